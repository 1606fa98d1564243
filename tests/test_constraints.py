"""Tests of ancf2d.constraints (exact elimination, support rows) and ancf2d.restraint (the
rigid-motion check), and a small clamped cantilever solved through them."""

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from conftest import line, quad_strip, tri_strip

from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.errors import ArgumentError
from ancf2d.model import Material, Model
from ancf2d.restraint import check_restrained
from ancf2d.solvers.static import StaticProblem

MATERIAL = Material(2e6, 0.3, 0.01)


# -- eliminate ---------------------------------------------------------------------------------
def random_constraints(m, n, seed, sparse_columns=None):
    rng = np.random.default_rng(seed)
    C = rng.standard_normal((m, n))
    if sparse_columns is not None:  # only some coordinates involved
        C[:, np.setdiff1d(np.arange(n), sparse_columns)] = 0.0
    return C, rng.standard_normal(m)


def check_elimination(elim, C, d, n, seed=0):
    rng = np.random.default_rng(seed)
    T = elim.T.toarray()
    assert T.shape == (n, n - elim.rank)
    assert np.linalg.matrix_rank(T) == n - elim.rank
    assert len(elim.independent) + len(elim.dependent) == n
    assert set(elim.independent) | set(elim.dependent) == set(range(n))
    scale = np.abs(C).max() * max(1.0, np.abs(d).max())
    for _ in range(3):
        z = rng.standard_normal(n - elim.rank) * 10.0
        e = elim.expand(z)
        np.testing.assert_allclose(C @ e, d, rtol=0, atol=1e-12 * scale * 10.0 * n)
        np.testing.assert_array_equal(elim.restrict(e), z)
    np.testing.assert_allclose(C @ T, 0.0, atol=1e-12 * np.abs(C).max() * n)


@pytest.mark.parametrize(("m", "n"), [(1, 5), (4, 10), (7, 12), (12, 12)])
def test_eliminate_random_full_rank(m, n):
    C, d = random_constraints(m, n, seed=m * n)
    elim = eliminate(sp.csr_matrix(C), d, n)
    assert elim.rank == m
    check_elimination(elim, C, d, n)


def test_eliminate_involving_few_coordinates():
    n = 20
    C, d = random_constraints(3, n, seed=1, sparse_columns=[2, 5, 11, 17])
    elim = eliminate(sp.csr_matrix(C), d, n)
    assert elim.rank == 3
    assert set(elim.dependent) <= {2, 5, 11, 17}
    check_elimination(elim, C, d, n)
    # coordinates not involved are independent and pass through unchanged
    untouched = np.setdiff1d(np.arange(n), [2, 5, 11, 17])
    z = np.random.default_rng(2).standard_normal(n - 3)
    e = elim.expand(z)
    assert set(untouched) <= set(elim.independent)
    np.testing.assert_array_equal(e[elim.independent], z)


def test_eliminate_redundant_rows():
    n = 10
    C, d = random_constraints(4, n, seed=3)
    combination = 0.3 * C[0] - 2.0 * C[2]
    C2 = np.vstack([C, C[1], combination])
    d2 = np.concatenate([d, [d[1], 0.3 * d[0] - 2.0 * d[2]]])
    elim = eliminate(sp.csr_matrix(C2), d2, n)
    assert elim.rank == 4
    check_elimination(elim, C2, d2, n)


@pytest.mark.parametrize("kind", ["duplicate", "combination"])
def test_eliminate_contradictory_rows(kind):
    n = 8
    C, d = random_constraints(3, n, seed=4)
    if kind == "duplicate":
        extra, rhs = C[1], d[1] + 1e-3
    else:
        extra, rhs = C[0] + C[2], d[0] + d[2] + 0.5
    with pytest.raises(ArgumentError, match="contradict"):
        eliminate(sp.csr_matrix(np.vstack([C, extra])), np.append(d, rhs), n)


