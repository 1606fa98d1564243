"""The generalized-α step loop (Chung & Hulbert 1993), compiled.

With the Newmark relations

    z_{n+1} = z_n + h v_n + h² ((½ - β) a_n + β a_{n+1}),
    v_{n+1} = v_n + h ((1 - γ) a_n + γ a_{n+1}),

and the balance taken at the intermediate times, M_r a_{n+1-α_m} + D_r v_{n+1-α_f}
+ Tᵀ Q(z_{n+1-α_f}) = Tᵀ Q_e (D_r = α M_r), every step is a nonlinear equation in the increment
Δ = z_{n+1} - z_n alone:

    R(Δ) = c_M M_r Δ + b + Tᵀ Q(T (z_n + (1 - α_f) Δ) + g) = 0,
    c_M = (1 - α_m)/(β h²) + α (1 - α_f) γ/(β h),      b = M_r r_0 - Tᵀ Q_e,

r_0 a combination of v_n and a_n fixed for the step. Newton's tangent is
c_M M_r + (1 - α_f) K_r; it is kept while Newton contracts fast (each residual below a tenth of
the previous one) and rebuilt otherwise, or when the step length changes. A step is converged
when ‖R‖ is below the tolerance times ‖Tᵀ Q_e‖, or when the last correction is at the
coordinates' round-off with ‖R‖ below the tolerance's square root
(:mod:`ancf2d.solvers.convergence`).

The parameters follow from the spectral radius at infinite frequency ρ∞:
α_m = (2ρ∞ - 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1), γ = ½ - α_m + α_f, β = ¼ (1 - α_m + α_f)².

:func:`advance` runs whole steps in one compiled call, up to a stop time (the next output
sample): residual, tangent assembly, its reduction, factorisation and solve are all compiled
(:mod:`ancf2d.linalg`), so that small models are not dominated by the interpreter.
"""

import numpy as np

from .._jit import njit
from ..compiled.sparse import csr_row, expand, reduce
from ..kernel import affine_residual_loop, assemble, min_jacobian_loop
from ..laws import THIN_BEAM
from ..linalg import factorize_storage, solve_storage
from .convergence import is_at_roundoff, vector_norm
from .status import CONVERGED, NOT_CONVERGED, SINGULAR

# stats counters, in this order
STEPS, NEWTON_ITERATIONS, JACOBIAN_EVALUATIONS, FORCE_EVALUATIONS = range(4)
# clock: t, dissipated work, step length of the current factors (<= 0: none), t and the
# dissipated work before the last step, (generalized-α; nonzero) that the acceleration is still
# to be set from the equation of motion (``advance`` does it first and clears it), and
# (generalized-α; nonzero) that ``advance`` is to measure a sample instead of stepping: the
# strain energy and the smallest det F (or stretch of a beam) of the displacement in the
# reduction's buffer, returned in ENERGY and MIN_JACOBIAN
(TIME, DISSIPATED, FACTORED_STEP, PREVIOUS_TIME, PREVIOUS_DISSIPATED, START, MEASURE, ENERGY,
 MIN_JACOBIAN) = range(9)
CLOCK_SIZE = 9


def coefficients(rho_inf):
    """(α_m, α_f, γ, β) of generalized-α for the spectral radius ρ∞ at infinity."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, gamma, beta


@njit(cache=True)
def kinetic_rate(indptr, indices, data, v):
    """vᵀ M v."""
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * csr_row(indptr, indices, data, v, i)
    return s


@njit(cache=True)
def keep_state(damping, mass, z, v, z_before, v_before):
    """Before a step's update: keep (z, v) as the state before the step; return the
    dissipation rate α vᵀ M v there (0 without damping). ``mass``: any record with the
    reduced mass's CSR ``indptr``, ``indices``, ``data``."""
    rate = 0.0
    if damping != 0.0:
        rate = damping * kinetic_rate(mass.indptr, mass.indices, mass.data, v)
    for i in range(z.shape[0]):  # a loop: an array slice assignment would compile
        z_before[i] = z[i]  # numba's shape-error message (string formatting, ~2 s)
        v_before[i] = v[i]
    return rate


