"""Element 2432 on any convex quadrilateral (issue 11): the Adini / ACM space on the reference
square with local slope coordinates.

Run against the former 2432 (12 global monomials, inverted cell by cell; right only on
axis-parallel rectangles) every test here fails wherever that element was wrong: nodality and
reproduction on rotated (22.5°, 45°) rectangles and squares, kites, random and Gmsh cells;
conformity; every patch test; frame invariance of all four cantilevers; the mass matrix; the
convergence on Gmsh quads (too flexible by 3.7 %, 0.78 %, 0.14 %); the cell checks. (The
rectangle cases, and the parallelograms' cubics where the old space held them, pass on both.)

Measured with the mapped element (recorded in README.md and in studies/table1):

* nodality and derivatives to round-off on every shape below, including Gmsh's cells;
* jumps across interior edges: 9e-17 (random quads) and 1.6e-16 (Gmsh strip) relative;
* nonlinear patch tests through the scene contract: 2.4e-14 (parallelogram, general F),
  1.1e-14 (parallelogram, skew-loaded ends), 4e-16 (trapezoids), 1.1e-15 (random quads),
  7e-16 (Gmsh strip), relative;
* frame invariance of the cantilevers (p = 0.03 and p = 10, 8 x 1 and 32 x 4, 10° ... 90°):
  ≤ 1.3e-15 relative;
* the small cantilever on Gmsh unstructured quads refined by splitting (76 ... 4864 cells):
  see ``test_convergence_on_nested_gmsh_quads`` for the errors and orders;
* the mass matrix on Gmsh's unstructured quads: total mass exact, smallest/largest
  eigenvalue see ``test_mass_matrix_on_gmsh_quads``.
"""

import math
from pathlib import Path

import meshio
import numpy as np
import pytest
import skfem

from ancf2d.elements import ElementQuadACM, get_element
from ancf2d.errors import ArgumentError
from ancf2d.laws import PlaneStressStVenantKirchhoff
from ancf2d.mesh import create_rectangle, generate_strip, load_mesh
from ancf2d.model import Material, Model
from ancf2d.run import run_scene
from ancf2d.scene import load_scene

MESHES = Path(__file__).resolve().parents[1] / "meshes"
REF_CORNERS = np.array([[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1.0]])  # scikit-fem's square

# the small cantilever (studies/scenes/small_cantilever.toml)
L, H, B, E_MOD, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E_MOD * B * H**3 / 12
# its converged plane-stress tip deflection at p = 0.03 (tests/test_convergence.py: 2432 on
# (128, 16) ... (512, 64), Richardson with the observed order and the corner-singularity fit)
CONVERGED_P003 = 0.005029176


def rotation(degrees):
    a = math.radians(degrees)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def random_convex_quads(n, seed):
    """Convex quads with corners at random angles and radii around the origin."""
    rng = np.random.default_rng(seed)
    quads = []
    while len(quads) < n:
        angles = np.sort(rng.uniform(0, 2 * np.pi, 4))
        radii = rng.uniform(0.4, 1.0, 4)
        q = np.array([radii * np.cos(angles), radii * np.sin(angles)]).T
        e1, e2 = np.roll(q, -1, 0) - q, np.roll(q, 1, 0) - q
        crosses = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        if crosses.min() > 0.05:
            quads.append(q)
    return quads


def shapes():
    """(name, corners (4, 2) counter-clockwise) of single cells."""
    rect = np.array([[0.0, 0.0], [1.5, 0.0], [1.5, 0.6], [0.0, 0.6]])
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    out = [("rectangle", rect)]
    for angle in (0, 10, 22.5, 30, 45, 60, 75, 90):
        out.append((f"rectangle-{angle}deg", rect @ rotation(angle).T))
        out.append((f"square-{angle}deg", square @ rotation(angle).T))
    out.append(("parallelogram", np.array([[0.0, 0.0], [1.0, 0.0], [1.4, 0.7], [0.4, 0.7]])))
    out.append(("rotated-parallelogram",
                np.array([[0.0, 0.0], [1.0, 0.0], [1.4, 0.7], [0.4, 0.7]]) @ rotation(33).T))
    out.append(("trapezoid", np.array([[0.0, 0.0], [1.2, 0.0], [0.9, 0.6], [0.2, 0.6]])))
    out.append(("kite", np.array([[0.0, -0.5], [1.0, 0.0], [0.0, 0.5], [-0.3, 0.0]])))
    out += [(f"random-{k}", q) for k, q in enumerate(random_convex_quads(6, seed=11))]
    return out


