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
from numba import njit

from ..errors import SolverError
from ..kernel import element_loop
from ..linalg import Factorization, factorize_storage, solve_storage
from .convergence import is_at_roundoff, vector_norm

EPSILON = float(np.finfo(float).eps)
CONVERGED, FAILED = 0, 1


@njit(cache=True)
def _residual_and_floor(kernel, reduction, external, load_factor, z, residual):
    """Tᵀ(Q(u) - λ Q_e) into ``residual`` at u = T z + g; returns (‖residual‖, its round-off
    floor 1000 ε ‖Tᵀ(|Q| + λ|Q_e|)‖, the magnitudes summed by parts)."""
    d, w, elements, law, parameters, scatter, tangent, magnitude = kernel
    t_indptr, t_indices, t_data, offset, displacement, force = reduction
    none, no_scatter = np.zeros(1), np.zeros((1, 1), np.int64)
    for i in range(displacement.shape[0]):
        s = offset[i]
        for p in range(t_indptr[i], t_indptr[i + 1]):
            s += t_data[p] * z[t_indices[p]]
        displacement[i] = s
    force[:] = 0.0
    magnitude[:] = 0.0
    element_loop(d, w, elements, displacement, law, parameters, False, force, magnitude,
                 no_scatter, none)
    residual[:] = 0.0
    scale = np.zeros(residual.shape[0])
    for i in range(displacement.shape[0]):
        for p in range(t_indptr[i], t_indptr[i + 1]):
            j = t_indices[p]
            residual[j] += t_data[p] * (force[i] - load_factor * external[i])
            scale[j] += t_data[p] * (magnitude[i] + load_factor * abs(external[i]))
    return vector_norm(residual), 1000.0 * EPSILON * vector_norm(scale)


@njit(cache=True)
def newton(kernel, reduction, linear, external, load_factor, z, settings):
    """Newton iterations at a fixed load factor, in one compiled call; ``z`` is updated.

    ``settings``: ‖Tᵀ Q_e‖ (N), tolerance, increment tolerance (m), body size (m), maximum
    iterations. Returns (status, iterations, relative residual).
    """
    d, w, elements, law, parameters, scatter, tangent, magnitude = kernel
    displacement, force = reduction[4], reduction[5]
    kind, key, band_rows, order, op_indptr, op_indices, op_data, storage = linear
    scale, tolerance, increment_tolerance, extent = settings[:4]
    max_iterations = int(settings[4])
    none = np.zeros(1)
    residual = np.empty(z.shape[0])
    norm, floor = _residual_and_floor(kernel, reduction, external, load_factor, z, residual)
    norm /= scale
    growth = 0
    for iteration in range(1, max_iterations + 1):
        # tangent at the current u (left in ``displacement`` by the residual)
        tangent[:] = 0.0
        force[:] = 0.0
        element_loop(d, w, elements, displacement, law, parameters, True, force, none, scatter,
                     tangent)
        for i in range(storage.shape[0]):
            s = 0.0
            for p in range(op_indptr[i], op_indptr[i + 1]):
                s += op_data[p] * tangent[op_indices[p]]
            storage[i] = s
        if not factorize_storage(kind, key, storage, band_rows):
            return FAILED, iteration - 1, norm  # a singular tangent
        correction = solve_storage(kind, key, storage, band_rows, order, residual)
        step = vector_norm(correction)
        if not np.isfinite(step):
            return FAILED, iteration - 1, norm
        for i in range(z.shape[0]):
            z[i] -= correction[i]
        previous = norm
        norm, floor = _residual_and_floor(kernel, reduction, external, load_factor, z,
                                          residual)
        norm /= scale
        if not np.isfinite(norm):
            return FAILED, iteration, norm
        growth = growth + 1 if norm > previous else 0
        if growth >= 3 or norm > 1e6 * max(previous, 1.0):
            return FAILED, iteration, norm
        # converged: residual below the tolerance, or at its round-off floor, with a small
        # last increment; or an increment at the round-off of the coordinates themselves
        # (nothing left to improve in double precision) with a residual below √tolerance
        if norm <= max(tolerance, floor / scale) and step <= increment_tolerance:
            return CONVERGED, iteration, norm
        if is_at_roundoff(step, norm, z, extent, tolerance):
            return CONVERGED, iteration, norm
    return FAILED, max_iterations, norm


@dataclass
class StaticStats:
    """Counters of a static solve."""

    newton_iterations: int = 0
    load_steps: int = 0
    cutbacks: int = 0
    wall_time_s: float = 0.0
    history: list = field(default_factory=list)  # (load factor, iterations, relative residual)

    @property
    def relative_residual(self):
        """‖Tᵀ(Q - λQ_e)‖ / ‖Tᵀ Q_e‖ of the last converged step (0 without a load)."""
        return float(self.history[-1][2]) if self.history else 0.0

    def as_dict(self):
        return {"newton_iterations": self.newton_iterations, "load_steps": self.load_steps,
                "cutbacks": self.cutbacks, "wall_time_s": self.wall_time_s,
                "relative_residual": self.relative_residual}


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
        self.load_factor = 0.0  # the last converged load factor
        self._pattern = model.kernel.reduced_pattern(elimination)
        self._arrays = None

    def residual(self, z, load_factor):
        """Reduced residual Tᵀ(Q(u) - λ Q_e)."""
        u = self.elimination.expand(z)
        return self.elimination.reduce_vector(self.model.kernel.force(u) - load_factor
                                              * self.external_force)

    def _newton(self, z, load_factor, reduced_load):
        """Newton iterations at a fixed load factor (:func:`newton`, compiled). Returns (z,
        iterations, relative residual, converged).

        The residual is evaluated after every update (a force-only pass), so a converged
        iterate costs no extra tangent.
        """
        kernel, pattern = self.model.kernel, self._pattern
        if self._arrays is None:
            (t_indptr, t_indices, t_data, offset), displacement, force = \
                kernel.reduction_arrays(self.elimination)
            storage = np.empty(int(np.prod(pattern.shape)))
            self._factors = Factorization(pattern, storage)  # its SuperLU slot, if any
            self._arrays = (
                (*kernel.compiled_arrays(), np.zeros(kernel.nnz), np.zeros(kernel.n)),
                (t_indptr, t_indices, t_data, offset, displacement, force),
                (pattern.kind_code, self._factors.key, pattern.band_rows, pattern.order,
                 *pattern.operator_arrays(), storage))
        settings = np.array([np.linalg.norm(reduced_load), self.tolerance,
                             self.increment_tolerance, self._extent, self.max_iterations])
        z = np.array(z, dtype=float)
        status, iterations, norm = newton(*self._arrays, self.external_force, load_factor, z,
                                          settings)
        self.stats.newton_iterations += iterations
        return z, iterations, norm, status == CONVERGED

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
                self.load_factor = load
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
                    f"after {self.stats.load_steps} load steps",
                    load_factor=load, displacement=elim.expand(z))
        self.stats.wall_time_s = time.perf_counter() - start
        return elim.expand(z)
