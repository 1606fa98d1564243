"""The Table 2 / Fig. 4 study and the locking study run in quick mode and keep their numbers."""

import json
from pathlib import Path

import pytest
from _studies import load_study

from ancf2d.references import elastica_reissner

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def table2(tmp_path_factory):
    out = tmp_path_factory.mktemp("table2")
    study = load_study("table2_elastica")
    return study.run(quick=True, out=out), out, study


@pytest.fixture(scope="module")
def locking(tmp_path_factory):
    out = tmp_path_factory.mktemp("locking")
    return load_study("locking").run(quick=True, out=out), out


def rows_of(results, p):
    case = next(c for c in results["cases"] if c["p"] == p)
    return case, {(r["element"], r["mesh"]): r for r in case["rows"]}


# -- Table 2 ------------------------------------------------------------------------------
def test_table2_writes_json_markdown_and_figure(table2):
    results, out, _ = table2
    assert json.loads((out / "table2.json").read_text())["cases"] == results["cases"]
    markdown = (out / "table2.md").read_text()
    assert "## p = 10" in markdown
    assert "| 2432 | 2 x 1 | 36 |" in markdown
    figure = out / "fig4_elastica.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert figure.stat().st_size > 10_000


def test_table2_golden_two_2432_at_p10(table2):
    _, rows = rows_of(table2[0], 10)
    row = rows[("2432", "2 x 1")]
    # golden values of this implementation (clamp holds r and r_y on x = 0; corner forces;
    # 10 load steps)
    assert row["delta_V"] == pytest.approx(0.40052181990585267, rel=1e-8)
    assert row["delta_H"] == pytest.approx(0.26905798127326075, rel=1e-8)
    # within 1.2 % (δ_V) and 3.1 % (δ_H) of the exact elastica, as Fig. 4 shows
    assert row["diff_inextensible_delta_V_pct"] == pytest.approx(1.180, abs=0.002)
    assert row["diff_inextensible_delta_H_pct"] == pytest.approx(3.041, abs=0.002)


def test_table2_references(table2):
    case, _ = rows_of(table2[0], 10)
    refs = case["references"]
    # the tabulated exact values (reference/README.md), times L = 0.5
    assert refs["inextensible"]["delta_V"] == pytest.approx(0.5 * 0.810609024880, rel=1e-10)
    assert refs["reissner"]["delta_V"] == pytest.approx(0.5 * 0.8225115859, rel=1e-9)
    assert refs["extensible"]["delta_H"] == pytest.approx(0.5 * 0.5540263823, rel=1e-9)
    assert case["P"] == pytest.approx(10 * 0.2083333333 / 0.25, rel=1e-9)
    # the converged continuum is more flexible than the Reissner beam (quick levels)
    assert refs["converged"]["delta_V"] / refs["reissner"]["delta_V"] == pytest.approx(
        1.0032, abs=0.001)


@pytest.mark.parametrize("p", [1, 10])
def test_table2_2432_rows_converge(table2, p):
    case, rows = rows_of(table2[0], p)
    for ny in (1, 2):
        errors = [abs(rows[("2432", f"{n} x {ny}")]["diff_converged_delta_V_pct"])
                  for n in (1, 2, 4)]
        assert errors[0] > errors[1] > errors[2], (p, ny)
    assert abs(rows[("2432", "4 x 2")]["diff_converged_delta_V_pct"]) < 0.8
    # 2332 on unstructured Gmsh triangles: within 0.5 % of the converged plane stress
    # (p = 1: 0.35 and 0.11 %)
    for label in ("Gmsh h/1", "Gmsh h/2"):
        assert abs(rows[("2332", label)]["diff_converged_delta_V_pct"]) < 0.5


def test_table2_1222_converges_to_the_extensible_elastica(table2):
    results, _, study = table2
    for p in (1, 10):
        _, rows = rows_of(results, p)
        exact = elastica_reissner(p, study.BEAM["beta_a"], 0.0)
        row = rows[("1222", "16")]
        assert row["delta_V_over_L"] == pytest.approx(exact.delta_V_over_L, rel=1e-5)
        assert row["delta_H_over_L"] == pytest.approx(exact.delta_H_over_L, rel=1e-5)


