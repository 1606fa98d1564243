"""Tests of the scalar elements behind the families: nodal conditions, polynomial
reproduction, the ACM element against the paper's Eq. (5), and the ACM per-mesh cache."""

import numpy as np
import pytest
import skfem

from ancf2d.elements import ELEMENTS, ElementQuadACM, ElementTriSpecht, get_element

LOCAL_VERTICES = {"quad": np.array([[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1.0]]),
                  "tri": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
                  "line": np.array([[0.0, 1.0]])}

# one convex, distorted quadrilateral and one scalene triangle (unit size, at the origin)
QUAD = np.array([[0.0, 0.0], [1.2, 0.1], [1.0, 0.9], [-0.1, 0.7]])
TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.15], [0.3, 0.8]])
RECTANGLE = np.array([[0.0, 0.0], [1.5, 0.0], [1.5, 0.6], [0.0, 0.6]])


def single_cell(cell, vertices, clockwise=False):
    """A one-cell mesh of the given vertices (counter-clockwise input), optionally reversed."""
    p = np.asarray(vertices, float).T
    order = np.arange(p.shape[1])
    if clockwise:
        order = np.concatenate([[0], order[:0:-1]])
    t = order[:, None]
    if cell == "quad":
        return skfem.MeshQuad1(p, t)
    return skfem.MeshTri1(p, t, sort_t=False)


def local_random_points(cell, n, rng):
    if cell == "quad":
        return rng.uniform(0.05, 0.95, (2, n))
    if cell == "tri":
        b = rng.dirichlet(np.ones(3), n).T
        b = 0.05 + 0.85 * b  # keep off the edges
        b /= b.sum(axis=0)
        return b[1:]
    return rng.uniform(0.05, 0.95, (1, n))


def nodal_matrix(mesh, element, scale):
    """Nodal functionals applied to the basis functions, (nel, nb, nb), made dimensionless.

    Row (node, dof): value, or scale * derivative; column: basis function, slope functions
    divided by scale. For a correct element this is the identity.
    """
    cell = "line" if mesh.p.shape[0] == 1 else ("tri" if mesh.t.shape[0] == 3 else "quad")
    X = LOCAL_VERTICES[cell]
    mapping = mesh._mapping()
    nd = element.nodal_dofs
    nb = X.shape[1] * nd
    matrix = np.zeros((mesh.t.shape[1], nb, nb))
    for i in range(nb):
        field = element.gbasis(mapping, X, i)[0]
        for node in range(X.shape[1]):
            matrix[:, node * nd, i] = np.array(field)[:, node]
            for d in range(nd - 1):
                matrix[:, node * nd + 1 + d, i] = scale * field.grad[d][:, node]
    column = np.ones(nb)
    for node in range(X.shape[1]):
        column[node * nd + 1:(node + 1) * nd] = scale
    return matrix / column


PLANE_CASES = [("rectangle", RECTANGLE), ("distorted quad", QUAD), ("scalene triangle", TRIANGLE)]


@pytest.mark.parametrize("code", ["2432", "2412", "2332", "2312"])
@pytest.mark.parametrize("clockwise", [False, True], ids=["ccw", "cw"])
@pytest.mark.parametrize("placement", [(0.0, 0.0, 1.0), (10.0, 5.0, 1e-3), (-3.0, 7.0, 1e3)],
                         ids=["origin", "far-small", "large"])
def test_nodal_conditions_plane(code, clockwise, placement):
    family = get_element(code)
    sx, sy, size = placement
    shapes = [v for _, v in PLANE_CASES if len(v) == {"quad": 4, "tri": 3}[family.cell]]
    for vertices in shapes:
        mesh = single_cell(family.cell, vertices * size + (sx, sy), clockwise)
        matrix = nodal_matrix(mesh, family.make_scalar(), size)
        err = np.abs(matrix - np.eye(matrix.shape[1])).max()
        assert err < 1e-10, f"{code}: nodal conditions off by {err:.3e}"