@njit(cache=True)
def close_step(clock, stats, t, h, damping, rate_before, m_indptr, m_indices, m_data, v):
    """The bookkeeping after a step from t to t + h (shared by the compiled step loops): the
    dissipated work by the trapezoidal rule on α vᵀ M_r v (``rate_before`` at t, ``v`` the new
    velocity), the clock and the step count. Returns t + h."""
    clock[PREVIOUS_DISSIPATED] = clock[DISSIPATED]
    if damping != 0.0:
        rate_after = damping * kinetic_rate(m_indptr, m_indices, m_data, v)
        clock[DISSIPATED] += 0.5 * h * (rate_before + rate_after)
    clock[PREVIOUS_TIME] = t
    clock[TIME] = t + h
    stats[STEPS] += 1
    return t + h


@njit(cache=True)
def initial_acceleration(kernel, reduction, mass, linear, load, damping, z, v, a):
    """a = M_r⁻¹ (Tᵀ Q_e - Tᵀ Q(T z + g)) - α v into ``a``, with M_r factorised in the
    effective tangent's storage (which the next step factorises again); False where M_r is
    singular. The force, factorisation and solve are the compiled functions that the Python
    path (:meth:`~ancf2d.solvers.dynamic.DynamicProblem.acceleration`) calls, in the same
    order: the same bits. A function of its own rather than written out in :func:`advance`:
    there, second call sites of the factorisation and the solve made the step loop ~5 %
    slower (the first compile is ~0.6 s dearer this way)."""
    m = z.shape[0]
    force = np.empty(m)
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(False), bool(False))  # noqa: UP018
    reduce(r.t_indptr, r.t_indices, r.t_data, r.force, force)
    storage = linear.storage
    for i in range(storage.shape[0]):
        storage[i] = mass.storage[i]
    if not factorize_storage(linear.kind, linear.key, storage, linear.band_rows):
        return False
    for i in range(m):
        force[i] = load[i] - force[i]
    solved = solve_storage(linear.kind, linear.key, storage, linear.band_rows, linear.order,
                           force)
    for i in range(m):
        a[i] = solved[i] - damping * v[i]
    return True


