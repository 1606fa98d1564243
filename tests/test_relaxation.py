"""Statics by damped dynamic relaxation: agreement with Newton, robustness where a single Newton
step fails, the period estimates, and the command line."""

import json
import math

import numpy as np
import pytest

from ancf2d import problem_from_scene
from ancf2d.cli import main
from ancf2d.errors import SolverError
from ancf2d.scene import ANALYSIS_TYPES, validate_scene
from ancf2d.solvers import relaxation
from ancf2d.solvers.relaxation import RelaxationProblem
from ancf2d.solvers.static import StaticProblem

L, H, B, E = 0.5, 0.05, 0.01, 2.0e6
EI = E * B * H**3 / 12


def strip(nx, total, element="2432"):
    """The paper's cantilever strip, clamped on the left, two corner forces at the free end."""
    return {
        "mesh": {"element": element, "rectangle": {"length": L, "height": H, "nx": nx, "ny": 1}},
        "material": {"E": E, "nu": 0.3, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, 0.0], "force": [0.0, -total / 2]},
                 {"at": [L, H], "force": [0.0, -total / 2]}],
        "analysis": {"type": "static"},
        "probes": {"tip": [L, H / 2]},
    }


def beam(n, total, length=L, height=H, density=None):
    """A 1222 cantilever along x, clamped at the origin, tip force at its end."""
    scene = {
        "mesh": {"element": "1222", "line": {"length": length, "n": n, "height": height}},
        "material": {"E": E, "nu": 0.3, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [length, 0.0], "force": [0.0, -total]}],
        "analysis": {"type": "static"},
        "probes": {"tip": [length, 0.0]},
    }
    if density is not None:
        scene["material"]["density"] = density
    return scene


def build(data):
    problem = problem_from_scene(validate_scene(data))
    return problem.model, problem.elimination, problem.external_force, problem.probe_points


def tip(model, displacement, points):
    return model.displacements(displacement, points)[0]


def newton_tip(data, load_steps=10):
    model, elimination, force, points = build(data)
    problem = StaticProblem(model, elimination, force, load_steps=load_steps)
    return tip(model, problem.solve(), points)


CASES = {
    "small cantilever 2432": (strip(8, 0.025), 1),
    "p = 10 cantilever 2432": (strip(4, 10 * EI / L**2), 10),
    "1222 beam": (beam(8, 0.025), 1),
}


@pytest.mark.parametrize("name", CASES)
def test_relaxation_agrees_with_newton(name):
    data, load_steps = CASES[name]
    expected = newton_tip(data, load_steps)
    model, elimination, force, points = build(data)
    problem = RelaxationProblem(model, elimination, force)
    got = tip(model, problem.solve(), points)
    assert np.linalg.norm(got - expected) <= 1e-6 * np.linalg.norm(expected)
    stats = problem.stats
    assert stats.relative_residual <= 1e-10
    assert 10 < stats.pseudo_time_steps < 300
    assert stats.newton_iterations >= stats.pseudo_time_steps
    assert stats.period_s > 0 and stats.wall_time_s > 0
    assert set(stats.as_dict()) >= {"pseudo_time_steps", "period_s", "newton_iterations",
                                    "wall_time_s", "relative_residual"}


def test_relaxation_converges_where_a_single_newton_step_fails():
    data = strip(4, 50 * EI / L**2)  # p = 50
    model, elimination, force, points = build(data)
    single = StaticProblem(model, elimination, force, load_steps=1, min_step=1.0)
    with pytest.raises(SolverError, match="last converged load factor 0"):
        single.solve()
    expected = newton_tip(data, load_steps=10)
    problem = RelaxationProblem(model, elimination, force)
    got = tip(model, problem.solve(), points)
    assert np.linalg.norm(got - expected) <= 1e-6 * np.linalg.norm(expected)
    assert expected[1] < -0.4  # a large deflection: the tip drops by most of the length


def slender_strip(p):
    """A 2432 strip of 20 x 4 cells with L/h = 50, clamped on the left, a tip force at the
    middle of the free end: p = P L² / EI."""
    length, height = 1.0, 0.02
    return {
        "mesh": {"element": "2432", "rectangle": {"length": length, "height": height,
                                                  "nx": 20, "ny": 4}},
        "material": {"E": E, "nu": 0.3, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [length, height / 2],
                  "force": [0.0, -p * E * B * height**3 / 12 / length**2]}],
        "analysis": {"type": "static"},
        "probes": {"tip": [length, height / 2]},
    }


