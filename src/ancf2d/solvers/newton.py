r"""The one Newton core: the static Newton iterations and the pseudo-time steps of dynamic
relaxation, compiled.

It solves R(z) = 0 for the equation of an :class:`~ancf2d.compiled.abi.Equation`,

    R(z) = Tᵀ[Q(T z + g) - λ Q_e] + a M_r (z - z₀) + c,      tangent  K_r(z) + a M_r,

with Q the elastic force of the kernel, T, g the elimination of the supports and M_r = Tᵀ M T:

* a = 0: static equilibrium at the load factor λ (:mod:`ancf2d.solvers.static`, and the final
  step of arc-length continuation);
* a = 1/h² + c_d/h, c = -M_r v₀/h, λ = 1: the backward-Euler step z₀ → z of damped dynamic
  relaxation M_r z̈ + c_d M_r ż + Tᵀ[Q - Q_e] = 0 (:mod:`ancf2d.solvers.relaxation`), the
  affine residual of :func:`ancf2d.kernel.affine_residual_loop` with α = 1.

Convergence (relative to ``settings.load_norm`` = ‖Tᵀ Q_e‖):

* the residual below the tolerance, or below its round-off floor (1000 ε times the summed
  magnitudes of its contributions) where that is higher, with the last correction below
  ``increment_tolerance``;
* or the last correction at the round-off of the coordinates, 1e3 ε (‖z‖ + ``extent``), with
  the residual below √tolerance (:func:`~ancf2d.solvers.convergence.is_at_roundoff`): in
  slender bodies the residual stalls above the first floor while the state no longer changes;
* or, where ``loose`` >= 0, the residual below ``loose`` once Newton stagnates (a residual
  that falls by less than half).

Newton gives up when the residual grows three times in a row, jumps by 1e6, stagnates
``max_stagnation`` times in a row (where > 0), turns non-finite, when the tangent is singular,
or after ``max_iterations``. The tangent is assembled and factorised at every iteration
(``contraction`` < 0: statics) or kept, across iterations and across solves, while each
residual is below ``contraction`` times the previous one (relaxation: the factors of the
step's matrix K_r + a M_r serve many steps).

The state of a solve lives in a :class:`~ancf2d.compiled.abi.NewtonWork`, so that
:func:`iterate` can run it in chunks of iterations and report between them (the progress
line of a long load step) with the same iterates as in one call. Statics enters through
:func:`static_newton`, which builds its equation in compiled code; relaxation calls
:func:`newton` with its step's equation: one compiled specialisation serves both.
"""

import time

import numpy as np

from .._jit import njit
from ..compiled.abi import Equation, NewtonSettings, NewtonWork, ReducedMass
from ..compiled.sparse import expand, reduce, reduce_tangent
from ..kernel import assemble, min_jacobian_loop
from ..laws import THIN_BEAM
from ..linalg import BANDED, banded_negative_pivots, factorize_storage, solve_storage
from .convergence import is_at_roundoff, vector_norm
from .status import CONVERGED, NON_FINITE, NOT_CONVERGED, RUNNING, SINGULAR

EPSILON = float(np.finfo(float).eps)

# NewtonWork.values
NORM, FLOOR, PREVIOUS, STEP, MIN_JACOBIAN = range(5)
# NewtonWork.counts
ITERATIONS, GROWTH, STAGNATION, STARTED, FACTORIZATIONS, FACTORED, NEGATIVE = range(7)
#: ``counts[NEGATIVE]`` where the tangent is singular (-1: SuperLU's factors, counted from Python)
SINGULAR_TANGENT = -2

#: A solve with a progress report runs in chunks of iterations that last about this long, s.
REPORT_INTERVAL = 0.25
#: ``budget`` of :func:`static_newton` that asks for the tangent's factors at z alone
FACTORIZE_ONLY = -1


