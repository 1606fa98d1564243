"""The dynamics studies (flying lasagna, flexible ellipsograph) in quick mode: their files,
golden numbers and the physics they must respect."""

import json
from pathlib import Path

import numpy as np
import pytest
from _studies import load_study

from ancf2d.run import run_scene
from ancf2d.scene import load_scene

STUDIES = Path(__file__).resolve().parents[1] / "studies"
GRAVITY = 9.81


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    out = tmp_path_factory.mktemp("pendulum")
    study = load_study("pendulum")
    return study.run(quick=True, out=out), out, study


@pytest.fixture(scope="module")
def ellipsograph(tmp_path_factory):
    out = tmp_path_factory.mktemp("ellipsograph")
    study = load_study("ellipsograph")
    return study.run(quick=True, out=out), out, study


def all_runs(case):
    return {"reference": case["reference"], **case["models"]}


# -- flying lasagna -----------------------------------------------------------------------
PENDULUM_SCALE = 7800 * 0.5 * 0.1 * 0.01 * GRAVITY * 0.25  # m g L/2, J


def test_pendulum_writes_json_markdown_and_figures(pendulum):
    results, out, _ = pendulum
    assert json.loads((out / "pendulum.json").read_text())["cases"] == results["cases"]
    markdown = (out / "pendulum.md").read_text()
    assert "## damped" in markdown and "## undamped" in markdown
    assert "| I | 2432 | 2 x 1 | 36 |" in markdown
    assert "| III | 2312 | 4 x 1 | 20 |" in markdown
    for name in ("fig6_pendulum_damped", "fig6_pendulum_undamped", "fig5_pendulum_positions"):
        figure = out / f"{name}.png"
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert figure.stat().st_size > 10_000


def test_pendulum_golden_point_a(pendulum):
    cases = pendulum[0]["cases"]
    golden = {  # u_A at t = 0.3 s of this implementation (generalized-α, ρ∞ 0.9, 1 ms)
        ("damped", "reference"): (-0.17154773467639256, -0.491527219923726),
        ("damped", "I"): (-0.19316828983016807, -0.49220733684001927),
        ("damped", "II"): (-0.20768793989756523, -0.503553249369586),
        ("damped", "III"): (-0.21168046989225217, -0.5133009249451708),
        ("undamped", "reference"): (-0.1911409514586481, -0.5145612331501158),
        ("undamped", "I"): (-0.21412160393375726, -0.513897581181125),
        ("undamped", "II"): (-0.2281326911362252, -0.5223848427287748),
        ("undamped", "III"): (-0.23001276088884354, -0.5304452614532966),
    }
    for (case, model), value in golden.items():
        got = all_runs(cases[case])[model]["A_end"]
        assert got == pytest.approx(value, rel=1e-8), (case, model)
    assert cases["damped"]["reference"]["mesh"] == [16, 4]
    assert pendulum[0]["cases"]["damped"]["t"][-1] == pytest.approx(0.3)


def test_pendulum_direct_run_matches_the_scene_contract(pendulum):
    """The study integrates through problem_from_scene: same as ancf2d.run."""
    model_i = pendulum[0]["cases"]["damped"]["models"]["I"]["series"]
    results = run_scene(load_scene(STUDIES / "scenes" / "pendulum.toml",
                                   ["analysis.t_end=0.3"]))
    displacement = np.array(results["probes"]["A"]["displacement"])
    assert np.abs(displacement[:, 0] - model_i["ux"]).max() < 1e-12
    assert np.abs(displacement[:, 1] - model_i["uy"]).max() < 1e-12


def test_pendulum_damped_energy_decreases_and_balances(pendulum):
    for name, run in all_runs(pendulum[0]["cases"]["damped"]).items():
        total = np.array(run["energy"]["total"])
        dissipated = np.array(run["energy"]["dissipated"])
        assert np.all(np.diff(total) < 0.0), name
        assert dissipated[-1] > 0.05 * PENDULUM_SCALE, name
        # kinetic + strain + gravity + dissipated work stays at its initial 0
        assert np.abs(total + dissipated).max() < 1e-4 * PENDULUM_SCALE, name


