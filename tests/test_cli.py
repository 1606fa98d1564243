"""End-to-end tests of the ``ancf2d`` command line: ``run``, ``elements``, exit codes, messages.

Most cases call :func:`ancf2d.cli.main` in-process (fast; ``capfd`` also catches output written
straight to the file descriptors); a few run ``python -m ancf2d.cli`` as a subprocess, where
exit status, stdout/stderr separation and tracebacks are seen exactly as a user sees them.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _scenes import BEAM_SCENE

import ancf2d
from ancf2d.cli import main
from ancf2d.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "studies" / "scenes" / "small_cantilever.toml"
MESHES = ROOT / "meshes"
CODES = {"2312", "2412", "2332", "2432", "1222"}

#: The small cantilever scene exactly as documented (a frozen copy of the studies file): the
#: core format that must keep validating and running.
CORE_SCENE = """\
# The paper's small cantilever (Sec. 4.1, Table 1): total tip load 0.025 N as two corner forces.
title = "Small cantilever, 2432, n = 8"

[mesh]
element = "2432"
rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }

[material]
E = 2.0e6
nu = 0.3
thickness = 0.01

[[support]]
on = "left"
fix = "clamp"

[[load]]
at = [0.5, 0.0]
force = [0.0, -0.0125]

[[load]]
at = [0.5, 0.05]
force = [0.0, -0.0125]

[analysis]
type = "static"
load_steps = 1
tolerance = 1e-10

[probes]
tip = [0.5, 0.025]
"""

#: Tip deflection of the small cantilever (paper, Table 1), m.
TIP_UY = -0.005030

MATERIAL = """\
[material]
E = 2.0e6
nu = 0.3
thickness = 0.01
"""

SUPPORT = """\
[[support]]
on = "left"
fix = "clamp"
"""


def _scene(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _variant(old, new):
    """The core scene with one piece of text replaced (which must be there)."""
    assert old in CORE_SCENE, old
    return CORE_SCENE.replace(old, new, 1)


def _run(capfd, *argv):
    """``main(argv)`` in-process: (exit status, stdout, stderr)."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse errors, --help, --version
        status = exc.code
    out, err = capfd.readouterr()
    return status, out, err


def _run_json(capfd, *argv):
    status, out, err = _run(capfd, "run", *argv, "--json")
    assert status == 0, err
    assert err == ""
    return json.loads(out)


def _subprocess(*argv, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "ancf2d.cli", *map(str, argv)], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def _tip(results):
    return np.array(results["probes"]["tip"]["displacement"])


# ------------------------------------------------------------------------------------------
# 1. the small cantilever: JSON, summary, output file
# ------------------------------------------------------------------------------------------


def _check_small_results(results):
    assert results["version"] == 1
    assert results["element"] == "2432"
    assert isinstance(results["dofs"], int) and not isinstance(results["dofs"], bool)
    assert results["dofs"] == 9 * 2 * 6 == 108
    assert results["analysis"] == "static"
    tip = results["probes"]["tip"]
    assert tip["reference"] == [0.5, 0.025]
    assert set(tip) >= {"reference", "position", "displacement"}
    assert len(tip["position"]) == 2 and len(tip["displacement"]) == 2
    np.testing.assert_allclose(tip["position"],
                               np.add(tip["reference"], tip["displacement"]), atol=1e-15)
    stats = results["stats"]
    assert set(stats) >= {"newton_iterations", "load_steps", "wall_time_s"}
    assert isinstance(stats["newton_iterations"], int) and stats["newton_iterations"] >= 1
    assert isinstance(stats["load_steps"], int) and stats["load_steps"] >= 1
    assert isinstance(stats["wall_time_s"], float) and stats["wall_time_s"] >= 0.0
    uy = tip["displacement"][1]
    assert abs(uy - TIP_UY) <= 0.01 * abs(TIP_UY), uy


def test_small_cantilever_json_subprocess(tmp_path):
    out = tmp_path / "out.json"
    proc = _subprocess("run", SMALL, "--json", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    results = json.loads(proc.stdout)  # stdout is only the JSON document
    _check_small_results(results)
    assert json.loads(out.read_text()) == results  # -o writes the same JSON
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]  # no temp files left


def test_small_cantilever_summary(capfd, tmp_path):
    out = tmp_path / "sub" / "out.json"
    status, stdout, err = _run(capfd, "run", SMALL, "-o", out)
    assert status == 0, err
    assert err == ""
    assert "2432" in stdout and "108 DOF" in stdout and "tip" in stdout
    assert stdout.startswith("Small cantilever, 2432, n = 8\n")
    with pytest.raises(json.JSONDecodeError):
        json.loads(stdout)
    _check_small_results(json.loads(out.read_text()))
    assert [p.name for p in out.parent.iterdir()] == ["out.json"]