@pytest.mark.parametrize("placement", [(0.0, 1.0), (10.0, 1e-3), (-50.0, 1e2)])
def test_nodal_conditions_hermite(placement):
    shift, size = placement
    mesh = skfem.MeshLine1.init_tensor(shift + size * np.array([0.0, 0.4, 1.0, 1.3]))
    matrix = nodal_matrix(mesh, get_element("1222").make_scalar(), size)
    assert np.abs(matrix - np.eye(4)).max() < 1e-10


def interpolate(mesh, element, poly, X):
    """Interpolant of poly (callable returning value and gradient) at local points X.

    Returns the interpolant's value (nel, np) and gradient (dim, nel, np) and the exact ones.
    """
    mapping = mesh._mapping()
    nd = element.nodal_dofs
    nnodes = mesh.t.shape[0]
    value = 0.0
    grad = 0.0
    for i in range(nnodes * nd):
        node, dof = divmod(i, nd)
        vertex = mesh.p[:, mesh.t[node]]  # (dim, nel)
        val, gr = poly(vertex)
        coefficient = val if dof == 0 else gr[dof - 1]
        field = element.gbasis(mapping, X, i)[0]
        value = value + coefficient[:, None] * np.array(field)
        grad = grad + coefficient[None, :, None] * field.grad
    x = mapping.F(X)
    exact_value, exact_grad = poly(x)
    return value, grad, exact_value, exact_grad


def monomial(p, q, centre=(0.0, 0.0)):
    """x^p y^q in coordinates relative to centre, with its gradient."""

    def f(x):
        a, b = x[0] - centre[0], x[1] - centre[1]
        value = a**p * b**q
        dx = p * a ** max(p - 1, 0) * b**q if p else np.zeros_like(a)
        dy = q * a**p * b ** max(q - 1, 0) if q else np.zeros_like(a)
        return value, np.array([dx, dy])

    return f


def reproduction_error(mesh, element, poly, n=20, seed=0):
    cell = "tri" if mesh.t.shape[0] == 3 else "quad"
    X = local_random_points(cell, n, np.random.default_rng(seed))
    value, grad, ev, eg = interpolate(mesh, element, poly, X)
    scale = max(np.abs(ev).max(), np.abs(eg).max(), 1.0)
    return max(np.abs(value - ev).max(), np.abs(grad - eg).max()) / scale


ACM_MONOMIALS = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2),
                 (3, 0), (2, 1), (1, 2), (0, 3), (3, 1), (1, 3)]


@pytest.mark.parametrize("pq", ACM_MONOMIALS, ids=[f"x{p}y{q}" for p, q in ACM_MONOMIALS])
def test_acm_reproduces_its_monomials_on_rectangles(meshes, pq):
    mesh = meshes.quad_strip(2.0, 1.0, 3, 2)
    assert reproduction_error(mesh, ElementQuadACM(), monomial(*pq)) < 1e-11


def test_acm_reproduces_linear_fields_on_distorted_quads(meshes):
    """On general quads the mapped space holds the bilinear-in-(ξ, η) fields: x, y, 1 exact;
    x² is not (its ξ²η² part is missing; see tests/test_acm_quad.py for the rest)."""
    mesh = meshes.quad_strip(2.0, 1.0, 3, 2, distort=0.25)
    for pq in [(0, 0), (1, 0), (0, 1)]:
        assert reproduction_error(mesh, ElementQuadACM(), monomial(*pq)) < 1e-13, pq
    assert reproduction_error(mesh, ElementQuadACM(), monomial(2, 0)) > 1e-4


def test_acm_reproduces_monomials_far_from_origin(meshes):
    """Small rectangles far from the origin: only corner differences enter, so exact."""
    base = meshes.quad_strip(2.0, 1.0, 3, 2)
    mesh = skfem.MeshQuad1(base.p * 1e-3 + np.array([[10.0], [5.0]]), base.t)
    centre = (10.001, 5.0005)
    for p, q in ACM_MONOMIALS:
        err = reproduction_error(mesh, ElementQuadACM(), monomial(p, q, centre))
        # relative to the size of the gradient of a monomial of degree p + q in local
        # coordinates, h^(p+q-1); the attainable accuracy is about eps |x| / h ~ 1e-12
        assert err / 1e-3 ** max(p + q - 1, 0) < 1e-10, (p, q, err)


