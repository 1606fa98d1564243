"""ancf2d advise: the estimator on synthetic sequences, the strip rule, TOML writing, and
honesty on real scenes (estimates within a factor of 3 of the true error on the levels the
choice rests on; the chosen model's true error within the tolerance)."""

import argparse
import io
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from ancf2d import advise as adv
from ancf2d.errors import InputError
from ancf2d.scene import load_scene, validate_scene

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

SCENES = Path(__file__).resolve().parents[1] / "studies" / "scenes"

# Converged plane-stress tip displacements [ux, uy] (m) of the probe at (L, H/2), computed with
# 2432 on meshes refined by two both ways and Richardson extrapolation of the finest triple:
# small cantilever (32x8, 64x16, 128x32; observed order 1.40; rel. uncertainty ~1e-5),
# elastica p = 10 (32x4 ... 128x16; order 1.16 / 1.45; rel. uncertainty ~2e-5).
CANTILEVER = np.array([[-3.03244e-05, -5.029170e-03]])
ELASTICA = np.array([[-0.2832124, -0.4126195]])
# The damped pendulum (studies/scenes/pendulum.toml) up to t_end = 0.1 s: uy of point A at the
# samples t = 0, 0.01, ..., 0.1 s (ux < 2e-7 m), 2432 32x32 at dt = 2.5e-4 s (differences to
# 16x16 at 1.4e-5, to dt = 5e-4 s at 1.1e-5 of max |u|).
PENDULUM_UY = [0.0, -0.00048968326, -0.0019554758, -0.00439250927, -0.00779593912,
               -0.0121609477, -0.0174827248, -0.0237565254, -0.0309776184, -0.0391411655,
               -0.0482429929]
PENDULUM = np.column_stack([np.zeros(len(PENDULUM_UY)), PENDULUM_UY])
REFERENCE_UNCERTAINTY = 5e-5  # levels truer than 10x this are not compared


# ------------------------------------------------------------------------------------------
# The estimator on synthetic sequences
# ------------------------------------------------------------------------------------------


def sequence(limit, amplitude, order, levels, ratio=2.0):
    return [np.array([limit]) + np.array([amplitude]) * ratio ** (-order * k)
            for k in range(levels)]


def test_richardson_recovers_limit_and_errors():
    values = sequence([0.1, -1.0], [0.01, 0.2], 2.0, 5)
    est = adv.analyse_sequence(values, 2.0, (1.0, 4.5))
    assert est.method == "richardson" and est.trusted
    assert est.order == pytest.approx(2.0, abs=1e-9)
    np.testing.assert_allclose(est.limit, [[0.1, -1.0]], atol=1e-12)
    claim = est.errors[-1]
    assert claim == pytest.approx(adv.relative_distance(values[-1], [[0.1, -1.0]]), rel=1e-6)
    for v, e in zip(values[:-1], est.errors, strict=False):  # plus the limit's uncertainty
        assert e == pytest.approx(adv.relative_distance(v, [[0.1, -1.0]]) + claim, rel=1e-6)


def test_three_levels_are_not_trusted():
    est = adv.analyse_sequence(sequence([0, 1], [0, 0.1], 2.0, 3))
    assert est.method == "richardson" and not est.trusted
    assert any("stability needs 4" in r for r in est.reasons)


def test_locking_transition_not_trusted():
    # a locked element: u_h = u / (1 + C h^2), C h^2 >> 1 on coarse meshes
    values = [np.array([[0.0, -1.0 / (1.0 + 400.0 * 4.0**-k)]]) for k in range(5)]
    est = adv.analyse_sequence(values, 2.0, adv.ORDER_BAND["2412"])
    assert not est.trusted
    assert est.orders[2] < 0  # the differences grow first


def test_stable_small_order_outside_band_not_trusted():
    # steady convergence at order 0.7 (a wrong apparent order): the band rejects it
    est = adv.analyse_sequence(sequence([0, 1], [0, 0.3], 0.7, 6), 2.0, adv.ORDER_BAND["2412"])
    assert not est.trusted
    assert any("band" in r for r in est.reasons)