# The core's small helpers (_mass_part, _converged, _dot, _count_negative, _converged_state)
# are inlined by numba into their compiled callers (inline="always"): compiled on their own,
# each would be a compilation of its own and optimised and generated again in each caller's
# code on a first run.
@njit(cache=True)
def _static_part(kernel, reduction, external, load_factor, z, residual):
    """Tᵀ[Q(u) - λ Q_e] into ``residual`` at u = T z + g (left in ``reduction.displacement``);
    returns the magnitudes Tᵀ(|Q| + λ|Q_e|) of its contributions, N."""
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(False), bool(True))  # noqa: UP018
    # loops rather than array expressions (each compiles a kernel of its own on a first run)
    force, magnitude = r.force, kernel.magnitude
    loaded = np.empty(force.shape[0])
    for i in range(force.shape[0]):
        loaded[i] = force[i] - load_factor * external[i]
    reduce(r.t_indptr, r.t_indices, r.t_data, loaded, residual)
    for i in range(force.shape[0]):
        loaded[i] = magnitude[i] + load_factor * abs(external[i])
    scale = np.empty(residual.shape[0])
    reduce(r.t_indptr, r.t_indices, r.t_data, loaded, scale)
    return scale


@njit(cache=True, inline="always")
def _mass_part(mass, mass_factor, start, constant, z, residual, static, scale):
    """Adds a M_r (z - z₀) + c to ``residual`` (keeping its static part in ``static``) and
    the magnitudes of those terms to ``scale``."""
    for i in range(residual.shape[0]):
        static[i] = residual[i]
        signed = 0.0
        size = 0.0
        for p in range(mass.indptr[i], mass.indptr[i + 1]):
            term = mass.data[p] * (z[mass.indices[p]] - start[mass.indices[p]])
            signed += term
            size += abs(term)
        residual[i] += mass_factor * signed + constant[i]
        scale[i] += abs(mass_factor) * size + abs(constant[i])


@njit(cache=True)
def residual_and_floor(kernel, reduction, equation, z, residual, static):
    """R(z) of ``equation`` into ``residual`` (its static part Tᵀ[Q - λ Q_e] also into
    ``static`` where a != 0); returns (‖R‖, its round-off floor 1000 ε ‖Tᵀ(|Q| + λ|Q_e|)
    + |a M_r (z - z₀)| + |c|‖, the magnitudes summed by parts), N.

    ``kernel``: ElementArrays with a magnitude buffer; leaves u = T z + g in
    ``reduction.displacement``. (The core runs the same two parts itself, so that the static
    equation's unused mass arrays are not passed on at every call.)"""
    e = equation
    scale = _static_part(kernel, reduction, e.external, e.load_factor, z, residual)
    if e.mass_factor != 0.0:
        _mass_part(e.mass, e.mass_factor, e.start, e.constant, z, residual, static, scale)
    return vector_norm(residual), 1000.0 * EPSILON * vector_norm(scale)


@njit(cache=True)
def factorize_at(kernel, reduction, linear, mass_storage, mass_factor, z):
    """Assemble the reduced tangent Tᵀ K(T z + g) T, add a M_r (``mass_storage``: M_r in the
    tangent's storage; nothing where a = 0) and factorise it into ``linear``'s storage or
    SuperLU slot; returns False when it is singular."""
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(True), bool(False))  # noqa: UP018
    storage = linear.storage
    reduce_tangent(linear, kernel.tangent, storage)
    if mass_factor != 0.0:
        for i in range(storage.shape[0]):
            storage[i] += mass_factor * mass_storage[i]
    return factorize_storage(linear.kind, linear.key, storage, linear.band_rows)


@njit(cache=True)
def factorize_tangent(kernel, reduction, linear, z):
    """Assemble and factorise the reduced tangent Tᵀ K(T z + g) T (statics: its inertia, the
    arc-length predictor); returns False when it is singular. :func:`factorize_at` with
    a = 0, written out: a call through it would cost the reference counts of every array."""
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(True), bool(False))  # noqa: UP018
    reduce_tangent(linear, kernel.tangent, linear.storage)
    return factorize_storage(linear.kind, linear.key, linear.storage, linear.band_rows)


@njit(cache=True, inline="always")
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True, inline="always")
def _converged(norm, floor, step, stagnation, z, settings):
    """The convergence tests of the module docstring (``norm``, ``floor`` relative)."""
    s = settings
    if norm <= max(s.tolerance, floor) and step <= s.increment_tolerance:
        return True
    if stagnation > 0 and norm <= s.loose:
        return True
    return is_at_roundoff(step, norm, z, s.extent, s.tolerance)


