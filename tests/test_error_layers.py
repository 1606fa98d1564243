"""Where error messages name what: the library names its Python arguments, the scene layer
(:mod:`ancf2d.problem`) names the scene keys, the command line its options.

Below the scene layer a bad argument is an :class:`~ancf2d.errors.ArgumentError` (a plain
``ValueError``, not an ``InputError``) whose message has no scene key and no command-line
option, and a bad mesh file a :class:`~ancf2d.errors.FileError` (a ``ValueError`` naming the
file); the same mistake in a scene or on the command line is an ``InputError`` with the key,
option or file, one line on stderr and exit status 2.
"""

import dataclasses
import inspect
import pickle
import re
from pathlib import Path

import meshio
import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from conftest import line, quad_strip

from ancf2d import limits
from ancf2d.cli import main
from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.errors import ArgumentError, FileError, InputError
from ancf2d.io.atomic import check_file_target, check_folder_target
from ancf2d.mesh import check_cells, create_line, create_rectangle, generate_strip, load_mesh
from ancf2d.model import Material, Model
from ancf2d.output.render import check_picture_path, parse_size
from ancf2d.output.vtk import check_output_dir
from ancf2d.problem import problem_from_scene
from ancf2d.restraint import check_restrained
from ancf2d.result import solve
from ancf2d.scene import load_scene
from ancf2d.scene.spec import Section
from ancf2d.solvers.dynamic import DynamicProblem

SMALL = Path(__file__).resolve().parents[1] / "studies" / "scenes" / "small_cantilever.toml"
MATERIAL = Material(2e6, 0.3, 0.01)
BOUNDARIES = "(it has: bottom, left, right, top)"
#: Scene keys (``support.0.at``, ``load.at``, ``support: ...``, a bare ``on = ...``), which no
#: library message may contain.
SCENE_KEYS = re.compile(r"^(on|at) =|\b(support|load|probes|mesh|analysis)(\.\w+)+|\bsupport:")
#: Command-line options (``--png``, ``--vtk``), which no library message may contain either.
OPTIONS = re.compile(r"(^|\s)--\w")
FOLDED = "quad cell 1 is inverted: it is folded over cell 0 (both lie on the same side of their " \
         "shared edge)"


def _strip():
    return Model(quad_strip(0.5, 0.05, 8, 1), get_element("2432"), MATERIAL)


def _beam():
    return Model(line(0.5, 4), get_element("1222"), MATERIAL, section_height=0.05)


def _not_held():
    model = _strip()
    check_restrained(model, Constraints(model.n).matrix)


def _contradiction():
    C = sp.csr_matrix(np.array([[1.0, 0.0], [1.0, 0.0]]))
    eliminate(C, np.array([0.0, 1.0]), 2)


def _folded():
    """Two quads, the second folded over the first."""
    p = np.array([[0, 0], [2.5, 0], [2, 0], [0, 1], [2.5, 1], [2, 1]], float).T
    return skfem.MeshQuad1(p, np.array([[0, 1, 4, 3], [1, 2, 5, 4]]).T)