@pytest.mark.parametrize("p", [1e-3, 1.0])
def test_relaxation_of_a_slender_strip_stops_at_rest_to_round_off(p):
    """Its residual has a floor of ~1e-8 of the load (one ulp of the coordinates moves it that
    much), far above the tolerance 1e-10, at every scale of the load. Relaxation used to stall
    there: a step's tolerance fell below the floor, the step was halved to nothing, and the
    run failed at a relative residual of ~3e-7. Newton solves it (its correction reaches the
    coordinates' round-off); relaxation now stops when the body is at rest to round-off."""
    data = slender_strip(p)
    model, elimination, force, points = build(data)
    newton = StaticProblem(model, elimination, force, load_steps=10)
    expected = newton.solve()
    assert newton.stats.relative_residual > 1e-10  # the floor: the tolerance is out of reach
    problem = RelaxationProblem(model, elimination, force)
    got = problem.solve()
    assert np.linalg.norm(got - expected) <= 1e-9 * np.linalg.norm(expected)
    stats = problem.stats
    assert stats.relative_residual <= 1e-7  # at the floor, far below √tolerance
    assert stats.cutbacks == 0 and stats.pseudo_time_steps < 200


def test_eigen_and_trial_periods_agree():
    model, elimination, force, _ = build(strip(8, 0.025))
    problem = RelaxationProblem(model, elimination, force)
    eigen, trial = problem.eigen_period(), problem.trial_period()
    assert trial == pytest.approx(eigen, rel=0.02)
    # with the default settings the two differ by the trial's O(h²) error only
    assert trial == pytest.approx(eigen, rel=2e-3)


def test_eigen_period_dense_and_sparse_agree(monkeypatch):
    model, elimination, force, _ = build(strip(8, 0.025))
    sparse = RelaxationProblem(model, elimination, force).eigen_period()
    monkeypatch.setattr(relaxation, "DENSE_LIMIT", 10**6)
    dense = RelaxationProblem(model, elimination, force).eigen_period()
    assert sparse == pytest.approx(dense, rel=1e-9)


def test_eigen_period_matches_euler_bernoulli_cantilever():
    length, height, density = 1.0, 0.01, 7800.0
    model, elimination, force, _ = build(beam(16, 1.0, length, height, density))
    problem = RelaxationProblem(model, elimination, force)
    ei, mass_per_length = E * B * height**3 / 12, density * B * height
    omega = 1.875104068711961**2 * math.sqrt(ei / (mass_per_length * length**4))
    assert problem.eigen_period() == pytest.approx(2 * math.pi / omega, rel=1e-3)
    assert problem.trial_period() == pytest.approx(2 * math.pi / omega, rel=0.02)


def test_density_changes_the_period_but_not_the_answer():
    light = build(beam(8, 0.025))
    heavy = build(beam(8, 0.025, density=7800.0))
    answers = []
    for model, elimination, force, points in (light, heavy):
        problem = RelaxationProblem(model, elimination, force)
        answers.append((problem.stats, tip(model, problem.solve(), points)))
    (light_stats, light_tip), (heavy_stats, heavy_tip) = answers
    assert heavy_stats.period_s == pytest.approx(light_stats.period_s * math.sqrt(7800), rel=1e-9)
    np.testing.assert_allclose(heavy_tip, light_tip, rtol=1e-8)


def test_given_period_is_used_and_any_period_gives_the_same_answer():
    data = beam(8, 0.025)
    expected = newton_tip(data, load_steps=1)
    model, elimination, force, points = build(data)
    eigen = RelaxationProblem(model, elimination, force).eigen_period()
    problem = RelaxationProblem(model, elimination, force, period=1.5 * eigen)
    got = tip(model, problem.solve(), points)
    assert problem.stats.period_s == 1.5 * eigen
    assert np.linalg.norm(got - expected) <= 1e-6 * np.linalg.norm(expected)


def test_no_load_is_the_undeformed_state():
    model, elimination, force, _ = build(beam(4, 0.025))
    problem = RelaxationProblem(model, elimination, np.zeros_like(force))
    assert not np.any(problem.solve())
    assert problem.stats.pseudo_time_steps == 0