def test_bounded_when_order_above_band():
    est = adv.analyse_sequence(sequence([0, 1], [0, 0.3], 6.0, 5), 2.0, (1.0, 4.5))
    assert est.method == "bounded" and est.trusted
    # conservative: at least the true error on every level
    for v, e in zip(sequence([0, 1], [0, 0.3], 6.0, 5), est.errors, strict=True):
        assert e >= adv.relative_distance(v, [[0, 1]]) * (1 - 1e-12)


def test_converged_at_noise_floor():
    values = [np.array([[0.0, 1.0 + d]]) for d in (1e-3, 1e-10, 2e-11, 1e-11)]
    est = adv.analyse_sequence(values, 2.0, (1.0, 4.5), noise=1e-8)
    assert est.method == "converged" and est.trusted


def fake_solver(limits, orders, amplitude=0.05):
    """A solver returning u = limit + a h^p for each family; h = 1 / nx (or 1 / n)."""

    def solve(scene, probe):
        element = scene.mesh.element
        n = scene.mesh.rectangle.nx if scene.mesh.rectangle else scene.mesh.line.n
        u = np.array(limits[element]) * (1.0 + amplitude * n ** -orders[element])
        return u.reshape(1, 2), 10 * n * n, 1e-4 * n * n

    return solve


def test_cross_check_rejects_a_wrong_limit():
    # 2412 converges steadily, at an order inside its band, to a limit 3 % off: its own
    # sequence cannot tell; the other families' limits can.
    scene = load_scene(SCENES / "small_cantilever.toml")
    limits = {"2432": [0.0, -1.0], "2332": [0.0, -1.0], "2412": [0.0, -0.97]}
    solver = fake_solver(limits, {"2432": 2.0, "2332": 2.0, "2412": 2.0})
    advisor = adv.advise(scene, 1e-3, elements=["2432", "2332", "2412"], solver=solver)
    by = {c.element: c for c in advisor.candidates}
    assert not by["2412"].trusted
    assert any("limit disagrees" in f for f in by["2412"].flags)
    assert all(x[0].element != "2412" for x in advisor.eligible())
    assert advisor.best[0].element in ("2432", "2332")


def test_one_family_alone_is_not_confirmed():
    # two families, only one converged: nothing confirms it
    scene = load_scene(SCENES / "small_cantilever.toml")
    limits = {"2432": [0.0, -1.0], "2412": [0.0, -1.0]}
    solver = fake_solver(limits, {"2432": 2.0, "2412": 0.3})
    advisor = adv.advise(scene, 1e-3, elements=["2432", "2412"], solver=solver, max_dofs=3000)
    assert advisor.best is None
    assert advisor.report()["status"].startswith("no candidate")


# ------------------------------------------------------------------------------------------
# The strip rule
# ------------------------------------------------------------------------------------------


def raw(name, *overrides):
    return load_scene(SCENES / f"{name}.toml", list(overrides)).raw


def test_strip_rule_cantilever():
    beam, how = adv.beam_mapping(raw("small_cantilever"))
    assert beam is not None, how
    assert beam["mesh"] == {"element": "1222", "line": {"length": 0.5, "n": 2, "height": 0.05}}
    assert beam["support"] == [{"on": "left", "fix": "clamp"}]
    assert beam["load"] == [{"at": [0.5, 0.0], "force": [0.0, -0.025]}]
    assert beam["probes"] == {"tip": [0.5, 0.0]}
    validate_scene(beam)


def test_strip_rule_point_supports_and_gravity():
    beam, _ = adv.beam_mapping(raw("ellipsograph"))
    assert beam["support"] == [{"at": [0.0, 0.0], "fix": "y"}, {"at": [1.0, 0.0], "fix": "x"}]
    assert beam["load"] == [{"gravity": [0.0, -9.81]}]
    assert beam["probes"] == {"midpoint": [0.5, 0.0]}
    beam, _ = adv.beam_mapping(raw("pendulum"))  # L/H = 5 exactly qualifies
    assert beam["support"] == [{"at": [0.0, 0.0], "fix": "pin"}]


