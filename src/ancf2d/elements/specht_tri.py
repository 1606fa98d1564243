"""Element 2332's scalar space: Specht's 9-DOF triangle (paper Eqs. 11-12, read as in
docs/paper_notes.md).

Each vertex carries ``u``, ``u_x``, ``u_y`` (global first derivatives). With the area
coordinates Δ_i = (c_i1 x + c_i2 y + c_i3) / (2Δ) and, for each cyclic permutation (i, j, k) of
(1, 2, 3),

    c_i1 = y_j - y_k,   c_i2 = x_k - x_j,   c_i3 = x_j y_k - x_k y_j,
    l_i^2 = c_i1^2 + c_i2^2   (squared length of the edge opposite vertex i),
    μ_k   = (l_j^2 - l_i^2) / l_k^2,
    P_i   = Δ_i^2 Δ_j + ½ Δ_i Δ_j Δ_k [3 (1 - μ_k) Δ_i + (1 + 3 μ_k)(Δ_k - Δ_j)],

the shape functions are

    S_i0 = Δ_i - Δ_i Δ_j + Δ_k Δ_i + 2 P_i - 2 P_k,
    S_i1 = c_j2 (P_k - Δ_k Δ_i) + c_k2 P_i,
    S_i2 = -c_j1 (P_k - Δ_k Δ_i) - c_k1 P_i.

They are cubic in x, y, satisfy the nodal conditions and reproduce every complete quadratic
exactly; the cubic part of the space depends on the triangle's shape, which is why this cannot be
an :class:`skfem.ElementGlobal` with a fixed monomial set. The evaluation works from the global
point coordinates, so it does not depend on how scikit-fem maps the reference triangle, and it
holds for either vertex orientation.
"""

import numpy as np
from skfem.element import Element
from skfem.element.discrete_field import DiscreteField
from skfem.refdom import RefTri

from .last_evaluation import LastEvaluation, gbasis_arguments

_CYCLIC = ((0, 1, 2), (1, 2, 0), (2, 0, 1))


def _p_and_gradient(d, i, j, k, mu_k):
    """P_i and its partial derivatives with respect to (Δ_i, Δ_j, Δ_k)."""
    a = 3.0 * (1.0 - mu_k)
    b = 1.0 + 3.0 * mu_k
    di, dj, dk = d[i], d[j], d[k]
    triple = di * dj * dk
    q = a * di + b * (dk - dj)
    value = di**2 * dj + 0.5 * triple * q
    d_i = 2.0 * di * dj + 0.5 * (dj * dk * q + triple * a)
    d_j = di**2 + 0.5 * (di * dk * q - triple * b)
    d_k = 0.5 * (di * dj * q + triple * b)
    return value, {i: d_i, j: d_j, k: d_k}


def specht_basis(vertices, x):
    """Evaluate all nine Specht functions and their gradients.

    Parameters
    ----------
    vertices : ndarray, shape (2, 3, nel)
        Undeformed vertex coordinates of each triangle, m.
    x : ndarray, shape (2, nel, npoints)
        Points in undeformed global coordinates, m.

    Returns
    -------
    values : ndarray, shape (9, nel, npoints)
        Local DOF order: vertex 1 (u, u_x, u_y), vertex 2 (...), vertex 3 (...).
    gradients : ndarray, shape (9, 2, nel, npoints)
        d/dx and d/dy, 1/m.
    """
    # work relative to the centroid: absolute coordinates far from the origin would cancel
    centroid = vertices.mean(axis=1)  # (2, nel)
    vertices = vertices - centroid[:, None, :]
    x = x - centroid[:, :, None]
    xv, yv = vertices[0][..., None], vertices[1][..., None]  # (3, nel, 1)
    c1 = np.array([yv[j] - yv[k] for _, j, k in _CYCLIC])
    c2 = np.array([xv[k] - xv[j] for _, j, k in _CYCLIC])
    c3 = np.array([xv[j] * yv[k] - xv[k] * yv[j] for _, j, k in _CYCLIC])
    twice_area = c3.sum(axis=0)
    d = (c1 * x[0] + c2 * x[1] + c3) / twice_area  # area coordinates (3, nel, np)
    grad_d = np.array([c1, c2]) / twice_area  # (2, 3, nel, 1)
    length2 = c1**2 + c2**2

    p_val, p_grad = [None] * 3, [None] * 3
    for i, j, k in _CYCLIC:
        mu_k = (length2[j] - length2[i]) / length2[k]
        p_val[i], p_grad[i] = _p_and_gradient(d, i, j, k, mu_k)

    def grad_of(partials):
        """Gradient in x, y of a function given its partials {m: dS/dΔ_m}."""
        return sum(grad_d[:, m] * dm for m, dm in partials.items())

    def add(*terms):
        out = {}
        for factor, partials in terms:
            for m, dm in partials.items():
                out[m] = out.get(m, 0.0) + factor * dm
        return out

    values, gradients = [], []
    for i, j, k in _CYCLIC:
        pi, dpi = p_val[i], p_grad[i]
        pk, dpk = p_val[k], p_grad[k]
        dij = {i: d[j], j: d[i]}  # partials of Δ_i Δ_j
        dki = {k: d[i], i: d[k]}  # partials of Δ_k Δ_i
        s0 = d[i] - d[i] * d[j] + d[k] * d[i] + 2.0 * pi - 2.0 * pk
        ds0 = add((1.0, {i: np.ones_like(d[i])}), (-1.0, dij), (1.0, dki), (2.0, dpi), (-2.0, dpk))
        w = pk - d[k] * d[i]  # P_k - Δ_k Δ_i
        dw = add((1.0, dpk), (-1.0, dki))
        s1 = c2[j] * w + c2[k] * pi
        ds1 = add((c2[j], dw), (c2[k], dpi))
        s2 = -c1[j] * w - c1[k] * pi
        ds2 = add((-c1[j], dw), (-c1[k], dpi))
        for s, ds in ((s0, ds0), (s1, ds1), (s2, ds2)):
            values.append(s)
            gradients.append(grad_of(ds))
    return np.array(values), np.array(gradients)


class ElementTriSpecht(Element):
    """Specht's 9-DOF triangle (scalar): ``u``, ``u_x``, ``u_y`` at each vertex."""

    nodal_dofs = 3
    maxdeg = 3
    dofnames = ["u", "u_x", "u_y"]
    doflocs = np.array([[0.0, 0.0]] * 3 + [[1.0, 0.0]] * 3 + [[0.0, 1.0]] * 3)
    refdom = RefTri

    def __init__(self):
        self._last = LastEvaluation()  # all nine functions are evaluated at once

    def _evaluate(self, mapping, X, tind):
        mesh = mapping.mesh
        x = mapping.F(X, tind=tind)
        if x.ndim == 2:
            x = x[:, None, :]
        return specht_basis(mesh.p[:, mesh.t[:, tind]], x)

    def gbasis(self, mapping, X, i, tind=None):
        mesh, X, tind = gbasis_arguments(mapping, X, tind)
        values, gradients = self._last.get(mesh, X, tind,
                                           lambda: self._evaluate(mapping, X, tind))
        return (DiscreteField(value=values[i], grad=gradients[i]),)
