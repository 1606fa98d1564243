"""Tests of ancf2d.mesh: structured meshes, Gmsh strips, mesh files and their errors."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
import skfem

from ancf2d.errors import ArgumentError, FileError
from ancf2d.mesh import cell_kind, create_line, create_rectangle, generate_strip, load_mesh

MESHES = Path(__file__).parents[1] / "meshes"
SIDES = ("left", "right", "bottom", "top")


def signed_areas(mesh):
    """Shoelace signed area of every cell."""
    x, y = mesh.p[0][mesh.t], mesh.p[1][mesh.t]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0)


def facet_length(mesh, facets):
    """Total length of the given facets of a planar mesh."""
    a, b = mesh.p[:, mesh.facets[0, facets]], mesh.p[:, mesh.facets[1, facets]]
    return float(np.sum(np.linalg.norm(b - a, axis=0)))


def check_strip(mesh, length, height):
    """CCW cells, area L*H, and the four sides as named boundaries on the right lines."""
    areas = signed_areas(mesh)
    assert np.all(areas > 0)
    assert np.sum(areas) == pytest.approx(length * height, rel=1e-12)
    assert set(SIDES) <= set(mesh.boundaries)
    expected = {"left": height, "right": height, "bottom": length, "top": length}
    lines = {"left": (0, 0.0), "right": (0, length), "bottom": (1, 0.0), "top": (1, height)}
    boundary = set(mesh.boundary_facets().tolist())
    for name in SIDES:
        facets = mesh.boundaries[name]
        assert len(facets) > 0
        assert set(np.asarray(facets).tolist()) <= boundary
        assert facet_length(mesh, facets) == pytest.approx(expected[name], rel=1e-12)
        axis, value = lines[name]
        np.testing.assert_allclose(mesh.p[axis][mesh.facets[:, facets]], value, atol=1e-12)
    # the sides cover the whole boundary
    sides = np.concatenate([mesh.boundaries[name] for name in SIDES])
    assert sorted(sides.tolist()) == sorted(boundary)


# ----------------------------------------------------------------------------------------
# create_rectangle, create_line, cell_kind


@pytest.mark.parametrize(
    "cells, cls, per_quad", [("quad", skfem.MeshQuad1, 1), ("tri", skfem.MeshTri1, 2)]
)
@pytest.mark.parametrize("nx, ny", [(1, 1), (8, 1), (3, 4)])
def test_rectangle_counts_orientation_boundaries(cells, cls, per_quad, nx, ny):
    mesh = create_rectangle(0.5, 0.05, nx, ny, cells)
    assert type(mesh) is cls
    assert cell_kind(mesh) == cells
    assert mesh.p.shape == (2, (nx + 1) * (ny + 1))
    assert mesh.t.shape[1] == per_quad * nx * ny
    check_strip(mesh, 0.5, 0.05)
    assert len(mesh.boundaries["left"]) == len(mesh.boundaries["right"]) == ny
    assert len(mesh.boundaries["bottom"]) == len(mesh.boundaries["top"]) == nx


def test_rectangle_quad_vertex_order():
    mesh = create_rectangle(2.0, 1.0, 2, 1)
    x, y = mesh.p[0][mesh.t], mesh.p[1][mesh.t]
    # (x0, y0), (x1, y0), (x1, y1), (x0, y1)
    np.testing.assert_allclose(x[0], x[3])
    np.testing.assert_allclose(x[1], x[2])
    np.testing.assert_allclose(y[0], y[1])
    np.testing.assert_allclose(y[2], y[3])
    assert np.all(x[1] > x[0]) and np.all(y[3] > y[0])
    np.testing.assert_allclose(mesh.p[:, mesh.t[:, 1]].T, [[1, 0], [2, 0], [2, 1], [1, 1]])


def test_rectangle_tri_diagonal_lower_left_to_upper_right():
    mesh = create_rectangle(1.0, 1.0, 3, 2, "tri")
    p, t = mesh.p, mesh.t
    for k in range(t.shape[1]):
        corners = p[:, t[:, k]].T
        lower_left = corners.min(axis=0)
        upper_right = corners.max(axis=0)
        # both ends of the diagonal are vertices of every triangle
        assert any(np.allclose(c, lower_left) for c in corners)
        assert any(np.allclose(c, upper_right) for c in corners)
    # triangles 2k and 2k+1 make up quad k
    np.testing.assert_allclose(signed_areas(mesh)[0::2] + signed_areas(mesh)[1::2], 1 / 6)


@pytest.mark.parametrize(
    "args",
    [
        (0.0, 1.0, 1, 1),
        (1.0, -1.0, 1, 1),
        (float("nan"), 1.0, 1, 1),
        (1.0, 1.0, 0, 1),
        (1.0, 1.0, 1, 1.5),
        (1.0, 1.0, True, 1),
        (1.0, 1.0, 1, 1, "hex"),
        ("1", 1.0, 1, 1),
    ],
)
def test_rectangle_invalid(args):
    with pytest.raises(ArgumentError):
        create_rectangle(*args)


def test_line():
    mesh = create_line(2.0, 4)
    assert isinstance(mesh, skfem.MeshLine1)
    assert cell_kind(mesh) == "line"
    np.testing.assert_allclose(mesh.p, [[0.0, 0.5, 1.0, 1.5, 2.0]])
    assert mesh.t.shape == (2, 4)
    assert np.all(np.diff(mesh.p[0][mesh.t], axis=0) > 0)
    assert set(mesh.boundaries) == {"left", "right"}
    assert mesh.p[0, mesh.facets[0, mesh.boundaries["left"]]].tolist() == [0.0]
    assert mesh.p[0, mesh.facets[0, mesh.boundaries["right"]]].tolist() == [2.0]
    for bad in [(0.0, 2), (1.0, 0), (1.0, 2.0)]:
        with pytest.raises(ArgumentError):
            create_line(*bad)


@pytest.mark.parametrize("n", [1, 2, 7, 16])
def test_line_boundaries_are_the_facets_of_its_end_points(n):
    """create_line names its ends without building the facets: the indices that looking the
    end points up among scikit-fem's facets gives (dtype included)."""
    from ancf2d.mesh.cells import _point_facets

    mesh = create_line(0.5, n)
    for name, point in (("left", 0), ("right", n)):
        expected = _point_facets(mesh, np.array([point]))
        assert mesh.boundaries[name].dtype == expected.dtype
        assert mesh.boundaries[name].tolist() == expected.tolist()


