"""The explicit central-difference step loop (velocity Verlet), compiled.

    v_{n+½} = v_n + ½ h a_n,      z_{n+1} = z_n + h v_{n+½},
    f_{n+1} = M_r⁻¹ Tᵀ (Q_e - Q(z_{n+1})),
    v_{n+1} = (v_{n+½} + ½ h f_{n+1}) / (1 + ½ α h),      a_{n+1} = f_{n+1} - α v_{n+1},

with the mass-proportional damping D = α M_r taken implicitly in closed form. One force
evaluation and one solve with the factorised constant mass per step; second order; stable for
h < 2/ω_max (undamped), ω_max the highest eigenfrequency of the constrained system. The
damping's factor (1 - α h/2)/(1 + α h/2) on the velocity turns negative for α h > 2 (the
velocity changes sign every step), so the driver refuses α h >= 2.

:func:`advance` runs whole steps in one compiled call, up to a stop time (the next output
sample). A non-finite state stops it at once (``NON_FINITE``, with the last finite state
kept); the energy test of a blow-up is made by the caller at the samples.
"""

import numpy as np

from .._jit import njit
from ..kernel import reduced_force_loop
from ..linalg import solve_storage
from .generalized_alpha import FORCE_EVALUATIONS, TIME, close_step, keep_state
from .status import CONVERGED, NON_FINITE


@njit(cache=True)
def advance(kernel, reduction, mass, settings, load, state, before, clock, stats, t_stop):
    """Run central-difference steps from ``clock[TIME]`` until t >= ``t_stop`` (or t_end).

    Parameters
    ----------
    kernel : ElementArrays
        The compiled element loop's arrays (:mod:`ancf2d.compiled.abi`, as are the next
        three; no tangent buffer needed).
    reduction : Reduction
        The elimination u = T z + g and the full vectors' buffers.
    mass : FactorizedMass
        The reduced mass M_r (CSR) and its factorisation.
    settings : CentralSettings
    load : ndarray
        Tᵀ Q_e, N.
    state, before, clock, stats, t_stop
        As in :func:`ancf2d.solvers.generalized_alpha.advance`.

    Returns
    -------
    int
        ``CONVERGED`` or ``NON_FINITE`` (the state is that of ``clock[TIME]``).
    """
    m_indptr, m_indices, m_data = mass.indptr, mass.indices, mass.data
    z, v, a = state
    z_before, v_before = before
    damping, dt, t_end = settings.damping, settings.dt, settings.t_end
    m = z.shape[0]
    work = np.empty((4, m))
    z_new, v_half, internal, rhs = work[0], work[1], work[2], work[3]
    t = clock[TIME]
    while t < t_end - 1e-12:
        h = min(dt, t_end - t)
        for i in range(m):
            v_half[i] = v[i] + 0.5 * h * a[i]
            z_new[i] = z[i] + h * v_half[i]
        reduced_force_loop(kernel, reduction, z_new, internal)
        stats[FORCE_EVALUATIONS] += 1
        for i in range(m):
            rhs[i] = load[i] - internal[i]
        acceleration = solve_storage(mass.kind, mass.key, mass.factors, mass.band_rows,
                                     mass.order, rhs)
        shrink = 1.0 / (1.0 + 0.5 * damping * h)
        finite = True
        for i in range(m):
            finite = finite and np.isfinite(z_new[i]) and np.isfinite(acceleration[i])
        if not finite:
            return NON_FINITE
        rate_before = keep_state(damping, mass, z, v, z_before, v_before)
        for i in range(m):
            v[i] = (v_half[i] + 0.5 * h * acceleration[i]) * shrink
            a[i] = acceleration[i] - damping * v[i]
            z[i] = z_new[i]
        t = close_step(clock, stats, t, h, damping, rate_before, m_indptr, m_indices, m_data, v)
        if t >= t_stop - 1e-12:
            break
    return CONVERGED