def test_acm_does_not_reproduce_x2y2(meshes):
    """x²y² is not in the 12-monomial space (sanity check that the test can fail)."""
    mesh = meshes.quad_strip(2.0, 1.0, 2, 2)
    assert reproduction_error(mesh, ElementQuadACM(), monomial(2, 2)) > 1e-4


QUADRATICS = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]


@pytest.mark.parametrize("clockwise", [False, True], ids=["ccw", "cw"])
def test_specht_reproduces_quadratics_not_cubics(meshes, clockwise):
    single = single_cell("tri", TRIANGLE * 1.3 + 0.2, clockwise)
    strip = meshes.tri_strip(2.0, 1.0, 3, 2, distort=0.25)
    for mesh in (single, strip):
        assert np.all(np.abs(meshes.signed_areas(mesh)) > 0)
        for pq in QUADRATICS:
            assert reproduction_error(mesh, ElementTriSpecht(), monomial(*pq)) < 1e-12, pq
        # Specht's space contains only part of the cubics: x³ is not reproduced
        assert reproduction_error(mesh, ElementTriSpecht(), monomial(3, 0)) > 1e-6


def test_specht_reproduces_quadratics_far_from_origin(meshes):
    """Small triangles far from the origin: quadratics in local coordinates still exact."""
    base = meshes.tri_strip(2.0, 1.0, 3, 2, distort=0.25)
    h = 1e-3
    mesh = skfem.MeshTri1(base.p * h + np.array([[10.0], [5.0]]), base.t, sort_t=False)
    centre = (10.001, 5.0005)
    for p, q in QUADRATICS:
        err = reproduction_error(mesh, ElementTriSpecht(), monomial(p, q, centre))
        assert err / h ** max(p + q - 1, 0) < 1e-10, (p, q, err)


def test_hermite_reproduces_cubics():
    mesh = skfem.MeshLine1.init_tensor(np.array([0.0, 0.3, 0.45, 1.0, 1.7]))
    element = get_element("1222").make_scalar()
    X = np.random.default_rng(3).uniform(0.0, 1.0, (1, 15))
    for k in range(4):
        def poly(x, k=k):
            return x[0] ** k, np.array([k * x[0] ** max(k - 1, 0)])

        value, grad, ev, eg = interpolate(mesh, element, poly, X)
        np.testing.assert_allclose(value, ev, rtol=0, atol=1e-12 * 1.7**k)
        np.testing.assert_allclose(grad, eg, rtol=0, atol=1e-11 * 1.7**k)
    # and the hessian the beam's curvature uses: exact for a cubic
    field = [element.gbasis(mesh._mapping(), X, i)[0] for i in range(4)]
    x1, x2 = mesh.p[0, mesh.t[0]], mesh.p[0, mesh.t[1]]
    coeff = [x1**3, 3 * x1**2, x2**3, 3 * x2**2]
    second = sum(c[:, None] * f.hess[0, 0] for c, f in zip(coeff, field, strict=True))
    np.testing.assert_allclose(second, 6 * mesh._mapping().F(X)[0], rtol=1e-11)


def test_hermite_does_not_reproduce_quartic():
    mesh = skfem.MeshLine1.init_tensor(np.array([0.0, 0.5, 1.0]))
    element = get_element("1222").make_scalar()
    X = np.array([[0.3, 0.6]])
    value, _, ev, _ = interpolate(mesh, element,
                                  lambda x: (x[0] ** 4, np.array([4 * x[0] ** 3])), X)
    assert np.abs(value - ev).max() > 1e-4