def test_table2_translational_elements_lock(table2):
    _, rows = rows_of(table2[0], 1)
    # p = 1: 2412 37 % and 2312 78 % too stiff in δ_V on 8 x 1
    assert rows[("2412", "8 x 1")]["diff_converged_delta_V_pct"] > 30
    assert rows[("2312", "8 x 1")]["diff_converged_delta_V_pct"] > 70


def test_table2_figure_shapes_close_to_the_elastica(table2):
    offsets = table2[0]["figure"]["max_offset"]
    for p in ("1", "2", "5", "10"):
        assert offsets[p]["2 x 2432"] < 0.011  # m, at most 2.2 % of L
    assert offsets["1"]["4 x 2 2432"] < 5e-4


# -- locking --------------------------------------------------------------------------------
def ratios(results, element, ny=1):
    return [next(m["ratio"] for m in row["models"] if (m["element"], m["ny"]) == (element, ny))
            for row in results["slenderness"]]


def test_locking_writes_files(locking):
    results, out = locking
    assert json.loads((out / "locking.json").read_text())["slenderness"] == results["slenderness"]
    assert "| 2412 | 1 |" in (out / "locking.md").read_text()
    chart = out / "locking.png"
    assert chart.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert chart.stat().st_size > 10_000


def test_locking_translational_elements_lock(locking):
    results = locking[0]
    r2412, r2312 = ratios(results, "2412"), ratios(results, "2312")
    # falling with the slenderness, to 1.6 % and 0.55 % of Timoshenko at L/h = 100
    assert all(b < a for a, b in zip(r2412, r2412[1:], strict=False))
    assert all(b < a for a, b in zip(r2312, r2312[1:], strict=False))
    assert r2412[0] < 0.85 and r2412[-1] < 0.03
    assert r2312[0] < 0.35 and r2312[-1] < 0.01
    assert r2412[-1] == pytest.approx(0.0163, abs=5e-4)


def test_locking_slope_elements_do_not_lock(locking):
    results = locking[0]
    for element in ("2332", "2432"):
        assert all(0.96 < r < 1.0 for r in ratios(results, element)), element
    for row in results["slenderness"]:  # the fine plane-stress value: the clamp's 0.6 % at s=5
        assert 0.99 < row["fine_2432"]["ratio"] < 1.0


def test_locking_distortion(locking):
    d = locking[0]["distortion"]
    rows = {row["kind"]: row["ratio"] for row in d["rows"]}
    # every mesh converges monotonically from below to its body's value (2432 is conforming on
    # any convex quad; the parallelogram body's reference comes from 2332, an independent
    # conforming element): quick run 80 x 8 at 1.2e-4, 7.7e-4, 6.5e-4, 1.6e-4 below
    for kind in ("rectangle", "parallelogram", "trapezoid", "random"):
        errors = [1.0 - r for r in rows[kind]]
        assert errors[0] > errors[1] > errors[2] > 0, kind
        assert errors[-1] < 1e-3, kind
    # the former, nonconforming 2432 was too flexible here (trapezoids > 1.05, random > 1.005)
    assert rows["trapezoid"][0] == pytest.approx(0.99347, abs=5e-5)
    assert rows["random"][0] == pytest.approx(0.99857, abs=5e-5)
    # at 40 x 4 distortion makes the mesh a little stiffer (a = 0, 0.25, 0.5: trapezoids
    # 0.99959, 0.99954, 0.99779; random 0.99959, 0.99959, 0.99953)
    for row in d["sweep"]["rows"]:
        assert row["ratio"][0] == pytest.approx(rows["rectangle"][1], rel=1e-12)
        assert row["ratio"][0] > row["ratio"][1] > row["ratio"][2] > 0.997, row["kind"]
