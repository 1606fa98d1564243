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

``line_search`` adds an energy line search to the Newton update (off by default: measured, it
costs 2 to 4 times the iterations on the paper's benchmarks). ``control = "arc-length"``
follows the path by arc-length continuation instead of load steps, ``"auto"`` switches to it
where a load step fails (:mod:`ancf2d.solvers.continuation`; load control cannot pass a limit
point). Every converged step is recorded in ``path`` with the number of negative eigenvalues
of the reduced tangent (its inertia, from the pivots of the factorisations), so that an
unstable equilibrium is reported as such (``stats.stable``). A failure says what the last
converged state showed: its smallest det F and the inertia of its tangent (docs/statics.md).
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .._jit import load_compiled, njit
from ..compiled.abi import NewtonSettings
from ..compiled.sparse import csr_matvec, expand, reduce
from ..errors import SolverError
from ..kernel import assemble
from ..linalg import Factorization, factorize_storage, solve_storage
from .convergence import is_at_roundoff, vector_norm
from .inversion import check_inversion
from .linear import tiny_load_answer
from .status import CONVERGED, NON_FINITE, NOT_CONVERGED, SINGULAR

EPSILON = float(np.finfo(float).eps)
CONTROLS = ("load", "arc-length", "auto")
LINE_SEARCH = False  # the default of StaticProblem(line_search=...)


@njit(cache=True)
def _residual_and_floor(kernel, reduction, external, load_factor, z, residual):
    """Tᵀ(Q(u) - λ Q_e) into ``residual`` at u = T z + g (``kernel``: ElementArrays with a
    magnitude buffer, ``reduction``: Reduction); returns (‖residual‖, its round-off floor
    1000 ε ‖Tᵀ(|Q| + λ|Q_e|)‖, the magnitudes summed by parts)."""
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(False), bool(True))  # noqa: UP018
    reduce(r.t_indptr, r.t_indices, r.t_data, r.force - load_factor * external, residual)
    scale = np.empty(residual.shape[0])
    reduce(r.t_indptr, r.t_indices, r.t_data, kernel.magnitude + load_factor * np.abs(external),
           scale)
    return vector_norm(residual), 1000.0 * EPSILON * vector_norm(scale)


@njit(cache=True)
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def newton(kernel, reduction, linear, external, load_factor, z, settings):
    """Newton iterations at a fixed load factor, in one compiled call; ``z`` is updated.

    ``kernel``, ``reduction``, ``linear``, ``settings``: the records of
    :mod:`ancf2d.compiled.abi` (ElementArrays with tangent and magnitude buffers, Reduction,
    LinearSystem, NewtonSettings). Returns (status, iterations, relative residual, size of the
    last correction in m).

    The line search (Crisfield, Non-linear Finite Element Analysis of Solids and Structures,
    vol. 1, 1991, Sec. 9.5) looks along the Newton correction d for the minimum of the total
    potential Π(z - α d), whose slope is -dᵀ r(z - α d): where the tangent is definite
    (dᵀ r(z) > 0) and the full step overshoots (dᵀ r(z - d) < -0.8 dᵀ r(z)), α is cut by
    regula falsi on dᵀ r, within [0.1 α, 0.9 α], up to eight times. Near the solution the full
    step is kept (dᵀ r(z - d) is of second order), so Newton's quadratic convergence stays.
    """
    scale, tolerance = settings.load_norm, settings.tolerance
    increment_tolerance, extent = settings.increment_tolerance, settings.extent
    max_iterations, line_search = settings.max_iterations, settings.line_search
    residual = np.empty(z.shape[0])
    norm, floor = _residual_and_floor(kernel, reduction, external, load_factor, z, residual)
    norm /= scale
    growth = 0
    for iteration in range(1, max_iterations + 1):
        # tangent at the current u (left in ``displacement`` by the residual)
        assemble(kernel, reduction.displacement, reduction.force, bool(True),  # noqa: UP018
                 bool(False))  # noqa: UP018
        csr_matvec(linear.op_indptr, linear.op_indices, linear.op_data, kernel.tangent,
                   linear.storage)
        if not factorize_storage(linear.kind, linear.key, linear.storage, linear.band_rows):
            return SINGULAR, iteration - 1, norm, np.inf
        # solved for the residual scaled to unit norm, so that a tiny one (a load of 1e-320 N)
        # does not lose its digits to subnormal arithmetic in the substitutions
        size = vector_norm(residual)
        correction = solve_storage(linear.kind, linear.key, linear.storage, linear.band_rows,
                                   linear.order,
                                   residual / size if size > 0.0 else residual) * size
        step = vector_norm(correction)
        slope = _dot(correction, residual)  # -dΠ/dα at α = 0: > 0 where K is definite
        if not np.isfinite(step):
            return NON_FINITE, iteration - 1, norm, np.inf
        for i in range(z.shape[0]):
            z[i] -= correction[i]
        previous = norm
        norm, floor = _residual_and_floor(kernel, reduction, external, load_factor, z,
                                          residual)
        norm /= scale
        if line_search and slope > 0.0:
            # energy line search: the total potential Π along z - α d has the slope
            # -dᵀ r(z - α d); where the full step overshoots its minimum (dᵀ r turns
            # negative beyond -η dᵀ r(z), η = 0.8) α is cut by regula falsi on dᵀ r
            alpha = 1.0
            after = _dot(correction, residual) if np.isfinite(norm) else -np.inf
            for _ in range(8):
                if after >= -0.8 * slope:
                    break
                trial = alpha * slope / (slope - after) if np.isfinite(after) else 0.5 * alpha
                trial = min(max(trial, 0.1 * alpha), 0.9 * alpha)
                for i in range(z.shape[0]):
                    z[i] += (alpha - trial) * correction[i]
                alpha = trial
                norm, floor = _residual_and_floor(kernel, reduction, external, load_factor,
                                                  z, residual)
                norm /= scale
                after = _dot(correction, residual) if np.isfinite(norm) else -np.inf
            step *= alpha
        if not np.isfinite(norm):
            return NON_FINITE, iteration, norm, np.inf
        growth = growth + 1 if norm > previous else 0
        if growth >= 3 or norm > 1e6 * max(previous, 1.0):
            return NOT_CONVERGED, iteration, norm, step
        # converged: residual below the tolerance, or at its round-off floor, with a small
        # last increment; or an increment at the round-off of the coordinates themselves
        # (nothing left to improve in double precision) with a residual below √tolerance
        if norm <= max(tolerance, floor / scale) and step <= increment_tolerance:
            return CONVERGED, iteration, norm, step
        if is_at_roundoff(step, norm, z, extent, tolerance):
            return CONVERGED, iteration, norm, step
    return NOT_CONVERGED, max_iterations, norm, np.inf