SHAPES = shapes()
PARALLELOGRAMS = [(n, q) for n, q in SHAPES
                  if np.allclose(q[0] + q[2], q[1] + q[3], rtol=0, atol=1e-14)]


def single_cells(corners, size=1.0, shift=(0.0, 0.0)):
    p = (np.asarray(corners) * size + shift).T
    return skfem.MeshQuad1(p, np.arange(4)[:, None])


def gmsh_cells():
    return load_mesh(MESHES / "cantilever_quads_unstructured.msh")


CELL_SETS = [(name, lambda q=q: single_cells(q)) for name, q in SHAPES]
CELL_SETS += [("far-and-small-45deg", lambda: single_cells(SHAPES[9][1], 1e-3, (3e3, -2e3))),
              ("gmsh-unstructured-strip", gmsh_cells)]
IDS = [name for name, _ in CELL_SETS]


def basis_at(mesh, X):
    """All 12 functions (12, nel, np) and gradients (12, 2, nel, np) at reference points X."""
    element = ElementQuadACM()
    mapping = mesh._mapping()
    fields = [element.gbasis(mapping, X, i)[0] for i in range(12)]
    return np.array([np.asarray(f) for f in fields]), np.array([f.grad for f in fields])


def cell_size(mesh):
    corners = mesh.p[:, mesh.t]
    return np.ptp(corners, axis=1).max(axis=0)  # (nel,)


def jacobian(mesh, X):
    """dx/dX (2, 2, nel, np) of scikit-fem's bilinear map of [0, 1]², from corner differences."""
    v = mesh.p[:, mesh.t]  # (2, 4, nel)
    v = (v - v[:, :1])[:, :, :, None]
    x0, x1 = X[0][None, None], X[1][None, None]
    d0 = (1 - x1) * (v[:, 1] - v[:, 0]) + x1 * (v[:, 2] - v[:, 3])
    d1 = (1 - x0) * (v[:, 3] - v[:, 0]) + x0 * (v[:, 2] - v[:, 1])
    return np.stack([d0, d1], axis=1)


@pytest.mark.parametrize("make", [m for _, m in CELL_SETS], ids=IDS)
def test_nodality(make):
    """Value and scaled global derivatives of each function at each corner: the identity."""
    mesh = make()
    h = cell_size(mesh)[:, None]
    values, grads = basis_at(mesh, REF_CORNERS)
    nel = mesh.t.shape[1]
    matrix = np.zeros((nel, 12, 12))
    for i in range(12):
        scale_i = 1.0 if i % 3 == 0 else 1.0 / h[:, 0]
        for node in range(4):
            matrix[:, 3 * node, i] = values[i, :, node] * scale_i
            matrix[:, 3 * node + 1, i] = h[:, 0] * grads[i, 0, :, node] * scale_i
            matrix[:, 3 * node + 2, i] = h[:, 0] * grads[i, 1, :, node] * scale_i
    err = np.abs(matrix - np.eye(12)).max()
    assert err < 1e-12, err


@pytest.mark.parametrize("make", [m for _, m in CELL_SETS], ids=IDS)
def test_gradients_match_finite_differences(make):
    mesh = make()
    X = np.random.default_rng(2).uniform(0.05, 0.95, (2, 7))
    values, grads = basis_at(mesh, X)
    J = jacobian(mesh, X)
    h = cell_size(mesh)[None, :, None]
    step = 1e-5
    for k in range(2):
        e = np.zeros((2, 1))
        e[k] = step
        fd = (basis_at(mesh, X + e)[0] - basis_at(mesh, X - e)[0]) / (2 * step)
        chain = grads[:, 0] * J[0, k] + grads[:, 1] * J[1, k]  # ∇φ · ∂x/∂X_k
        # value functions are O(1), slope functions O(h)
        scale = np.where(np.arange(12)[:, None, None] % 3 == 0, 1.0, h)
        np.testing.assert_allclose(fd / scale, chain / scale, rtol=0, atol=1e-8)