def test_cell_kind_rejects_other_meshes():
    with pytest.raises(TypeError):
        cell_kind(skfem.MeshTet())


def test_gmsh_not_imported_with_module():
    code = "import sys, ancf2d.mesh; assert 'gmsh' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# ----------------------------------------------------------------------------------------
# generate_strip + load_mesh


@pytest.mark.parametrize("msh_version", [4.1, 2.2])
@pytest.mark.parametrize(
    "cells, structured, cls",
    [
        ("quad", True, skfem.MeshQuad1),
        ("tri", True, skfem.MeshTri1),
        ("tri", False, skfem.MeshTri1),
        ("quad", False, skfem.MeshQuad1),
    ],
)
def test_generate_strip_round_trip(tmp_path, cells, structured, cls, msh_version):
    path = tmp_path / "strip.msh"
    out = generate_strip(path, 0.5, 0.05, 8, 2, cells, structured, 0.0125, msh_version)
    assert out == path and path.is_file()
    assert [f.name for f in tmp_path.iterdir()] == ["strip.msh"]  # no temporary file left
    assert path.read_text().splitlines()[1].startswith(str(msh_version))
    mesh = load_mesh(path)
    assert type(mesh) is cls
    check_strip(mesh, 0.5, 0.05)
    assert set(mesh.subdomains) == {"body"}
    assert len(mesh.subdomains["body"]) == mesh.t.shape[1]
    if structured:
        assert mesh.t.shape[1] == 8 * 2 * (1 if cells == "quad" else 2)
        assert len(mesh.boundaries["bottom"]) == 8 and len(mesh.boundaries["left"]) == 2
    else:
        assert mesh.t.shape[1] > 8 * 2 * 2