@pytest.mark.parametrize("coupled", [False, True])
def test_eliminate_selection_is_the_matrix_of_its_triplets(coupled):
    """T of supports of single coordinates (built directly) and of coupled rows (from
    triplets): the arrays, index types and format that scipy's triplet constructor gives."""
    n = 12
    C = np.zeros((4, n))
    C[[0, 1, 2, 3], [7, 0, 3, 11]] = [1.0, 2.0, -1.0, 0.5]
    C[0, 7] = 1.0
    if coupled:
        C[2, 5] = 1.0
    elim = eliminate(sp.csr_matrix(C), np.zeros(4), n)
    check_elimination(elim, C, np.zeros(4), n)
    assert elim.is_selection != coupled
    T = elim.T
    rows, cols = T.nonzero()
    expected = sp.csr_matrix((T.data, (rows, cols)), shape=T.shape)
    for ours, theirs in ((T.data, expected.data), (T.indices, expected.indices),
                         (T.indptr, expected.indptr)):
        assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()
    assert T.has_canonical_format
    if not coupled:
        assert T.indptr.tolist() == np.concatenate([[0], np.cumsum(
            ~np.isin(np.arange(n), [7, 0, 3, 11]))]).tolist()


def test_eliminate_no_constraints():
    elim = eliminate(sp.csr_matrix((0, 6)), np.zeros(0), 6)
    assert elim.rank == 0
    z = np.arange(6.0)
    np.testing.assert_array_equal(elim.expand(z), z)


def test_eliminate_rows_of_different_scale():
    """Position rows (entries ~1) next to clamp rows of derivatives on a 1 mm mesh (~1e3):
    every row holds to round-off relative to its own size."""
    n = 9
    for seed in range(5):
        C, d = random_constraints(3, n, seed=5 + seed)
        C[2] *= 1e3
        d[2] *= 1e3
        elim = eliminate(sp.csr_matrix(C), d, n)
        assert elim.rank == 3
        z = np.random.default_rng(seed).standard_normal(n - 3)
        e = elim.expand(z)
        for row, rhs in zip(C, d, strict=True):
            assert abs(row @ e - rhs) <= 1e-12 * np.abs(row).max() * (1 + np.abs(e).max())


# -- support rows ------------------------------------------------------------------------------
def random_admissible(model, C, seed):
    """A random displacement u satisfying the homogeneous constraints C u = 0."""
    elim = eliminate(C, np.zeros(C.shape[0]), model.n)
    z = np.random.default_rng(seed).standard_normal(elim.T.shape[1])
    return elim.expand(z)


def coordinates(model, dofname, nodes):
    """Interleaved coordinate indices (nnodes, 2) of one nodal DOF name at some nodes."""
    scalar = model.basis.nodal_dofs[model.element.dofnames.index(dofname), nodes]
    return 2 * scalar[:, None] + np.arange(2)


def test_boundary_clamp_on_2432_holds_positions_and_tangential_slope():
    model = Model(quad_strip(2.0, 1.0, 3, 2), get_element("2432"), MATERIAL)
    C = boundary_rows(model, "left", "clamp")
    left = model.boundary_nodes("left")
    assert len(left) == 3
    # with d = C e0: the held values are the undeformed ones
    elim = eliminate(C, C @ model.reference, model.n)
    e = elim.expand(np.random.default_rng(0).standard_normal(elim.T.shape[1]))
    np.testing.assert_allclose(e[coordinates(model, "u", left)], model.mesh.p[:, left].T,
                               atol=1e-14)
    np.testing.assert_allclose(e[coordinates(model, "u_y", left)], [[0.0, 1.0]] * 3,
                               atol=1e-14)
    # r_x at the left nodes and everything at the other nodes stays free
    free = np.concatenate([coordinates(model, "u_x", left).ravel(),
                           coordinates(model, "u", np.setdiff1d(np.arange(12), left)).ravel()])
    assert set(free) <= set(elim.independent)
    assert elim.rank == 12


