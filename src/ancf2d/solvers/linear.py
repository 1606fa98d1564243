"""The answer of a static problem whose load is too small to feel the nonlinearity.

The elastic force is Q(u) = K u + O(|H| K u), H the displacement gradient: its nonlinear part
is smaller than the linear one by the size of the gradient. Where the linear answer has
max |H| <= ε (machine epsilon), the nonlinear terms are below the round-off of the linear
ones and the linear answer *is* the static answer to working precision. Such loads (a point
force of 1e-170 N, or a subnormal 5e-324 N) cannot be load-stepped or iterated on: λ Q_e and
the residuals sink into subnormal numbers and lose their digits. The linear system is solved
instead for the load scaled to unit norm, and the answer scaled back, so that its digits
survive down to the smallest subnormal load.
"""

import numpy as np

from .convergence import vector_norm

EPSILON = float(np.finfo(float).eps)
#: Loads above this fraction of E b L are not even tried (their gradients are far above ε).
SCREEN = 1e-9


def tiny_load_answer(model, elimination, external_force):
    """Displacement u (all coordinates) of the linear answer when it is exact to round-off.

    Parameters
    ----------
    model : ancf2d.model.Model
    elimination : ancf2d.constraints.Elimination
        The supports, eliminated for the displacement u (g the held values).
    external_force : ndarray
        Dead generalised load Q_e, N.

    Returns
    -------
    ndarray or None
        u = T z + g with K_r z = Tᵀ (Q_e − Q(g)) (K_r the reduced tangent at g), when the
        largest displacement gradient of u − g is at most ε; ``None`` otherwise (the load is
        large enough for Newton), or when K_r is singular.
    """
    load = np.asarray(external_force, float)
    material = model.material
    # a cheap screen first: a gradient of ε needs a load far below the stiffness scale E b L
    # (plane; E b h for a beam), whatever the slenderness (which only raises the gradient)
    extent = 1.0 if model.is_beam else model.extent
    if load.size and abs(load).max() > SCREEN * material.young * model.section_area * extent:
        return None
    kernel = model.kernel
    offset = elimination.g
    force, data = kernel.tangent_data(offset)
    rhs = elimination.reduce_vector(load - force)
    size = vector_norm(rhs)
    if size == 0.0 or not np.isfinite(size):
        return None
    pattern = kernel.reduced_pattern(elimination)
    try:
        z = pattern.factorize(pattern.reduce(data)).solve(rhs / size) * size
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(z)):
        return None
    u = elimination.expand(z)
    if np.max(np.abs(kernel.gradients(u - offset)), initial=0.0) > EPSILON:
        return None
    return u