@pytest.mark.parametrize("overrides, reason", [
    (["mesh.rectangle.height=0.2"], "not a slender strip"),
    (["support.0.on=bottom"], "not an end section"),
    (["support.0.fix=x"], "no beam equivalent"),
    (["load.0.at=[0.25, 0.0]"], "neither on the centroid line"),
    (["load.0.force=[1.0, -0.0125]"], "net moment"),
])
def test_strip_rule_rejects(overrides, reason):
    beam, how = adv.beam_mapping(raw("small_cantilever", *overrides))
    assert beam is None and reason in how


def test_strip_rule_end_traction_and_offset_probe():
    data = raw("small_cantilever")
    data["load"] = [{"on": "right", "traction": [0.0, -50.0]}]
    data["probes"] = {"top": [0.5, 0.05]}
    beam, _ = adv.beam_mapping(data)
    assert beam["load"] == [{"on": "right", "traction": [0.0, -50.0]}]
    assert beam["probes"] == {"top": [0.5, 0.025]}


# ------------------------------------------------------------------------------------------
# TOML writing and the dynamic probe path
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["small_cantilever", "elastica", "pendulum", "ellipsograph"])
def test_toml_round_trip(name):
    scene = load_scene(SCENES / f"{name}.toml")
    text = adv.dumps_toml(scene.raw, "first line\nsecond")
    assert text.startswith("# first line\n# second\n")
    assert validate_scene(tomllib.loads(text)).raw == scene.raw


def test_toml_strings_and_keys():
    data = {"title": 'quote " back \\ tab \t uni é ☃', "probes": {"a-b_1": [1.0, 2.5e-12]},
            "analysis": {"type": "static"}}
    assert tomllib.loads(adv.dumps_toml(data)) == data


@pytest.mark.parametrize("name, probe", [("pendulum", "A"), ("ellipsograph", "midpoint")])
def test_dynamic_probe_path_matches_run_scene(name, probe):
    from ancf2d.run import run_scene

    overrides = ["analysis.t_end=0.02", "analysis.output_dt=0.005"]
    for data in (raw(name, *overrides), adv.beam_mapping(raw(name, *overrides))[0]):
        if data["mesh"]["element"] == "1222":
            data["probes"] = {probe: [data["probes"][probe][0], 0.004]}  # off the axis
        scene = validate_scene(data)
        value, dofs, _ = adv.solve_probe(scene, probe)
        results = run_scene(scene)
        np.testing.assert_allclose(value, results["probes"][probe]["displacement"],
                                   rtol=1e-12, atol=1e-15)
        assert dofs == results["dofs"]


# ------------------------------------------------------------------------------------------
# Honesty on real scenes
# ------------------------------------------------------------------------------------------


def check_honesty(advisor, reference, tol, every_eligible=False):
    """Every level the choice rests on (the chosen one and every cheaper trusted estimate;
    with ``every_eligible`` also every level that met tol): estimate within 3x of the truth;
    the chosen model's true error within tol."""
    report = advisor.report()
    checked = 0
    for c, entry in zip(advisor.candidates, report["candidates"], strict=True):
        levels = [lv for lv in entry["levels"] if not lv.get("abandoned")]
        for run, level in zip(c.space_runs, levels, strict=True):
            if not (level["in_decision"] or (every_eligible and level["eligible"])):
                continue
            true = adv.relative_distance(run.value, reference)
            if true < 10 * REFERENCE_UNCERTAINTY:
                continue
            ratio = level["estimated_error"] / true
            assert 1 / 3 <= ratio <= 3, (c.element, level["label"], level["step"], ratio)
            checked += 1
    assert checked >= 1
    chosen_run = advisor.best[2]
    assert adv.relative_distance(chosen_run.value, reference) <= tol
    assert report["chosen"]["estimated_error"] <= tol
    return report


