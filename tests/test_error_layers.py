"""Where error messages name what: the library names its Python arguments, the scene layer
(:mod:`ancf2d.problem`) names the scene keys.

Below the scene layer a bad argument is an :class:`~ancf2d.errors.ArgumentError` (a plain
``ValueError``, not an ``InputError``) whose message has no scene key; the same mistake in a
scene is an ``InputError`` with the key, one line on stderr and exit status 2.
"""

import inspect
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import line, quad_strip

from ancf2d import limits
from ancf2d.cli import main
from ancf2d.constraints import Constraints, boundary_rows, check_restrained, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.errors import ArgumentError, InputError
from ancf2d.model import Material, Model
from ancf2d.result import solve
from ancf2d.scene import load_scene
from ancf2d.solvers.dynamic import DynamicProblem

SMALL = Path(__file__).resolve().parents[1] / "studies" / "scenes" / "small_cantilever.toml"
MATERIAL = Material(2e6, 0.3, 0.01)
BOUNDARIES = "(it has: bottom, left, right, top)"
#: Scene keys (``support.0.at``, ``load.at``, ``support: ...``, a bare ``on = ...``), which no
#: library message may contain.
SCENE_KEYS = re.compile(r"^(on|at) =|\b(support|load|probes|mesh|analysis)(\.\w+)+|\bsupport:")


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
                 boundary_rows, point_rows]


@pytest.mark.parametrize("function", LIBRARY_CALLS, ids=lambda f: f.__qualname__)
def test_library_calls_take_no_scene_key(function):
    assert "key" not in inspect.signature(function).parameters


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


def test_a_dense_elimination_too_big_names_the_supports(monkeypatch, capfd):
    """The memory bound of a coupled block (a point clamp couples a cell's coordinates):
    the library says what it was eliminating, the scene layer adds the key."""
    monkeypatch.setattr(limits, "dense_bytes", lambda rows, columns: 1e30)
    status = main(["run", str(SMALL), "--json", "--set", "support.0.at=[0.25, 0.025]"])
    out, err = capfd.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("error: support: eliminating "), err
    assert "coupled constraint rows" in err and "would need about" in err