def test_generate_strip_tri_diagonal_matches_create_rectangle(tmp_path):
    path = generate_strip(tmp_path / "t.msh", 1.0, 1.0, 3, 2, "tri")
    loaded = load_mesh(path)
    built = create_rectangle(1.0, 1.0, 3, 2, "tri")

    def triangles(mesh):
        return sorted(tuple(sorted(map(tuple, np.round(mesh.p[:, c].T, 9)))) for c in mesh.t.T)

    assert triangles(loaded) == triangles(built)


def test_generate_strip_errors(tmp_path):
    with pytest.raises(ArgumentError, match="msh"):
        generate_strip(tmp_path / "strip.vtk", 1.0, 0.1, 2, 1)
    with pytest.raises(ArgumentError, match="does not exist"):
        generate_strip(tmp_path / "missing" / "strip.msh", 1.0, 0.1, 2, 1)
    with pytest.raises(ArgumentError):
        generate_strip(tmp_path / "strip.msh", 1.0, 0.1, 2, 1, msh_version=3.0)
    with pytest.raises(ArgumentError):
        generate_strip(tmp_path / "strip.msh", 1.0, 0.1, 2, 1, cells="hex")
    # too coarse for the full-quad recombination: Gmsh fails, no file is left behind
    with pytest.raises(ValueError, match="strip.msh"):
        generate_strip(tmp_path / "strip.msh", 0.5, 0.05, 8, 1, "quad", False, 0.1)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("msh_version", [2.2, 4.1])
def test_binary_msh(tmp_path, msh_version):
    import gmsh

    ascii_path = generate_strip(tmp_path / "ascii.msh", 0.5, 0.05, 8, 2, "tri")
    binary_path = tmp_path / "binary.msh"
    gmsh.initialize([], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(ascii_path))
        gmsh.option.setNumber("Mesh.Binary", 1)
        gmsh.option.setNumber("Mesh.MshFileVersion", msh_version)
        gmsh.write(str(binary_path))
    finally:
        gmsh.finalize()
    mesh = load_mesh(binary_path)
    assert isinstance(mesh, skfem.MeshTri1) and mesh.t.shape == (3, 32)
    check_strip(mesh, 0.5, 0.05)


# ----------------------------------------------------------------------------------------
# committed meshes and the script that writes them

COMMITTED = {
    "cantilever_quads_8x1.msh": (skfem.MeshQuad1, 0.5, 0.05, 8),
    "cantilever_tri_8x2.msh": (skfem.MeshTri1, 0.5, 0.05, 32),
    "cantilever_tri_unstructured.msh": (skfem.MeshTri1, 0.5, 0.05, None),
    "cantilever_quads_unstructured.msh": (skfem.MeshQuad1, 0.5, 0.05, None),
    "pendulum_quads_2x1.msh": (skfem.MeshQuad1, 0.5, 0.1, 2),
}


@pytest.mark.parametrize("name", sorted(COMMITTED))
def test_committed_meshes_load(name):
    cls, length, height, ncells = COMMITTED[name]
    path = MESHES / name
    assert path.stat().st_size < 200_000
    mesh = load_mesh(path)
    assert type(mesh) is cls
    check_strip(mesh, length, height)
    if ncells is not None:
        assert mesh.t.shape[1] == ncells