def test_boundary_slider_holds_one_component():
    model = Model(quad_strip(2.0, 1.0, 3, 2), get_element("2432"), MATERIAL)
    C = boundary_rows(model, "left", "x")
    u = random_admissible(model, C, seed=1)
    left = model.boundary_nodes("left")
    np.testing.assert_allclose(u[coordinates(model, "u", left)[:, 0]], 0.0, atol=1e-14)
    np.testing.assert_allclose(u[coordinates(model, "u_y", left)[:, 0]], 0.0, atol=1e-14)
    assert np.all(np.abs(u[coordinates(model, "u", left)[:, 1]]) > 1e-6)
    # every material point of the left edge keeps x = 0 (the ACM trace on x = 0 is the cubic
    # Hermite interpolant of the held nodal values and tangential slopes)
    points = np.column_stack([np.zeros(7), np.linspace(0.0, 1.0, 7)])
    np.testing.assert_allclose(model.displacements(u, points)[:, 0], 0.0, atol=1e-13)


def test_boundary_rows_on_a_slanted_edge():
    """A clamp on a skew boundary holds the slope along that boundary."""
    base = tri_strip(2.0, 1.0, 2, 2)
    p = base.p.copy()
    p[0] += 0.5 * p[1]  # the left edge is now the line x = y / 2
    mesh = skfem.MeshTri1(p, base.t, sort_t=False).with_boundaries(
        {"left": lambda x: np.isclose(x[0], 0.5 * x[1])})
    model = Model(mesh, get_element("2332"), MATERIAL)
    u = random_admissible(model, boundary_rows(model, "left", "clamp"), seed=2)
    points = np.column_stack([0.5 * np.linspace(0, 1, 9), np.linspace(0.0, 1.0, 9)])
    np.testing.assert_allclose(model.displacements(u, points), 0.0, atol=1e-12)


MESHES_FOR_POINTS = {
    "2432-rectangles": ("2432", lambda: quad_strip(2.0, 1.0, 3, 2)),
    "2432-distorted": ("2432", lambda: quad_strip(2.0, 1.0, 3, 2, distort=0.25)),
    "2412-distorted": ("2412", lambda: quad_strip(2.0, 1.0, 3, 2, distort=0.25)),
    "2332-scalene": ("2332", lambda: tri_strip(2.0, 1.0, 3, 2, distort=0.25)),
    "2312-scalene": ("2312", lambda: tri_strip(2.0, 1.0, 3, 2, distort=0.25)),
}
INTERIOR_POINTS = [(0.7, 0.9), (0.7824563809913241, 0.29840122301687566), (1.234, 0.567),
                   (1.0, 0.5)]


@pytest.mark.parametrize("case", list(MESHES_FOR_POINTS))
@pytest.mark.parametrize("fix", ["pin", "clamp"])
def test_point_rows_hold_the_point(case, fix):
    code, make = MESHES_FOR_POINTS[case]
    model = Model(make(), get_element(code), MATERIAL)
    for k, point in enumerate(INTERIOR_POINTS):
        C = point_rows(model, point, fix)
        u = random_admissible(model, C, seed=k)
        assert np.abs(u).max() > 0.1
        np.testing.assert_allclose(model.displacements(u, [point]), 0.0, atol=1e-12)
        if fix == "clamp":
            # no rotation at the point: the skew part of the displacement gradient is zero
            du_dx = model.shape_matrix([point], 0) @ u.reshape(-1, 2)
            du_dy = model.shape_matrix([point], 1) @ u.reshape(-1, 2)
            assert abs(du_dx[0, 1] - du_dy[0, 0]) < 1e-12
            assert abs(du_dx[0, 0]) + abs(du_dy[0, 1]) > 1e-3  # the stretches stay free


@pytest.mark.parametrize("fix", ["x", "y"])
def test_point_rows_single_component(fix):
    model = Model(quad_strip(2.0, 1.0, 3, 2), get_element("2432"), MATERIAL)
    point = (1.234, 0.567)
    u = random_admissible(model, point_rows(model, point, fix), seed=3)
    held = {"x": 0, "y": 1}[fix]
    moved = model.displacements(u, [point])[0]
    assert abs(moved[held]) < 1e-12
    assert abs(moved[1 - held]) > 1e-6


