"""Tests for ancf2d.scene: reading, overriding and validating TOML scene files."""

import json
import math
from pathlib import Path

import pytest

from ancf2d.errors import InputError
from ancf2d.scene import (
    ANALYSIS_TYPES,
    Scene,
    apply_override,
    load_scene,
    parse_override,
    validate_scene,
)

VALID = """\
title = "cantilever"

[mesh]
element = "2432"
rectangle = { length = 0.5, height = 0.05, nx = 4, ny = 1 }

[material]
E = 2.0e6
nu = 0.3
thickness = 0.01
density = 7800

[[support]]
on = "left"
fix = "clamp"

[[support]]
at = [0.5, 0.0]
fix = "y"

[[load]]
at = [0.5, 0.0]
force = [0.0, -0.0125]

[[load]]
on = "right"
traction = [1.0, 0]

[[load]]
gravity = [0.0, -9.81]

[analysis]
type = "static"
load_steps = 5
tolerance = 1e-8
max_iterations = 30

[probes]
tip = [0.5, 0.025]
"""

MINIMAL = """\
[mesh]
element = "2412"
rectangle = { length = 1, height = 0.1, nx = 8, ny = 2 }

[material]
E = 1e6
nu = 0.25
thickness = 0.02

[analysis]
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(tmp_path: Path, text: str, overrides=()) -> str:
    with pytest.raises(InputError) as info:
        load_scene(write(tmp_path, text), overrides)
    message = str(info.value)
    assert "\n" not in message
    assert not message.startswith("error")
    return message


def replace(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


# ----------------------------------------------------------------------------- valid scenes


def test_valid_scene_round_trips(tmp_path):
    scene = load_scene(write(tmp_path, VALID))
    assert isinstance(scene, Scene)
    assert scene.path == (tmp_path / "scene.toml").resolve()
    assert scene.title == "cantilever"
    assert scene.mesh.element == "2432"
    assert scene.mesh.rectangle == {"length": 0.5, "height": 0.05, "nx": 4, "ny": 1}
    assert scene.mesh.line is None and scene.mesh.file is None
    assert scene.material.E == 2.0e6 and scene.material["nu"] == 0.3
    assert scene.material.thickness == 0.01
    assert scene.material.density == 7800.0 and isinstance(scene.material.density, float)
    assert [(s.on, s.at, s.fix) for s in scene.supports] == [
        ("left", None, "clamp"),
        (None, (0.5, 0.0), "y"),
    ]
    kinds = [load.kind for load in scene.loads]
    assert kinds == ["force", "traction", "gravity"]
    assert scene.loads[0].at == (0.5, 0.0) and scene.loads[0].force == (0.0, -0.0125)
    assert scene.loads[1].on == "right" and scene.loads[1].traction == (1.0, 0.0)
    assert scene.loads[2].gravity == (0.0, -9.81)
    assert dict(scene.analysis) == {
        "type": "static",
        "load_steps": 5,
        "tolerance": 1e-8,
        "max_iterations": 30,
        "control": "load",  # the defaults of the keys added by issue 13
        "line_search": False,
        "max_arc_steps": 500,
        "allow_inverted": False,
    }
    assert dict(scene.probes) == {"tip": (0.5, 0.025)}

    # raw is plain, JSON-serialisable data that validates to the same scene
    raw = json.loads(json.dumps(scene.raw))
    assert raw == scene.raw
    assert "kind" not in raw["load"][0]
    again = validate_scene(raw, scene.path)
    assert again == scene
    assert again.raw == scene.raw


def test_sections_are_read_only(tmp_path):
    scene = load_scene(write(tmp_path, VALID))
    with pytest.raises(AttributeError):
        scene.material.E = 1.0
    with pytest.raises(TypeError):
        scene.material["E"] = 1.0
    with pytest.raises(AttributeError):
        scene.material.no_such_key  # noqa: B018


def test_defaults(tmp_path):
    scene = load_scene(write(tmp_path, MINIMAL))
    assert scene.title == ""
    assert scene.material.density is None
    assert scene.supports == () and scene.loads == ()
    assert dict(scene.probes) == {}
    assert dict(scene.analysis) == {
        "type": "static",
        "load_steps": 10,
        "tolerance": 1e-10,
        "max_iterations": 25,
        "control": "load",
        "line_search": False,
        "max_arc_steps": 500,
        "allow_inverted": False,
    }
    assert scene.mesh.rectangle.length == 1.0 and isinstance(scene.mesh.rectangle.length, float)
    assert "density" not in scene.raw["material"]
    assert scene.raw["analysis"]["load_steps"] == 10


def test_line_mesh_for_beam_element(tmp_path):
    text = replace(MINIMAL, 'element = "2412"', "element = 1222")
    text = replace(
        text,
        "rectangle = { length = 1, height = 0.1, nx = 8, ny = 2 }",
        "line = { length = 2.0, n = 16, height = 0.1 }",
    )
    scene = load_scene(write(tmp_path, text))
    assert scene.mesh.element == "1222"
    assert scene.mesh.line == {"length": 2.0, "n": 16, "height": 0.1}
    assert scene.mesh.rectangle is None


def test_mesh_file_resolved_relative_to_scene(tmp_path):
    sub = tmp_path / "cases"
    sub.mkdir()
    (sub / "beam.msh").write_text("mesh")
    text = replace(
        MINIMAL, "rectangle = { length = 1, height = 0.1, nx = 8, ny = 2 }", 'file = "beam.msh"'
    )
    scene = load_scene(write(sub, text))
    assert scene.mesh.file == (sub / "beam.msh").resolve()
    assert scene.mesh.file.is_absolute()
    assert scene.raw["mesh"]["file"] == str(scene.mesh.file)


def test_missing_mesh_file(tmp_path):
    text = replace(
        MINIMAL, "rectangle = { length = 1, height = 0.1, nx = 8, ny = 2 }", 'file = "nope.msh"'
    )
    message = error_of(tmp_path, text)
    assert message.startswith('mesh.file = "nope.msh"') and "nope.msh" in message


def test_analysis_type_is_extensible():
    assert {"static", "relaxation"} <= set(ANALYSIS_TYPES)


# ------------------------------------------------------------------------------ file errors


def test_missing_file(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(InputError, match="absent.toml"):
        load_scene(path)


def test_unreadable_file_is_a_directory(tmp_path):
    with pytest.raises(InputError, match="cannot read scene file"):
        load_scene(tmp_path)


def test_toml_syntax_error(tmp_path):
    text = replace(MINIMAL, "nu = 0.25", "nu = = 0.25")
    message = error_of(tmp_path, text)
    assert "scene.toml" in message
    assert "line 7" in message and "column" in message


# ------------------------------------------------------------------------ structural errors


def test_unknown_key_top_level(tmp_path):
    message = error_of(tmp_path, "colour = 'red'\n" + VALID)
    assert message == ("unknown key 'colour'; a scene takes title, mesh, material, support, "
                       "load, analysis, probes")


def test_unknown_key_nested(tmp_path):
    text = replace(VALID, "nx = 4, ny = 1", "nx = 4, ny = 1, nz = 2")
    assert error_of(tmp_path, text) == ("unknown key 'mesh.rectangle.nz'; mesh.rectangle takes "
                                        "length, height, nx, ny")


def test_unknown_key_in_support_entry(tmp_path):
    text = replace(VALID, 'fix = "y"', 'fix = "y"\nstrength = 3')
    assert error_of(tmp_path, text) == ("unknown key 'support.1.strength'; support.1 takes on, "
                                        "at, fix")


def test_unknown_key_in_analysis(tmp_path):
    text = replace(VALID, "load_steps = 5", "load_steps = 5\ntime_step = 0.1")
    assert error_of(tmp_path, text).startswith("unknown key 'analysis.time_step'; analysis "
                                               "takes type, load_steps, tolerance, ")


def test_unknown_key_suggests_the_closest_known_one(tmp_path):
    text = replace(VALID, "load_steps = 5", "load_step = 5")
    assert error_of(tmp_path, text) == ("unknown key 'analysis.load_step'; did you mean "
                                        "'analysis.load_steps'?")
    text = replace(VALID, "nx = 4, ny = 1", "nx = 4, nyy = 1")
    assert error_of(tmp_path, text) == ("unknown key 'mesh.rectangle.nyy'; did you mean "
                                        "'mesh.rectangle.ny'?")


@pytest.mark.parametrize("section", ["mesh", "material", "analysis"])
def test_missing_section(tmp_path, section):
    lines = MINIMAL.splitlines()
    start = lines.index(f"[{section}]")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
    text = "\n".join(lines[:start] + lines[end:]) + "\n"
    assert error_of(tmp_path, text) == f"missing section [{section}]"


def test_missing_required_key(tmp_path):
    text = replace(MINIMAL, "E = 1e6\n", "")
    message = error_of(tmp_path, text)
    assert message.startswith("material.E:") and "missing" in message


def test_support_must_be_array_of_tables(tmp_path):
    text = MINIMAL + '[support]\non = "left"\nfix = "pin"\n'
    assert error_of(tmp_path, text).startswith("support:")


# ----------------------------------------------------------------------------- value errors


@pytest.mark.parametrize("nu", ["0.5", "-1", "0.7", "-1.5"])
def test_nu_out_of_range(tmp_path, nu):
    message = error_of(tmp_path, replace(VALID, "nu = 0.3", f"nu = {nu}"))
    assert message == f"material.nu = {nu}: must satisfy -1 < nu < 0.5"


@pytest.mark.parametrize(
    "key,old",
    [("E", "E = 2.0e6"), ("thickness", "thickness = 0.01"), ("density", "density = 7800")],
)
@pytest.mark.parametrize("bad", ["0", "-1.0"])
def test_positive_material_constants(tmp_path, key, old, bad):
    message = error_of(tmp_path, replace(VALID, old, f"{key} = {bad}"))
    assert message == f"material.{key} = {bad}: must be > 0"


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_non_finite_rejected(tmp_path, bad):
    message = error_of(tmp_path, replace(VALID, "E = 2.0e6", f"E = {bad}"))
    assert message.startswith(f"material.E = {bad}:") and "finite" in message
    message = error_of(tmp_path, replace(VALID, "gravity = [0.0, -9.81]", f"gravity = [0, {bad}]"))
    assert message.startswith("load.2.gravity") and "finite" in message


def test_unknown_element_code(tmp_path):
    message = error_of(tmp_path, replace(VALID, 'element = "2432"', 'element = "9999"'))
    assert message.startswith('mesh.element = "9999": must be one of')
    assert '"2432"' in message


def test_element_code_as_integer(tmp_path):
    scene = load_scene(write(tmp_path, replace(VALID, 'element = "2432"', "element = 2332")))
    assert scene.mesh.element == "2332"


def test_both_rectangle_and_line(tmp_path):
    text = replace(VALID, "[material]", "line = { length = 1.0, n = 4, height = 0.1 }\n[material]")
    message = error_of(tmp_path, text)
    assert message.startswith("mesh:")
    assert "rectangle and line" in message


def test_no_mesh_shape(tmp_path):
    text = replace(VALID, "rectangle = { length = 0.5, height = 0.05, nx = 4, ny = 1 }\n", "")
    message = error_of(tmp_path, text)
    assert message.startswith("mesh:")
    assert "rectangle, line, file" in message and "none given" in message


def test_beam_element_with_rectangle(tmp_path):
    message = error_of(tmp_path, replace(VALID, 'element = "2432"', 'element = "1222"'))
    assert message.startswith("mesh.rectangle:") and "1222" in message


def test_line_with_plane_element(tmp_path):
    text = replace(
        VALID,
        "rectangle = { length = 0.5, height = 0.05, nx = 4, ny = 1 }",
        "line = { length = 2.0, n = 16, height = 0.1 }",
    )
    assert error_of(tmp_path, text).startswith("mesh.line:")


@pytest.mark.parametrize(
    "old,new,prefix",
    [
        ("nx = 4", "nx = 4.5", "mesh.rectangle.nx = 4.5: must be an integer"),
        ("nx = 4", 'nx = "4"', 'mesh.rectangle.nx = "4": must be an integer'),
        ("nx = 4", "nx = 4.0", "mesh.rectangle.nx = 4.0: must be an integer"),
        ("nx = 4", "nx = true", "mesh.rectangle.nx = true: must be an integer"),
        ("nx = 4", "nx = 0", "mesh.rectangle.nx = 0: must be >= 1"),
        ("force = [0.0, -0.0125]", "force = [1]", "load.0.force = [1]: must be a list of 2"),
        ("force = [0.0, -0.0125]", "force = [1, 2, 3]", "load.0.force = [1, 2, 3]:"),
        ("force = [0.0, -0.0125]", 'force = [1, "2"]', 'load.0.force = [1, "2"]:'),
        ("E = 2.0e6", 'E = "big"', 'material.E = "big": must be a number'),
        ("E = 2.0e6", "E = false", "material.E = false: must be a number"),
        ("tip = [0.5, 0.025]", "tip = 0.5", "probes.tip = 0.5: must be a list of 2"),
        ("load_steps = 5", "load_steps = 0", "analysis.load_steps = 0: must be >= 1"),
        (
            "tolerance = 1e-8",
            "tolerance = 1.0",
            "analysis.tolerance = 1.0: must satisfy 0 < tolerance < 1",
        ),
        ('title = "cantilever"', "title = 3", "title = 3: must be a string"),
        ('type = "static"', 'type = "modal"', 'analysis.type = "modal": must be one of'),
        (
            "rectangle = { length = 0.5, height = 0.05, nx = 4, ny = 1 }",
            "rectangle = 3",
            "mesh.rectangle = 3: must be a table",
        ),
    ],
)
def test_wrong_types_and_ranges(tmp_path, old, new, prefix):
    message = error_of(tmp_path, replace(VALID, old, new))
    assert message.startswith(prefix)


def test_probe_name_must_be_identifier(tmp_path):
    message = error_of(tmp_path, replace(VALID, "tip = [", '"tip-1" = ['))
    assert message.startswith("probes.tip-1:") and "identifier" in message


def test_support_with_both_on_and_at(tmp_path):
    text = replace(VALID, 'on = "left"\nfix = "clamp"', 'on = "left"\nat = [0, 0]\nfix = "clamp"')
    message = error_of(tmp_path, text)
    assert message.startswith("support.0:") and "on and at" in message


def test_support_with_neither_on_nor_at(tmp_path):
    text = replace(VALID, 'on = "left"\nfix = "clamp"', 'fix = "clamp"')
    assert error_of(tmp_path, text).startswith("support.0: exactly one of on, at")


def test_support_fix_unknown(tmp_path):
    message = error_of(tmp_path, replace(VALID, 'fix = "clamp"', 'fix = "glue"'))
    assert message.startswith('support.0.fix = "glue": must be one of')


def test_support_fix_missing(tmp_path):
    message = error_of(tmp_path, replace(VALID, 'on = "left"\nfix = "clamp"', 'on = "left"'))
    assert message.startswith("support.0.fix:") and "missing" in message


def test_load_with_two_kinds(tmp_path):
    text = replace(VALID, "gravity = [0.0, -9.81]", "gravity = [0.0, -9.81]\nforce = [1, 0]")
    message = error_of(tmp_path, text)
    assert message.startswith("load.2:") and "force and gravity" in message


def test_load_with_no_kind(tmp_path):
    text = replace(VALID, "gravity = [0.0, -9.81]", "at = [0, 0]")
    assert error_of(tmp_path, text).startswith("load.2: exactly one of force, traction, gravity")


def test_load_with_key_of_another_kind(tmp_path):
    text = replace(VALID, 'on = "right"\ntraction', 'on = "right"\nat = [0, 0]\ntraction')
    assert error_of(tmp_path, text) == "load.1.at: not allowed together with traction"


def test_force_without_point(tmp_path):
    text = replace(VALID, "at = [0.5, 0.0]\nforce", "force")
    message = error_of(tmp_path, text)
    assert message.startswith("load.0.at:") and "missing" in message


def test_gravity_without_density(tmp_path):
    message = error_of(tmp_path, replace(VALID, "density = 7800\n", ""))
    assert message.startswith("material.density:") and "load.2" in message


# -------------------------------------------------------------------------------- overrides


@pytest.mark.parametrize(
    "text,key,value",
    [
        ("mesh.rectangle.nx=8", ["mesh", "rectangle", "nx"], 8),
        ("material.E = 3e6", ["material", "E"], 3e6),
        ("mesh.element=2432", ["mesh", "element"], 2432),
        ('mesh.element="2432"', ["mesh", "element"], "2432"),
        ("support.0.fix=pin", ["support", "0", "fix"], "pin"),
        ("load.1.force=[0,-1]", ["load", "1", "force"], [0, -1]),
        ("title=My beam", ["title"], "My beam"),
        ("title=", ["title"], ""),
        ("analysis.tolerance=1e-6", ["analysis", "tolerance"], 1e-6),
    ],
)
def test_parse_override(text, key, value):
    assert parse_override(text) == (key, value)


@pytest.mark.parametrize("text", ["mesh.rectangle.nx", "=3", "mesh..nx=3", "mesh.=3"])
def test_parse_override_bad_syntax(text):
    with pytest.raises(InputError) as info:
        parse_override(text)
    assert repr(text) in str(info.value)


def test_override_without_equals_in_load_scene(tmp_path):
    message = error_of(tmp_path, VALID, ["mesh.rectangle.nx"])
    assert "mesh.rectangle.nx" in message and "KEY=VALUE" in message


def test_override_nested_numeric(tmp_path):
    scene = load_scene(write(tmp_path, VALID), ["mesh.rectangle.nx=8", "material.nu=0.2"])
    assert scene.mesh.rectangle.nx == 8
    assert scene.material.nu == 0.2
    assert scene.raw["mesh"]["rectangle"]["nx"] == 8


def test_override_string(tmp_path):
    scene = load_scene(write(tmp_path, VALID), ["title=bent beam", 'support.1.fix="x"'])
    assert scene.title == "bent beam"
    assert scene.supports[1].fix == "x"


def test_override_element_code_integer(tmp_path):
    scene = load_scene(write(tmp_path, VALID), ["mesh.element=2312"])
    assert scene.mesh.element == "2312"


def test_override_creates_unknown_key(tmp_path):
    message = error_of(tmp_path, VALID, ["mesh.rectangle.nz=3"])
    assert message == "unknown key 'mesh.rectangle.nz'; mesh.rectangle takes length, height, nx, ny"
    message = error_of(tmp_path, VALID, ["solver.method=newton"])
    assert message.startswith("unknown key 'solver'; a scene takes title, mesh, ")


def test_override_creates_section(tmp_path):
    text = replace(MINIMAL, "[analysis]\n", "")
    scene = load_scene(write(tmp_path, text), ["analysis.load_steps=3"])
    assert scene.analysis.load_steps == 3


def test_override_array_of_tables_index(tmp_path):
    scene = load_scene(write(tmp_path, VALID), ["support.0.fix=pin", "load.0.force=[0,-1]"])
    assert scene.supports[0].fix == "pin"
    assert scene.loads[0].force == (0.0, -1.0)


def test_override_appends_array_entry(tmp_path):
    scene = load_scene(write(tmp_path, MINIMAL), ["support.0.on=left", "support.0.fix=clamp"])
    assert [(s.on, s.fix) for s in scene.supports] == [("left", "clamp")]


def test_override_value_is_validated(tmp_path):
    message = error_of(tmp_path, VALID, ["material.nu=0.7"])
    assert message == "material.nu = 0.7: must satisfy -1 < nu < 0.5"
    message = error_of(tmp_path, VALID, ["material.E=nan"])
    assert message.startswith("material.E = nan:")


def test_override_index_errors():
    data = {"support": [{"on": "left"}], "mesh": {"element": "2432"}}
    with pytest.raises(InputError, match=r"^support\.5: index 5 out of range"):
        apply_override(data, "support.5.fix", "pin")
    with pytest.raises(InputError, match=r"^support\.fix: support is an array"):
        apply_override(data, "support.fix", "pin")
    with pytest.raises(InputError, match=r"^mesh\.element\.x: "):
        apply_override(data, ["mesh", "element", "x"], 1)


def test_apply_override_creates_tables():
    data: dict = {}
    apply_override(data, ["a", "b", "c"], 1)
    apply_override(data, "a.b.d", [1, 2])
    apply_override(data, "list.0.x", 2)
    assert data == {"a": {"b": {"c": 1, "d": [1, 2]}}, "list": [{"x": 2}]}


def test_validate_scene_without_file():
    data = {
        "mesh": {"element": "2312", "rectangle": {"length": 1, "height": 1, "nx": 1, "ny": 1}},
        "material": {"E": 1, "nu": 0, "thickness": 1},
        "analysis": {"type": "static"},
    }
    scene = validate_scene(data)
    assert scene.path is None
    assert math.isclose(scene.analysis.tolerance, 1e-10)