def interpolate_per_cell(mesh, field, X):
    """Interpolant at X of a field given per cell as field(ξ, η) -> value, (dξ, dη).

    The global DOFs of corner c are the value and ∇u = J⁻ᵀ (u_ξ, u_η) there.
    """
    values, grads = basis_at(mesh, X)
    Jc = jacobian(mesh, REF_CORNERS) / 2.0  # d x / d(ξ, η), ξ = 2 X - 1
    xi, eta = 2 * REF_CORNERS - 1
    u, (u_xi, u_eta) = field(xi[None, :], eta[None, :])
    det = Jc[0, 0] * Jc[1, 1] - Jc[0, 1] * Jc[1, 0]
    ux = (Jc[1, 1] * u_xi - Jc[1, 0] * u_eta) / det
    uy = (-Jc[0, 1] * u_xi + Jc[0, 0] * u_eta) / det
    dofs = np.stack([u * np.ones_like(ux), ux, uy], axis=-1)  # (nel, 4, 3)
    dofs = dofs.reshape(dofs.shape[0], 12)
    value = np.einsum("ie,iep->ep", dofs.T, values)
    grad = np.einsum("ie,ikep->kep", dofs.T, grads)
    return value, grad


@pytest.mark.parametrize("make", [m for _, m in CELL_SETS], ids=IDS)
def test_reproduces_fields_bilinear_in_xi_eta(make):
    """u = α + β ξ + γ η + δ ξη (this includes every global linear field): exact."""
    mesh = make()
    X = np.random.default_rng(3).uniform(0.0, 1.0, (2, 9))
    J = jacobian(mesh, X) / 2.0
    xi, eta = 2 * X - 1
    h = cell_size(mesh)[:, None]
    for a, b, c, d in ((1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 1.0, 0), (0.3, -0.7, 0.4, 1.1)):
        def field(s, t, a=a, b=b, c=c, d=d):
            return a + b * s + c * t + d * s * t, (b + d * t, c + d * s)

        value, grad = interpolate_per_cell(mesh, field, X)
        u, (u_xi, u_eta) = field(xi, eta)
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        gx = (J[1, 1] * u_xi - J[1, 0] * u_eta) / det
        gy = (-J[0, 1] * u_xi + J[0, 0] * u_eta) / det
        assert np.abs(value - u).max() < 1e-13
        assert np.abs(h * (grad[0] - gx)).max() < 1e-12
        assert np.abs(h * (grad[1] - gy)).max() < 1e-12


CUBICS = [(p, q) for p in range(4) for q in range(4) if p + q <= 3]


@pytest.mark.parametrize("corners", [q for _, q in PARALLELOGRAMS],
                         ids=[n for n, _ in PARALLELOGRAMS])
def test_reproduces_global_cubics_on_parallelograms(corners):
    mesh = single_cells(corners)
    X = np.random.default_rng(4).uniform(0.0, 1.0, (2, 9))
    x = mesh._mapping().F(X)  # (2, 1, np)
    values, grads = basis_at(mesh, X)
    v = mesh.p[:, mesh.t[:, 0]]
    for p, q in CUBICS:
        dofs = []
        for c in range(4):
            a, b = v[:, c]
            dofs += [a**p * b**q, p * a ** max(p - 1, 0) * b**q, q * a**p * b ** max(q - 1, 0)]
        dofs = np.array(dofs)
        value = np.einsum("i,iep->ep", dofs, values)
        grad = np.einsum("i,ikep->kep", dofs, grads)
        exact = x[0] ** p * x[1] ** q
        gx = p * x[0] ** max(p - 1, 0) * x[1] ** q
        gy = q * x[0] ** p * x[1] ** max(q - 1, 0)
        assert np.abs(value - exact).max() < 1e-12, (p, q)
        assert np.abs(grad[0] - gx).max() < 1e-11, (p, q)
        assert np.abs(grad[1] - gy).max() < 1e-11, (p, q)


def test_quadratics_not_reproduced_on_a_trapezoid():
    """x² ∘ X has a ξ²η² part on a non-parallelogram: the degree is one there (docstring)."""
    corners = dict(SHAPES)["trapezoid"]
    mesh = single_cells(corners)
    X = np.random.default_rng(5).uniform(0.1, 0.9, (2, 9))
    x = mesh._mapping().F(X)
    values, _ = basis_at(mesh, X)
    v = mesh.p[:, mesh.t[:, 0]]
    dofs = np.array([f for c in range(4) for f in (v[0, c] ** 2, 2 * v[0, c], 0.0)])
    assert np.abs(np.einsum("i,iep->ep", dofs, values) - x[0] ** 2).max() > 1e-4