def test_make_strips_script(tmp_path):
    spec = importlib.util.spec_from_file_location("make_strips", MESHES / "make_strips.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path)]) == 0
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(COMMITTED)
    for name, (cls, *_rest) in COMMITTED.items():
        assert type(load_mesh(tmp_path / name)) is cls


# ----------------------------------------------------------------------------------------
# load_mesh on hand-made files


def write_msh22(path, points, cells, physical=None, field_data=None):
    """Write a Gmsh 2.2 file with meshio; ``cells`` is a list of (type, array)."""
    if physical is None:
        physical = [np.zeros(len(data), dtype=int) for _, data in cells]
    cell_data = {
        "gmsh:physical": physical,
        "gmsh:geometrical": [np.ones(len(data), dtype=int) for _, data in cells],
    }
    mesh = meshio.Mesh(points, cells, cell_data=cell_data, field_data=field_data or {})
    meshio.write(path, mesh, file_format="gmsh22", binary=False)
    return path


def test_clockwise_cells_are_flipped_and_unused_points_dropped(tmp_path):
    # point 4 is unused; both cells are clockwise
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 0]], dtype=float)
    tris = np.array([[0, 2, 1], [0, 3, 2]])
    mesh = load_mesh(write_msh22(tmp_path / "cw.msh", points, [("triangle", tris)]))
    assert isinstance(mesh, skfem.MeshTri1)
    assert mesh.p.shape == (2, 4)
    assert np.all(signed_areas(mesh) > 0)
    assert np.sum(signed_areas(mesh)) == pytest.approx(1.0)

    quads = np.array([[0, 3, 2, 1]])  # clockwise: (0,0) (0,1) (1,1) (1,0)
    pts = np.vstack((points[4], points[:4]))  # unused point first: everything renumbered
    mesh = load_mesh(write_msh22(tmp_path / "cwq.msh", pts, [("quad", quads + 1)]))
    assert isinstance(mesh, skfem.MeshQuad1)
    assert mesh.p.shape == (2, 4)
    assert signed_areas(mesh) == pytest.approx([1.0])


def test_boundary_groups_of_a_hand_made_file(tmp_path):
    points = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], dtype=float)
    cells = [("quad", np.array([[0, 1, 2, 3]])), ("line", np.array([[3, 0], [1, 2]]))]
    physical = [np.array([7]), np.array([1, 2])]
    field_data = {"left": np.array([1, 1]), "right": np.array([2, 1]), "body": np.array([7, 2])}
    path = write_msh22(tmp_path / "groups.msh", points, cells, physical, field_data)
    mesh = load_mesh(path)
    assert set(mesh.boundaries) == {"left", "right"}
    assert facet_length(mesh, mesh.boundaries["left"]) == pytest.approx(1.0)
    np.testing.assert_allclose(mesh.p[0][mesh.facets[:, mesh.boundaries["right"]]], 2.0)
    assert mesh.subdomains["body"].tolist() == [0]


def test_line_mesh_with_and_without_point_groups(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, 0], [9, 9, 0]], dtype=float)
    lines = np.array([[0, 2], [1, 2]])  # second cell runs backwards
    mesh = load_mesh(write_msh22(tmp_path / "line.msh", points, [("line", lines)]))
    assert isinstance(mesh, skfem.MeshLine1)
    assert mesh.p.shape == (1, 3)
    assert np.all(np.diff(mesh.p[0][mesh.t], axis=0) > 0)
    assert mesh.p[0, mesh.facets[0, mesh.boundaries["left"]]].tolist() == [0.0]
    assert mesh.p[0, mesh.facets[0, mesh.boundaries["right"]]].tolist() == [1.0]

    cells = [("vertex", np.array([[0], [1]])), ("line", lines)]
    physical = [np.array([1, 2]), np.array([3, 3])]
    field_data = {"clamp": np.array([1, 0]), "tip": np.array([2, 0]), "beam": np.array([3, 1])}
    path = write_msh22(tmp_path / "beam.msh", points, cells, physical, field_data)
    mesh = load_mesh(path)
    assert set(mesh.boundaries) == {"clamp", "tip"}
    assert mesh.p[0, mesh.facets[0, mesh.boundaries["tip"]]].tolist() == [1.0]
    assert sorted(mesh.subdomains["beam"].tolist()) == [0, 1]


