"""Tests of the elastic kernel and the model's constant operators, for every element family:
rigid-body invariance, consistency of energy, force and tangent, the mass matrix, and patch
tests (homogeneous deformations, solved uniaxial stretch, the beam's axial and bending
stiffness)."""

from functools import cache

import numpy as np
import pytest
import skfem
from conftest import line, quad_strip, tri_strip

from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.laws import PlaneStressStVenantKirchhoff
from ancf2d.model import Material, Model
from ancf2d.solvers.static import StaticProblem

YOUNG, POISSON, THICKNESS, DENSITY = 1e7, 0.3, 0.1, 7800.0
LENGTH, HEIGHT = 2.0, 1.0
BEAM_LENGTH, BEAM_HEIGHT = 1.0, 0.05
MATERIAL = Material(YOUNG, POISSON, THICKNESS, DENSITY)


def nonuniform_rectangles():
    mesh = skfem.MeshQuad1.init_tensor(np.array([0.0, 0.3, 1.1, LENGTH]),
                                       np.array([0.0, 0.2, HEIGHT]))
    return mesh.with_boundaries({"left": lambda x: np.isclose(x[0], 0.0),
                                 "right": lambda x: np.isclose(x[0], LENGTH),
                                 "bottom": lambda x: np.isclose(x[1], 0.0),
                                 "top": lambda x: np.isclose(x[1], HEIGHT)})


MESHES = {
    "rectangles": lambda: quad_strip(LENGTH, HEIGHT, 3, 2),
    "nonuniform-rectangles": nonuniform_rectangles,
    "distorted-quads": lambda: quad_strip(LENGTH, HEIGHT, 3, 2, distort=0.25),
    "right-triangles": lambda: tri_strip(LENGTH, HEIGHT, 3, 2),
    "scalene-triangles": lambda: tri_strip(LENGTH, HEIGHT, 3, 2, distort=0.25),
    "line": lambda: line(BEAM_LENGTH, 4),
    "graded-line": lambda: line(BEAM_LENGTH, 5, graded=True),
}

CASES = [("2432", "rectangles"), ("2432", "distorted-quads"),
         ("2412", "rectangles"), ("2412", "distorted-quads"),
         ("2332", "right-triangles"), ("2332", "scalene-triangles"),
         ("2312", "right-triangles"), ("2312", "scalene-triangles"),
         ("1222", "line"), ("1222", "graded-line")]
IDS = [f"{code}-{mesh}" for code, mesh in CASES]
PLANE_CASES = [c for c in CASES if c[0] != "1222"]
PLANE_IDS = [f"{code}-{mesh}" for code, mesh in PLANE_CASES]


@cache
def model_for(code, mesh_name):
    family = get_element(code)
    height = BEAM_HEIGHT if family.kind == "beam" else None
    return Model(MESHES[mesh_name](), family, MATERIAL, section_height=height)


def field_displacement(model, position, gradient):
    """u = e - e0 for the field r(X) = position(X) with constant-per-node slopes gradient(X).

    position: (npoints, 2) -> (npoints, 2); gradient: (npoints, 2) -> (npoints, 2, 2) with
    gradient[:, :, k] = ∂r/∂X_k.
    """
    e = np.zeros((model.n_scalar, 2))
    points = model.mesh.p.T
    if points.shape[1] == 1:
        points = np.column_stack([points[:, 0], np.zeros(len(points))])
    grad = gradient(points)
    for j, name in enumerate(model.element.dofnames):
        dofs = model.basis.nodal_dofs[j]
        if name == "u":
            e[dofs] = position(points)
        elif name == "u_x":
            e[dofs] = grad[:, :, 0]
        elif name == "u_y":
            e[dofs] = grad[:, :, 1]
    return e.ravel() - model.reference


def homogeneous(model, F, shift=(0.0, 0.0)):
    """Displacement of r = F X + shift (exact in every element's space)."""
    F = np.asarray(F, float)
    return field_displacement(model, lambda X: X @ F.T + shift,
                              lambda X: np.broadcast_to(F, (len(X), 2, 2)))