def test_pendulum_undamped_energy_is_conserved(pendulum):
    for name, run in all_runs(pendulum[0]["cases"]["undamped"]).items():
        energy = run["energy"]
        assert max(energy["kinetic"]) > 0.5 * PENDULUM_SCALE, name  # it does swing
        assert np.abs(np.array(energy["total"])).max() < 1e-4 * PENDULUM_SCALE, name


def test_pendulum_pin_holds_and_point_a_falls(pendulum):
    for case in pendulum[0]["cases"].values():
        for name, run in all_runs(case).items():
            assert run["pin_drift"] < 1e-12 and run["constraint_residual"] < 1e-12, name
            uy = np.array(run["series"]["uy"])
            assert np.all(np.diff(uy[1:]) < 0.0), name  # A falls through the first 0.3 s
            assert run["first_inversion_t"] is None and run["min_det_F"] > 0.5, name


def test_pendulum_reference_converges_and_time_step_is_negligible(pendulum):
    for case in pendulum[0]["cases"].values():
        ref = case["reference"]
        first, last = (i["max_norm"] for i in ref["increments_regular"])
        assert last < 0.6 * first  # (4,1)->(8,2) then (8,2)->(16,4): 0.014 then 0.006 m
        assert ref["dt_check"]["regular"]["max_norm"] < 0.01 * last
        assert ref["estimated_error"] < 0.01  # m, 2 % of L
        assert case["regular_until_t"] == pytest.approx(0.3)  # no inversion in 0.3 s


def test_pendulum_models_agree_with_the_reference(pendulum):
    """At t = 0.3 s (the bottom of the first swing) every model is within 0.05 m (10 % of L)
    of the (16, 4) reference, model I within 0.025 m, and all within 0.1 m over the run;
    model I is the closest (the translational elements are stiffer in bending)."""
    for case in pendulum[0]["cases"].values():
        models = case["models"]
        for name, model in models.items():
            assert np.linalg.norm(model["deviation"]["at_end"]) < 0.05, name
            assert model["deviation"]["max_norm"] < 0.1, name
        assert np.linalg.norm(models["I"]["deviation"]["at_end"]) < 0.025
        assert models["I"]["deviation"]["max_norm"] == min(
            m["deviation"]["max_norm"] for m in models.values())


# -- flexible ellipsograph ----------------------------------------------------------------
ELLIPSOGRAPH_SCALE = 7800 * 1.0 * 0.02 * 0.01 * GRAVITY * 0.5  # m g L/2, J


def ellipsograph_runs(results):
    return {"reference": results["reference"], "2432": results["model_2432"],
            **{f"1222 n={n}": b for n, b in results["beams"].items()},
            "1222 limit": results["beam_limit"]}


def test_ellipsograph_writes_json_markdown_and_figures(ellipsograph):
    results, out, _ = ellipsograph
    assert json.loads((out / "ellipsograph.json").read_text())["beams"] == results["beams"]
    markdown = (out / "ellipsograph.md").read_text()
    assert "| 2432 | 2 x 1 | 36 |" in markdown and "| 1222 | n = 16 | 68 |" in markdown
    for name in ("fig7_ellipsograph_positions", "fig8_ellipsograph_ux", "fig9_ellipsograph_uy"):
        figure = out / f"{name}.png"
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert figure.stat().st_size > 10_000