def test_q1_reproduces_bilinear_on_rectangles_linear_on_distorted(meshes):
    element = get_element("2412").make_scalar()
    rect = meshes.quad_strip(2.0, 1.0, 3, 2)
    for pq in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        assert reproduction_error(rect, element, monomial(*pq)) < 1e-13, pq
    distorted = meshes.quad_strip(2.0, 1.0, 3, 2, distort=0.25)
    for pq in [(0, 0), (1, 0), (0, 1)]:
        assert reproduction_error(distorted, element, monomial(*pq)) < 1e-13, pq
    # bilinear Q1 is isoparametric: xy is not in its space on a general quadrilateral
    assert reproduction_error(distorted, element, monomial(1, 1)) > 1e-6


def test_p1_reproduces_linear(meshes):
    element = get_element("2312").make_scalar()
    mesh = meshes.tri_strip(2.0, 1.0, 3, 2, distort=0.25)
    for pq in [(0, 0), (1, 0), (0, 1)]:
        assert reproduction_error(mesh, element, monomial(*pq)) < 1e-13, pq
    assert reproduction_error(mesh, element, monomial(2, 0)) > 1e-4


def eq5(xi, eta, l, w):
    """The paper's Eq. (5): the 12 ACM functions on the rectangle [0, l] x [0, w]."""
    return np.array([
        -(xi - 1) * (eta - 1) * (2 * eta**2 - eta + 2 * xi**2 - xi - 1),
        -l * xi * (xi - 1) ** 2 * (eta - 1),
        -w * eta * (eta - 1) ** 2 * (xi - 1),
        xi * (2 * eta**2 - eta - 3 * xi + 2 * xi**2) * (eta - 1),
        -l * xi**2 * (xi - 1) * (eta - 1),
        w * xi * eta * (eta - 1) ** 2,
        -xi * eta * (1 - 3 * xi - 3 * eta + 2 * eta**2 + 2 * xi**2),
        l * xi**2 * eta * (xi - 1),
        w * xi * eta**2 * (eta - 1),
        eta * (xi - 1) * (2 * xi**2 - xi - 3 * eta + 2 * eta**2),
        l * xi * eta * (xi - 1) ** 2,
        -w * eta**2 * (xi - 1) * (eta - 1),
    ])


def eq5_gradient(xi, eta, l, w, step=1e-6):
    """Central differences of Eq. (5) (cubic in each variable: the error is O(step²))."""
    dx = (eq5(xi + step, eta, l, w) - eq5(xi - step, eta, l, w)) / (2 * step * l)
    dy = (eq5(xi, eta + step, l, w) - eq5(xi, eta - step, l, w)) / (2 * step * w)
    return dx, dy


@pytest.mark.parametrize("size", [(1.0, 1.0), (2.0, 0.5), (0.03, 0.007)])
def test_acm_equals_eq5_on_rectangle(size):
    l, w = size
    mesh = single_cell("quad", np.array([[0, 0], [l, 0], [l, w], [0, w]]))
    element = ElementQuadACM()
    X = local_random_points("quad", 25, np.random.default_rng(7))
    X = np.hstack([X, LOCAL_VERTICES["quad"], [[0.5, 0.0], [0.0, 0.5]]])
    mapping = mesh._mapping()
    x = mapping.F(X)[:, 0]
    xi, eta = x[0] / l, x[1] / w
    expected = eq5(xi, eta, l, w)
    dx, dy = eq5_gradient(xi, eta, l, w)
    scale = np.array([1.0, l, w] * 4)
    for i in range(12):
        field = element.gbasis(mapping, X, i)[0]
        np.testing.assert_allclose(np.array(field)[0], expected[i], rtol=0, atol=1e-13 * scale[i])
        np.testing.assert_allclose(field.grad[0][0], dx[i], rtol=0, atol=1e-8 * scale[i] / l)
        np.testing.assert_allclose(field.grad[1][0], dy[i], rtol=0, atol=1e-8 * scale[i] / w)


