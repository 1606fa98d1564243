"""Element 1222's scalar space: the cubic Hermite line element.

DOF per node: ``u`` and ``u_x`` (the derivative along the undeformed axis x). On an element
x_1 <= x <= x_2 of length l, with ξ = (x - x_1)/l,

    H_1 = 1 - 3ξ^2 + 2ξ^3,  H_2 = l (ξ - 2ξ^2 + ξ^3),  H_3 = 3ξ^2 - 2ξ^3,  H_4 = l (ξ^3 - ξ^2).

Vectorised over the two components of r this is the planar ANCF cable (thin beam) element of
Shabana, dncm 1222 (8 DOF). The functions are written out here (rather than using
:class:`skfem.ElementLineHermite`, which inverts a Vandermonde matrix of global monomials) so that
they stay exact on short elements far from the origin.
"""

import numpy as np
from skfem.element import Element
from skfem.element.discrete_field import DiscreteField
from skfem.refdom import RefLine

from .last_evaluation import LastEvaluation, gbasis_arguments


def hermite_basis(xi, length):
    """Cubic Hermite functions and their first two derivatives in x.

    Parameters
    ----------
    xi : ndarray
        Local coordinate (x - x_1)/l in [0, 1].
    length : ndarray
        Element length l, m, broadcastable against ``xi``.

    Returns
    -------
    values, first, second : ndarray, shape (4,) + xi.shape
        H_a, dH_a/dx and d^2H_a/dx^2 (x in m).
    """
    l = length
    values = np.array([1 - 3 * xi**2 + 2 * xi**3,
                       l * (xi - 2 * xi**2 + xi**3),
                       3 * xi**2 - 2 * xi**3,
                       l * (xi**3 - xi**2)])
    first = np.array([(-6 * xi + 6 * xi**2) / l,
                      1 - 4 * xi + 3 * xi**2,
                      (6 * xi - 6 * xi**2) / l,
                      3 * xi**2 - 2 * xi])
    second = np.array([(-6 + 12 * xi) / l**2,
                       (-4 + 6 * xi) / l,
                       (6 - 12 * xi) / l**2,
                       (6 * xi - 2) / l])
    return values, first, second


class ElementLineHermiteExact(Element):
    """Cubic Hermite line element (scalar) with ``u``, ``u_x`` per node. scikit-fem asks for
    the functions one at a time with the same points; all four are evaluated at once and the
    last evaluation is kept for the next three."""

    nodal_dofs = 2
    maxdeg = 3
    dofnames = ["u", "u_x"]
    doflocs = np.array([[0.0], [0.0], [1.0], [1.0]])
    refdom = RefLine

    def __init__(self):
        self._last = LastEvaluation()

    def _evaluate(self, mapping, X, tind):
        mesh = mapping.mesh
        x = mapping.F(X, tind=tind)[0]  # (nel, npoints)
        if x.ndim == 1:
            x = x[None, :]
        x1 = mesh.p[0, mesh.t[0, tind]][:, None]
        length = mesh.p[0, mesh.t[1, tind]][:, None] - x1
        return hermite_basis((x - x1) / length, length)

    def gbasis(self, mapping, X, i, tind=None):
        mesh, X, tind = gbasis_arguments(mapping, X, tind)
        values, first, second = self._last.get(mesh, X, tind,
                                               lambda: self._evaluate(mapping, X, tind))
        return (DiscreteField(value=values[i], grad=first[i][None], hess=second[i][None, None]),)