LIBRARY_CASES = {
    # name: (call, the message exactly, or its start when it ends with "...")
    "locate": (lambda: _strip().locate([[0.2, 0.02], [0.7, 0.0]]),
               "points[1] = [0.7, 0.0]: the point lies outside the body"),
    "shape-matrix": (lambda: _strip().shape_matrix([[0.7, 0.0]], derivative=1),
                     "points[0] = [0.7, 0.0]: the point lies outside the body"),
    "point-force": (lambda: _strip().point_force((0.7, 0.0), (0.0, -1.0)),
                    "point = [0.7, 0.0]: the point lies outside the body"),
    "point-rows": (lambda: point_rows(_strip(), (0.7, 0.0), "clamp"),
                   "point = [0.7, 0.0]: the point lies outside the body"),
    "boundary-facets": (lambda: _strip().boundary_facets("west"),
                        f"name = 'west': the mesh has no boundary of that name {BOUNDARIES}"),
    "boundary-rows": (lambda: boundary_rows(_strip(), "west", "clamp"),
                      f"boundary = 'west': the mesh has no boundary of that name {BOUNDARIES}"),
    "traction": (lambda: _strip().traction_force("west", (1.0, 0.0)),
                 f"boundary = 'west': the mesh has no boundary of that name {BOUNDARIES}"),
    "beam-axis": (lambda: point_rows(_beam(), (0.3, 0.01), "pin"),
                  "point = [0.3, 0.01]: points of a beam for loads and supports must lie on its "
                  "axis y = 0"),
    "beam-section": (lambda: _beam().displacements(np.zeros(_beam().n), [[0.3, 0.1]]),
                     "points[0] = [0.3, 0.1]: outside the beam's section |y| <= h/2 = 0.025"),
    "not-held": (_not_held, "C: the body is not held enough for a static solution (a ..."),
    "contradiction": (_contradiction, "C: the constraints contradict each other"),
    "element-code": (lambda: get_element("9999"),
                     "code = '9999': unknown element code (choose one of ..."),
    "beam-height": (lambda: Model(line(0.5, 4), get_element("1222"), MATERIAL),
                    "section_height = None: the 1222 beam needs its section height"),
    "integrator": (lambda: DynamicProblem(None, None, None, None, integrator="euler"),
                   "integrator = 'euler': unknown integrator (choose one of ..."),
    # the mesh package
    "rectangle-nx": (lambda: create_rectangle(1.0, 0.1, 0, 1), "nx = 0: must be an integer >= 1"),
    "rectangle-cells": (lambda: create_rectangle(1.0, 0.1, 2, 1, cells="hex"),
                        "cells = 'hex': must be 'quad' or 'tri'"),
    "line-length": (lambda: create_line(-1.0, 2), "length = -1.0: must be a positive number"),
    "check-cells": (lambda: check_cells(_folded()), f"mesh: {FOLDED}"),
    "model-cells": (lambda: Model(_folded(), get_element("2432"), MATERIAL), f"mesh: {FOLDED}"),
    "strip-version": (lambda: generate_strip("strip.msh", 1.0, 0.1, 2, 1, msh_version=3.0),
                      "msh_version = 3.0: must be 2.2 or 4.1"),
    "strip-suffix": (lambda: generate_strip("strip.vtk", 1.0, 0.1, 2, 1),
                     "path = strip.vtk: a Gmsh mesh file name must end in .msh"),
    # output targets: the argument, not the option that the command line gives it through
    "picture-path": (lambda: check_picture_path("a.jpg"),
                     "path = a.jpg: unknown file type '.jpg' (use .png)"),
    "output-dir": (lambda: check_output_dir(SMALL),
                   f"directory = {SMALL}: exists and is not a folder"),
    "file-target": (lambda: check_file_target(SMALL.parent), f"path = {SMALL.parent}: is a folder"),
    "folder-target": (lambda: check_folder_target(" "), "path: empty file name"),
    "picture-size": (lambda: parse_size("3x3"),
                     "text = '3x3': width and height must lie in 16 ... 8192 pixels"),
}


def _matches(message, expected):
    if expected.endswith("..."):
        return message.startswith(expected[:-3])
    return message == expected


@pytest.mark.parametrize("case", LIBRARY_CASES)
def test_library_errors_name_the_argument_not_a_scene_key(case):
    call, expected = LIBRARY_CASES[case]
    with pytest.raises(ValueError) as info:
        call()
    error = info.value
    assert type(error) is ArgumentError and not isinstance(error, InputError)
    assert _matches(str(error), expected), str(error)
    assert not SCENE_KEYS.search(str(error)), str(error)
    assert not OPTIONS.search(str(error)), str(error)


def test_density_is_named_as_the_materials_attribute():
    with pytest.raises(ArgumentError) as info:
        _ = _strip().mass_matrix
    assert str(info.value) == "material.density = None: needed for the mass matrix"
    assert not isinstance(info.value, InputError)


def test_the_index_names_the_offending_point_and_the_error_survives_pickling():
    with pytest.raises(ArgumentError) as info:
        _strip().locate([[0.1, 0.01], [0.2, 0.02], [0.9, 0.0]])
    error = info.value
    assert (error.argument, error.index, error.value) == ("points", 2, "[0.9, 0.0]")
    assert error.keyed("probes.tip") == "probes.tip = [0.9, 0.0]: the point lies outside the body"
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is ArgumentError and str(copy) == str(error) and copy.index == 2


LIBRARY_CALLS = [Model.locate, Model.shape_matrix, Model.displacements, Model.point_force,
                 Model.boundary_facets, Model.boundary_nodes, Model.traction_force,
                 boundary_rows, point_rows, check_cells, check_picture_path, check_output_dir,
                 check_file_target, check_folder_target]