@dataclass
class StaticStats:
    """Counters of a static solve."""

    newton_iterations: int = 0
    load_steps: int = 0
    cutbacks: int = 0
    wall_time_s: float = 0.0
    history: list = field(default_factory=list)  # (load factor, iterations, relative residual)
    arc_length_steps: int = 0  # converged steps of the arc-length continuation
    control: str = "load"  # how the path was followed: "load", "arc-length" or "load+arc-length"
    negative_eigenvalues: int = 0  # of the reduced tangent at the answer
    stability_changes: list = field(default_factory=list)  # (load factor, count before, after)
    min_jacobian: float | None = None  # smallest det F (beam: |r'|) of the answer

    @property
    def relative_residual(self):
        """‖Tᵀ(Q - λQ_e)‖ / ‖Tᵀ Q_e‖ of the last converged step (0 without a load)."""
        return float(self.history[-1][2]) if self.history else 0.0

    def as_dict(self):
        return {"newton_iterations": self.newton_iterations, "load_steps": self.load_steps,
                "cutbacks": self.cutbacks, "wall_time_s": self.wall_time_s,
                "relative_residual": self.relative_residual,
                "arc_length_steps": self.arc_length_steps, "control": self.control,
                "negative_eigenvalues": self.negative_eigenvalues,
                "stable": self.negative_eigenvalues == 0, "min_jacobian": self.min_jacobian}