# -- conformity ------------------------------------------------------------------------------
def random_quad_mesh():
    """A 6 x 4 grid with interior and side nodes moved by up to 0.3 of a cell (convex)."""
    rng = np.random.default_rng(8)
    x, y = np.meshgrid(np.linspace(0, 2.0, 7), np.linspace(0, 1.0, 5))
    x[1:-1, 1:-1] += 0.3 * (2.0 / 6) * rng.uniform(-1, 1, (3, 5))
    y[1:-1, 1:-1] += 0.3 * (1.0 / 4) * rng.uniform(-1, 1, (3, 5))
    p = rotation(17) @ np.vstack([x.ravel(), y.ravel()]) + np.array([[5.0], [-3.0]])
    i, j = np.meshgrid(np.arange(6), np.arange(4))
    n00 = (j * 7 + i).ravel()
    return skfem.MeshQuad1(p, np.vstack([n00, n00 + 1, n00 + 8, n00 + 7]))


@pytest.mark.parametrize("make", [random_quad_mesh, gmsh_cells], ids=["random", "gmsh"])
def test_conforming_across_every_interior_edge(make):
    mesh = make()
    model = Model(mesh, get_element("2432"), Material(E_MOD, NU, B))
    coefficients = np.random.default_rng(9).standard_normal(model.n_scalar)
    interior = np.flatnonzero(mesh.f2t[1] >= 0)
    sigma = np.array([0.0, 0.17, 0.5, 0.81, 1.0])
    traces = []
    for side in (0, 1):
        cells = mesh.f2t[side, interior]
        v0, v1 = mesh.facets[:, interior]
        local0 = np.argmax(mesh.t[:, cells] == v0, axis=0)
        local1 = np.argmax(mesh.t[:, cells] == v1, axis=0)
        forward = local1 == (local0 + 1) % 4  # the cell runs along the facet from v0 to v1
        start = np.where(forward, local0, local1)
        s = np.where(forward[:, None], sigma[None, :], 1.0 - sigma[None, :])
        a, b = REF_CORNERS[:, start], REF_CORNERS[:, (start + 1) % 4]
        X = a[:, :, None] + s[None] * (b - a)[:, :, None]  # (2, nfacets, ns)
        element = model.element
        trace = 0.0
        for i in range(12):
            f = element.gbasis(model.basis.mapping, X, i, tind=cells)[0]
            dof = model.basis.element_dofs[i, cells]
            trace = trace + coefficients[dof][:, None] * np.asarray(f)
        traces.append(trace)
    scale = np.abs(traces[0]).max()
    jump = np.abs(traces[0] - traces[1]).max() / scale
    assert jump < 1e-12, jump


# -- scenes: mesh files with named boundaries, solved through the scene contract ---------------
def write_mesh(path, p, t, boundaries):
    """A Gmsh 2.2 file of quads ``t`` (4, nel) with boundary groups {name: edges (2, k)}."""
    points = np.column_stack([p.T, np.zeros(p.shape[1])])
    cells = [("quad", t.T)]
    physical = [np.full(t.shape[1], 100)]
    field_data = {"body": np.array([100, 2])}
    for tag, (name, edges) in enumerate(boundaries.items(), start=1):
        cells.append(("line", np.asarray(edges).T))
        physical.append(np.full(np.asarray(edges).shape[1], tag))
        field_data[name] = np.array([tag, 1])
    cell_data = {"gmsh:physical": physical,
                 "gmsh:geometrical": [np.ones(len(c[1]), dtype=int) for c in cells]}
    meshio.write(path, meshio.Mesh(points, cells, cell_data=cell_data, field_data=field_data),
                 file_format="gmsh22", binary=False)
    return path


def write_skfem_mesh(path, mesh, transform=lambda p: p):
    boundaries = {name: mesh.facets[:, facets] for name, facets in mesh.boundaries.items()}
    return write_mesh(path, transform(mesh.p), mesh.t, boundaries)


def toml_value(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)


def solve(tmp_path, name, mesh_file, supports, loads, probes, steps=1, element="2432",
          tolerance=1e-12):
    """Write a scene file, solve it as the CLI does; probe displacements {name: (2,)}."""
    lines = [f'title = "{name}"', "[mesh]", f'element = "{element}"', f'file = "{mesh_file}"',
             "[material]", f"E = {E_MOD!r}", f"nu = {NU!r}", f"thickness = {B!r}"]
    for table, entries in (("support", supports), ("load", loads)):
        for entry in entries:
            lines.append(f"[[{table}]]")
            lines += [f"{k} = {toml_value(v)}" for k, v in entry.items()]
    lines += ["[analysis]", 'type = "static"', f"load_steps = {steps}", f"tolerance = {tolerance}",
              "[probes]"]
    lines += [f"{k} = {toml_value(list(map(float, v)))}" for k, v in probes.items()]
    scene = tmp_path / f"{name}.toml"
    scene.write_text("\n".join(lines) + "\n")
    results = run_scene(load_scene(scene))
    return {k: np.array(v["displacement"]) for k, v in results["probes"].items()}