@njit(cache=True, separate=True)
def newton(kernel, reduction, linear, equation, z, settings, work, budget):
    """Newton iterations on ``equation``, at most ``budget`` of them in this call; ``z`` and
    ``work`` are updated.

    ``kernel``, ``reduction``, ``linear``, ``equation``, ``settings``, ``work``: the records
    of :mod:`ancf2d.compiled.abi` (ElementArrays with tangent and magnitude buffers,
    Reduction, LinearSystem, Equation, NewtonSettings, NewtonWork). A solve begins where
    ``work.counts[STARTED]`` is 0 (:func:`begin`), with its counters reset and its initial
    residual tested too (with no last correction). Returns a status of
    :mod:`ancf2d.solvers.status`: ``RUNNING`` when the budget is spent first (call again to
    go on). ``work.values`` holds the relative residual, its floor, the one before and the
    size of the last correction (m; inf after a failure), ``work.counts`` the iterations,
    the growth and stagnation counts, the factorisations and the negative pivots of the last
    one (its inertia; -1 where it is SuperLU's, counted from Python).

    The line search (``settings.line_search``; Crisfield, Non-linear Finite Element Analysis
    of Solids and Structures, vol. 1, 1991, Sec. 9.5) looks along the Newton correction d for
    the minimum of the total potential Π(z - α d), whose slope is -dᵀ r(z - α d): where the
    tangent is definite (dᵀ r(z) > 0) and the full step overshoots (dᵀ r(z - d) < -0.8 dᵀ
    r(z)), α is cut by regula falsi on dᵀ r, within [0.1 α, 0.9 α], up to eight times. Near
    the solution the full step is kept (dᵀ r(z - d) is of second order), so Newton's quadratic
    convergence stays.
    """
    s = settings
    scale = s.load_norm
    values, counts, residual, static = work.values, work.counts, work.residual, work.static
    # the equation's parts, so that the static equation's empty mass arrays are not passed
    # on to every residual (each array passed to a call costs reference counting)
    external, load_factor = equation.external, equation.load_factor
    mass, mass_factor = equation.mass, equation.mass_factor
    start, constant = equation.start, equation.constant
    r = reduction
    if counts[STARTED] == 0:
        counts[STARTED] = 1
        counts[ITERATIONS] = counts[GROWTH] = counts[STAGNATION] = counts[FACTORIZATIONS] = 0
        magnitudes = _static_part(kernel, r, external, load_factor, z, residual)
        if mass_factor != 0.0:
            _mass_part(mass, mass_factor, start, constant, z, residual, static, magnitudes)
        values[NORM] = vector_norm(residual) / scale
        values[FLOOR] = 1000.0 * EPSILON * vector_norm(magnitudes) / scale
        values[PREVIOUS], values[STEP] = np.inf, np.inf
        if not np.isfinite(values[NORM]):
            return NON_FINITE
        # counts[STAGNATION] (0) rather than a literal 0: the loop's compiled copy of _converged
        if _converged(values[NORM], values[FLOOR], np.inf, counts[STAGNATION], z, s):
            return CONVERGED
    norm, floor, previous = values[NORM], values[FLOOR], values[PREVIOUS]
    iteration, growth, stagnation = counts[ITERATIONS], counts[GROWTH], counts[STAGNATION]
    status = RUNNING
    step = np.inf
    storage = linear.storage
    for _ in range(budget):
        if iteration >= s.max_iterations:
            status = NOT_CONVERGED
            break
        if counts[FACTORED] == 0 or s.contraction < 0.0 or norm > s.contraction * previous:
            # the tangent at the current iterate: the last residual left its u in displacement
            counts[FACTORED] = 0
            counts[FACTORIZATIONS] += 1
            assemble(kernel, r.displacement, r.force, bool(True), bool(False))  # noqa: UP018
            reduce_tangent(linear, kernel.tangent, storage)
            if mass_factor != 0.0:
                for i in range(storage.shape[0]):
                    storage[i] += mass_factor * mass.storage[i]
            if not factorize_storage(linear.kind, linear.key, storage, linear.band_rows):
                status = SINGULAR
                break
            counts[FACTORED] = 1
            counts[NEGATIVE] = (banded_negative_pivots(storage, linear.band_rows)
                                if linear.kind == BANDED else -1)
        # solved for the residual scaled to unit norm, so that a tiny one (a load of 1e-320 N)
        # does not lose its digits to subnormal arithmetic in the substitutions
        size = vector_norm(residual)
        rhs = residual
        if size > 0.0:  # loops rather than array expressions: see _static_part
            rhs = np.empty(residual.shape[0])
            for i in range(residual.shape[0]):
                rhs[i] = residual[i] / size
        correction = solve_storage(linear.kind, linear.key, storage, linear.band_rows,
                                   linear.order, rhs)
        for i in range(correction.shape[0]):
            correction[i] *= size
        step = vector_norm(correction)
        slope = _dot(correction, residual)  # -dΠ/dα at α = 0: > 0 where K is definite
        if not np.isfinite(step):
            status = NON_FINITE
            break
        for i in range(z.shape[0]):
            z[i] -= correction[i]
        iteration += 1
        previous = norm
        alpha, after = 1.0, 0.0
        for search in range(9):
            if search > 0:  # energy line search: see the docstring
                trial = alpha * slope / (slope - after) if np.isfinite(after) else 0.5 * alpha
                trial = min(max(trial, 0.1 * alpha), 0.9 * alpha)
                for i in range(z.shape[0]):
                    z[i] += (alpha - trial) * correction[i]
                alpha = trial
            magnitudes = _static_part(kernel, r, external, load_factor, z, residual)
            if mass_factor != 0.0:
                _mass_part(mass, mass_factor, start, constant, z, residual, static, magnitudes)
            norm = vector_norm(residual) / scale
            floor = 1000.0 * EPSILON * vector_norm(magnitudes) / scale
            if not (s.line_search and slope > 0.0):
                break
            # the total potential Π along z - α d has the slope -dᵀ r(z - α d); where the
            # full step overshoots its minimum (dᵀ r turns negative beyond -η dᵀ r(z),
            # η = 0.8) α is cut by regula falsi on dᵀ r, up to eight times
            after = _dot(correction, residual) if np.isfinite(norm) else -np.inf
            if after >= -0.8 * slope:
                break
        step *= alpha
        if not np.isfinite(norm):
            status = NON_FINITE
            break
        stagnation = stagnation + 1 if norm > 0.5 * previous else 0
        if _converged(norm, floor, step, stagnation, z, s):
            status = CONVERGED
            break
        growth = growth + 1 if norm > previous else 0
        if (growth >= 3 or norm > 1e6 * max(previous, 1.0)
                or (s.max_stagnation > 0 and stagnation >= s.max_stagnation)):
            status = NOT_CONVERGED
            break
    values[NORM], values[FLOOR], values[PREVIOUS] = norm, floor, previous
    values[STEP] = step if status == CONVERGED or status == RUNNING else np.inf
    counts[ITERATIONS], counts[GROWTH], counts[STAGNATION] = iteration, growth, stagnation
    return status