def test_acm_instance_reused_on_another_mesh(meshes):
    """One element instance on two meshes (and back): the per-mesh cache must follow."""
    first = meshes.quad_strip(2.0, 1.0, 2, 2)
    second = meshes.quad_strip(1.0, 3.0, 2, 2, distort=0.2)
    shared = ElementQuadACM()
    X = local_random_points("quad", 6, np.random.default_rng(11))
    for mesh in (first, second, first, second):
        mapping = skfem.CellBasis(mesh, shared, intorder=3).mapping
        for i in range(12):
            got = shared.gbasis(mapping, X, i)[0]
            want = ElementQuadACM().gbasis(mesh._mapping(), X, i)[0]
            np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=1e-13)
            np.testing.assert_allclose(got.grad, want.grad, rtol=0, atol=1e-12)
    # a mesh with the same topology and other coordinates (a new object) too
    moved = skfem.MeshQuad1(first.p * 2.0 + 1.0, first.t)
    basis = skfem.CellBasis(moved, shared, intorder=3)
    assert reproduction_error(moved, shared, monomial(3, 1)) < 1e-11
    assert basis.mapping.mesh is moved


def test_acm_basis_in_model_subset_of_cells(meshes):
    """Evaluation on a subset of cells (tind) gives those cells' functions."""
    mesh = meshes.quad_strip(2.0, 1.0, 3, 2, distort=0.2)
    element = ElementQuadACM()
    X = local_random_points("quad", 4, np.random.default_rng(5))
    mapping = mesh._mapping()
    tind = np.array([4, 1])
    for i in range(12):
        whole = element.gbasis(mapping, X, i)[0]
        part = element.gbasis(mapping, X, i, tind=tind)[0]
        np.testing.assert_allclose(np.array(part), np.array(whole)[tind], rtol=0, atol=1e-14)
        np.testing.assert_allclose(part.grad, whole.grad[:, tind], rtol=0, atol=1e-13)


def test_registry():
    assert set(ELEMENTS) == {"2432", "2332", "2412", "2312", "1222"}
    assert get_element(2432) is ELEMENTS["2432"]
    for code, family in ELEMENTS.items():
        element = family.make_scalar()
        assert element is not family.make_scalar()
        assert family.has_slopes == ("u_x" in element.dofnames), code
        assert family.nodal_coordinates == 2 * element.nodal_dofs
    from ancf2d.errors import ArgumentError

    with pytest.raises(ArgumentError, match="unknown element"):
        get_element("9999")


def test_registry_holds_the_family_facts_studies_and_advise_use():
    from ancf2d.elements import families

    assert families("plane") == ("2432", "2332", "2412", "2312")
    assert families("beam") == ("1222",)
    assert len({f.marker for f in ELEMENTS.values()}) == len(ELEMENTS)  # one style per family
    assert len({f.color for f in ELEMENTS.values()}) == len(ELEMENTS)
    for code, family in ELEMENTS.items():
        low, high = family.order_band
        assert 0 < low < high, code
        assert (family.base_aspect is None) == (family.kind == "beam"), code
        # slopes bend without locking: long base cells; positions only: near-square ones
        if family.kind == "plane":
            assert family.base_aspect == (8.0 if family.has_slopes else 2.0), code


@pytest.mark.parametrize("refdom", [skfem.refdom.RefLine, skfem.refdom.RefQuad,
                                    skfem.refdom.RefTri])
@pytest.mark.parametrize("intorder", range(0, 14))
def test_tabulated_quadrature_is_scikit_fem_s_bit_for_bit(refdom, intorder):
    """The tabulated Gauss rules (the families' orders on lines and quads, and the facets of
    the plane cells) are the arrays scikit-fem computes, every bit; the rest is its own."""
    from skfem.quadrature import get_quadrature as skfem_rule

    from ancf2d.elements.quadrature import get_quadrature

    X, W = get_quadrature(refdom, intorder)
    X0, W0 = skfem_rule(refdom, intorder)
    for ours, theirs in ((X, X0), (W, W0)):
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        assert ours.tobytes() == theirs.tobytes()


def test_the_families_rules_are_tabulated():
    """Every family's line rule (the cells of the beam and the quads, the facets of every
    plane cell) comes from the table: no model's set-up runs NumPy's leggauss."""
    from ancf2d.elements.quadrature import _line_rule

    for family in ELEMENTS.values():
        assert _line_rule(family.intorder) is not None, family.code