def nominal_stress(F):
    """First Piola-Kirchhoff stress P = F S of plane-stress SVK (P[:, k]: on material face k)."""
    return PlaneStressStVenantKirchhoff(E_MOD, NU).first((F - np.eye(2)).T).T


def outward_normal(p, edges, inside):
    a, b = p[:, edges[0, 0]], p[:, edges[1, 0]]
    n = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)
    return n if n @ (a - inside) > 0 else -n


def grid(nx, ny, length, height, move):
    """Quads on a (nx+1) x (ny+1) grid of points move(x, y); boundaries by grid side."""
    x, y = np.meshgrid(np.linspace(0, length, nx + 1), np.linspace(0, height, ny + 1))
    p = np.array(move(x, y)).reshape(2, -1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    n00 = (j * (nx + 1) + i).ravel()
    t = np.vstack([n00, n00 + 1, n00 + nx + 2, n00 + nx + 1])
    ids = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    sides = {"bottom": ids[0], "top": ids[-1], "left": ids[:, 0], "right": ids[:, -1]}
    return p, t, {k: np.vstack([v[:-1], v[1:]]) for k, v in sides.items()}


def patch_bodies():
    rng = np.random.default_rng(21)
    shift = rng.uniform(-0.3, 0.3, (5, 9)) * np.array([[0.0], [1], [1], [1], [0.0]])
    lift = rng.uniform(-0.3, 0.3, (5, 9))
    lift[[0, -1]] = 0.0
    return {
        # parallelogram body and cells, skew ends (the end edges lean by 0.4 H / H)
        "parallelogram": grid(6, 2, 1.0, 0.2, lambda x, y: (x + 2.0 * y, y)),
        # a rectangle of trapezoids: the vertical grid lines alternate in slope
        "trapezoids": grid(6, 2, 1.0, 0.2, lambda x, y: (
            x + np.where((np.arange(7) % 2 == 1) & (np.arange(7) < 6), 1.0, 0.0)[None, :]
            * (y - 0.1) * 0.6, y)),
        # random quads: interior nodes moved, side nodes along their side
        "random": grid(8, 4, 1.0, 0.2, lambda x, y: (
            x + shift[:, :] * (1.0 / 8) * ((x > 0) & (x < 1.0)),
            y + lift[:, :] * (0.2 / 4) * ((y > 0) & (y < 0.2)))),
    }


def gmsh_body(tmp_path):
    path = generate_strip(tmp_path / "strip.msh", 1.0, 0.2, 10, 3, cells="quad",
                          structured=False, mesh_size=0.07)
    mesh = load_mesh(path)
    return mesh.p, mesh.t, {k: mesh.facets[:, v] for k, v in mesh.boundaries.items()}, path


@pytest.mark.parametrize("body", ["parallelogram", "trapezoids", "random", "gmsh"])
def test_nonlinear_patch_through_the_scene(tmp_path, body):
    """A homogeneous deformation r = F X (stretch with shear, F upper triangular) held by dead
    tractions P N on the four sides, a pin at the origin and a y-roller at (xr, 0)."""
    if body == "gmsh":
        p, t, sides, path = gmsh_body(tmp_path)
    else:
        p, t, sides = patch_bodies()[body]
        path = write_mesh(tmp_path / f"{body}.msh", p, t, sides)
    mesh = load_mesh(path)
    if body != "parallelogram":
        assert np.ptp(mesh.p[0]) == pytest.approx(1.0) and np.ptp(mesh.p[1]) == pytest.approx(0.2)
    if body in ("trapezoids", "random", "gmsh"):
        corners = mesh.p[:, mesh.t]
        assert not np.allclose(corners[:, 0] + corners[:, 2], corners[:, 1] + corners[:, 3])
    F = np.array([[1.06, 0.05], [0.0, 0.97]])
    P = nominal_stress(F)
    centre = mesh.p.mean(axis=1)
    loads = [{"on": name, "traction": list(P @ outward_normal(p, edges, centre))}
             for name, edges in sides.items()]
    right_bottom = p[:, sides["bottom"]].reshape(2, -1)[:, np.argmax(
        p[0, sides["bottom"].ravel()])]
    supports = [{"at": [0.0, 0.0], "fix": "pin"}, {"at": list(right_bottom), "fix": "y"}]
    rng = np.random.default_rng(5)
    probes = {f"n{k}": mesh.p[:, k] for k in rng.choice(mesh.p.shape[1], 6, replace=False)}
    X = mesh._mapping().F(rng.uniform(0, 1, (2, 1)), tind=rng.choice(mesh.t.shape[1], 4))
    probes.update({f"x{k}": X[:, k, 0] for k in range(4)})
    got = solve(tmp_path, body, path, supports, loads, probes, steps=2)
    worst = 0.0
    scale = max(np.linalg.norm((F - np.eye(2)) @ v) for v in probes.values())
    for name, point in probes.items():
        worst = max(worst, np.linalg.norm(got[name] - (F - np.eye(2)) @ point) / scale)
    assert worst < 1e-10, worst


def test_uniaxial_stretch_of_a_parallelogram_with_skew_loaded_ends(tmp_path):
    """Equal and opposite tractions on the two skew ends only: a homogeneous stretch."""
    p, t, sides = patch_bodies()["parallelogram"]
    path = write_mesh(tmp_path / "para.msh", p, t, sides)
    traction = 2.5e5  # P11, N/m²
    roots = np.roots([E_MOD / 2, 0.0, -E_MOD / 2, -traction])
    lam1 = float(max(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0))
    lam2 = math.sqrt(1.0 - 2.0 * NU * 0.5 * (lam1**2 - 1.0))
    F = np.diag([lam1, lam2])
    centre = p.mean(axis=1)
    # P = P11 e_x ⊗ e_x: the traction on an end of outward normal N is (P11 N_x, 0)
    loads = [{"on": name, "traction": [traction * outward_normal(p, sides[name], centre)[0],
                                       0.0]} for name in ("left", "right")]
    assert abs(loads[0]["traction"][0]) < 0.9 * traction  # the ends are skew
    supports = [{"at": [0.0, 0.0], "fix": "pin"}, {"at": [1.0, 0.0], "fix": "y"}]
    probes = {"far": [1.4, 0.2], "mid": [0.7, 0.1], "top": [0.4, 0.2]}
    got = solve(tmp_path, "para", path, supports, loads, probes, steps=2)
    for name, point in probes.items():
        exact = (F - np.eye(2)) @ np.array(point)
        assert np.linalg.norm(got[name] - exact) < 1e-10 * np.linalg.norm(exact), name


# -- frame invariance ------------------------------------------------------------------------
def cantilever(tmp_path, nx, ny, angle, p_load):
    """Tip displacement of the clamped strip rotated by ``angle``, rotated back."""
    R = rotation(angle)
    mesh = create_rectangle(L, H, nx, ny, cells="quad")
    path = write_skfem_mesh(tmp_path / f"c{nx}x{ny}-{angle}.msh", mesh, lambda p: R @ p)
    force = p_load * EI / L**2
    loads = [{"at": list(R @ [L, y]), "force": list(R @ [0.0, -force / 2])} for y in (0.0, H)]
    got = solve(tmp_path, f"c{nx}x{ny}-{angle}-{p_load}", path, [{"on": "left", "fix": "clamp"}],
                loads, {"tip": R @ [L, H / 2], "top": R @ [L / 2, H]},
                steps=max(1, math.ceil(p_load / 3)))
    return {k: R.T @ v for k, v in got.items()}


@pytest.mark.parametrize("p_load", [0.03, 10.0])
@pytest.mark.parametrize("nx, ny", [(8, 1), (32, 4)])
def test_frame_invariance_of_the_cantilevers(tmp_path, nx, ny, p_load):
    reference = cantilever(tmp_path, nx, ny, 0, p_load)
    if p_load == 10.0:  # large deflection (the elastica: δ_V = 0.81 L)
        assert -reference["tip"][1] > 0.7 * L
    for angle in (10, 30, 45, 90):
        got = cantilever(tmp_path, nx, ny, angle, p_load)
        for name, value in got.items():
            err = np.linalg.norm(value - reference[name]) / np.linalg.norm(reference[name])
            assert err < 1e-10, (angle, name, err)


# -- convergence and mass on Gmsh unstructured quads -----------------------------------------
def small_cantilever_tip(tmp_path, path, element="2432"):
    loads = [{"at": [L, y], "force": [0.0, -0.0125]} for y in (0.0, H)]
    got = solve(tmp_path, Path(path).stem + element, path, [{"on": "left", "fix": "clamp"}],
                loads, {"tip": [L, H / 2]}, element=element, tolerance=1e-10)
    return -got["tip"][1]


def numbered_along_x(path):
    """The same mesh with its nodes numbered along the strip (Gmsh's numbering of refined
    meshes makes the sparse factorisation about twice as slow; the answer is the same)."""
    mesh = load_mesh(path)
    order = np.argsort(mesh.p[0] + 1e-3 * mesh.p[1], kind="stable")
    new = np.empty_like(order)
    new[order] = np.arange(order.size)
    sides = {name: new[mesh.facets[:, facets]] for name, facets in mesh.boundaries.items()}
    return write_mesh(Path(path).with_suffix(".x.msh"), mesh.p[:, order], new[mesh.t], sides)


def test_convergence_on_nested_gmsh_quads(tmp_path):
    """The small cantilever on one Gmsh unstructured quad mesh (mesh size H/2, 76 cells) and
    three uniform refinements of it (304, 1216, 4864 cells).

    Measured: errors against v∞ = 0.005029176 m of 1.86e-3, 5.51e-4, 2.01e-4, 7.54e-5
    relative, orders 1.76, 1.46, 1.41: the clamped-free corners' rate (2 λ₁ = 1.52
    asymptotically; 2432 on rectangles shows 1.68, 1.39, 1.36, 1.40, tests/test_convergence.py);
    Richardson with the observed order on the last three is 5.4e-6 below v∞ (the observed order
    is below the asymptotic one, so it under-extrapolates, as on rectangles): the limit of 2432
    on rectangles and of 2332 on triangles (studies/table1_small_cantilever.py). The former
    2432 converged from above (3.7 %, 0.78 %, 0.14 % too flexible on the first three)."""
    values = []
    for k in range(4):
        path = generate_strip(tmp_path / f"q{k}.msh", L, H, 20, 2, cells="quad",
                              structured=False, mesh_size=H / 2, refinements=k)
        values.append(small_cantilever_tip(tmp_path, numbered_along_x(path)))
    errors = [(CONVERGED_P003 - v) / CONVERGED_P003 for v in values]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:], strict=False)]
    print("errors", errors, "orders", orders)
    assert all(e > 0 for e in errors)  # from below, as a conforming displacement method
    assert 1.5 < orders[0] < 2.0, orders  # pre-asymptotic, as on rectangles (1.68)
    for order in orders[1:]:
        assert 1.3 < order < 1.6, orders
    d1, d2 = values[2] - values[1], values[3] - values[2]
    extrapolated = values[3] + d2 / (d1 / d2 - 1.0)
    print("Richardson", extrapolated, extrapolated / CONVERGED_P003 - 1)
    assert extrapolated == pytest.approx(CONVERGED_P003, rel=1e-5)
    assert errors[-1] < 1e-4