@pytest.mark.parametrize("function", LIBRARY_CALLS, ids=lambda f: f.__qualname__)
def test_library_calls_take_no_scene_key(function):
    assert not {"key", "where"} & set(inspect.signature(function).parameters)


# -- mesh files: FileError naming the file; the scene layer says the same as an InputError ----
def _write(path, points, cells, groups=None):
    """A Gmsh 2.2 file; ``groups`` {name: line cells (k, 2)} become physical line groups."""
    points = np.column_stack([np.asarray(points, float), np.zeros(len(points))])
    cells = [(kind, np.asarray(data)) for kind, data in cells]
    physical = [np.zeros(len(data), int) for _, data in cells]
    field_data = {}
    for tag, (name, edges) in enumerate((groups or {}).items(), start=1):
        cells.append(("line", np.asarray(edges)))
        physical.append(np.full(len(edges), tag))
        field_data[name] = np.array([tag, 1])
    cell_data = {"gmsh:physical": physical,
                 "gmsh:geometrical": [np.ones(len(data), int) for _, data in cells]}
    meshio.write(path, meshio.Mesh(points, cells, cell_data=cell_data, field_data=field_data),
                 file_format="gmsh22", binary=False)
    return path


LEFT = {"left": [[3, 0]]}
QUADS = [("quad", [[0, 1, 4, 3], [1, 2, 5, 4]])]
MESH_FILES = {
    # name: (points, cells, element, the reason after "PATH: ")
    "folded": ([[0, 0], [2.5, 0], [2, 0], [0, 1], [2.5, 1], [2, 1]], QUADS, "2432", FOLDED),
    "not-convex": ([[0, 0], [1, 0], [1.3, 0.8], [0, 1], [1, 1], [2, 1]], QUADS, "2432",
                   "quad cell 1 is not convex (or is degenerate or self-intersecting): the "
                   "Jacobian determinant of its bilinear map is ..."),
    "mixed": ([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0]],
              [("quad", [[0, 1, 2, 3]]), ("triangle", [[1, 4, 2]])], "2432",
              "mixed triangle and quad cells are not supported"),
    "zero-area": ([[0, 0], [1, 0], [2, 0], [0, 1]], [("triangle", [[0, 1, 2]])], "2312",
                  "triangle cell 0 has zero area"),
    "zero-length": ([[0, 0], [1, 0], [1, 0], [0, 0]], [("line", [[0, 1], [1, 2]])], "1222",
                    "line cell 1 has zero length"),
    "off-axis": ([[0, 0], [1, 0], [0, 1], [0, 0]], [("line", [[0, 1], [1, 2]])], "1222",
                 "a line-only mesh must lie on the x axis (y = z = 0); max |y|, |z| = 1"),
}


@pytest.mark.parametrize("case", MESH_FILES)
def test_a_bad_mesh_file_is_a_file_error_naming_the_file(tmp_path, case):
    points, cells, _, reason = MESH_FILES[case]
    path = _write(tmp_path / f"{case}.msh", points, cells, LEFT)
    with pytest.raises(ValueError) as info:
        load_mesh(path)
    error = info.value
    assert type(error) is FileError and not isinstance(error, InputError)
    assert _matches(str(error), f"{path}: {reason}"), str(error)
    assert (error.path, _matches(error.reason, reason)) == (path, True)
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is FileError and str(copy) == str(error)


def test_a_missing_mesh_file_is_a_file_error(tmp_path):
    with pytest.raises(FileError) as info:
        load_mesh(tmp_path / "none.msh")
    assert str(info.value) == f"{tmp_path / 'none.msh'}: mesh file not found"
    assert not isinstance(info.value, InputError)


@pytest.mark.parametrize("case", MESH_FILES)
def test_the_same_mesh_file_in_a_scene_is_an_input_error_naming_it(tmp_path, case, capfd):
    points, cells, element, reason = MESH_FILES[case]
    path = _write(tmp_path / f"{case}.msh", points, cells, LEFT)
    scene = load_scene(SMALL, [f'mesh.element="{element}"', f"mesh.file='{path}'"])
    with pytest.raises(InputError) as info:
        problem_from_scene(scene)
    assert _matches(str(info.value), f"{path}: {reason}"), str(info.value)
    status = main(["run", str(SMALL), "--json", "--set", f'mesh.element="{element}"',
                   "--set", f"mesh.file='{path}'"])
    out, err = capfd.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert _matches(err.rstrip("\n"), f"error: {path}: {reason}"), err