def test_console_script_runs(tmp_path):
    script = Path(sys.executable).parent / "ancf2d"
    if not script.exists():
        pytest.skip("console script not installed next to this interpreter")
    proc = subprocess.run([str(script), "run", str(SMALL), "--json"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    _check_small_results(json.loads(proc.stdout))


def test_console_entry_pauses_the_collector_and_freezes_what_is_left(monkeypatch):
    """The console script and ``python -m ancf2d`` run :func:`ancf2d.cli.console`: main with
    the collector off while it starts, then the objects left frozen so that the shutdown does
    not walk them."""
    import gc

    from ancf2d import cli
    from ancf2d.scene import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["ancf2d"] == "ancf2d.cli:console"
    assert "console()" in (ROOT / "src" / "ancf2d" / "__main__.py").read_text()
    calls = []
    monkeypatch.setattr(gc, "isenabled", lambda: True)
    for name in ("disable", "enable", "freeze"):
        monkeypatch.setattr(gc, name, lambda name=name: calls.append(name))
    monkeypatch.setattr(gc, "set_threshold", lambda *t: calls.append(("threshold", t)))

    def command(argv=None):  # a command other than run resumes the collector before it starts
        calls.append(("main", argv))
        cli.resume_collector()
        return 3

    monkeypatch.setattr(cli, "main", command)
    assert cli.console(["elements"]) == 3
    assert calls == ["disable", ("main", ["elements"]), "freeze",
                     ("threshold", cli.GC_THRESHOLDS), "enable", "freeze"]
    assert cli.GC_THRESHOLDS[0] > 700  # CPython's default young generation


_COLLECTOR_DURING_RUN = """
import gc, json, sys
import ancf2d.problem as front
from ancf2d import cli

seen = {}
build = front.problem_from_scene


def spied(*args, **options):
    seen["set-up"] = gc.isenabled()
    problem = build(*args, **options)
    solve = problem.solve

    def solving(*args, **options):
        seen["solve"], seen["thresholds"] = gc.isenabled(), list(gc.get_threshold())
        return solve(*args, **options)

    problem.solve = solving
    return problem


front.problem_from_scene = spied
status = cli.console(["run", sys.argv[1], "--json"])
print(json.dumps({**seen, "status": status}), file=sys.stderr)
"""


def test_run_sets_up_without_collections_and_solves_with_them(tmp_path):
    """``ancf2d run`` builds its problem with the collector off (~50 ms of collections of the
    start's long-lived objects) and solves with it on again, at the console's thresholds."""
    from ancf2d import cli

    scene = tmp_path / "beam.toml"
    scene.write_text(BEAM_SCENE)
    run = subprocess.run([sys.executable, "-c", _COLLECTOR_DURING_RUN, str(scene)],
                         capture_output=True, text=True, timeout=600)
    seen = json.loads(run.stderr.strip().splitlines()[-1])
    assert seen == {"set-up": False, "solve": True, "thresholds": list(cli.GC_THRESHOLDS),
                    "status": 0}
    assert json.loads(run.stdout)["stats"]["newton_iterations"] > 0


# ------------------------------------------------------------------------------------------
# 2. overrides and every element code
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("overrides", "element", "dofs"), [
    (["mesh.rectangle.nx=4"], "2432", 5 * 2 * 6),
    (["mesh.element=2412"], "2412", 9 * 2 * 2),
    (["mesh.element=2332"], "2332", 9 * 2 * 6),
    (["mesh.element=2312"], "2312", 9 * 2 * 2),
    (["mesh.element=2412", "mesh.rectangle.nx=4", "mesh.rectangle.ny=2"], "2412", 5 * 3 * 2),
])
def test_set_overrides_element_and_mesh(capfd, overrides, element, dofs):
    args = [a for o in overrides for a in ("--set", o)]
    results = _run_json(capfd, SMALL, *args)
    assert results["element"] == element
    assert results["dofs"] == dofs
    assert np.all(np.isfinite(_tip(results)))
    assert _tip(results)[1] < 0.0  # bends down under the downward load


def test_triangle_elements_on_rectangle_use_triangles(capfd):
    for code in ("2332", "2312"):
        results = _run_json(capfd, SMALL, "--set", f"mesh.element={code}")
        assert results["mesh"] == {"cells": 16, "nodes": 18}


def test_2332_on_unstructured_triangle_file(capfd, tmp_path):
    text = _variant('element = "2432"\nrectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }',
                    f'element = "2332"\nfile = "{MESHES / "cantilever_tri_unstructured.msh"}"')
    results = _run_json(capfd, _scene(tmp_path, text))
    assert results["element"] == "2332"
    assert results["mesh"]["cells"] == 410
    assert results["dofs"] == 6 * results["mesh"]["nodes"]
    uy = _tip(results)[1]
    assert abs(uy - TIP_UY) <= 0.05 * abs(TIP_UY), uy


#: Tip load of the 1222 beam for p = P L^2 / (EI) = 1: EI = E t h^3 / 12, N.
BEAM_P = 2.0e6 * 0.01 * 0.05**3 / 12.0 / 0.5**2


def _beam_scene(n=8):
    length, height, E, thickness = 0.5, 0.05, 2.0e6, 0.01
    return f"""\
[mesh]
element = "1222"
line = {{ length = {length!r}, n = {n}, height = {height!r} }}

[material]
E = {E!r}
nu = 0.3
thickness = {thickness!r}

[[support]]
on = "left"
fix = "clamp"

[[load]]
at = [0.5, 0.0]
force = [0.0, {-BEAM_P!r}]

[analysis]
load_steps = 5

[probes]
tip = [0.5, 0.0]
"""


def test_1222_beam_matches_extensible_elastica(capfd, tmp_path):
    assert math.isclose(BEAM_P, 0.8333333, rel_tol=1e-6)
    results = _run_json(capfd, _scene(tmp_path, _beam_scene(8)))
    assert results["element"] == "1222"
    assert results["dofs"] == 9 * 4
    ux, uy = _tip(results)
    length = 0.5
    assert abs(-uy / length - 0.3018849674) <= 1e-4
    assert abs(-ux / length - 0.0562288323) <= 1e-4


# ------------------------------------------------------------------------------------------
# 3. Gmsh file scene = structured rectangle
# ------------------------------------------------------------------------------------------

_TRACTION = ('[[load]]\nat = [0.5, 0.0]\nforce = [0.0, -0.0125]\n\n'
             '[[load]]\nat = [0.5, 0.05]\nforce = [0.0, -0.0125]\n',
             '[[load]]\non = "right"\ntraction = [0.0, -5.0]\n')


@pytest.mark.parametrize("traction", [False, True], ids=["corner-forces", "traction-right"])
def test_gmsh_quads_match_structured_rectangle(capfd, tmp_path, traction):
    rectangle = CORE_SCENE if not traction else _variant(*_TRACTION)
    from_file = rectangle.replace(
        "rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }",
        f'file = "{MESHES / "cantilever_quads_8x1.msh"}"')
    assert from_file != rectangle
    a = _run_json(capfd, _scene(tmp_path, rectangle, "rectangle.toml"))
    b = _run_json(capfd, _scene(tmp_path, from_file, "file.toml"))
    assert a["dofs"] == b["dofs"] == 108
    assert a["mesh"] == b["mesh"]
    ta, tb = _tip(a), _tip(b)
    assert np.linalg.norm(tb - ta) <= 1e-9 * np.linalg.norm(ta), (ta, tb)


# ------------------------------------------------------------------------------------------
# 4. bad input: exit 2, one "error: " line naming the culprit, nothing else
# ------------------------------------------------------------------------------------------


def _no_supports():
    return _variant(SUPPORT + "\n", "")


def _garbage_mesh(tmp_path):
    (tmp_path / "garbage.msh").write_bytes(bytes(range(256)) * 4)
    return _variant("rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }",
                    'file = "garbage.msh"')


BAD_SCENES = {
    # name: (scene text or a function of tmp_path, --set overrides, substrings of the message)
    "toml-syntax": ("[mesh\nelement = 2432\n", [], ["scene.toml", "invalid TOML", "line 1"]),
    "unknown-top-key": ('colour = "red"\n' + CORE_SCENE, [], ["unknown key 'colour'"]),
    "unknown-nested-key": (_variant("ny = 1 }", "ny = 1, nz = 2 }"), [],
                           ["unknown key 'mesh.rectangle.nz'"]),
    "unknown-support-key": (_variant('fix = "clamp"\n', 'fix = "clamp"\nfixed = true\n'), [],
                            ["unknown key 'support.0.fixed'"]),
    "missing-material": (_variant(MATERIAL, ""), [], ["missing section [material]"]),
    "nu-0.5": (_variant("nu = 0.3", "nu = 0.5"), [], ["material.nu = 0.5"]),
    "nu-minus-1": (_variant("nu = 0.3", "nu = -1.0"), [], ["material.nu = -1.0"]),
    "E-0": (_variant("E = 2.0e6", "E = 0"), [], ["material.E = 0"]),
    "thickness-negative": (_variant("thickness = 0.01", "thickness = -1"), [],
                           ["material.thickness = -1"]),
    "density-0": (_variant("thickness = 0.01", "thickness = 0.01\ndensity = 0"), [],
                  ["material.density = 0"]),
    "element-2442": (_variant('element = "2432"', 'element = "2442"'), [],
                     ["mesh.element", "2442"]),
    "quad-element-tri-mesh": (
        _variant("rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }",
                 f'file = "{MESHES / "cantilever_tri_8x2.msh"}"'), [],
        ["2432", "triangle", "cantilever_tri_8x2.msh"]),
    "missing-mesh-file": (
        _variant("rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }",
                 'file = "no_such_mesh.msh"'), [], ["mesh.file", "no_such_mesh.msh"]),
    "garbage-mesh-file": (_garbage_mesh, [], ["garbage.msh", "cannot read mesh file"]),
    "unknown-boundary": (_variant('on = "left"', 'on = "west"'), [], ["support.0.on", "west"]),
    "load-outside": (_variant("at = [0.5, 0.0]", "at = [0.6, 0.0]"), [],
                     ["load.0.at = [0.6, 0.0]", "outside"]),
    "probe-outside": (_variant("tip = [0.5, 0.025]", "tip = [0.5, 0.2]"), [],
                      ["probes.tip = [0.5, 0.2]", "outside"]),
    "no-supports": (_no_supports(), [], ["not held"]),
    "slider-only": (_variant('fix = "clamp"', 'fix = "x"'), [], ["not held"]),
    "set-syntax": (CORE_SCENE, ["foo"], ["'foo'", "KEY=VALUE"]),
    "set-nx-0": (CORE_SCENE, ["mesh.rectangle.nx=0"], ["mesh.rectangle.nx = 0"]),
    "set-unknown-key": (CORE_SCENE, ["mesh.rectangle.nz=2"], ["unknown key 'mesh.rectangle.nz'"]),
}


def _check_input_error(status, out, err, expected, output_dir, json_mode=True):
    assert status == 2, (status, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert err.endswith("\n")
    assert lines[0].startswith("error: "), err
    for text in expected:
        assert text in lines[0], (text, lines[0])
    if json_mode:
        assert out == ""
    assert list(output_dir.iterdir()) == []  # neither out.json nor a temporary file


@pytest.mark.parametrize("case", list(BAD_SCENES))
def test_bad_input(capfd, tmp_path, case):
    text, overrides, expected = BAD_SCENES[case]
    if callable(text):
        text = text(tmp_path)
    scene = _scene(tmp_path, text)
    output_dir = tmp_path / "results"
    output_dir.mkdir()
    args = [a for o in overrides for a in ("--set", o)]
    status, out, err = _run(capfd, "run", scene, "--json", *args, "-o", output_dir / "out.json")
    _check_input_error(status, out, err, expected, output_dir)


def test_bad_input_without_json_prints_nothing_on_stdout(capfd, tmp_path):
    output_dir = tmp_path / "results"
    output_dir.mkdir()
    status, out, err = _run(capfd, "run", SMALL, "--set", "material.nu=0.5",
                            "-o", output_dir / "out.json")
    _check_input_error(status, out, err, ["material.nu = 0.5"], output_dir, json_mode=False)


def test_missing_scene_file(capfd, tmp_path):
    output_dir = tmp_path / "results"
    output_dir.mkdir()
    status, out, err = _run(capfd, "run", tmp_path / "nothere.toml", "--json",
                            "-o", output_dir / "out.json")
    _check_input_error(status, out, err, ["nothere.toml", "not found"], output_dir)


def test_unknown_option(capfd, tmp_path):
    status, out, err = _run(capfd, "run", SMALL, "--json", "--bogus",
                            "-o", tmp_path / "out.json")
    _check_input_error(status, out, err, ["--bogus"], tmp_path)


@pytest.mark.parametrize(("case", "argv"), [
    ("toml-syntax", None),
    ("garbage-mesh-file", None),
    ("set-syntax", None),
    ("unknown-option", ["--bogus"]),
])
def test_bad_input_subprocess(tmp_path, case, argv):
    output_dir = tmp_path / "results"
    output_dir.mkdir()
    if argv is None:
        text, overrides, expected = BAD_SCENES[case]
        if callable(text):
            text = text(tmp_path)
        scene = _scene(tmp_path, text)
        argv = [a for o in overrides for a in ("--set", o)]
    else:
        scene, expected = SMALL, argv
    proc = _subprocess("run", scene, "--json", *argv, "-o", output_dir / "out.json")
    _check_input_error(proc.returncode, proc.stdout, proc.stderr, expected, output_dir)


# ------------------------------------------------------------------------------------------
# 5. solver failure: exit 3
# ------------------------------------------------------------------------------------------

_FAILING = ["--set", "analysis.max_iterations=1", "--set", "analysis.load_steps=1",
            "--set", "load.0.force=[0.0, -1e4]", "--set", "load.1.force=[0.0, -1e4]"]


def _check_solver_error(status, out, err, output_dir):
    assert status == 3, (status, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert "last converged" in lines[0]
    assert out == ""
    assert list(output_dir.iterdir()) == []


def test_solver_failure_exit_3(capfd, tmp_path):
    status, out, err = _run(capfd, "run", SMALL, "--json", *_FAILING, "-o", tmp_path / "out.json")
    _check_solver_error(status, out, err, tmp_path)


def test_solver_failure_exit_3_subprocess(tmp_path):
    proc = _subprocess("run", SMALL, "--json", *_FAILING, "-o", tmp_path / "out.json")
    _check_solver_error(proc.returncode, proc.stdout, proc.stderr, tmp_path)


# ------------------------------------------------------------------------------------------
# 6. --help, --version, elements
# ------------------------------------------------------------------------------------------


def test_help_subprocess():
    proc = _subprocess("--help")
    assert proc.returncode == 0, proc.stderr
    assert "usage: ancf2d" in proc.stdout
    assert "run" in proc.stdout and "elements" in proc.stdout


def test_run_help(capfd):
    status, out, err = _run(capfd, "run", "--help")
    assert status == 0
    for option in ("--json", "--set", "--output"):
        assert option in out


def test_version(capfd):
    status, out, err = _run(capfd, "--version")
    assert status == 0
    assert out.strip() == f"ancf2d {ancf2d.__version__}"


def test_version_subprocess():
    proc = _subprocess("--version")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"ancf2d {ancf2d.__version__}"


def test_elements_lists_the_five_codes(capfd):
    status, out, err = _run(capfd, "elements")
    assert status == 0, err
    assert err == ""
    lines = out.splitlines()
    assert len(lines) == 5
    assert {line.split()[0] for line in lines} == CODES


def test_no_command_is_an_input_error(capfd):
    status, out, err = _run(capfd)
    assert status == 2
    assert err.startswith("error: ") and len(err.splitlines()) == 1


# ------------------------------------------------------------------------------------------
# 7. backward compatibility of the core scene format
# ------------------------------------------------------------------------------------------


def test_core_scene_format_still_validates_and_runs(capfd, tmp_path):
    path = _scene(tmp_path, CORE_SCENE, "small_cantilever.toml")
    scene = load_scene(path)
    assert scene.title == "Small cantilever, 2432, n = 8"
    assert scene.mesh.element == "2432"
    assert (scene.mesh.rectangle.nx, scene.mesh.rectangle.ny) == (8, 1)
    assert len(scene.supports) == 1 and len(scene.loads) == 2
    assert scene.analysis.type == "static" and scene.analysis.load_steps == 1
    assert dict(scene.probes) == {"tip": (0.5, 0.025)}
    _check_small_results(_run_json(capfd, path))



# -- ancf2d advise through the command line ------------------------------------------------
def test_advise_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "chosen.toml"
    status = main(["advise", str(SMALL), "--tol", "1e-2", "--json",
                   "--write", str(out), "--max-time", "60"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    report = json.loads(captured.out)
    assert report["tol"] == 1e-2 and report["probe"] == "tip"
    chosen = report["chosen"]
    assert chosen["estimated_error"] <= 1e-2 and chosen["element"] in {"2432", "2332", "1222"}
    assert main(["run", str(out), "--json"]) == 0  # the written scene runs


def test_advise_bad_tolerance_exits_2(capsys):
    status = main(["advise", str(SMALL), "--tol", "2"])
    err = capsys.readouterr().err
    assert status == 2 and err.startswith("error: ") and err.count("\n") == 1 and "tol" in err


def test_advise_nothing_within_budget_exits_3(capsys):
    status = main(["advise", str(SMALL), "--tol", "1e-9", "--max-dofs", "40",
                   "--json"])
    assert status == 3
