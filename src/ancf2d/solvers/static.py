"""Static equilibrium by Newton-Raphson with load stepping.

Solves Tᵀ [Q(u) - λ Q_e] = 0, u = T z + g, for the load factor λ going from 0 to 1, where u is
the displacement of the coordinates from the undeformed ones, Q the elastic force, Q_e the dead
external load and T, g the exact elimination of the supports (written for u).
Each load step starts from the last converged state; a step whose Newton iteration fails
(non-finite or growing residual, a singular tangent, too many iterations) is cut back to half
and retried, and the step grows back (doubling, up to the initial increment) after two easy
steps (at most six iterations; :mod:`ancf2d.solvers.stepping`, the controller that relaxation
shares). The iterations of a load step are one call of the compiled Newton core
(:mod:`ancf2d.solvers.newton`), in chunks when a progress line is drawn, so that a long load
step shows its iterations and residual there. A step is converged when the residual, relative
to the full external load, is below ``tolerance`` and the last increment is small compared
with the size of the body. Where the tolerance asks for more than the arithmetic can give,
the residual's round-off floor (1000 ε times the sum of the magnitudes of the force
contributions) takes its place; and a step whose Newton increment is at the round-off of the
coordinates (1e3 ε of their norm) is converged when its residual is below √tolerance: in
slender bodies the strains are formed from rotations much larger than themselves, and the
residual stalls above the floor while the state no longer changes.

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

import numpy as np

from ..compiled.abi import NewtonSettings
from ..errors import SolverError
from ..linalg import Factorization
from . import newton as core
from .inversion import check_inversion
from .linear import tiny_load_answer
from .status import CONVERGED, Record
from .stepping import StepController

CONTROLS = ("load", "arc-length", "auto")
LINE_SEARCH = False  # the default of StaticProblem(line_search=...)
EASY_ITERATIONS = 6  # a load step that took at most this many iterations is easy


class StaticStats(Record):
    """Counters of a static solve."""

    def __init__(self):
        self.newton_iterations = 0  #: over all load steps
        self.load_steps = 0  #: converged load steps
        self.cutbacks = 0  #: halved load steps
        self.wall_time_s = 0.0  #: the solve alone, s (set-up is ``setup_s``)
        self.history = []  # (load factor, iterations, relative residual)
        self.arc_length_steps = 0  # converged steps of the arc-length continuation
        self.control = "load"  # how the path was followed: "load", "arc-length", "load+arc-length"
        self.negative_eigenvalues = 0  # of the reduced tangent at the answer
        self.stability_changes = []  # (load factor, count before, count after)
        self.min_jacobian = None  # smallest det F (beam: |r'|) of the answer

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


class PathPoint(Record):
    """One converged state of the equilibrium path: its ``load_factor``, the
    ``negative_eigenvalues`` of the reduced tangent Tᵀ K T there and the reduced state ``z``.

    The count comes from the pivots of a factorisation: for load control that of the last
    Newton iteration, one update before the converged state, or at the state itself after a
    one-iteration step and at λ = 1; for arc-length at the state itself.
    """

    def __init__(self, load_factor, negative_eigenvalues, z):
        self.load_factor = load_factor
        self.negative_eigenvalues = negative_eigenvalues
        self.z = z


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
        self.external_force = np.ascontiguousarray(external_force, dtype=float)
        self.load_steps = int(load_steps)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.min_step = float(min_step)
        self.allow_inverted = bool(allow_inverted)
        extent = self._extent = model.extent
        self.increment_tolerance = float(increment_tolerance if increment_tolerance is not None
                                         else max(np.sqrt(self.tolerance), 1e-12) * extent)
        self.stats = StaticStats()
        self.progress = progress  # progress(load factor, note) before and after each step
        self.load_factor = 0.0  # the last converged load factor
        self._pattern = model.kernel.reduced_pattern(elimination)
        self._arrays = None
        self._core = None  # the Newton core's compiled entry for these arrays (_prepare)
        self._state_min_jacobian = None  # of the state _newton returned, where at λ = 1
        self._answer_min_jacobian = None  # of the answer of _solve, where the core gave it
        self._settings = None  # the Newton core's NewtonSettings (_core_settings)

    def residual(self, z, load_factor):
        """Reduced residual Tᵀ(Q(u) - λ Q_e)."""
        u = self.elimination.expand(z)
        return self.elimination.reduce_vector(self.model.kernel.force(u) - load_factor
                                              * self.external_force)

    def _newton(self, z, load_factor, count=True):
        """Newton iterations at a fixed load factor (the compiled core,
        :func:`~ancf2d.solvers.newton.static_newton`). Returns (z, iterations, relative residual,
        converged).

        The residual is evaluated after every update (a force-only pass), so a converged
        iterate costs no extra tangent. With ``count``, a converged state also gets its
        stability count (:meth:`_negative_count`) and, at λ = 1, its smallest det F
        (``_state_min_jacobian``) in the same call. With a live progress line, a long solve
        reports its iterations (:meth:`_report_iteration`).
        """
        self._prepare()
        settings = self._core_settings()
        z = np.array(z, dtype=float)
        report = None
        if self._live_progress():
            def report(iteration, norm):
                self._report_iteration(load_factor, iteration, norm)
        work = self._work
        status = core.iterate(self._core, (*self._arrays, self.external_force,
                                           float(load_factor), z, settings, work),
                              work, settings.max_iterations, report, (bool(count),))
        iterations = int(work.counts[core.ITERATIONS])
        self.stats.newton_iterations += iterations
        converged = status == CONVERGED
        self._state_min_jacobian = (float(work.values[core.MIN_JACOBIAN])
                                    if count and converged and load_factor >= 1.0 - 1e-14
                                    else None)
        return z, iterations, float(work.values[core.NORM]), converged

    def _core_settings(self):
        """The Newton core's settings (built once): a fresh tangent at every iteration, no
        stagnation tests; the residual's scale ‖Tᵀ Q_e‖ left to the core (NaN)."""
        if self._settings is None:
            self._settings = NewtonSettings(np.nan, self.tolerance, self.increment_tolerance,
                                            self._extent, self.max_iterations,
                                            self.line_search, -1.0, -1.0, 0)
        return self._settings

    def prepare(self):
        """Build the compiled loops' arrays and load their code (part of the set-up, so that
        ``stats.wall_time_s`` is the solve alone): the one entry of the Newton core, which
        also counts the stability, measures det F at the answer and scales the residual."""
        self._prepare()

    def _prepare(self):
        """Build the compiled loops' arrays once, and find the Newton core's compiled entry
        for them (:meth:`~ancf2d.kernel.ElasticKernel.compiled_entry`: loaded once per kernel
        and elimination, and then called without numba's per-call type dispatch; every
        argument has its type by construction: the kernel's records, float64 vectors, the
        settings and work records built here)."""
        kernel, pattern = self.model.kernel, self._pattern
        if self._arrays is None:
            self._factors = Factorization(pattern, np.empty(pattern.storage_size))
            self._arrays = (kernel.element_arrays(magnitude=True, into=self._factors),
                            kernel.reduction(self.elimination), self._factors.linear_system())
            self._work = core.new_work(pattern.size)
            z = np.zeros(pattern.size)
            self._core = kernel.compiled_entry(
                core.static_newton, self.elimination, *self._arrays, self.external_force, 1.0,
                z, self._core_settings(), self._work, 1, True)
        return self._arrays

    def _negative_count(self):
        """Negative eigenvalues of the tangent at the state the last :meth:`_newton` converged
        to, as the core counted them (:func:`~ancf2d.solvers.newton._converged_state`); a
        singular tangent counts as all of them (reported as not stable)."""
        negative = int(self._work.counts[core.NEGATIVE])
        if negative == core.SINGULAR_TANGENT:
            return self._pattern.size
        return negative if negative >= 0 else self._factors.negative_pivots()

    def _factorize_at(self, z):
        """Factorise the reduced tangent at z into ``self._factors`` (its band LDLᵀ's
        negative pivots into the core's ``NEGATIVE`` count); False where it is singular."""
        arrays = self._prepare()
        z = np.ascontiguousarray(z, dtype=float)
        return self._core(*arrays, self.external_force, 1.0, z, self._core_settings(), self._work,
                          core.FACTORIZE_ONLY, False) == CONVERGED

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
        check_inversion(self.model, displacement, self.stats, self.allow_inverted,
                        smallest=self._answer_min_jacobian)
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
        self._answer_min_jacobian = None
        if not reduced_load.any():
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
        steps = StepController(nominal, self.min_step * nominal, EASY_ITERATIONS)
        load = 0.0
        while load < 1.0 - 1e-14:
            step = steps.propose(1.0 - load)
            self._report(load, f"Newton at load factor {load + step:.4g}")
            trial, iterations, norm, ok = self._newton(z, load + step)
            if ok:
                z, load = trial, load + step
                self.load_factor = load
                self.stats.load_steps += 1
                self.stats.history.append((load, iterations, float(norm)))
                self._record(z, load, self._negative_count())
                self._answer_min_jacobian = self._state_min_jacobian
                steps.accept(iterations)
                continue
            self.stats.cutbacks += 1
            if not steps.reject():
                failed = steps.failed
                if self.control == "auto":
                    self.stats.control = "load+arc-length"
                    return self._arc_length(z, load, reduced_load, failed, start)
                self.stats.wall_time_s = time.perf_counter() - start
                raise SolverError(
                    f"Newton failed at load factor {load + failed:.6g} even with a load "
                    f"increment of {failed:.3g}; last converged load factor {load:.6g} "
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
        if self._factorize_at(z):
            negative = int(self._work.counts[core.NEGATIVE])
            negative = negative if negative >= 0 else self._factors.negative_pivots()
            text += (f" and the tangent has {negative} negative eigenvalue"
                     f"{'' if negative == 1 else 's'}")
        else:
            text += " and the tangent is singular"
        return (text + ": a limit point or bifurcation of the load path (or a material "
                "instability) stops load control; try analysis.control = \"arc-length\" or "
                "\"auto\", or analysis.type = \"relaxation\"")

    def _live_progress(self):
        """Whether a progress line is drawn (a callback whose ``enabled`` is not False)."""
        return self.progress is not None and getattr(self.progress, "enabled", True)

    def _report(self, load, note, force=True):
        if self.progress is not None:
            stats = self.stats
            self.progress(load, f"{stats.load_steps} steps, {stats.newton_iterations} Newton "
                                f"iterations{'; ' + note if note else ''}", force=force)

    def _report_iteration(self, target, iteration, norm):
        """Within a long Newton solve at load factor ``target``: its iteration and relative
        residual on the progress line (drawn at the bar's pace, not forced)."""
        self._report(self.load_factor, f"Newton at load factor {target:.4g}: iteration "
                                       f"{iteration}, residual {norm:.2e}", force=False)


def smallest_jacobian(model, u):
    """Smallest det F (plane) or stretch |r'| (beam) over the quadrature points at the
    displacement u: <= 0 means an element turned inside out (or a beam folded onto itself)."""
    return model.min_jacobian(u)