_NO_MASS = ReducedMass(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0))


def static_equation(external, load_factor):
    """The :class:`~ancf2d.compiled.abi.Equation` of statics, Tᵀ[Q - λ Q_e] = 0 (a = 0)."""
    return Equation(external, float(load_factor), _NO_MASS, 0.0, _NO_MASS.data, _NO_MASS.data)


def new_work(size):
    """A :class:`~ancf2d.compiled.abi.NewtonWork` for ``size`` unknowns (factors not valid)."""
    return NewtonWork(np.zeros(size), np.zeros(size), np.zeros(5), np.zeros(7, np.int64))


def begin(work):
    """Start a new solve in ``work`` (the validity of the factors is kept)."""
    work.counts[STARTED] = 0


@njit(cache=True, inline="always")
def _count_negative(linear, work, factorized):
    """``work.counts[NEGATIVE]`` after a factorisation of the tangent into ``linear``: its
    band LDLᵀ's negative pivots, -1 for SuperLU's (counted from Python), ``SINGULAR_TANGENT``
    where it was singular."""
    if not factorized:
        work.counts[NEGATIVE] = SINGULAR_TANGENT
    elif linear.kind == BANDED:
        work.counts[NEGATIVE] = banded_negative_pivots(linear.storage, linear.band_rows)
    else:
        work.counts[NEGATIVE] = -1