def test_point_clamp_on_beam_holds_slope_direction():
    model = Model(line(1.0, 4), get_element("1222"), MATERIAL, section_height=0.05)
    point = (0.3, 0.0)
    u = random_admissible(model, point_rows(model, point, "clamp"), seed=4)
    np.testing.assert_allclose(model.displacements(u, [point]), 0.0, atol=1e-12)
    slope = model.shape_matrix([point], 0) @ u.reshape(-1, 2)
    assert abs(slope[0, 1]) < 1e-12
    with pytest.raises(ArgumentError, match="axis"):
        point_rows(model, (0.3, 0.01), "pin")


def test_point_rows_outside_body():
    model = Model(quad_strip(2.0, 1.0, 2, 1), get_element("2412"), MATERIAL)
    with pytest.raises(ArgumentError, match="outside"):
        point_rows(model, (2.5, 0.5), "pin")


# -- check_restrained --------------------------------------------------------------------------
def restrained(model, *blocks):
    constraints = Constraints(model.n)
    for rows in blocks:
        constraints.add(rows, "test")
    check_restrained(model, constraints.matrix)


@pytest.mark.parametrize("code", ["2432", "2412"])
def test_check_restrained(code):
    model = Model(quad_strip(0.5, 0.05, 8, 1), get_element(code), MATERIAL)
    with pytest.raises(ArgumentError, match="not held"):
        restrained(model)
    with pytest.raises(ArgumentError, match="rotation"):
        restrained(model, point_rows(model, (0.0, 0.0), "pin"))
    with pytest.raises(ArgumentError, match="rotation"):
        restrained(model, point_rows(model, (0.25, 0.025), "pin"))
    restrained(model, boundary_rows(model, "left", "clamp"))
    restrained(model, boundary_rows(model, "left", "pin"))
    restrained(model, point_rows(model, (0.0, 0.0), "pin"), point_rows(model, (0.5, 0.0), "y"))
    restrained(model, boundary_rows(model, "left", "x"), point_rows(model, (0.0, 0.0), "y"))
    with pytest.raises(ArgumentError, match="translation along y"):
        restrained(model, boundary_rows(model, "left", "x"))
    with pytest.raises(ArgumentError, match="translation along x"):
        restrained(model, boundary_rows(model, "bottom", "y"))


def test_check_restrained_point_clamp_is_enough():
    model = Model(quad_strip(0.5, 0.05, 4, 1), get_element("2432"), MATERIAL)
    restrained(model, point_rows(model, (0.25, 0.025), "clamp"))


def test_check_restrained_names_the_rotation_away_from_origin():
    """A body far from the origin, held by one pin: the free motion is the rotation about the
    pin, and the message must say so (the translations are both held by the pin)."""
    base = quad_strip(0.5, 0.05, 4, 1)
    mesh = skfem.MeshQuad1(base.p + np.array([[10.0], [0.0]]), base.t)
    model = Model(mesh, get_element("2412"), MATERIAL)
    with pytest.raises(ArgumentError, match="rotation"):
        restrained(model, point_rows(model, (10.0, 0.0), "pin"))


def test_check_restrained_beam():
    model = Model(line(1.0, 4), get_element("1222"), MATERIAL, section_height=0.05)
    with pytest.raises(ArgumentError, match="rotation"):
        restrained(model, boundary_rows(model, "left", "pin"))
    restrained(model, boundary_rows(model, "left", "clamp"))
    restrained(model, boundary_rows(model, "left", "pin"), boundary_rows(model, "right", "y"))


# -- a small clamped cantilever -----------------------------------------------------------------
def cantilever_tip(nx, length=0.5, height=0.05):
    model = Model(quad_strip(length, height, nx, 1), get_element("2432"), MATERIAL)
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
    check_restrained(model, constraints.matrix)
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    load = (model.point_force((length, 0.0), (0.0, -0.0125))
            + model.point_force((length, height), (0.0, -0.0125)))
    u = StaticProblem(model, elimination, load).solve()
    # the clamp is kept exactly
    left = model.boundary_nodes("left")
    np.testing.assert_array_equal(u[coordinates(model, "u", left)], 0.0)
    return model.displacements(u, [(length, height / 2)])[0]


