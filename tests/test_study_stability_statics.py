"""The stability-statics study in quick mode: the p = 100 paths, buckling loads and the
post-buckling curves."""

import pytest
from _studies import load_study


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("stability_statics")
    return load_study("stability_statics").run(quick=True, out=out), out


def test_files(study):
    _, out = study
    for name in ("stability_statics.json", "stability_statics.md", "stability_statics.png"):
        assert (out / name).is_file(), name
    assert (out / "stability_statics.png").stat().st_size > 20_000


def test_cantilever_controls(study):
    controls = study[0]["cantilever"]["controls"]
    assert not controls["load"]["completed"] and not controls["line search"]["completed"]
    assert 0.32 < controls["load"]["load_factor"] < 0.33
    relaxed = controls["relaxation"]["tip"]
    for name in ("arc-length", "auto"):
        assert controls[name]["completed"]
        assert max(abs(a - b) for a, b in zip(controls[name]["tip"], relaxed, strict=True)) < 1e-6
        assert not all(controls[name]["path"]["stable"])  # it crossed unstable branches


def test_buckling_and_post_buckling(study):
    results = study[0]
    assert abs(results["buckling"]["1222"]["rows"][-1]["relative_to_euler"]) < 1e-5
    for element in ("2432", "2332"):
        rows = results["buckling"][element]["rows"]
        assert abs(rows[-1]["relative_to_engesser"]) < abs(rows[0]["relative_to_engesser"])
    rows = results["post_buckling"]["1222"]["rows"]
    last = rows[-1]
    assert last["load_ratio"] == pytest.approx(results["post_buckling"]["1222"]["top_ratio"])
    assert last["deflection_over_L"] == pytest.approx(0.80085, abs=2e-4)