def test_a_mesh_file_too_large_is_named_at_each_layer(tmp_path, monkeypatch, capfd):
    path = _write(tmp_path / "m.msh", *MESH_FILES["folded"][:2], LEFT)
    monkeypatch.setattr(limits, "MAX_MESH_BYTES", 10)
    size = path.stat().st_size
    with pytest.raises(FileError, match=rf"^{re.escape(str(path))}: mesh file is {size:,} bytes, "
                                        r"more than the 10 allowed$"):
        load_mesh(path)
    assert main(["run", str(SMALL), "--set", f"mesh.file='{path}'"]) == 2
    err = capfd.readouterr().err
    assert err == f"error: {path}: mesh file is {size:,} bytes, more than the 10 allowed\n"


# -- the memory bound of a dense elimination ---------------------------------------------------
def test_a_dense_elimination_too_big_is_an_argument_error(monkeypatch):
    monkeypatch.setattr(limits, "available_memory", lambda: 1000.0)
    assert limits.memory_shortfall(500.0) is None
    assert limits.memory_shortfall(2e6) == ("would need about 1.91 MiB of memory, 0.000954 MiB "
                                            "available")
    chain = sp.diags([np.ones(49), -np.ones(49)], [0, 1], shape=(49, 60), format="csr")
    with pytest.raises(ValueError) as info:
        eliminate(chain, np.zeros(49), 60)
    error = info.value
    assert type(error) is ArgumentError and error.argument == "C"
    assert str(error).startswith("C: eliminating 49 coupled constraint rows on 50 coordinates "
                                 "(a dense QR): would need about "), str(error)
    assert not SCENE_KEYS.search(str(error))


# -- checks that scene validation makes first: said about the key when a value gets past it ----
def _unchecked(scene, section, **values):
    """``scene`` with ``values`` in ``section``, past scene validation (as a scene built in
    code, or a check the schema lacks, would give them to the layers below)."""
    table = getattr(scene, section)
    return dataclasses.replace(scene, **{section: Section({**table, **values})})


def _beam_scene():
    return load_scene(SMALL, ['mesh.element="1222"', "mesh.line={length=0.5, n=4, height=0.05}",
                              "load.0.at=[0.5, 0.0]", "load.1.at=[0.5, 0.0]",
                              "probes.tip=[0.5, 0.0]"])


UNCHECKED = {
    # name: (scene, section, values, the InputError's message or its start)
    "element": (lambda: load_scene(SMALL), "mesh", {"element": "9999"},
                "mesh.element = '9999': unknown element code (choose one of ..."),
    "nx": (lambda: load_scene(SMALL), "mesh", {"rectangle": Section(
        {"length": 0.5, "height": 0.05, "nx": 0, "ny": 1})},
           "mesh.rectangle.nx = 0: must be an integer >= 1"),
    "line-n": (_beam_scene, "mesh", {"line": Section({"length": 0.5, "n": 0, "height": 0.05})},
               "mesh.line.n = 0: must be an integer >= 1"),
    "height": (_beam_scene, "mesh", {"line": Section({"length": 0.5, "n": 4, "height": None})},
               "mesh.line.height = None: the 1222 beam needs its section height"),
    "density": (lambda: load_scene(SMALL, ["load.2.gravity=[0.0, -9.81]",
                                           "material.density=1000.0"]),
                "material", {"density": None}, "material.density = None: needed for gravity"),
    "integrator": (lambda: load_scene(SMALL, ['analysis.type="dynamic"', "analysis.t_end=0.01",
                                              "analysis.dt=0.001", "material.density=1000.0"]),
                   "analysis", {"integrator": "euler"},
                   "analysis.integrator = 'euler': unknown integrator (choose one of ..."),
    "dynamic-density": (lambda: load_scene(SMALL, ['analysis.type="dynamic"',
                                                   "analysis.t_end=0.01", "analysis.dt=0.001",
                                                   "material.density=1000.0"]),
                        "material", {"density": None},
                        "material.density = None: needed for the mass matrix"),
}