def rotation(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def size_scales(model):
    """Per-coordinate length scale: element size for positions, 1 for slopes."""
    scales = np.ones((model.n_scalar, 2))
    p = model.mesh.p
    h = float(np.ptp(p[0])) / model.mesh.t.shape[1] ** (1 / p.shape[0])
    scales[model.basis.nodal_dofs[0]] = h
    return scales.ravel()


def one_percent_state(model):
    """A 1% uniaxial stretch along x, for force and energy scales."""
    return homogeneous(model, np.diag([1.01, 1.0]))


def random_state(model, seed):
    """A large rotation with a homogeneous strain and a 5% random perturbation."""
    rng = np.random.default_rng(seed)
    F = rotation(0.4) @ np.array([[1.05, 0.03], [0.02, 0.97]])
    base = homogeneous(model, F, shift=(0.1, -0.2))
    return base + 0.05 * size_scales(model) * rng.uniform(-1.0, 1.0, model.n)


@pytest.mark.parametrize(("code", "mesh_name"), CASES, ids=IDS)
@pytest.mark.parametrize("angle", [0.7, 2.5, -3.0])
def test_rigid_motion_is_stress_free(code, mesh_name, angle):
    model = model_for(code, mesh_name)
    reference = one_percent_state(model)
    energy_scale = model.kernel.energy(reference)
    force_scale = np.abs(model.kernel.force(reference)).max()
    assert energy_scale > 0 and force_scale > 0
    u = homogeneous(model, rotation(angle), shift=(3.0, -1.5))
    assert model.kernel.energy(u) < 1e-20 * energy_scale
    assert np.abs(model.kernel.force(u)).max() < 1e-9 * force_scale
    force, tangent = model.kernel.force_and_tangent(u)
    assert np.abs(force).max() < 1e-9 * force_scale
    # the rigid modes at the rotated state: the tangent annihilates them
    e = (u + model.reference).reshape(-1, 2)
    modes = np.zeros((model.n_scalar, 2, 3))
    modes[model.basis.nodal_dofs[0], 0, 0] = 1.0
    modes[model.basis.nodal_dofs[0], 1, 1] = 1.0
    modes[:, :, 2] = e @ np.array([[0.0, 1.0], [-1.0, 0.0]])  # J e
    product = tangent @ modes.reshape(model.n, 3)
    assert np.abs(product).max() < 1e-9 * abs(tangent).max() * np.abs(modes).max()


@pytest.mark.parametrize(("code", "mesh_name"), CASES, ids=IDS)
def test_rigid_modes_are_null_at_reference(code, mesh_name):
    model = model_for(code, mesh_name)
    _, tangent = model.kernel.force_and_tangent(np.zeros(model.n))
    modes = model.rigid_modes()
    assert modes.shape == (model.n, 3)
    assert np.abs(tangent @ modes).max() < 1e-10 * abs(tangent).max() * np.abs(modes).max()
    # and nothing else is: the tangent at rest has exactly the three rigid modes as null space
    # (checked on the smaller beam and triangle meshes, dense)
    if model.n <= 80:
        eig = np.linalg.eigvalsh(tangent.toarray())
        assert np.sum(np.abs(eig) < 1e-10 * np.abs(eig).max()) == 3


@pytest.mark.parametrize(("code", "mesh_name"), CASES, ids=IDS)
def test_tangent_and_force_match_finite_differences(code, mesh_name):
    model = model_for(code, mesh_name)
    kernel = model.kernel
    u = random_state(model, seed=42)
    force, tangent = kernel.force_and_tangent(u)
    np.testing.assert_allclose(kernel.force(u), force, rtol=0, atol=1e-13 * np.abs(force).max())
    assert abs(tangent - tangent.T).max() <= 1e-12 * abs(tangent).max()
    rng = np.random.default_rng(7)
    scales = size_scales(model)
    for _ in range(3):
        v = scales * rng.uniform(-1.0, 1.0, model.n)
        step = 1e-6
        fd_force = (kernel.force(u + step * v) - kernel.force(u - step * v)) / (2 * step)
        kv = tangent @ v
        assert np.linalg.norm(fd_force - kv) <= 1e-6 * np.linalg.norm(kv)
        fd_energy = (kernel.energy(u + step * v) - kernel.energy(u - step * v)) / (2 * step)
        assert abs(fd_energy - force @ v) <= 1e-6 * np.abs(force).max() * np.abs(v).sum()
        assert abs(fd_energy - force @ v) <= 1e-6 * abs(force @ v)


@pytest.mark.parametrize(("code", "mesh_name"), CASES, ids=IDS)
def test_mass_matrix(code, mesh_name):
    model = model_for(code, mesh_name)
    mass = model.mass_matrix
    assert mass.shape == (model.n, model.n)
    assert abs(mass - mass.T).max() <= 1e-15 * abs(mass).max()
    eig = np.linalg.eigvalsh(mass.toarray())
    assert eig.min() > 1e-8 * eig.max()
    if model.is_beam:
        expected = DENSITY * THICKNESS * BEAM_HEIGHT * BEAM_LENGTH
    else:
        expected = DENSITY * THICKNESS * LENGTH * HEIGHT
    modes = model.rigid_modes()
    tx, ty = modes[:, 0], modes[:, 1]
    assert tx @ (mass @ tx) == pytest.approx(expected, rel=1e-12)
    assert ty @ (mass @ ty) == pytest.approx(expected, rel=1e-12)
    assert abs(tx @ (mass @ ty)) < 1e-14 * expected
    assert model.total_mass == pytest.approx(expected, rel=1e-12)
    gravity = model.gravity_force((0.3, -9.81))
    assert tx @ gravity == pytest.approx(0.3 * expected, rel=1e-12)
    assert ty @ gravity == pytest.approx(-9.81 * expected, rel=1e-12)
    # M t is the gravity force of a unit acceleration along t
    np.testing.assert_allclose(mass @ ty, model.gravity_force((0.0, 1.0)), rtol=0,
                               atol=1e-13 * expected)


@pytest.mark.parametrize(("code", "mesh_name"), CASES, ids=IDS)
def test_mass_matrix_is_the_kronecker_product_of_the_scalar_mass(code, mesh_name):
    """The mass built directly holds the arrays of scipy's Kronecker product with I₂: the same
    entries in the same order, with the same index types (what the compiled code is typed
    by); an explicit zero of the scalar mass stays, as kron keeps it."""
    import scipy.sparse as sp

    from ancf2d.model import _interleaved

    model = model_for(code, mesh_name)
    scalar = model.scalar_mass * (DENSITY * model.section_area)
    with_zero = scalar.copy()
    with_zero.data[with_zero.indptr[1] + 1] = 0.0  # in the middle of a row
    for mass, of in ((model.mass_matrix, scalar), (_interleaved(with_zero), with_zero)):
        expected = sp.kron(of, sp.eye(2), format="csr")
        assert mass.shape == expected.shape
        for name in ("data", "indices", "indptr"):
            got, want = getattr(mass, name), getattr(expected, name)
            assert got.dtype == want.dtype, name
            np.testing.assert_array_equal(got, want, err_msg=name, strict=True)


def test_mass_matrix_needs_density():
    from ancf2d.errors import ArgumentError

    model = Model(quad_strip(1.0, 1.0, 1, 1), get_element("2412"),
                  Material(YOUNG, POISSON, THICKNESS))
    with pytest.raises(ArgumentError, match="density"):
        _ = model.mass_matrix


def interior_coordinates(model):
    boundary = np.unique(model.mesh.facets[:, model.mesh.boundary_facets()])
    interior = np.setdiff1d(np.arange(model.mesh.p.shape[1]), boundary)
    scalar = model.basis.nodal_dofs[:, interior].ravel()
    return (2 * scalar[:, None] + np.arange(2)).ravel()


SIDES = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "bottom": (0.0, -1.0), "top": (0.0, 1.0)}
PATCH_F = np.array([[1.1, 0.05], [0.02, 0.95]])


