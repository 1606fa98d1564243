"""Element 2432's scalar space: the Adini / ACM quadrilateral, mapped from the reference square.

Definition
----------
Each cell is the image of the reference square [-1, 1]² under the bilinear map of its four
corners x_0 … x_3 (counter-clockwise, corner c at (ξ_c, η_c) = (-1, -1), (1, -1), (1, 1),
(-1, 1)):

    X(ξ, η) = x̄ + a ξ + b η + c ξη,
    a = ¼ Σ ξ_c x_c,   b = ¼ Σ η_c x_c,   c = ¼ Σ ξ_c η_c x_c,

so ∂X/∂ξ = a + c η and ∂X/∂η = b + c ξ. On the square the scalar field is taken from the
12-term Adini / ACM space of the paper's Eq. (5) in (ξ, η),

    1, ξ, η, ξ², ξη, η², ξ³, ξ²η, ξη², η³, ξ³η, ξη³,

with the *local* nodal functionals u, u_ξ, u_η at the corners. With s = ξ_c ξ, t = η_c η the
shape functions of corner c are

    N_c   = (1 + s)(1 + t)(2 + s + t - s² - t²) / 8,
    N_cξ  = -ξ_c (1 + s)²(1 - s)(1 + t) / 8,
    N_cη  = -η_c (1 + t)²(1 - t)(1 + s) / 8.

The global nodal coordinates stay the ANCF ones, u, u_x, u_y (so positions, slopes, supports
and results are those of every other element); at each corner they are turned into the local
ones by the chain rule with the map's own edge directions there,

    u_ξ = (∂X/∂ξ)(x_c) · ∇u,   u_η = (∂X/∂η)(x_c) · ∇u,

a per-cell 12 x 12 transformation T (identity on the values, 2 x 2 blocks Jᵀ(x_c) on the
slopes), so that the global shape functions are φ = N T and their gradients J⁻ᵀ ∇_ξη φ at each
point. The evaluation uses only differences of corners: it does not depend on where the cell
lies.

What it is
----------
* **Unisolvent on every cell**: the nodal problem is that of the reference square, whatever
  the cell's shape (the old global-monomial version was singular on a rectangle rotated by 45°
  and near-singular on Gmsh's unstructured quads).
* **Conforming on any convex quad**: along an edge (say ξ = 1) the field is a cubic in the
  edge parameter (ξ³η and ξη³ reduce to η and η³), fixed by the values and the tangential
  derivatives u_η at the edge's two nodes. ∂X/∂η along that edge is half the edge vector,
  the same from both neighbouring cells (up to the direction of travel), so both see the
  same cubic: the element is C⁰ across every interior edge.
* **Rectangles with edges along the axes**: the map is a scaling, the space and the shape
  functions are exactly Eq. (5) (ξ = x/l, η = y/w on [0, l] x [0, w], u_x = u_ξ·2/l), the
  numbers of Tables 1 and 2 are unchanged.
* **Parallelograms** (c = 0, affine map): the mapped space contains the complete cubics in x
  and y (P3 ⊂ ACM, composed with an affine map), so every global cubic is reproduced.
* **General convex quads**: the space is {p̂ ∘ X⁻¹ : p̂ ∈ ACM}. It contains every field that
  is bilinear in (ξ, η), in particular x and y themselves: all global linear fields, hence
  rigid motions and homogeneous deformations (the patch test, exact). A global quadratic q
  becomes q ∘ X, whose ξ²η² coefficient is q₂(c) (q₂: the quadratic part of q), which is not
  in ACM: only the quadratics with q₂(c) = 0 are reproduced, so the global polynomial degree
  guaranteed on a general quad is one.
* **Frame invariant**: rotating the body rotates a, b, c, the corner Jacobians and the nodal
  gradients together: r_ξ = F ∂X/∂ξ turns into R r_ξ, the reference field into R r(ξ, η), and
  the energy (isotropic in the Green strain) is unchanged; the quadrature points are fixed in
  (ξ, η).

Convergence order that follows (Arnold, Boffi and Falk, Math. Comp. 71, 2002: a mapped space
approximates in H¹ to order r on general shape-regular quad meshes iff it contains Q_r, and to
the order of its complete polynomials P_r on asymptotically-parallelogram meshes):

* meshes that stay distorted as h → 0 (a new unstructured mesh at each size): Q1 ⊂ ACM but
  Q2 ⊄ ACM, so O(h) in the energy norm and O(h²) in L² and in displacement functionals;
* meshes refined by splitting every quad into four (nested; each refinement makes the cells
  parallelograms up to O(h²)): P3 ⊂ ACM gives the rectangles' order, O(h³) in the energy norm
  for smooth solutions.

For the clamped cantilevers of the studies the clamped-free corners (Williams' exponent
λ₁ = 0.758) cap the energy error at h^λ₁ and the tip deflection at h^(2 λ₁) = h^1.52 on any of
these meshes, which is what is observed (about 1.35-1.5, see tests/test_acm_quad.py).

Quadrature: 4 x 4 Gauss on the square. N_a N_b is of degree 6 in each of ξ, η and det J is
bilinear, so the mass matrix and the total mass are exact on every cell; on parallelograms the
small-strain stiffness is exact too (it is rational in (ξ, η) on general quads).

Cell shape checks (non-convex, inverted, degenerate) are not done here but where the mesh
meets the element: :func:`ancf2d.mesh.check_cells`.
"""

