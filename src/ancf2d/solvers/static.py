"""Static equilibrium by Newton-Raphson with load stepping.

Solves Tᵀ [Q(u) - λ Q_e] = 0, u = T z + g, for the load factor λ going from 0 to 1, where u is
the displacement of the coordinates from the undeformed ones, Q the elastic force, Q_e the dead
external load and T, g the exact elimination of the supports (written for u).
Each load step starts from the last converged state; a step whose Newton iteration fails
(non-finite or growing residual, a singular tangent, too many iterations) is cut back to half
and retried, and the step grows back (doubling, up to the initial increment) after easy steps.
A step is converged when the residual, relative to the full external load, is below
``tolerance`` and the last increment is small compared with the size of the body. Where the
tolerance asks for more than the arithmetic can give, the residual's round-off floor (1000 ε
times the sum of the magnitudes of the force contributions) takes its place; and a step whose
Newton increment is at the round-off of the coordinates (1e3 ε of their norm) is converged when
its residual is below √tolerance: in slender bodies the strains are formed from rotations much
larger than themselves, and the residual stalls above the floor while the state no longer
changes.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError
from .convergence import is_at_roundoff


@dataclass
class StaticStats:
    """Counters of a static solve."""

    newton_iterations: int = 0
    load_steps: int = 0
    cutbacks: int = 0
    wall_time_s: float = 0.0
    history: list = field(default_factory=list)  # (load factor, iterations, relative residual)

    def as_dict(self):
        return {"newton_iterations": self.newton_iterations, "load_steps": self.load_steps,
                "cutbacks": self.cutbacks, "wall_time_s": self.wall_time_s}


class StaticProblem:
    """A static problem that owns its Newton solver.

    Parameters
    ----------
    model : ancf2d.model.Model
    elimination : ancf2d.constraints.Elimination
        The supports, eliminated for the displacement u.
    external_force : ndarray
        Dead generalised load Q_e at load factor 1, N.
    load_steps : int
        Number of initial equal load increments.
    tolerance : float
        Relative residual ‖Tᵀ(Q - λQ_e)‖ / ‖Tᵀ Q_e‖ at convergence (relative to the full
        load, so that the criterion does not fall below round-off at small load factors).
    max_iterations : int
        Newton iterations per load step before the step is cut back.
    min_step : float
        Smallest load increment, as a fraction of the initial increment, before giving up.
    """

    def __init__(self, model, elimination, external_force, load_steps=10, tolerance=1e-10,
                 max_iterations=25, min_step=1e-4, increment_tolerance=None):
        self.model = model
        self.elimination = elimination
        self.external_force = np.asarray(external_force, float)
        self.load_steps = int(load_steps)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.min_step = float(min_step)
        extent = float(np.ptp(model.mesh.p)) if model.mesh.p.size else 1.0
        self._extent = extent
        self.increment_tolerance = (increment_tolerance if increment_tolerance is not None
                                    else max(np.sqrt(self.tolerance), 1e-12) * extent)
        self.stats = StaticStats()
        self._pattern = model.kernel.reduced_pattern(elimination)

    def residual(self, z, load_factor):
        """Reduced residual Tᵀ(Q(u) - λ Q_e)."""
        u = self.elimination.expand(z)
        return self.elimination.reduce_vector(self.model.kernel.force(u) - load_factor
                                              * self.external_force)

    def _residual_and_floor(self, z, load_factor):
        """Reduced residual and its round-off floor, 1000 ε ‖Tᵀ(|Q| + λ|Q_e|)‖ summed by parts."""
        elim = self.elimination
        force, magnitude = self.model.kernel.force_and_magnitude(elim.expand(z))
        residual = elim.reduce_vector(force - load_factor * self.external_force)
        scale = elim.reduce_vector(magnitude + load_factor * np.abs(self.external_force))
        return residual, 1000.0 * np.finfo(float).eps * np.linalg.norm(scale)

    def _correction(self, z, residual):
        """Newton correction -K_r⁻¹ r at z, or None when the tangent is singular."""
        elim, kernel = self.elimination, self.model.kernel
        u = elim.expand(z)
        try:
            _, data = kernel.tangent_data(u)
            return self._pattern.solve(self._pattern.reduce(data), -residual)
        except (RuntimeError, np.linalg.LinAlgError):
            return None

    def _newton(self, z, load_factor, reduced_load):
        """Newton iterations at a fixed load factor. Returns (z, iterations, residual, ok).

        The residual is evaluated after every update (a force-only pass), so a converged
        iterate costs no extra tangent.
        """
        scale = np.linalg.norm(reduced_load)
        residual, floor = self._residual_and_floor(z, load_factor)
        norm = np.linalg.norm(residual) / scale
        growth = 0
        for iteration in range(1, self.max_iterations + 1):
            dz = self._correction(z, residual)
            if dz is None or not np.all(np.isfinite(dz)):
                return z, iteration, norm, False
            z = z + dz
            self.stats.newton_iterations += 1
            previous = norm
            residual, floor = self._residual_and_floor(z, load_factor)
            norm = np.linalg.norm(residual) / scale
            if not np.isfinite(norm):
                return z, iteration, norm, False
            growth = growth + 1 if norm > previous else 0
            if growth >= 3 or norm > 1e6 * max(previous, 1.0):
                return z, iteration, norm, False
            # converged: residual below the tolerance, or at its round-off floor, with a small
            # last increment; or an increment at the round-off of the coordinates themselves
            # (nothing left to improve in double precision) with a residual below √tolerance
            step = np.linalg.norm(dz)
            if ((norm <= max(self.tolerance, floor / scale) and step <= self.increment_tolerance)
                    or is_at_roundoff(step, norm, z, self._extent, self.tolerance)):
                return z, iteration, norm, True
        return z, self.max_iterations, norm, False

    def solve(self, initial=None):
        """Run the load stepping from ``initial`` (default: undeformed).

        Returns
        -------
        ndarray
            The displacement u of all coordinates at λ = 1 (e = e_ref + u).

        Raises
        ------
        SolverError
            When a load step fails even at the smallest increment; the message gives the last
            converged load factor.
        """
        start = time.perf_counter()
        elim = self.elimination
        z = elim.restrict(np.zeros(self.model.n) if initial is None else initial)
        reduced_load = elim.reduce_vector(self.external_force)
        if not np.any(reduced_load):
            self.stats.wall_time_s = time.perf_counter() - start
            return elim.expand(z)
        nominal = 1.0 / self.load_steps
        step = nominal
        load = 0.0
        easy = 0
        while load < 1.0 - 1e-14:
            step = min(step, 1.0 - load)
            trial, iterations, norm, ok = self._newton(z, load + step, reduced_load)
            if ok:
                z, load = trial, load + step
                self.stats.load_steps += 1
                self.stats.history.append((load, iterations, float(norm)))
                easy = easy + 1 if iterations <= 6 else 0
                if easy >= 2 and step < nominal:
                    step, easy = min(2.0 * step, nominal), 0
                continue
            self.stats.cutbacks += 1
            step *= 0.5
            easy = 0
            if step < self.min_step * nominal:
                self.stats.wall_time_s = time.perf_counter() - start
                raise SolverError(
                    f"Newton failed at load factor {load + 2 * step:.6g} even with a load "
                    f"increment of {2 * step:.3g}; last converged load factor {load:.6g} "
                    f"after {self.stats.load_steps} load steps")
        self.stats.wall_time_s = time.perf_counter() - start
        return elim.expand(z)