@njit(cache=True, inline="always")
def _converged_state(kernel, reduction, linear, load_factor, z, settings, work):
    """Statics' stability count and inversion measure of a converged state z.

    The inertia of the tangent at z (``counts[NEGATIVE]``) is that of Newton's last
    factorisation, at the iterate before the last update, after two or more iterations; the
    tangent is factorised at z itself after one iteration or none (the last factorisation was
    then at the previous state, or there is none), and at the answer (λ = 1) unless Newton's
    last correction was below 1e-8 of the coordinates: the tangent then differs from the one
    factorised by that much, and so could only change its inertia for an eigenvalue that is
    zero to within 1e-8 of the matrix, a state singular to the precision of the count. At the
    answer ``values[MIN_JACOBIAN]`` gets the smallest det F (beam: stretch |r'|) at
    u = T z + g (:func:`~ancf2d.kernel.min_jacobian_loop`).
    """
    at_answer = load_factor >= 1.0 - 1e-14
    if at_answer:  # u = T z + g is in the displacement buffer, from the last residual
        work.values[MIN_JACOBIAN] = min_jacobian_loop(kernel.derivatives, kernel.elements,
                                                      reduction.displacement,
                                                      kernel.law == THIN_BEAM)
    if work.counts[ITERATIONS] <= 1 or (at_answer and not work.values[STEP] <= 1e-8 * (
            vector_norm(z) + settings.extent)):
        _count_negative(linear, work, factorize_tangent(kernel, reduction, linear, z))


@njit(cache=True)
def static_newton(kernel, reduction, linear, external, load_factor, z, settings, work, budget,
                  count):
    """:func:`newton` on the static equation Tᵀ[Q - λ Q_e] = 0 (a = 0), the equation built
    here: a call from Python then does not pay for unboxing its empty mass part (measured
    1.5-2 µs of a 55 µs solve of a 1222 beam of 4 elements).

    ``settings.load_norm`` NaN: the residual's scale is ‖Tᵀ Q_e‖, computed here (so that
    statics loads no compiled entry for it). With ``count`` a converged state also gets its
    stability count and, at λ = 1, its inversion measure (:func:`_converged_state`), in the
    same call. With ``budget`` =
    ``FACTORIZE_ONLY`` it only factorises the tangent at z (:func:`factorize_tangent`;
    ``SINGULAR`` or ``CONVERGED``) and counts its negative pivots into
    ``work.counts[NEGATIVE]``: the failure diagnosis through the entry statics loads anyway,
    not a second compiled entry that links the whole tree again.
    """
    if budget == FACTORIZE_ONLY:
        factorized = factorize_tangent(kernel, reduction, linear, z)
        _count_negative(linear, work, factorized)
        return CONVERGED if factorized else SINGULAR
    index = np.empty(0, np.int64)
    empty = np.empty(0)
    equation = Equation(external, load_factor, ReducedMass(index, index, empty, empty), 0.0,
                        empty, empty)
    s = settings
    if not s.load_norm == s.load_norm:  # NaN: the scale is ‖Tᵀ Q_e‖, computed here
        reduced = np.empty(z.shape[0])
        reduce(reduction.t_indptr, reduction.t_indices, reduction.t_data, external, reduced)
        s = NewtonSettings(vector_norm(reduced), s.tolerance, s.increment_tolerance, s.extent,
                           s.max_iterations, s.line_search, s.loose, s.contraction,
                           s.max_stagnation)
    status = newton(kernel, reduction, linear, equation, z, s, work, budget)
    if count and status == CONVERGED:
        _converged_state(kernel, reduction, linear, load_factor, z, s, work)
    return status


def iterate(core, arguments, work, max_iterations, report=None, after=()):
    """Run a Newton solve, ``core(*arguments, budget, *after)`` (:func:`newton` or
    :func:`static_newton`, or their compiled entries, with ``work`` among the ``arguments``;
    the iterate in them is updated), to its end; returns its status.

    Without ``report`` the solve is one compiled call. With ``report`` it runs in chunks of
    iterations that last about ``REPORT_INTERVAL`` (the first chunk one iteration, to measure
    them), and ``report(iteration, relative residual)`` is called after each chunk that did
    not end the solve once the solve has run for ``REPORT_INTERVAL``: the same iterates, at
    the price of one more call per solve where iterations are fast (and then no report).
    """
    begin(work)
    if report is None:
        return core(*arguments, max_iterations + 1, *after)
    budget = 1
    begun = time.perf_counter()
    while True:
        start = time.perf_counter()
        status = core(*arguments, budget, *after)
        if status != RUNNING:
            return status
        now = time.perf_counter()
        if now - begun >= REPORT_INTERVAL:
            report(int(work.counts[ITERATIONS]), float(work.values[NORM]))
        budget = max(1, int(REPORT_INTERVAL * budget / max(now - start, 1e-9)))
