"""The Python front door: the public API, scenes that replace keys, results as arrays, failures
that keep their state, and the README's scripting examples run as they stand."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ancf2d
from ancf2d import InputError, Problem, Result, Scene, SolverError, load_scene, problem_from_scene
from ancf2d import solve as solve_scene
from ancf2d.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"
CANTILEVER = SCENES / "small_cantilever.toml"
PENDULUM = SCENES / "pendulum.toml"


def readme_blocks():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Scripting"):]
    section = section[:section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_the_public_api_is_explicit_and_complete():
    expected = {"InputError", "Problem", "Result", "Scene", "SolverError", "__version__",
                "load_scene", "problem_from_scene", "solve", "sweep"}
    assert set(ancf2d.__all__) == expected
    for name in ancf2d.__all__:
        assert getattr(ancf2d, name) is not None
    with pytest.raises(AttributeError):
        ancf2d.no_such_name  # noqa: B018


def test_importing_the_package_loads_no_solver():
    code = ("import sys, ancf2d; heavy = [m for m in ('numba', 'scipy', 'skfem', 'ancf2d.model')"
            " if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_readme_scripting_study_runs_and_gives_table_1(capsys):
    study, failure = readme_blocks()
    exec(compile(study, "README scripting", "exec"), {"__name__": "readme"})  # noqa: S102
    rows = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    assert [int(row[0]) for row in rows] == [1, 2, 4, 8, 16]
    deflection = {int(row[0]): -float(row[2]) for row in rows}
    # Table 1 of this model (studies/table1_small_cantilever.py, README): 2432, ny = 1
    assert deflection[1] == pytest.approx(0.00470042, abs=1e-8)
    assert deflection[8] == pytest.approx(0.00498743, abs=1e-8)
    assert all(deflection[a] < deflection[b] for a, b in [(1, 2), (2, 4), (4, 8), (8, 16)])


def test_readme_failure_example_keeps_the_trajectory(capsys):
    _, failure = readme_blocks()
    exec(compile(failure, "README failure", "exec"), {"__name__": "readme"})  # noqa: S102
    match = re.fullmatch(r"blew up at t = ([0-9.]+) s; (\d+) samples kept\n",
                         capsys.readouterr().out)
    assert match and 0.0 < float(match.group(1)) < 0.2 and int(match.group(2)) >= 1


def test_python_m_ancf2d_is_the_command_line():
    out = subprocess.run([sys.executable, "-m", "ancf2d", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"ancf2d {ancf2d.__version__}"


# -- scenes ---------------------------------------------------------------------------------
def test_scene_replace_returns_a_new_validated_scene():
    scene = load_scene(CANTILEVER)
    finer = scene.replace("mesh.rectangle.nx", 16)
    assert finer.mesh.rectangle.nx == 16 and scene.mesh.rectangle.nx == 8
    assert finer.replace({"mesh.rectangle.ny": 2, "material.nu": 0.25}).material.nu == 0.25
    with pytest.raises(InputError, match=r"mesh\.rectangle\.nx = 0"):
        scene.replace("mesh.rectangle.nx", 0)
    with pytest.raises(InputError, match="unknown key 'mesh.rectangle.nz'"):
        scene.replace("mesh.rectangle.nz", 2)
    assert Scene.from_dict(scene.source, scene.path) == scene


def test_replace_switches_the_analysis_type_and_drops_what_it_does_not_take():
    scene = load_scene(CANTILEVER)
    relaxed = scene.replace("analysis.type", "relaxation")
    assert relaxed.analysis.type == "relaxation"
    assert relaxed.notes == ('dropped analysis.load_steps (not taken by analysis.type = '
                             '"relaxation")',)
    assert relaxed.analysis.tolerance == scene.analysis.tolerance  # shared keys are kept
    dynamic = scene.replace({"analysis.type": "dynamic", "analysis.t_end": 0.01,
                             "material.density": 7800.0})
    assert dynamic.analysis.tolerance == scene.analysis.tolerance  # given, so kept
    assert dynamic.analysis.max_iterations == 25  # defaults of the new type apply
    back = relaxed.replace("analysis.type", "static")
    assert back.analysis.load_steps == 10 and back.notes == ()


def test_replace_switches_the_mesh_source(tmp_path):
    scene = load_scene(CANTILEVER)
    mesh = ROOT / "meshes" / "cantilever_quads_8x1.msh"
    from_file = scene.replace("mesh.file", str(mesh))
    assert from_file.mesh.file == mesh and from_file.mesh.rectangle is None
    assert from_file.notes == (f"dropped mesh.rectangle (not taken by mesh.file = "
                               f"{str(mesh)!r})".replace("'", '"'),)
    with pytest.raises(InputError, match="exactly one of"):
        from_file.without("mesh.file")


def test_replace_switches_a_load_kind():
    scene = load_scene(CANTILEVER)
    traction = scene.replace({"load.0.traction": [0.0, -1.0], "load.0.on": "right"})
    assert traction.loads[0].kind == "traction"
    assert any("dropped load.0.force" in note for note in traction.notes)
    assert any("dropped load.0.at" in note for note in traction.notes)


def test_cli_set_switches_a_variant_with_a_note(capsys):
    assert main(["run", str(CANTILEVER), "--json", "--set", "analysis.type=relaxation"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["analysis"] == "relaxation"
    assert captured.err == ('note: dropped analysis.load_steps (not taken by analysis.type = '
                            '"relaxation")\n')


# -- results ---------------------------------------------------------------------------------
def test_result_is_arrays_and_to_json_is_the_cli_json(capsys):
    scene = load_scene(CANTILEVER)
    result = solve_scene(scene)
    assert isinstance(result, Result) and result.completed and result.load_factor == 1.0
    tip = result.probes["tip"]
    assert isinstance(tip.displacement, np.ndarray) and tip.displacement.shape == (2,)
    np.testing.assert_array_equal(tip.position, tip.reference + tip.displacement)
    assert result.displacement.shape == (result.dofs,)
    assert main(["run", str(CANTILEVER), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    mine = json.loads(json.dumps(result.to_json()))
    for data in (cli, mine):
        data["stats"].pop("wall_time_s"), data["stats"].pop("setup_s")
    assert mine == cli
    assert mine["ancf2d_version"] == ancf2d.__version__
    assert mine["scene"] == scene.raw and mine["scene"]["mesh"]["rectangle"]["nx"] == 8
    assert 0.0 <= mine["stats"]["relative_residual"] <= 1e-10


def test_result_field_evaluates_anywhere_and_agrees_with_the_probes():
    result = solve_scene(load_scene(CANTILEVER))
    tip = result.probes["tip"]
    field = result.field([tip.reference, [0.25, 0.025]])
    np.testing.assert_array_equal(field.displacement[0], tip.displacement)
    assert -tip.displacement[1] > -field.displacement[1, 1] > 0  # the middle moves less
    with pytest.raises(InputError, match="outside"):
        result.field([2.0, 0.0])


def test_dynamic_result_has_series_and_energies_without_negative_zeros(capsys):
    scene = load_scene(PENDULUM, ["analysis.t_end=0.05"])
    result = solve_scene(scene)
    assert result.t.shape == (6,) and result.displacement.shape == (6, result.dofs)
    assert result.probes["A"].displacement.shape == (6, 2)
    np.testing.assert_array_equal(result.energy["t"], result.t)
    np.testing.assert_array_equal(result.field(result.probes["A"].reference).displacement[:, 0],
                                  result.probes["A"].displacement)
    text = json.dumps(result.to_json())
    assert "-0.0," not in text and "-0.0]" not in text
    assert main(["run", str(PENDULUM), "--json", "--set", "analysis.t_end=0.05"]) == 0
    cli = json.loads(capsys.readouterr().out)
    mine = json.loads(text)
    for data in (cli, mine):
        data["stats"].pop("wall_time_s"), data["stats"].pop("setup_s")
    assert mine == cli


def test_to_pyvista_is_the_subdivided_vtk_mesh():
    pytest.importorskip("pyvista")
    result = solve_scene(load_scene(CANTILEVER))
    grid = result.to_pyvista(subdivide=2)
    assert grid.n_cells == 8 * 4 and grid.n_points == 8 * 9
    assert {"displacement", "von_mises", "cauchy_stress"} <= set(grid.point_data)


# -- problems and failures -------------------------------------------------------------------
def test_problem_from_scene_owns_its_solver():
    problem = problem_from_scene(load_scene(CANTILEVER))
    assert isinstance(problem, Problem) and problem.analysis == "static"
    assert problem.trajectory is None and problem.setup_s > 0
    result = problem.solve()
    assert problem.stats.newton_iterations == result.stats["newton_iterations"] > 0
    transient = problem_from_scene(load_scene(PENDULUM, ["analysis.t_end=0.02"]))
    transient.solve()
    assert transient.trajectory.t[-1] == pytest.approx(0.02)


def test_a_static_failure_keeps_the_last_converged_state():
    scene = load_scene(CANTILEVER, ["load.0.force=[0, -200]", "analysis.load_steps=2",
                                    "analysis.max_iterations=4"])
    with pytest.raises(SolverError) as caught:
        solve_scene(scene)
    error = caught.value
    assert error.result is not None and not error.result.completed
    assert 0.0 < error.load_factor < 1.0 and error.result.load_factor == error.load_factor
    assert error.result.stats["cutbacks"] > 0
    # the kept state is an equilibrium at that load factor
    problem = problem_from_scene(scene)
    z = problem.elimination.restrict(error.result.displacement)
    residual = problem.solver.residual(z, error.load_factor)
    load = problem.elimination.reduce_vector(problem.external_force)
    assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(load)
    assert np.linalg.norm(problem.solver.residual(z, 1.0)) > 0.1 * np.linalg.norm(load)


def test_a_dynamic_failure_keeps_the_trajectory_and_the_time():
    scene = load_scene(PENDULUM, ["analysis.integrator='central-difference'", "analysis.dt=0.01",
                                  "analysis.t_end=0.2"])
    with pytest.raises(SolverError) as caught:
        solve_scene(scene)
    error = caught.value
    partial = error.result
    assert not partial.completed and partial.t[-1] <= error.time < 0.2
    assert partial.displacement.shape == (len(partial.t), partial.dofs)
    assert partial.stats["steps"] > 0 and np.all(np.isfinite(partial.displacement))


def test_scene_keys_become_problems_in_one_module():
    """No module but problem.py builds a solver object from ``scene.analysis`` keys."""
    offenders = []
    for path in [*ROOT.glob("src/ancf2d/**/*.py"), *ROOT.glob("studies/*.py"),
                 *ROOT.glob("benchmarks/*.py")]:
        if path.name == "problem.py":
            continue
        text = path.read_text()
        if re.search(r"\b(Static|Relaxation|Dynamic)Problem\(", text) and "scene.analysis" in text:
            offenders.append(path.relative_to(ROOT))
    assert offenders == []