def test_ellipsograph_golden_midpoint(ellipsograph):
    runs = ellipsograph_runs(ellipsograph[0])
    golden = {  # midpoint displacement at t = 0.3 s of this implementation
        "reference": (0.023254444774835816, -0.3808654986111696),
        "2432": (0.0288604355365575, -0.3726299814215121),
        "1222 n=2": (0.02771268377061281, -0.3737553493428863),
        "1222 n=4": (0.023532845370339533, -0.38043611866203647),
        "1222 n=8": (0.0233008916588504, -0.3807893188002654),
        "1222 n=16": (0.02328120858929925, -0.38081994385618606),
    }
    for name, value in golden.items():
        assert runs[name]["mid_end"] == pytest.approx(value, rel=1e-8), name
    assert ellipsograph[0]["reference"]["mesh"] == [16, 4]
    # the Rayleigh quotient of eigh's mode (eigh's own eigenvalue, 1.6025055834 Hz, carried
    # ~2e-8 of round-off; the former 2432 gives 1.60250560164 Hz, the same to 5e-11)
    assert runs["reference"]["first_flexible_frequency_hz"] == pytest.approx(
        1.6025056017220476, rel=1e-8)
    assert runs["1222 limit"]["first_flexible_frequency_hz"] == pytest.approx(
        1.604154178114815, rel=1e-8)


def test_ellipsograph_midpoint_falls_energy_and_supports(ellipsograph):
    for name, run in ellipsograph_runs(ellipsograph[0]).items():
        uy = np.array(run["series"]["uy"])
        assert np.all(np.diff(uy[1:]) < 0.0), name  # falls throughout the first 0.3 s
        assert run["mid_end"][0] > 0.02, name  # and starts to move towards the slider x = 1
        assert run["energy_drift"] < 1e-5 * ELLIPSOGRAPH_SCALE, name  # undamped
        assert run["constraint_residual"] < 1e-12, name
        if run["min_det_F"] is not None:
            assert run["min_det_F"] > 0.98, name  # small strains: nothing near inversion


def test_ellipsograph_reference_is_converged(ellipsograph):
    ref = ellipsograph[0]["reference"]
    first, last = (i["max_norm"] for i in ref["increments"])
    assert last < 0.1 * first  # (4,1)->(8,2) then (8,2)->(16,4): 6.5e-4 then 3.0e-5 m
    assert ref["estimated_error"] < 1e-4


def test_ellipsograph_1222_converges_towards_2432(ellipsograph):
    """The beam's deviation from the plane reference falls with n (8e-3, 5e-4, 9e-5, 7e-5 m)
    down to the gap between the models (the beam limit, n = 32, is 6.8e-5 m off by 0.3 s): the
    1222 beam has no shear deformation and no rotary inertia, and its first flexible
    frequency is 0.10 % above the plane model's, as Timoshenko's correction predicts."""
    results = ellipsograph[0]
    deviations = [b["deviation"]["max_norm"] for b in results["beams"].values()]
    assert all(b < a for a, b in zip(deviations, deviations[1:], strict=False))
    assert deviations[-1] < 1e-4
    gap = results["beam_limit"]["deviation"]["max_norm"]
    assert deviations[-1] < 1.1 * gap  # n = 16 is as close as the beam can get
    assert results["beams"]["16"]["deviation_from_beam_limit"]["max_norm"] < 1e-5
    # the gap is the thin beam's: 1222 has the Euler-Bernoulli pinned-free frequency, the plane
    # model is lower by about the Timoshenko (shear + rotary inertia) estimate
    theory = results["beam_theory"]
    beam = results["beam_limit"]["first_flexible_frequency_hz"]
    assert beam == pytest.approx(theory["euler_bernoulli_hz"], rel=1e-5)
    drop = 1.0 - results["reference"]["first_flexible_frequency_hz"] / beam
    assert drop == pytest.approx(theory["timoshenko_relative_drop"], rel=0.1)
    # two 2432 elements are about as far off as two 1222 elements, within 1 cm at 0.3 s
    model = results["model_2432"]["deviation"]["max_norm"]
    assert model < 0.01
    assert model == pytest.approx(results["beams"]["2"]["deviation"]["max_norm"], rel=0.3)