def nominal_stress(F):
    """First Piola-Kirchhoff stress P = F S (P[c, k]: component c, material direction k)."""
    law = PlaneStressStVenantKirchhoff(YOUNG, POISSON)
    return law.first((F - np.eye(2)).T).T  # law.first rows are ∂W/∂g_k = P[:, k]


PATCH_CASES = [("2432", "rectangles"), ("2432", "nonuniform-rectangles"),
               ("2432", "distorted-quads"), ("2412", "rectangles"), ("2412", "distorted-quads"),
               ("2332", "right-triangles"), ("2332", "scalene-triangles"),
               ("2312", "right-triangles"), ("2312", "scalene-triangles")]
PATCH_IDS = [f"{code}-{mesh}" for code, mesh in PATCH_CASES]


@pytest.mark.parametrize(("code", "mesh_name"), PATCH_CASES, ids=PATCH_IDS)
def test_homogeneous_deformation_patch(code, mesh_name):
    """r = F X: the internal force is the consistent force of the traction P N on the boundary,
    and zero at every interior coordinate."""
    model = model_for(code, mesh_name)
    u = homogeneous(model, PATCH_F, shift=(0.3, -0.1))
    force = model.kernel.force(u)
    scale = np.abs(force).max()
    assert scale > 0
    assert np.abs(force[interior_coordinates(model)]).max() < 1e-9 * scale
    P = nominal_stress(PATCH_F)
    boundary = sum(model.traction_force(name, P @ np.array(normal))
                   for name, normal in SIDES.items())
    np.testing.assert_allclose(force, boundary, rtol=0, atol=1e-9 * scale)
    # the energy is W(F) times the volume
    law = PlaneStressStVenantKirchhoff(YOUNG, POISSON)
    expected = float(law.energy((PATCH_F - np.eye(2)).T)) * LENGTH * HEIGHT * THICKNESS
    assert model.kernel.energy(u) == pytest.approx(expected, rel=1e-12)


