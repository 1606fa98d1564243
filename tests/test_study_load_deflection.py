"""The load-deflection sweep study in its quick mode, through studies/run_all.py's client."""

import json

import pytest
from _studies import load_study

from ancf2d import load_scene, solve

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("load_deflection")
    from ancf2d.sweeps import local_cluster

    cluster = local_cluster(workers=2)
    with distributed.Client(cluster) as client:
        seconds = load_study("run_all").run_all(out, quick=True, only=["load_deflection"],
                                                client=client)
    cluster.close()
    assert set(seconds) == {"load_deflection"}
    return json.loads((out / "load_deflection" / "load_deflection.json").read_text()), out


def test_every_case_ran_and_the_chart_is_gathered(study):
    results, out = study
    assert results["failed_cases"] == 0
    assert [m["model"] for m in results["models"]] == ["2432 2x1", "2432 8x1", "2332 4x1",
                                                       "1222 n=4"]
    assert all(m["p"] == [0, 10, 50, 100] for m in results["models"])
    assert (out / "figures" / "load_deflection.png").stat().st_size > 20_000
    assert len(list((out / "load_deflection" / "cases").glob("*.json"))) == 16


def test_sweep_values_are_those_of_a_direct_run(study):
    module = load_study("load_deflection")
    results, _ = study
    for index, (label, scene, overrides) in enumerate(module.MODELS_QUICK):
        p = 50
        case = load_scene(scene, [*overrides, ("load.0.traction", module.traction(p)),
                                  ("analysis.load_steps", module.load_steps(p))])
        ux, uy = solve(case).to_json()["probes"]["tip"]["displacement"]
        model = results["models"][index]
        assert model["model"] == label
        at = model["p"].index(p)
        assert model["delta_V_over_L"][at] == -uy / module.L
        assert model["delta_H_over_L"][at] == -ux / module.L


def test_curves_follow_the_exact_beams_at_moderate_load(study):
    results, _ = study
    at = results["p"].index(10)
    reissner = results["references_at_p"]["Reissner"]["delta_V_over_L"][at]
    extensible = results["references_at_p"]["extensible elastica"]["delta_V_over_L"][at]
    models = {m["model"]: m for m in results["models"]}
    # p = 10: 8 x 2432 within 0.3 % of the Reissner beam (README, Studies)
    assert models["2432 8x1"]["delta_V_over_L"][at] == pytest.approx(reissner, rel=3e-3)
    # the 1222 beam tends to the extensible elastica (n = 4: within 0.3 %)
    assert models["1222 n=4"]["delta_V_over_L"][at] == pytest.approx(extensible, rel=3e-3)
    # the references: P L^2 / EI = 10 gives delta_V / L = 0.8106 for the inextensible elastica
    # (Bisshopp & Drucker; the value of studies/table2_elastica.py)
    inextensible = results["references_at_p"]["inextensible elastica"]["delta_V_over_L"][at]
    assert inextensible == pytest.approx(0.81061, abs=1e-5)