def test_mass_matrix_on_gmsh_quads():
    """Total mass exact, M positive definite. Smallest/largest eigenvalue of the scalar mass
    matrix measured 2.7e-8 (2e-15 with the former element: numerically singular); that is the
    units' h² between position and slope coordinates: with the slope coordinates scaled by the
    mesh size h = 0.0125 m it is 1.7e-4 (2432 on 40 x 4 rectangles: 4.7e-8 and 2.9e-4; 2332 on
    the Gmsh triangles: 6.3e-8 and 3.9e-4)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    mesh = load_mesh(MESHES / "cantilever_quads_unstructured.msh")
    model = Model(mesh, get_element("2432"), Material(E_MOD, NU, B, 7800.0))
    expected = 7800.0 * B * L * H
    assert model.total_mass == pytest.approx(expected, rel=1e-13)
    modes = model.rigid_modes()
    for k in (0, 1):
        assert modes[:, k] @ (model.mass_matrix @ modes[:, k]) == pytest.approx(expected,
                                                                                rel=1e-13)

    def extreme_ratio(matrix):
        largest = spla.eigsh(matrix, k=1, which="LA", return_eigenvectors=False)[0]
        smallest = spla.eigsh(matrix, k=1, sigma=0, which="LM", return_eigenvectors=False)[0]
        return smallest / largest

    mass = model.scalar_mass.tocsc()
    ratio = extreme_ratio(mass)
    scale = np.ones(mass.shape[0])
    scale[model.basis.nodal_dofs[1:].ravel()] = 1.0 / 0.0125
    scaled = extreme_ratio((sp.diags(scale) @ mass @ sp.diags(scale)).tocsc())
    print("smallest/largest eigenvalue of the mass matrix", ratio, "slopes scaled by h", scaled)
    assert ratio > 1e-8
    assert scaled > 1e-5


# -- unusable cells --------------------------------------------------------------------------
def two_cells(p):
    return skfem.MeshQuad1(np.asarray(p, float).T, np.array([[0, 1, 4, 3], [1, 2, 5, 4]]).T)


@pytest.mark.parametrize("code", ["2432", "2412"])
@pytest.mark.parametrize("case, match", [
    ("dart", "cell 1 is not convex"), ("collinear", "cell 1 is not convex"),
    ("folded", "cell 1 is inverted"), ("point", "cell 0 is degenerate")])
def test_unusable_quads_are_argument_errors(code, case, match):
    base = [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]
    p = np.array(base, float)
    if case == "dart":
        p[2] = [1.3, 0.8]  # cell 1 = (1,0) (1.3,0.8) (2,1) (1,1): a reflex corner
    elif case == "collinear":
        p[5] = [1.5, 1.0]
        p[2] = [2.0, 1.0]  # (1,0) (2,1) (1.5,1) (1,1): three corners on y = 1
    elif case == "folded":
        p[1], p[4] = [2.5, 0.0], [2.5, 1.0]  # cell 1 turns over onto cell 0
    elif case == "point":
        p[[0, 1, 3, 4]] = [1.0, 0.5]
    mesh = two_cells(p)
    with pytest.raises(ArgumentError, match=match):
        Model(mesh, get_element(code), Material(E_MOD, NU, B))


@pytest.mark.parametrize("code", ["2332", "2312"])
def test_unusable_triangles_are_argument_errors(code):
    p = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [1, 2]], float).T
    flat = skfem.MeshTri1(p, np.array([[0, 1, 2], [1, 3, 4]]).T, sort_t=False)
    with pytest.raises(ArgumentError, match="triangle cell 1 is degenerate"):
        Model(flat, get_element(code), Material(E_MOD, NU, B))
    folded = skfem.MeshTri1(p[:, :4], np.array([[0, 1, 2], [0, 1, 3]]).T, sort_t=False)
    with pytest.raises(ArgumentError, match="triangle cell 1 is inverted"):
        Model(folded, get_element(code), Material(E_MOD, NU, B))


def test_clockwise_numbering_is_not_inverted():
    """scikit-fem's init_tensor numbers quads clockwise: a mirror numbering, accepted."""
    mesh = skfem.MeshQuad1.init_tensor(np.linspace(0, 1, 3), np.linspace(0, 1, 2))
    Model(mesh, get_element("2432"), Material(E_MOD, NU, B))