# ----------------------------------------------------------------------------------------
# load_mesh errors


def assert_input_error(path, match=None):
    with pytest.raises(FileError, match=match) as info:
        load_mesh(path)
    message = str(info.value)
    assert Path(path).name in message
    assert "\n" not in message
    return message


def test_missing_file(tmp_path):
    assert_input_error(tmp_path / "nothing.msh", "not found")


def test_garbage_file(tmp_path, capsys):
    path = tmp_path / "garbage.msh"
    path.write_text("this is not a mesh\n(1 2 3)\n")
    assert_input_error(path, "cannot read")
    binary = tmp_path / "binary.msh"
    binary.write_bytes(bytes(range(256)) * 4)
    assert_input_error(binary, "cannot read")
    assert capsys.readouterr().out == ""  # meshio's own printing is bypassed


def test_unknown_extension(tmp_path):
    path = tmp_path / "mesh.xyz"
    path.write_text("1 2 3\n")
    assert_input_error(path, "format")


def test_mixed_triangles_and_quads(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], dtype=float)
    cells = [("quad", np.array([[0, 1, 2, 3]])), ("triangle", np.array([[1, 4, 2]]))]
    path = write_msh22(tmp_path / "mixed.msh", points, cells)
    assert_input_error(path, "mixed triangle and quad cells are not supported")
    vtu = tmp_path / "mixed.vtu"
    meshio.write(vtu, meshio.Mesh(points, cells))
    assert_input_error(vtu, "mixed triangle and quad cells are not supported")


def test_higher_order_cells(tmp_path):
    points = np.array(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.5, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0]], dtype=float
    )
    path = write_msh22(tmp_path / "tri6.msh", points, [("triangle6", np.array([range(6)]))])
    assert "triangle6" in assert_input_error(path, "higher-order")

    x, y = np.meshgrid([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
    points = np.column_stack((x.ravel(), y.ravel(), np.zeros(9)))
    quad9 = np.array([[0, 2, 8, 6, 1, 5, 7, 3, 4]])
    path = write_msh22(tmp_path / "quad9.msh", points, [("quad9", quad9)])
    assert "quad9" in assert_input_error(path, "higher-order")


def test_non_planar_and_off_axis(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.5]], dtype=float)
    path = write_msh22(tmp_path / "bent.msh", points, [("triangle", np.array([[0, 1, 2]]))])
    assert_input_error(path, "non-planar")
    path = write_msh22(tmp_path / "slanted.msh", points, [("line", np.array([[0, 1], [1, 2]]))])
    assert_input_error(path, "x axis")


def test_no_supported_cells(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0]], dtype=float)
    path = write_msh22(tmp_path / "points.msh", points, [("vertex", np.array([[0], [1]]))])
    assert_input_error(path, "no supported")
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    path = write_msh22(tmp_path / "tet.msh", points, [("tetra", np.array([[0, 1, 2, 3]]))])
    assert_input_error(path, "3D")


def test_bad_cells(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], dtype=float)
    path = write_msh22(tmp_path / "flat.msh", points, [("triangle", np.array([[0, 1, 2]]))])
    assert_input_error(path, "zero area")
    points = np.array([[0, 0, 0], [2, 0, 0], [0.5, 0.5, 0], [0, 2, 0]], dtype=float)
    path = write_msh22(tmp_path / "dart.msh", points, [("quad", np.array([[0, 1, 2, 3]]))])
    assert_input_error(path, "convex")
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    cells = [("quad", np.array([[0, 1, 2, 3]])), ("line", np.array([[0, 2]]))]
    field_data = {"diag": np.array([1, 1])}
    physical = [np.array([0]), np.array([1])]
    path = write_msh22(tmp_path / "diag.msh", points, cells, physical, field_data)
    assert_input_error(path, "not an edge")
