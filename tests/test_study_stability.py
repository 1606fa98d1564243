"""The dynamics studies run in quick mode: central-difference stability, cost against
stiffness, work-precision of the integrators."""

from pathlib import Path

import pytest
from _studies import load_study

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"


@pytest.fixture(scope="module")
def stability(tmp_path_factory):
    out = tmp_path_factory.mktemp("stability")
    return load_study("stability").run(quick=True, out=out), out


@pytest.fixture(scope="module")
def work_precision(tmp_path_factory):
    out = tmp_path_factory.mktemp("work_precision_dynamics")
    return load_study("work_precision_dynamics").run(quick=True, out=out), out


def test_stability_files(stability):
    _, out = stability
    for name in ("stability.json", "stability.md", "stability_cd.png", "stability_cost.png"):
        assert (out / name).is_file(), name
    for name in ("stability_cd.png", "stability_cost.png"):
        assert (out / name).stat().st_size > 10_000, name
    assert "unstable" in (out / "stability.md").read_text()


def test_central_difference_fails_above_and_runs_below_the_critical_step(stability):
    central = stability[0]["central_difference"]
    rows = central["rows"]
    assert {r["ratio"] for r in rows} >= {0.5, 0.9, 1.1, 2.0}
    for r in rows:
        if r["ratio"] < 1.0:
            assert r["stable"], r
            assert r["error_max"] < 1e-3  # m, against the rk45 reference
            assert r["energy_drift"] < 1e-2
        if r["ratio"] >= 1.1:
            assert not r["stable"], r
            assert "stable step" in r["message"]
            assert 0.0 < r["detected_t"] < central["t_end"]
    # the larger the step beyond dt_crit, the sooner the blow-up is caught
    unstable = sorted((r["ratio"], r["detected_t"]) for r in rows if not r["stable"])
    assert unstable[-1][1] <= unstable[0][1]
    # the instantaneous critical step stays close to the undeformed estimate
    history = central["critical_history"]
    assert 0.95 < history["min"] <= 1.0 + 1e-9 <= history["max"] < 1.1


def test_central_difference_above_critical_exits_3_from_the_command_line(stability, capsys):
    from ancf2d.cli import main

    critical = stability[0]["central_difference"]["critical_step"]
    status = main(["run", str(STUDIES / "scenes" / "pendulum.toml"), "--json",
                   "--set", "analysis.damping=0.0", "--set",
                   'analysis.integrator="central-difference"',
                   "--set", f"analysis.dt={2 * critical!r}", "--set", "analysis.t_end=0.2"])
    captured = capsys.readouterr()
    assert status == 3 and captured.out == ""
    assert "stable step" in captured.err


def series(results, method, key="steps"):
    rows = sorted((r["E"], r[key]) for r in results["stiffness"]["rows"]
                  if r["method"] == method and r["ok"])
    return [value for _, value in rows]


def test_rk45_steps_grow_with_stiffness(stability):
    results = stability[0]
    for rtol in ("1e-03", "1e-06"):
        steps = series(results, f"rk45 rtol={rtol}")
        assert len(steps) >= 3
        assert all(b > 1.5 * a for a, b in zip(steps, steps[1:], strict=False)), steps
    # toward the stiff end the growth per decade approaches sqrt(10) (stability limit)
    assert results["stiffness"]["step_growth_per_decade"]["rk45 rtol=1e-03"][-1] > 2.5
    # Dormand-Prince is stable on the imaginary axis only up to about |h omega| = 1
    assert results["stiffness"]["rk45_imaginary_axis_limit"] == pytest.approx(1.0, abs=0.05)


def test_generalized_alpha_steps_do_not_grow_with_stiffness(stability):
    results = stability[0]
    for rho in ("0.8", "1"):
        steps = series(results, f"generalized-alpha rho_inf={rho}")
        assert len(steps) >= 3 and len(set(steps)) == 1, steps
        errors = series(results, f"generalized-alpha rho_inf={rho}", "error_max")
        assert max(errors) < 1e-4  # m: accuracy of the slow motion, whatever E


def test_central_difference_cost_follows_the_critical_step(stability):
    steps = series(stability[0], "central-difference dt=0.9 dt_crit")
    for a, b in zip(steps, steps[1:], strict=False):
        assert b / a == pytest.approx(10**0.5, rel=0.1)


def test_work_precision_files(work_precision):
    _, out = work_precision
    for suffix in ("json", "md", "png"):
        assert (out / f"work_precision_dynamics.{suffix}").is_file(), suffix
    assert (out / "work_precision_dynamics.png").stat().st_size > 10_000


def errors(results, name):
    return [r["error"] for r in results["series"][name] if r["ok"]]


def test_work_precision_reference_is_tight(work_precision):
    results = work_precision[0]
    smallest = min(min(errors(results, name)) for name in results["series"])
    assert results["reference"]["estimated_error"] < 0.1 * smallest


def test_work_precision_errors_decrease(work_precision):
    results = work_precision[0]
    # second order in dt: each halving gains well over a factor 2 (ideal 4)
    for name in ("generalized-alpha rho_inf=1", "generalized-alpha rho_inf=0.8",
                 "central-difference"):
        values = errors(results, name)
        assert len(values) >= 2 and len(values) == len(results["series"][name]), name
        assert all(b < a / 2 for a, b in zip(values, values[1:], strict=False)), (name, values)
    # rk45: the global error follows rtol only roughly; allow a factor 2 against monotone
    # per step of the sweep, and ask for a large gain over the whole sweep
    values = errors(results, "rk45")
    assert all(b < 2 * a for a, b in zip(values, values[1:], strict=False)), values
    rtols = [r["rtol"] for r in results["series"]["rk45"]]
    assert values[-1] < values[0] * (rtols[-1] / rtols[0]) ** 0.5