@pytest.fixture(scope="module")
def cantilever_1e2():
    return adv.advise(load_scene(SCENES / "small_cantilever.toml"), 1e-2)


def test_honest_small_cantilever_1e2(cantilever_1e2):
    report = check_honesty(cantilever_1e2, CANTILEVER, 1e-2, every_eligible=True)
    # the slender strip's beam is a candidate; its estimate includes its model error (~0.6 %)
    beam = next(c for c in report["candidates"] if c["element"] == "1222")
    assert beam["mapping"] and beam["limit_difference"] == pytest.approx(5.8e-3, rel=0.1)


def test_honest_small_cantilever_1e3():
    advisor = adv.advise(load_scene(SCENES / "small_cantilever.toml"), 1e-3,
                         elements=["2432", "2332", "1222"])
    report = check_honesty(advisor, CANTILEVER, 1e-3, every_eligible=True)
    assert report["chosen"]["element"] in ("2432", "2332")  # the beam's model error is 6e-3


def test_honest_elastica_p10():
    advisor = adv.advise(load_scene(SCENES / "elastica.toml"), 1e-2)
    report = check_honesty(advisor, ELASTICA, 1e-2, every_eligible=True)
    beam = next(c for c in report["candidates"] if c["element"] == "1222")
    assert not any(level["eligible"] for level in beam["levels"])  # model error 1.5 %


def test_honest_damped_pendulum():
    scene = load_scene(SCENES / "pendulum.toml", ["analysis.t_end=0.1"])
    advisor = adv.advise(scene, 1e-2, max_dofs=600)
    report = check_honesty(advisor, PENDULUM, 1e-2)
    chosen = report["chosen"]
    assert chosen["analysis"]["dt"] >= 1e-3  # the step is part of the advice
    c = advisor.best[0]
    assert advisor.best[1] in c.verified  # its time error was measured on its own mesh
    time_entry = next(x for x in report["candidates"] if x["element"] == chosen["element"])
    assert time_entry["time"]["trusted"]


def test_locking_2412_not_chosen_and_flagged():
    # 2412 on the same long cells as 2432 (aspect 5 at the base): it locks; at a tight
    # tolerance within a small budget its sequence is flagged and never chosen
    advisor = adv.advise(load_scene(SCENES / "small_cantilever.toml"), 3e-3,
                         elements=["2432", "2332", "2412"], max_dofs=1200,
                         base_aspect={"2412": 8.0})
    by = {c.element: c for c in advisor.candidates}
    assert not by["2412"].trusted
    assert any("order" in f for f in by["2412"].flags)
    assert advisor.best is not None and advisor.best[0].element != "2412"
    assert all(x[0].element != "2412" for x in advisor.eligible())


# ------------------------------------------------------------------------------------------
# Command line entry points
# ------------------------------------------------------------------------------------------


def parse(*argv):
    return adv.add_arguments(argparse.ArgumentParser()).parse_args([str(a) for a in argv])