@dataclass
class PathPoint:
    """One converged state of the equilibrium path.

    ``negative_eigenvalues`` counts the negative eigenvalues of the reduced tangent Tᵀ K T
    (from the pivots of a factorisation: for load control that of the last Newton iteration,
    one update before the converged state, or at the state itself after a one-iteration
    step and at λ = 1; for arc-length at the state itself).
    """

    load_factor: float
    negative_eigenvalues: int
    z: np.ndarray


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
    line_search : bool
        Backtrack along the Newton correction while it does not decrease the residual
        (:func:`newton`).
    control : {"load", "arc-length", "auto"}
        Follow the path by load steps, by arc-length continuation
        (:mod:`ancf2d.solvers.continuation`), or by load steps switching to arc-length where
        a load step fails at the smallest increment.
    max_arc_steps : int
        Arc-length steps allowed before giving up.
    progress : callable, optional
        ``progress(load_factor, note, force=True)`` before each load step and at the end
        (:class:`ancf2d.progress.ProgressBar`).
    allow_inverted : bool
        Accept an equilibrium with det F <= 0 somewhere (``analysis.allow_inverted``); by
        default it is a :class:`~ancf2d.errors.SolverError`.

    After :meth:`solve`, ``path`` holds a :class:`PathPoint` for every converged step.
    """

    def __init__(self, model, elimination, external_force, load_steps=10, tolerance=1e-10,
                 max_iterations=25, min_step=1e-4, increment_tolerance=None,
                 line_search=LINE_SEARCH, control="load", max_arc_steps=500, progress=None,
                 allow_inverted=False):
        if control not in CONTROLS:
            raise ValueError(f"control = {control!r}: must be one of {', '.join(CONTROLS)}")
        self.line_search = bool(line_search)
        self.control = control
        self.max_arc_steps = int(max_arc_steps)
        self.path = []
        self.model = model
        self.elimination = elimination
        self.external_force = np.asarray(external_force, float)
        self.load_steps = int(load_steps)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.min_step = float(min_step)
        self.allow_inverted = bool(allow_inverted)
        extent = float(np.ptp(model.mesh.p)) if model.mesh.p.size else 1.0
        self._extent = extent
        self.increment_tolerance = (increment_tolerance if increment_tolerance is not None
                                    else max(np.sqrt(self.tolerance), 1e-12) * extent)
        self.stats = StaticStats()
        self.progress = progress  # progress(load factor, note) before and after each step
        self.load_factor = 0.0  # the last converged load factor
        self._last_step = np.inf  # size of Newton's last correction, m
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
        self._prepare()
        settings = NewtonSettings(vector_norm(reduced_load), self.tolerance,
                                  self.increment_tolerance, self._extent,
                                  self.max_iterations, bool(self.line_search))
        z = np.array(z, dtype=float)
        status, iterations, norm, self._last_step = newton(*self._arrays, self.external_force,
                                                           load_factor, z,
                                          settings)
        self.stats.newton_iterations += iterations
        return z, iterations, norm, status == CONVERGED

    def prepare(self):
        """Build the compiled loops' arrays and load their code (part of the set-up, so that
        ``stats.wall_time_s`` is the solve alone): the Newton loop, the tangent
        factorisation of the stability count, the load's norm and the inversion check."""
        from .continuation import factorize_tangent

        z = np.zeros(self.elimination.T.shape[1])
        arrays = self._prepare()
        load_compiled(newton, *arrays, self.external_force, 1.0, z,
                      NewtonSettings(1.0, 1.0, 1.0, 1.0, 1, False))
        load_compiled(factorize_tangent, *arrays, z)
        load_compiled(vector_norm, z)
        self.model.kernel.prepare_min_jacobian()

    def _prepare(self):
        """Build the compiled loops' arrays once."""
        kernel, pattern = self.model.kernel, self._pattern
        if self._arrays is None:
            storage = np.empty(int(np.prod(pattern.shape)))
            self._factors = Factorization(pattern, storage)  # its SuperLU slot, if any
            self._arrays = (kernel.element_arrays(tangent=True, magnitude=True),
                            kernel.reduction(self.elimination), self._factors.linear_system())
        return self._arrays

    def _inertia(self, z, iterations, load):
        """Negative eigenvalues of the tangent after a converged load step, from Newton's last
        factorisation (at the iterate before the last update) after two or more iterations;
        factorised at the converged state itself after one iteration (the last factorisation
        was then at the previous state), and at the answer (λ = 1) unless Newton's last
        correction was below 1e-8 of the coordinates: the tangent then differs from the one
        factorised by that much, and so could only change its inertia for an eigenvalue that
        is zero to within 1e-8 of the matrix, a state singular to the precision of the count."""
        settled = self._last_step <= 1e-8 * (float(np.linalg.norm(z)) + self._extent)
        if iterations <= 1 or (load >= 1.0 - 1e-14 and not settled):
            from .continuation import factorize_tangent

            if not factorize_tangent(*self._prepare(), z):
                return self._pattern.size  # singular: reported as not stable
        return self._factors.negative_pivots()

    def _record(self, z, load_factor, negative):
        """Append a converged state to ``path`` and note a change of the stability count."""
        if self.path and self.path[-1].negative_eigenvalues != negative:
            self.stats.stability_changes.append(
                (float(load_factor), self.path[-1].negative_eigenvalues, int(negative)))
        self.path.append(PathPoint(float(load_factor), int(negative), np.array(z)))
        self.load_factor = float(load_factor)
        self.stats.negative_eigenvalues = int(negative)

    def solve(self, initial=None):
        """Follow the load path from ``initial`` (default: undeformed; :meth:`_solve`), and
        check that the answer has no inverted element
        (:func:`~ancf2d.solvers.inversion.check_inversion`; ``stats.min_jacobian``) unless
        ``allow_inverted``. Returns the displacement u of all coordinates at λ = 1."""
        displacement = self._solve(initial)
        check_inversion(self.model, displacement, self.stats, self.allow_inverted)
        return displacement

    def _solve(self, initial=None):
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
        self.path = []
        if not np.any(reduced_load):
            self.stats.wall_time_s = time.perf_counter() - start
            return elim.expand(z)
        tiny = tiny_load_answer(self.model, elim, self.external_force) if initial is None \
            else None
        if tiny is not None:  # the linear answer is exact to round-off
            self.load_factor = 1.0
            self.stats.load_steps = 1
            self.stats.history.append((1.0, 0, 0.0))
            self.stats.wall_time_s = time.perf_counter() - start
            self._report(1.0, "")
            return tiny
        if self.control == "arc-length":
            return self._arc_length(z, 0.0, reduced_load, 1.0 / self.load_steps, start)
        nominal = 1.0 / self.load_steps
        step = nominal
        load = 0.0
        easy = 0
        while load < 1.0 - 1e-14:
            step = min(step, 1.0 - load)
            self._report(load, f"Newton at load factor {load + step:.4g}")
            trial, iterations, norm, ok = self._newton(z, load + step, reduced_load)
            if ok:
                z, load = trial, load + step
                self.load_factor = load
                self.stats.load_steps += 1
                self.stats.history.append((load, iterations, float(norm)))
                self._record(z, load, self._inertia(z, iterations, load))
                easy = easy + 1 if iterations <= 6 else 0
                if easy >= 2 and step < nominal:
                    step, easy = min(2.0 * step, nominal), 0
                continue
            self.stats.cutbacks += 1
            step *= 0.5
            easy = 0
            if step < self.min_step * nominal:
                if self.control == "auto":
                    self.stats.control = "load+arc-length"
                    return self._arc_length(z, load, reduced_load, 2 * step, start)
                self.stats.wall_time_s = time.perf_counter() - start
                raise SolverError(
                    f"Newton failed at load factor {load + 2 * step:.6g} even with a load "
                    f"increment of {2 * step:.3g}; last converged load factor {load:.6g} "
                    f"after {self.stats.load_steps} load steps; {self.diagnosis(z)}",
                    load_factor=load, displacement=elim.expand(z))
        self._report(1.0, "")
        self.stats.wall_time_s = time.perf_counter() - start
        return elim.expand(z)

    def _arc_length(self, z, load, reduced_load, increment, start):
        from .continuation import arc_length

        if self.stats.control == "load":
            self.stats.control = "arc-length"
        try:
            z = arc_length(self, z, load, reduced_load, increment)
        finally:
            self.stats.wall_time_s = time.perf_counter() - start
        return self.elimination.expand(z)

    def diagnosis(self, z):
        """What the state z shows, for a failure message: the smallest det F (or beam stretch)
        and the negative eigenvalues of the reduced tangent, with what to try."""
        u = self.elimination.expand(z)
        what = "beam stretch |r'|" if self.model.is_beam else "det F"
        text = f"there the smallest {what} is {smallest_jacobian(self.model, u):.3g}"
        from .continuation import factorize_tangent

        arrays = self._prepare()
        if factorize_tangent(*arrays, z):
            negative = self._factors.negative_pivots()
            text += (f" and the tangent has {negative} negative eigenvalue"
                     f"{'' if negative == 1 else 's'}")
        else:
            text += " and the tangent is singular"
        return (text + ": a limit point or bifurcation of the load path (or a material "
                "instability) stops load control; try analysis.control = \"arc-length\" or "
                "\"auto\", or analysis.type = \"relaxation\"")

    def _report(self, load, note):
        if self.progress is not None:
            stats = self.stats
            self.progress(load, f"{stats.load_steps} steps, {stats.newton_iterations} Newton "
                                f"iterations{'; ' + note if note else ''}", force=True)


def smallest_jacobian(model, u):
    """Smallest det F (plane) or stretch |r'| (beam) over the quadrature points at the
    displacement u: <= 0 means an element turned inside out (or a beam folded onto itself)."""
    return model.min_jacobian(u)