def test_cantilever_tip_deflection():
    tips = [cantilever_tip(nx) for nx in (1, 2, 4, 8)]
    deflections = [-tip[1] for tip in tips]
    assert deflections[-1] == pytest.approx(0.005030, rel=0.01)
    assert np.all(np.diff(deflections) > 0), deflections
    # the tip moves back (shortening of the projection) a little, as a bent beam does
    assert -1e-4 < tips[-1][0] < 0.0


@pytest.mark.parametrize("components", [(0, 1), (1, 0), (0,), (1,)])
def test_component_rows_are_the_scalar_rows_on_each_component(components):
    """Row i of component c (in the given order) holds scalar row i at coordinates 2 a + c:
    the Kronecker product with the unit row e_c, stacked over the components."""
    from ancf2d.constraints import _component_rows

    scalar = sp.random(5, 7, density=0.4, format="csr", random_state=3)
    rows = _component_rows(scalar, components)
    expected = sp.vstack([sp.kron(scalar, sp.csr_matrix(np.eye(2)[[c]])) for c in components],
                         format="csr")
    assert rows.shape == (5 * len(components), 14)
    assert np.array_equal(rows.toarray(), expected.toarray())
    assert rows.has_sorted_indices


def test_dense_components_label_as_scipy_does():
    """The small-graph components of check_restrained's motion groups: the same count and
    labels (the order of the groups, hence which free motion a message names) as scipy's."""
    from scipy.sparse.csgraph import connected_components

    from ancf2d.restraint import _dense_components

    rng = np.random.default_rng(1)
    for k in [1, 2, 3, 6, 9, 30, 60] * 10:
        adjacent = rng.random((k, k)) < rng.choice([0.02, 0.1, 0.3])
        adjacent |= adjacent.T
        expected = connected_components(sp.csr_matrix(adjacent), directed=False)
        count, label = _dense_components(adjacent)
        assert count == expected[0]
        np.testing.assert_array_equal(label, expected[1])


@pytest.mark.parametrize("code", ["2432", "2412", "2332", "2312", "1222"])
def test_dense_product_is_scipy_s_product_bit_for_bit(code, monkeypatch):
    """check_restrained's dense product of the constraints on the motions (no hinges, few
    motions) is what scipy's product of the motions' sparse matrix gives, every bit, for
    supports that hold the body and for ones that leave it free."""
    from ancf2d import restraint

    calls = []

    def checked(scaled, owner, owner_modes, k):
        dense = product(scaled, owner, owner_modes, k)
        a = np.flatnonzero(owner >= 0)
        rows = (2 * a[:, None, None] + np.arange(2)[None, :, None]
                + np.zeros(3, int)[None, None, :])
        cols = 3 * owner[a][:, None, None] + np.zeros(2, int)[None, :, None] + np.arange(3)
        motions = sp.csr_matrix((owner_modes[a].ravel(), (rows.ravel(), cols.ravel())),
                                shape=(scaled.shape[1], k))
        expected = (scaled @ motions).toarray()
        assert dense.tobytes() == expected.tobytes()
        calls.append(k)
        return dense

    product = restraint._dense_product
    monkeypatch.setattr(restraint, "_dense_product", checked)
    if code == "1222":
        model = Model(line(1.0, 5), get_element(code), MATERIAL, section_height=0.05)
        supports = [("left", "clamp"), ("left", "pin"), ("right", "y")]
        points = [(0.3, 0.0), (1.0, 0.0)]
    else:
        strip = quad_strip if code in ("2432", "2412") else tri_strip
        model = Model(strip(0.5, 0.05, 4, 2), get_element(code), MATERIAL)
        supports = [("left", "clamp"), ("left", "x"), ("bottom", "y"), ("top", "pin")]
        points = [(0.1, 0.02), (0.5, 0.0)]
    for on, fix in supports:
        for at in points:
            for point_fix in ("pin", "x", "clamp"):
                try:
                    restrained(model, boundary_rows(model, on, fix),
                               point_rows(model, at, point_fix))
                except ArgumentError as error:
                    assert "not held" in str(error)
        with pytest.raises(ArgumentError, match="not held"):
            restrained(model, point_rows(model, points[0], "x"))
    assert calls and set(calls) == {3}
