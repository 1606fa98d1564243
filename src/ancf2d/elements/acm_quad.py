"""Element 2432's scalar space: the Adini / ACM (Adini-Clough-Melosh) quadrilateral.

Each node carries the value and the two first derivatives of a scalar field u: ``u``, ``u_x``,
``u_y`` (12 DOF per element; 24 once vectorised for the two components of the position r). The
space is spanned by the 12 monomials

    1, x, y, x^2, xy, y^2, x^3, x^2 y, x y^2, y^3, x^3 y, x y^3

in the *undeformed global* coordinates x, y. On a rectangle with edges along the axes this is
exactly the paper's Eq. (5) (ξ = x/l, η = y/w); the element is built here, as in
:class:`skfem.ElementGlobal`, by inverting the 12 x 12 matrix of the nodal functionals applied to
the monomials, element by element. On a general quadrilateral the space is still the same 12
monomials, so every complete cubic in x and y is reproduced exactly, in particular constants,
linear fields and thus all rigid-body motions and homogeneous deformations. The functions then
satisfy the nodal conditions exactly but are no longer a tensor-product construction, and the
trace along a skew edge is a quartic that the edge's own DOF do not determine: the element is
nonconforming on such meshes (it remains conforming on axis-parallel rectangles).

Conditioning: the monomials are evaluated in the element's centred and scaled coordinates
((x - x_c)/s_x, (y - y_c)/s_y); the 12-monomial space is invariant under translations and
axis-parallel scalings, so this is the same space, without the ill-conditioning that global
monomials have on small elements far from the origin.
"""

import numpy as np
from skfem.element import Element
from skfem.element.discrete_field import DiscreteField
from skfem.refdom import RefQuad

# exponents (p, q) of the monomials x^p y^q
ACM_EXPONENTS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2),
                 (3, 0), (2, 1), (1, 2), (0, 3), (3, 1), (1, 3))


def _monomials(xi, eta, derivatives=2):
    """Monomials and their derivatives with respect to the scaled coordinates.

    Returns a dict keyed by the derivative multi-index ``(dx, dy)`` with arrays of shape
    ``(12,) + xi.shape``.
    """
    out = {}
    for dx in range(derivatives + 1):
        for dy in range(derivatives + 1 - dx):
            vals = []
            for p, q in ACM_EXPONENTS:
                if dx > p or dy > q:
                    vals.append(np.zeros_like(xi))
                    continue
                cx = np.prod(np.arange(p - dx + 1, p + 1)) if dx else 1.0
                cy = np.prod(np.arange(q - dy + 1, q + 1)) if dy else 1.0
                vals.append(cx * cy * xi ** (p - dx) * eta ** (q - dy))
            out[(dx, dy)] = np.array(vals)
    return out


class ElementQuadACM(Element):
    """The 12-DOF Adini / ACM quadrilateral in global coordinates (scalar).

    DOF per node: ``u``, ``u_x``, ``u_y``; node order as the mesh's cell, counter-clockwise.
    The per-mesh coefficient matrices are cached and recomputed whenever the element is used on
    another mesh (the object identity of the mesh is checked), so one instance may safely serve
    several bases.
    """

    nodal_dofs = 3
    maxdeg = 4
    dofnames = ["u", "u_x", "u_y"]
    doflocs = np.array([[0.0, 0.0]] * 3 + [[1.0, 0.0]] * 3 + [[1.0, 1.0]] * 3 + [[0.0, 1.0]] * 3)
    refdom = RefQuad

    def __init__(self):
        self._mesh = None
        self._coefficients = None

    def _prepare(self, mesh):
        if self._mesh is mesh:
            return
        vertices = mesh.p[:, mesh.t]  # (2, 4, nel)
        lo, hi = vertices.min(axis=1), vertices.max(axis=1)
        self._centre = 0.5 * (lo + hi)  # (2, nel)
        self._scale = 0.5 * (hi - lo)
        # nodal functionals applied to the monomials: rows (node, dof), columns monomials
        local = (vertices - self._centre[:, None, :]) / self._scale[:, None, :]
        mono = _monomials(local[0], local[1], derivatives=1)  # (12, 4, nel)
        sx, sy = self._scale
        rows = []
        for node in range(4):
            rows.append(mono[(0, 0)][:, node])
            rows.append(mono[(1, 0)][:, node] / sx)
            rows.append(mono[(0, 1)][:, node] / sy)
        vandermonde = np.moveaxis(np.array(rows), -1, 0)  # (nel, 12 dofs, 12 monomials)
        # basis i = sum_m C[m, i] monomial_m, with V C = I
        self._coefficients = np.linalg.inv(vandermonde)  # (nel, 12 monomials, 12 dofs)
        self._mesh = mesh

    def gbasis(self, mapping, X, i, tind=None):
        mesh = mapping.mesh
        self._prepare(mesh)
        if tind is None:
            tind = np.arange(mesh.t.shape[1])
        x = mapping.F(X, tind=tind)  # (2, nel, nqp)
        centre = self._centre[:, tind][:, :, None]
        scale = self._scale[:, tind][:, :, None]
        xi, eta = (x - centre) / scale
        mono = _monomials(xi, eta, derivatives=2)
        coeff = self._coefficients[tind][:, :, i].T[:, :, None]  # (12, nel, 1)
        sx, sy = scale

        def combine(key):
            return np.sum(coeff * mono[key], axis=0)

        value = combine((0, 0))
        grad = np.array([combine((1, 0)) / sx, combine((0, 1)) / sy])
        uxy = combine((1, 1)) / (sx * sy)
        hess = np.array([[combine((2, 0)) / sx**2, uxy], [uxy, combine((0, 2)) / sy**2]])
        return (DiscreteField(value=value, grad=grad, hess=hess),)