@njit(cache=True)
def advance(kernel, reduction, mass, linear, settings, load, state, before, clock, stats,
            t_stop):
    """Run generalized-α steps from ``clock[TIME]`` until t >= ``t_stop`` (or t_end).

    Parameters
    ----------
    kernel : ElementArrays
        The compiled element loop's arrays with a buffer for the tangent's CSR data
        (:mod:`ancf2d.compiled.abi`, as are the next four).
    reduction : Reduction
        The elimination u = T z + g and the full vectors' buffers.
    mass : ReducedMass
        The reduced mass M_r in CSR and in the tangent's reduced storage.
    linear : LinearSystem
        The :class:`~ancf2d.linalg.ReducedPattern` and the effective tangent's storage (which
        holds its factors between calls).
    settings : AlphaSettings
    load : ndarray
        Tᵀ Q_e, N.
    state : tuple
        (z, v, a), updated in place.
    before : tuple
        (z, v) before the last step taken (written).
    clock : ndarray
        See the ``TIME`` … constants; updated.
    stats : ndarray of int64
        Counters (``STEPS`` …), incremented.
    t_stop : float
        Return after the first step that reaches it, s.

    Returns
    -------
    int
        ``CONVERGED``; or ``NOT_CONVERGED``/``SINGULAR`` with the state of the last converged
        step (at ``clock[TIME]``); ``SINGULAR`` before any step where ``clock[START]`` asked
        for the initial acceleration and M_r is singular.

    Notes
    -----
    With ``clock[START]`` nonzero, a is first set from the equation of motion at (z, v),
    (:func:`initial_acceleration`, one force evaluation); with ``clock[MEASURE]`` nonzero no
    step is taken: the strain energy (J) and the smallest det F (plane) or stretch |r'| (beam)
    of the displacement u in ``reduction.displacement`` go to ``clock[ENERGY]`` and
    ``clock[MIN_JACOBIAN]`` (the element loop and :func:`~ancf2d.kernel.min_jacobian_loop`,
    as the Python path calls them: the same bits), and the flag is cleared. So a process loads
    this one compiled entry for the whole integration, its samples included.
    """
    if clock[MEASURE] != 0.0:
        u = reduction.displacement
        clock[ENERGY] = assemble(kernel, u, reduction.force, bool(False),  # noqa: UP018
                                 bool(False))  # noqa: UP018
        clock[MIN_JACOBIAN] = min_jacobian_loop(kernel.derivatives, kernel.elements, u,
                                                kernel.law == THIN_BEAM)
        clock[MEASURE] = 0.0
        return CONVERGED
    m_indptr, m_indices, m_data = mass.indptr, mass.indices, mass.data
    storage = linear.storage
    z, v, a = state
    z_before, v_before = before
    s = settings
    am, af, gamma, beta, damping, dt, t_end = (s.alpha_m, s.alpha_f, s.gamma, s.beta,
                                               s.damping, s.dt, s.t_end)
    tolerance, root_tolerance, extent = s.tolerance, s.root_tolerance, s.extent
    max_newton = s.max_newton
    load_norm = vector_norm(load)
    if load_norm == 0.0:
        load_norm = 1.0
    alpha = 1.0 - af
    m = z.shape[0]
    work = np.empty((5, m))
    constant, r0, increment, residual, trial = work[0], work[1], work[2], work[3], work[4]
    correction = np.zeros(m)
    if clock[START] != 0.0:
        stats[FORCE_EVALUATIONS] += 1
        clock[FACTORED_STEP] = -1.0
        if not initial_acceleration(kernel, reduction, mass, linear, load, damping, z, v, a):
            return SINGULAR
        clock[START] = 0.0
    t = clock[TIME]
    while t < t_end - 1e-12:
        h = min(dt, t_end - t)
        mass_factor = (1.0 - am) / (beta * h * h) + damping * alpha * gamma / (beta * h)
        c_v = -(1.0 - am) / (beta * h)
        c_a = am - (1.0 - am) * (0.5 / beta - 1.0)
        if damping != 0.0:
            c_v += damping * (1.0 - alpha * gamma / beta)
            c_a += damping * alpha * h * (1.0 - 0.5 * gamma / beta)
        for i in range(m):
            r0[i] = c_v * v[i] + c_a * a[i]
        for i in range(m):
            constant[i] = csr_row(m_indptr, m_indices, m_data, r0, i) - load[i]
            increment[i] = h * v[i] + h * h * (0.5 - beta) * a[i]  # predictor: a_{n+1} = 0
        converged = False
        previous = -1.0
        for _ in range(max_newton):
            norm = affine_residual_loop(kernel, reduction, mass, z, increment, alpha,
                                        mass_factor, constant, residual) / load_norm
            stats[FORCE_EVALUATIONS] += 1
            if not np.isfinite(norm):
                break
            if previous >= 0.0:
                if norm <= tolerance:
                    converged = True
                    break
                if norm <= root_tolerance:  # rarely: then test the correction's size
                    for i in range(m):
                        trial[i] = z[i] + increment[i]
                    if is_at_roundoff(vector_norm(correction), norm, trial, extent, tolerance):
                        converged = True
                        break
            if clock[FACTORED_STEP] != h or (previous >= 0.0 and norm > 0.1 * previous):
                # the residual call left u = T (z + α Δ) + g in ``displacement``
                assemble(kernel, reduction.displacement, reduction.force, bool(True),  # noqa: UP018
                         bool(False))  # noqa: UP018
                # where T is a selection the element loop added the tangent into the storage
                # itself (no operator); the record's fields are read once, out of the loop
                tangent, op_indptr = kernel.tangent, linear.op_indptr
                op_indices, op_data = linear.op_indices, linear.op_data
                direct = op_indptr.shape[0] == 0
                for i in range(storage.shape[0]):
                    entry = (tangent[i] if direct
                             else csr_row(op_indptr, op_indices, op_data, tangent, i))
                    storage[i] = mass_factor * mass.storage[i] + alpha * entry
                stats[JACOBIAN_EVALUATIONS] += 1
                if not factorize_storage(linear.kind, linear.key, storage, linear.band_rows):
                    clock[FACTORED_STEP] = -1.0
                    return SINGULAR
                clock[FACTORED_STEP] = h
            correction = solve_storage(linear.kind, linear.key, storage, linear.band_rows,
                                       linear.order, residual)
            for i in range(m):
                increment[i] -= correction[i]
            stats[NEWTON_ITERATIONS] += 1
            previous = norm
        if not converged:
            return NOT_CONVERGED
        rate_before = keep_state(damping, mass, z, v, z_before, v_before)
        for i in range(m):
            a_new = (increment[i] - h * v[i]) / (beta * h * h) - (0.5 / beta - 1.0) * a[i]
            v[i] += h * ((1.0 - gamma) * a[i] + gamma * a_new)
            a[i] = a_new
            z[i] += increment[i]
        t = close_step(clock, stats, t, h, damping, rate_before, m_indptr, m_indices, m_data, v)
        if t >= t_stop - 1e-12:
            break
    return CONVERGED