@pytest.mark.parametrize("case", UNCHECKED)
def test_a_value_past_scene_validation_is_said_about_its_key(case):
    make, section, values, expected = UNCHECKED[case]
    scene = _unchecked(make(), section, **values)
    with pytest.raises(ValueError) as info:
        problem_from_scene(scene)
    assert type(info.value) is InputError, repr(info.value)
    assert _matches(str(info.value), expected), str(info.value)


def test_result_field_names_its_points_argument():
    result = solve(load_scene(SMALL))
    with pytest.raises(InputError) as info:
        result.field([[0.25, 0.025], [2.0, 0.0]])
    assert str(info.value) == "points[1] = [2.0, 0.0]: the point lies outside the body"
    with pytest.raises(ValueError, match=r"^points\[0\] = \[2.0, 0.0\]: "):
        result.field([2.0, 0.0])  # one point given as (2,)


SCENE_CASES = {
    # name: (--set overrides, the stderr line exactly, or its start when it ends with "...")
    "support-at": (["support.0.at=[0.7, 0.0]"],
                   "support.0.at = [0.7, 0.0]: the point lies outside the body"),
    "support-on": (['support.0.on="west"'],
                   f"support.0.on = 'west': the mesh has no boundary of that name {BOUNDARIES}"),
    "traction-on": (["load.0.traction=[0.0, -1.0]", 'load.0.on="west"'],
                    f"load.0.on = 'west': the mesh has no boundary of that name {BOUNDARIES}"),
    "load-at": (["load.1.at=[0.6, 0.0]"],
                "load.1.at = [0.6, 0.0]: the point lies outside the body"),
    "probe": (["probes.tip=[0.5, 0.2]"],
              "probes.tip = [0.5, 0.2]: the point lies outside the body"),
    "beam-axis": (['mesh.element="1222"', "mesh.line={length=0.5, n=4, height=0.05}",
                   "load.0.at=[0.5, 0.01]"],
                  "load.0.at = [0.5, 0.01]: points of a beam for loads and supports must lie "
                  "on its axis y = 0"),
    "not-held": (['support.0.fix="x"'],
                 "support: the body is not held enough for a static solution (a translation "
                 "along y is free; the stiffness is singular)"),
}


@pytest.mark.parametrize("case", SCENE_CASES)
def test_the_same_mistakes_in_a_scene_name_the_key(case, capfd):
    overrides, expected = SCENE_CASES[case]
    status = main(["run", str(SMALL), "--json", *[a for o in overrides for a in ("--set", o)]])
    out, err = capfd.readouterr()
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert _matches(err[len("error: "):].rstrip("\n"), expected), err


OPTION_CASES = {
    # name: (options after the scene, the stderr line after "error: ")
    "png": (["--png", "{tmp}/a.jpg"], "--png {tmp}/a.jpg: unknown file type '.jpg' (use .png)"),
    "png-folder": (["--png", "{tmp}"], "--png {tmp}: unknown file type '(none)' (use .png)"),
    "vtk-file": (["--vtk", "{scene}"], "--vtk {scene}: exists and is not a folder"),
    "output-folder": (["--output", "{tmp}"], "--output {tmp}: is a folder"),
    "output-under-file": (["--output", "{scene}/r.json"],
                          "--output {scene}/r.json: {scene} is not a folder"),
    "size": (["--png", "{tmp}/a.png", "--size", "3x3"],
             "--size '3x3': width and height must lie in 16 ... 8192 pixels"),
}


@pytest.mark.parametrize("case", OPTION_CASES)
def test_the_command_line_names_its_option(case, tmp_path, capfd):
    options, expected = OPTION_CASES[case]
    fill = {"tmp": tmp_path, "scene": SMALL}
    status = main(["run", str(SMALL), *[o.format(**fill) for o in options]])
    out, err = capfd.readouterr()
    assert status == 2 and out == "" and list(tmp_path.iterdir()) == []
    assert err == f"error: {expected.format(**fill)}\n"


def test_a_dense_elimination_too_big_names_the_supports(monkeypatch, capfd):
    """The memory bound of a coupled block (a point clamp couples a cell's coordinates):
    the library says what it was eliminating, the scene layer adds the key."""
    monkeypatch.setattr(limits, "dense_bytes", lambda rows, columns: 1e30)
    status = main(["run", str(SMALL), "--json", "--set", "support.0.at=[0.25, 0.025]"])
    out, err = capfd.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("error: support: eliminating "), err
    assert "coupled constraint rows" in err and "would need about" in err