def test_acm_passes_constant_stress_patch_on_parallelograms():
    base = quad_strip(LENGTH, HEIGHT, 3, 2)
    p = base.p.copy()
    p[0] += 0.3 * p[1]
    model = Model(skfem.MeshQuad1(p, base.t), get_element("2432"), MATERIAL)
    force = model.kernel.force(homogeneous(model, PATCH_F))
    assert np.abs(force[interior_coordinates(model)]).max() < 1e-9 * np.abs(force).max()


def uniaxial_stretch(traction):
    """Exact stretches (λ1, λ2) of plane-stress SVK under a dead nominal traction along x.

    S11 = E E11, S22 = S12 = 0: E22 = -ν E11; P11 = λ1 S11 = E λ1 (λ1² - 1)/2.
    """
    roots = np.roots([YOUNG / 2, 0.0, -YOUNG / 2, -traction])
    lam1 = float(max(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0))
    e11 = 0.5 * (lam1**2 - 1.0)
    lam2 = np.sqrt(1.0 - 2.0 * POISSON * e11)
    return lam1, lam2


SOLVED_PATCH_CASES = [("2432", "rectangles"), ("2432", "nonuniform-rectangles"),
                      ("2432", "distorted-quads"), ("2412", "rectangles"),
                      ("2412", "distorted-quads"), ("2332", "scalene-triangles"),
                      ("2312", "scalene-triangles")]


@pytest.mark.parametrize(("code", "mesh_name"), SOLVED_PATCH_CASES,
                         ids=[f"{c}-{m}" for c, m in SOLVED_PATCH_CASES])
