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
from .generalized_alpha import CONVERGED, FORCE_EVALUATIONS, TIME, close_step, kinetic_rate

NON_FINITE = 3


@njit(cache=True)
def advance(kernel, reduction, mass, settings, load, state, before, clock, stats, t_stop):
    """Run central-difference steps from ``clock[TIME]`` until t >= ``t_stop`` (or t_end).

    Parameters
    ----------
    kernel : tuple
        (derivatives, weights, element dofs, law id, law parameters): the compiled element
        loop's arrays.
    reduction : tuple
        (T indptr, T indices, T data, g, displacement buffer, force buffer): the elimination.
    mass : tuple
        (indptr, indices, data) of the reduced mass M_r (CSR), and its factorisation (storage
        kind, SuperLU slot key, band rows, RCM order, factor storage).
    settings : ndarray
        damping α (1/s), dt (s), t_end (s).
    load : ndarray
        Tᵀ Q_e, N.
    state, before, clock, stats, t_stop
        As in :func:`ancf2d.solvers.generalized_alpha.advance`.

    Returns
    -------
    int
        ``CONVERGED`` or ``NON_FINITE`` (the state is that of ``clock[TIME]``).
    """
    d, w, elements, law, parameters = kernel
    t_indptr, t_indices, t_data, offset, displacement, force = reduction
    m_indptr, m_indices, m_data, kind, key, band_rows, order, factors = mass
    z, v, a = state
    z_before, v_before = before
    damping, dt, t_end = settings[0], settings[1], settings[2]
    m = z.shape[0]
    none = np.zeros(1)
    no_scatter = np.zeros((1, 1), np.int64)
    z_new = np.empty(m)
    v_half = np.empty(m)
    internal = np.empty(m)
    rhs = np.empty(m)
    t = clock[TIME]
    while t < t_end - 1e-12:
        h = min(dt, t_end - t)
        for i in range(m):
            v_half[i] = v[i] + 0.5 * h * a[i]
            z_new[i] = z[i] + h * v_half[i]
        reduced_force_loop(d, w, elements, law, parameters, z_new, t_indptr, t_indices, t_data,
                           offset, displacement, force, none, no_scatter, none, internal)
        stats[FORCE_EVALUATIONS] += 1
        for i in range(m):
            rhs[i] = load[i] - internal[i]
        acceleration = solve_storage(kind, key, factors, band_rows, order, rhs)
        shrink = 1.0 / (1.0 + 0.5 * damping * h)
        finite = True
        for i in range(m):
            finite = finite and np.isfinite(z_new[i]) and np.isfinite(acceleration[i])
        if not finite:
            return NON_FINITE
        rate_before = 0.0
        if damping != 0.0:
            rate_before = damping * kinetic_rate(m_indptr, m_indices, m_data, v)
        for i in range(m):
            z_before[i] = z[i]
            v_before[i] = v[i]
            v[i] = (v_half[i] + 0.5 * h * acceleration[i]) * shrink
            a[i] = acceleration[i] - damping * v[i]
            z[i] = z_new[i]
        t = close_step(clock, stats, t, h, damping, rate_before, m_indptr, m_indices, m_data, v)
        if t >= t_stop - 1e-12:
            break
    return CONVERGED