def test_too_few_steps_raise_with_the_residual_reached():
    model, elimination, force, _ = build(beam(4, 0.025))
    problem = RelaxationProblem(model, elimination, force, max_steps=3)
    with pytest.raises(SolverError, match="relative residual .* last converged pseudo-time"):
        problem.solve()
    assert problem.stats.pseudo_time_steps == 3
    assert problem.displacement is not None and np.any(problem.displacement)


# ------------------------------------------------------------------------- command line

#: The scene entry ``[analysis] type = "relaxation"`` (scene.py) lands together with the update
#: of tests/test_scene.py::test_analysis_type_is_extensible, which pins the set of types.
needs_scene_type = pytest.mark.skipif("relaxation" not in ANALYSIS_TYPES,
                                      reason="analysis.type = \"relaxation\" not in the schema yet")

SCENE = """\
title = "relaxed cantilever"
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
type = "relaxation"
tolerance = 1e-10
period_method = "eigen"
steps_per_period = 20
[probes]
tip = [0.5, 0.025]
"""
ANALYSIS_KEYS = 'tolerance = 1e-10\nperiod_method = "eigen"\nsteps_per_period = 20\n'


def _write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


@needs_scene_type
def test_cli_relaxation_json(capfd, tmp_path):
    path = _write(tmp_path, SCENE)
    assert main(["run", path, "--json"]) == 0
    out, err = capfd.readouterr()
    results = json.loads(out)
    assert results["analysis"] == "relaxation" and results["element"] == "2432"
    assert set(results["stats"]) >= {"pseudo_time_steps", "period_s", "newton_iterations",
                                     "wall_time_s", "relative_residual"}
    assert results["stats"]["relative_residual"] <= 1e-10
    assert results["probes"]["tip"]["displacement"][1] == pytest.approx(-0.0049874, rel=1e-4)
    static = SCENE.replace('type = "relaxation"\n' + ANALYSIS_KEYS,
                           'type = "static"\nload_steps = 1\n')
    assert main(["run", _write(tmp_path, static), "--json"]) == 0
    reference = json.loads(capfd.readouterr()[0])
    assert reference["analysis"] == "static"
    np.testing.assert_allclose(results["probes"]["tip"]["displacement"],
                               reference["probes"]["tip"]["displacement"], rtol=1e-6)


@needs_scene_type
def test_cli_relaxation_summary_and_trial(capfd, tmp_path):
    path = _write(tmp_path, SCENE)
    assert main(["run", path, "--set", 'analysis.period_method="trial"']) == 0
    out, _ = capfd.readouterr()
    assert "relaxation" in out and "tip" in out


@needs_scene_type
@pytest.mark.parametrize("key, message", [
    ("load_steps = 2", 'analysis.load_steps: not allowed for analysis.type = "relaxation"'),
    ("max_iterations = 5", "analysis.max_iterations: not allowed for analysis.type"),
    ("steps = 5", "unknown key 'analysis.steps'"),
    ("steps_per_period = 3", "analysis.steps_per_period = 3: must be >= 4"),
    ('period_method = "guess"', 'analysis.period_method = "guess": must be one of'),
    ("period = 0.0", "analysis.period = 0.0: must be > 0"),
    ("tolerance = 1.0", "analysis.tolerance = 1.0: must satisfy 0 < tolerance < 1"),
])
def test_cli_relaxation_bad_keys_exit_2(capfd, tmp_path, key, message):
    plain = 'type = "relaxation"\n'
    text = SCENE.replace(plain + ANALYSIS_KEYS, plain + key + "\n")
    assert main(["run", _write(tmp_path, text), "--json"]) == 2
    out, err = capfd.readouterr()
    assert out == "" and err.startswith("error: ") and message in err


@needs_scene_type
def test_cli_relaxation_max_steps_exit_3(capfd, tmp_path):
    path = _write(tmp_path, SCENE)
    output = tmp_path / "results.json"
    assert main(["run", path, "--json", "--set", "analysis.max_steps=3", "-o",
                 str(output)]) == 3
    out, err = capfd.readouterr()
    assert out == "" and not output.exists()
    assert "max_steps = 3" in err and "relative residual" in err and "last converged" in err