def test_folded_cell_in_a_file_is_exit_2(tmp_path, capsys):
    from ancf2d.cli import main

    p = np.array([[0, 0], [2.5, 0], [2, 0], [0, 1], [2.5, 1], [2, 1]], float).T
    t = np.array([[0, 1, 4, 3], [1, 2, 5, 4]]).T
    path = write_mesh(tmp_path / "folded.msh", p, t, {"left": np.array([[0], [3]])})
    scene = tmp_path / "s.toml"
    scene.write_text(f'[mesh]\nelement = "2432"\nfile = "{path}"\n[material]\nE = 1e6\n'
                     'nu = 0.3\nthickness = 0.01\n[[support]]\non = "left"\nfix = "clamp"\n'
                     '[[load]]\nat = [2.0, 1.0]\nforce = [0.0, -1.0]\n[analysis]\n'
                     'type = "static"\n')
    assert main(["run", str(scene)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cell 1 is inverted" in err and str(path) in err


@pytest.mark.parametrize("offset, nx", [(3e6, 16), (7e6, 4)])
def test_valid_strips_far_from_the_origin_are_accepted(tmp_path, offset, nx):
    """Issue 15: the zero-area test in absolute coordinates rejected these valid strips."""
    for cells in ("quad", "tri"):
        mesh = create_rectangle(L, H, nx, 1, cells=cells)
        points = np.column_stack([mesh.p.T + offset, np.zeros(mesh.p.shape[1])])
        kind = "quad" if cells == "quad" else "triangle"
        path = tmp_path / f"far-{cells}.msh"
        meshio.write(path, meshio.Mesh(points, [(kind, mesh.t.T)]), file_format="gmsh22",
                     binary=False)
        far = load_mesh(path)
        assert far.t.shape == mesh.t.shape
        code = "2432" if cells == "quad" else "2332"
        Model(far, get_element(code), Material(E_MOD, NU, B))