import numpy as np
from skfem.element import Element
from skfem.element.discrete_field import DiscreteField
from skfem.refdom import RefQuad

from .last_evaluation import LastEvaluation, gbasis_arguments

# reference corners (ξ_c, η_c) in the order of the mesh's cell (counter-clockwise)
_XI = np.array([-1.0, 1.0, 1.0, -1.0])
_ETA = np.array([-1.0, -1.0, 1.0, 1.0])


def bilinear_map(vertices):
    """Coefficients a, b, c of the bilinear map X = x̄ + a ξ + b η + c ξη of each cell.

    Parameters
    ----------
    vertices : ndarray, shape (2, 4, nel)
        Corners of each cell, counter-clockwise, m.

    Returns
    -------
    a, b, c : ndarray, shape (2, nel)
        m (the map's derivatives are ∂X/∂ξ = a + c η, ∂X/∂η = b + c ξ).
    """
    v = vertices - vertices[:, :1]  # differences only: no digits lost far from the origin
    a = 0.25 * np.einsum("c,kcn->kn", _XI, v)
    b = 0.25 * np.einsum("c,kcn->kn", _ETA, v)
    c = 0.25 * np.einsum("c,kcn->kn", _XI * _ETA, v)
    return a, b, c


def acm_basis(vertices, X):
    """Evaluate the twelve mapped ACM functions and their gradients.

    Parameters
    ----------
    vertices : ndarray, shape (2, 4, nel)
        Undeformed corners of each cell, counter-clockwise, m.
    X : ndarray, shape (2, nel, npoints)
        Points in scikit-fem's reference square [0, 1]² (ξ = 2 X₀ - 1, η = 2 X₁ - 1).

    Returns
    -------
    values : ndarray, shape (12, nel, npoints)
        Local DOF order: corner 0 (u, u_x, u_y), corner 1 (...), corner 2, corner 3.
    gradients : ndarray, shape (12, 2, nel, npoints)
        d/dx and d/dy, 1/m.
    """
    xi, eta = 2.0 * X[0] - 1.0, 2.0 * X[1] - 1.0  # (nel, np)
    a, b, c = (m[:, :, None] for m in bilinear_map(vertices))  # (2, nel, 1)
    # Jacobian at the points and its inverse transpose
    x_xi, x_eta = a + c * eta, b + c * xi  # (2, nel, np)
    det = x_xi[0] * x_eta[1] - x_xi[1] * x_eta[0]
    # corner Jacobians: the local slopes are u_ξ = j_xi · ∇u, u_η = j_eta · ∇u
    j_xi = a + c * _ETA[:, None, None, None]  # (4, 2, nel, 1)
    j_eta = b + c * _XI[:, None, None, None]

    xc, ec = _XI[:, None, None], _ETA[:, None, None]
    s, t = xc * xi, ec * eta  # (4, nel, np)
    ps, ms, pt, mt = 1.0 + s, 1.0 - s, 1.0 + t, 1.0 - t
    # value functions and their (ξ, η) derivatives
    n0 = ps * pt * (2.0 + s + t - s * s - t * t) / 8.0
    n0_xi = xc * pt * (3.0 + t - 3.0 * s * s - t * t) / 8.0
    n0_eta = ec * ps * (3.0 + s - 3.0 * t * t - s * s) / 8.0
    # local slope functions: f(s) = (1 + s)²(1 - s), f'(s) = (1 - 3 s)(1 + s)
    fs, ft = ps * ps * ms, pt * pt * mt
    nx = -xc * fs * pt / 8.0
    nx_xi = -(1.0 - 3.0 * s) * ps * pt / 8.0
    nx_eta = -xc * ec * fs / 8.0
    ny = -ec * ft * ps / 8.0
    ny_xi = -xc * ec * ft / 8.0
    ny_eta = -(1.0 - 3.0 * t) * pt * ps / 8.0

    values = np.empty((4, 3) + xi.shape)
    d_xi = np.empty_like(values)
    d_eta = np.empty_like(values)
    values[:, 0], d_xi[:, 0], d_eta[:, 0] = n0, n0_xi, n0_eta
    for k in range(2):  # global slope component k: u_x (k = 0) or u_y (k = 1)
        p, q = j_xi[:, k], j_eta[:, k]  # (4, nel, 1)
        values[:, 1 + k] = p * nx + q * ny
        d_xi[:, 1 + k] = p * nx_xi + q * ny_xi
        d_eta[:, 1 + k] = p * nx_eta + q * ny_eta
    gradients = np.empty((4, 3, 2) + xi.shape)
    gradients[:, :, 0] = (x_eta[1] * d_xi - x_xi[1] * d_eta) / det
    gradients[:, :, 1] = (x_xi[0] * d_eta - x_eta[0] * d_xi) / det
    return values.reshape((12,) + xi.shape), gradients.reshape((12, 2) + xi.shape)