@pytest.mark.parametrize("traction", [3e5, -2e5])
def test_solved_uniaxial_patch(code, mesh_name, traction):
    model = model_for(code, mesh_name)
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "x"), "left slider")
    constraints.add(point_rows(model, (0.0, 0.0), "y"), "corner")
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    load = model.traction_force("right", (traction, 0.0))
    u = StaticProblem(model, elimination, load, load_steps=2, tolerance=1e-12).solve()
    lam1, lam2 = uniaxial_stretch(traction)
    assert abs(lam1 - 1.0) > 0.01
    exact = homogeneous(model, np.diag([lam1, lam2]))
    np.testing.assert_allclose(u, exact, rtol=0, atol=1e-9 * np.abs(exact).max())
    tip = u.reshape(-1, 2)[model.basis.nodal_dofs[0]][np.argmax(model.mesh.p[0]
                                                                + model.mesh.p[1])]
    assert tip == pytest.approx([(lam1 - 1.0) * LENGTH, (lam2 - 1.0) * HEIGHT], rel=1e-9)


@pytest.mark.parametrize(("code", "mesh_name"), PLANE_CASES, ids=PLANE_IDS)
def test_displacements_of_homogeneous_field_at_points(code, mesh_name):
    """model.displacements at arbitrary material points of r = F X + c is (F - I) X + c."""
    model = model_for(code, mesh_name)
    u = homogeneous(model, PATCH_F, shift=(0.3, -0.1))
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(0.0, LENGTH, 12), rng.uniform(0.0, HEIGHT, 12)])
    points = np.vstack([points, [[LENGTH, HEIGHT], [0.0, 0.0], [LENGTH / 2, HEIGHT / 2]]])
    got = model.displacements(u, points)
    expected = points @ (PATCH_F - np.eye(2)).T + (0.3, -0.1)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


# -- the 1222 beam ---------------------------------------------------------------------------
AXIAL = YOUNG * THICKNESS * BEAM_HEIGHT
BENDING = YOUNG * THICKNESS * BEAM_HEIGHT**3 / 12


def clamped_beam(model):
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
    return eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)


@pytest.mark.parametrize("mesh_name", ["line", "graded-line"])
@pytest.mark.parametrize("strain", [0.02, -0.01])
def test_beam_axial_patch(mesh_name, strain):
    model = model_for("1222", mesh_name)
    force = strain * AXIAL
    by_traction = model.traction_force("right", (force / (THICKNESS * BEAM_HEIGHT), 0.0))
    by_point = model.point_force((BEAM_LENGTH, 0.0), (force, 0.0))
    np.testing.assert_allclose(by_traction, by_point, rtol=0, atol=1e-12 * abs(force))
    u = StaticProblem(model, clamped_beam(model), by_point, load_steps=1,
                      tolerance=1e-12).solve()
    exact = homogeneous(model, np.diag([1.0 + strain, 1.0]))
    np.testing.assert_allclose(u, exact, rtol=0, atol=1e-10 * abs(strain) * BEAM_LENGTH)
    tip = model.displacements(u, [(BEAM_LENGTH, 0.0)])[0]
    assert tip[0] == pytest.approx(strain * BEAM_LENGTH, rel=1e-10)
    assert abs(tip[1]) < 1e-12 * BEAM_LENGTH