def test_json_write_and_chart(tmp_path):
    out = tmp_path / "chosen.toml"
    stdout = io.StringIO()
    args = parse(SCENES / "small_cantilever.toml", "--tol", "1e-2", "--json", "--write", out,
                 "--elements", "2432,2332,1222")
    assert adv.run_advise(args, stdout=stdout) == 0
    report = json.loads(stdout.getvalue())
    for key in ("tol", "probe", "chosen", "candidates"):
        assert key in report
    assert set(report["chosen"]) >= {"element", "mesh", "analysis", "estimated_error",
                                     "wall_time_s"}
    assert report["probe"] == "tip" and report["tol"] == 1e-2
    assert (tmp_path / "chosen.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left
    from ancf2d.cli import main

    assert main(["run", str(out), "--json"]) == 0
    scene = load_scene(out)
    assert scene.mesh.element == report["chosen"]["element"]


def test_no_candidate_within_budget_exits_3(tmp_path, capsys):
    args = parse(SCENES / "small_cantilever.toml", "--tol", "1e-4", "--max-dofs", "100",
                 "--elements", "2432,2332", "--write", tmp_path / "x.toml")
    assert adv.run_advise(args) == 3
    out = capsys.readouterr().out
    assert "no candidate meets tol" in out and "best found" in out
    assert not (tmp_path / "x.toml").exists()


def test_progress_bar_silent_with_json(monkeypatch):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    err = Terminal()
    monkeypatch.setattr("sys.stderr", err)
    args = parse(SCENES / "small_cantilever.toml", "--tol", "0.05", "--json",
                 "--elements", "2432,2332")
    assert adv.run_advise(args, stdout=io.StringIO()) == 0
    assert err.getvalue() == ""
    args = parse(SCENES / "small_cantilever.toml", "--tol", "0.05", "--elements", "2432,2332")
    assert adv.run_advise(args, stdout=io.StringIO()) == 0
    assert "advise" in err.getvalue()


@pytest.mark.parametrize("argv, message", [
    (["--tol", "0"], "--tol"),
    (["--tol", "1e-2", "--probe", "nope"], "no such probe"),
    (["--tol", "1e-2", "--elements", "9999"], "unknown element"),
    (["--tol", "1e-2", "--max-dofs", "0"], "--max-dofs"),
    (["--tol", "1e-2", "--set", "probes={}"], "needs a probe"),
])
def test_bad_input(argv, message):
    with pytest.raises(InputError, match=message):
        adv.run_advise(parse(SCENES / "small_cantilever.toml", *argv))


def test_mesh_file_unsupported(tmp_path):
    mesh = tmp_path / "strip.msh"
    mesh.write_text("not read")
    scene = tmp_path / "s.toml"
    scene.write_text((SCENES / "small_cantilever.toml").read_text().replace(
        'rectangle = { length = 0.5, height = 0.05, nx = 8, ny = 1 }', 'file = "strip.msh"'))
    with pytest.raises(InputError, match="mesh.file"):
        adv.run_advise(parse(scene, "--tol", "1e-2"))


def test_line_scene_advises_the_beam():
    beam, _ = adv.beam_mapping(raw("small_cantilever"))
    advisor = adv.advise(validate_scene(beam), 1e-6)
    report = advisor.report()
    assert [c["element"] for c in report["candidates"]] == ["1222"]
    # the beam on its own: nearly linear, converges to the solver's precision fast
    assert report["chosen"]["element"] == "1222"
    assert math.isfinite(report["chosen"]["estimated_error"])


def test_the_package_re_exports_and_starts_light():
    """``ancf2d.advise`` keeps its names; the command line's import does not load the solvers
    (the registry comes with the first name that needs it, scikit-fem with the first element
    made)."""
    import subprocess

    code = ("import sys, ancf2d.advise as a; from ancf2d.cli import main; "
            "assert not {'skfem', 'numpy'} & set(sys.modules), sorted(sys.modules); "
            "a.Level; assert 'ancf2d.elements.registry' in sys.modules; "
            "from ancf2d.elements import get_element; get_element('2432').make_scalar(); "
            "assert 'skfem' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
    for name in adv.__all__:
        assert getattr(adv, name) is not None, name
    assert adv.ORDER_BAND["2412"] == (1.0, 2.5) and adv.BASE_ASPECT["2432"] == 8.0


def test_the_chosen_model_is_a_named_level():
    limits = {"2432": [0.0, -1.0], "2332": [0.0, -1.0]}
    advisor = adv.advise(load_scene(SCENES / "small_cantilever.toml"), 1e-3,
                         elements=["2432", "2332"], solver=fake_solver(limits, {"2432": 2.0,
                                                                                 "2332": 2.0}))
    best = advisor.best
    assert isinstance(best, adv.Level)
    assert best.run is best[2] and best.candidate.element in ("2432", "2332")
    assert best.estimate <= 1e-3
    assert best.run.spec.mesh_label == advisor.report()["chosen"]["label"]