class ElementQuadACM(Element):
    """The 12-DOF Adini / ACM quadrilateral on the reference square (scalar).

    DOF per node: ``u``, ``u_x``, ``u_y`` (global derivatives); node order as the mesh's cell,
    counter-clockwise. scikit-fem asks for the functions one at a time with the same points;
    all twelve are evaluated at once and the last evaluation is kept for the next eleven.
    """

    nodal_dofs = 3
    maxdeg = 4
    dofnames = ["u", "u_x", "u_y"]
    doflocs = np.array([[0.0, 0.0]] * 3 + [[1.0, 0.0]] * 3 + [[1.0, 1.0]] * 3 + [[0.0, 1.0]] * 3)
    refdom = RefQuad

    def __init__(self):
        self._last = LastEvaluation()

    def _evaluate(self, mesh, X, tind):
        return self._last.get(mesh, X, tind,
                              lambda: acm_basis(mesh.p[:, mesh.t[:, tind]], X))

    def gbasis(self, mapping, X, i, tind=None):
        mesh, X, tind = gbasis_arguments(mapping, X, tind)
        if X.ndim == 2:
            X = np.broadcast_to(X[:, None, :], (2, len(tind), X.shape[1]))
        values, gradients = self._evaluate(mesh, X, tind)
        return (DiscreteField(value=values[i], grad=gradients[i]),)