@pytest.mark.parametrize("mesh_name", ["line", "graded-line"])
def test_beam_linear_stiffness_is_exact_for_cubics(mesh_name):
    """At rest, ½ vᵀKv is EA/2 ∫ u'² + EI/2 ∫ w''² for polynomial fields of degree <= 3."""
    model = model_for("1222", mesh_name)
    _, tangent = model.kernel.force_and_tangent(np.zeros(model.n))
    L = BEAM_LENGTH
    fields = {  # (axial u(x), transverse w(x), expected vᵀKv)
        "u=x": ((lambda x: x, lambda x: 1.0), None, AXIAL * L),
        "u=x²": ((lambda x: x**2, lambda x: 2 * x), None, AXIAL * 4 * L**3 / 3),
        "w=x²": (None, (lambda x: x**2, lambda x: 2 * x), BENDING * 4 * L),
        "w=x³": (None, (lambda x: x**3, lambda x: 3 * x**2), BENDING * 12 * L**3),
    }
    for name, (axial, transverse, expected) in fields.items():
        def position(X, axial=axial, transverse=transverse):
            out = np.zeros_like(X)
            if axial:
                out[:, 0] = axial[0](X[:, 0])
            if transverse:
                out[:, 1] = transverse[0](X[:, 0])
            return out

        def gradient(X, axial=axial, transverse=transverse):
            out = np.zeros((len(X), 2, 2))
            if axial:
                out[:, 0, 0] = axial[1](X[:, 0])
            if transverse:
                out[:, 1, 0] = transverse[1](X[:, 0])
            return out

        v = field_displacement(model, position, gradient) + model.reference  # the field
        assert v @ (tangent @ v) == pytest.approx(expected, rel=1e-11), name


def test_beam_small_tip_load_matches_euler_bernoulli():
    """A tiny transverse tip load: δ = P L³ / (3 EI) up to O(θ²) (cubic Hermite is exact)."""
    model = model_for("1222", "graded-line")
    L = BEAM_LENGTH
    P = 1e-4 * 3 * BENDING / L**2  # δ/L = 1e-4
    load = model.point_force((L, 0.0), (0.0, P))
    u = StaticProblem(model, clamped_beam(model), load, load_steps=1, tolerance=1e-12).solve()
    tip = model.displacements(u, [(L, 0.0)])[0]
    assert tip[1] == pytest.approx(P * L**3 / (3 * BENDING), rel=1e-6)
    # a point on the top fibre at the tip moves back by h/2 times the tip rotation P L²/(2EI)
    top = model.displacements(u, [(L, BEAM_HEIGHT / 2)])[0]
    rotation_angle = P * L**2 / (2 * BENDING)
    assert top[0] - tip[0] == pytest.approx(-BEAM_HEIGHT / 2 * rotation_angle, rel=1e-5)


@pytest.mark.parametrize("code", ["2432", "2412", "2332", "2312", "1222"])
def test_shape_matrix_is_the_matrix_of_its_triplets(code):
    """The shape matrices (built row by row) have the arrays, index types and format that
    scipy's triplet constructor gives the same values at the cells' dofs, explicit zeros (a
    function that vanishes at a node) included, for points inside cells, on edges and at
    nodes."""
    import scipy.sparse as sp

    if code == "1222":
        model = Model(line(1.0, 3), get_element(code), Material(2e6, 0.3, 0.01),
                      section_height=0.05)
        points = [(0.0, 0.0), (0.2, 0.0), (1.0 / 3.0, 0.0), (0.9, 0.0), (1.0, 0.0)]
    else:
        strip = quad_strip if code in ("2432", "2412") else tri_strip
        model = Model(strip(0.5, 0.05, 3, 2), get_element(code), Material(2e6, 0.3, 0.01))
        points = [(0.0, 0.0), (0.1, 0.01), (0.25, 0.025), (0.5, 0.05), (0.3, 0.0)]
    zeros = 0
    for derivative in (None, 0) if code == "1222" else (None, 0, 1):
        S = model.shape_matrix(points, derivative)
        cells, fields = model._local_fields(np.array(points, float), {})
        values = np.array([(f if derivative is None else f.grad[derivative]).ravel()
                           for f in fields])
        rows = np.tile(np.arange(len(points)), (len(fields), 1))
        expected = sp.csr_matrix((values.ravel(), (rows.ravel(),
                                                   model.dofs.element_dofs[:, cells].ravel())),
                                 shape=S.shape)
        for ours, theirs in ((S.data, expected.data), (S.indices, expected.indices),
                             (S.indptr, expected.indptr)):
            assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()
        assert S.has_canonical_format
        zeros += int(np.sum(S.data == 0.0))
    assert zeros > 0  # explicit zeros were compared
