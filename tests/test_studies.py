"""The studies run in their quick mode and reproduce their golden numbers."""

import json
from pathlib import Path

import pytest
from _studies import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def table1(tmp_path_factory):
    out = tmp_path_factory.mktemp("table1")
    results = load_study("table1_small_cantilever").run(quick=True, out=out)
    return results, out


def test_table1_writes_json_and_markdown(table1):
    results, out = table1
    assert json.loads((out / "table1.json").read_text())["rows"] == results["rows"]
    markdown = (out / "table1.md").read_text()
    assert "| 2432 | 8 | 108 |" in markdown
    # the sign convention is stated: the paper's, positive where ancf2d is below (stiffer)
    assert "Δ = (reference − δ_V) / reference, in %: the paper's convention" in markdown
    row = next(r for r in results["rows"] if (r["element"], r["n"]) == ("2432", 1))
    assert row["delta_V"] < results["timoshenko"] and row["diff_timoshenko_pct"] > 0


def test_table1_golden_2432(table1):
    rows = {(r["element"], r["n"]): r["delta_V"] for r in table1[0]["rows"]}
    # golden values of this implementation (clamp holds r and r_y on x = 0; corner forces)
    assert rows[("2432", 1)] == pytest.approx(0.004700418858544, rel=1e-9)
    assert rows[("2432", 8)] == pytest.approx(0.004987428022583, rel=1e-9)
    # within 1 % of the plane-stress value of docs/paper_notes.md at n = 8
    assert rows[("2432", 8)] == pytest.approx(0.005030, rel=0.01)


def test_table1_converges_monotonically(table1):
    for element in ("2432", "2332", "2412", "2312"):
        values = [r["delta_V"] for r in table1[0]["rows"] if r["element"] == element]
        assert all(b > a for a, b in zip(values, values[1:], strict=False)), element


def test_table1_translational_elements_lock(table1):
    rows = {(r["element"], r["n"]): r["delta_V"] for r in table1[0]["rows"]}
    assert rows[("2412", 8)] < 0.7 * rows[("2432", 8)]
    assert rows[("2312", 8)] < 0.3 * rows[("2432", 8)]


def test_table1_converged_reference_near_notes(table1):
    converged = table1[0]["converged_plane_stress"]
    # corner forces instead of a parabolic traction: the converged values agree to ~0.1 %
    assert converged["value"] == pytest.approx(0.005030, rel=2e-3)
    # quick levels (8, 1) ... (32, 4) only: within 0.05 % of the full run's 0.0050292 m, and the
    # band covers the difference between its two extrapolations
    assert converged["value"] == pytest.approx(0.0050292, rel=5e-4)
    assert converged["error_band"] == pytest.approx(
        abs(converged["richardson"] - converged["corner_fit"]), rel=1e-12)


def test_run_all_gathers_figures(tmp_path):
    seconds = load_study("run_all").run_all(tmp_path, quick=True,
                                            only=["work_precision_dynamics"])
    assert set(seconds) == {"work_precision_dynamics"}
    figures = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert figures == sorted(p.name for p in (tmp_path / "work_precision_dynamics").glob("*.png"))
    assert figures and all((tmp_path / "figures" / f).stat().st_size > 10_000 for f in figures)


def test_table1_gmsh_sequences_converge_from_below(table1):
    """2432 on rectangles, 2432 on Gmsh unstructured quads and 2332 on Gmsh unstructured
    triangles, each refined by splitting: monotone from below towards the converged value.
    (The Gmsh meshes depend on Gmsh's version, so the bands are physical, not golden: quick
    run, 2432 on 76 and 304 Gmsh quads 0.0050198 and 0.0050264 m, 0.186 % and 0.055 % below
    the converged 0.0050292 m of the full run.)"""
    converged = 0.0050292  # m, the full run (README.md)
    sequences = {s["model"]: s for s in table1[0]["gmsh"]}
    assert set(sequences) == {"2432 rectangles", "2432 Gmsh unstructured quads",
                              "2332 Gmsh unstructured triangles"}
    for name, sequence in sequences.items():
        values = [r["delta_V"] for r in sequence["rows"]]
        assert len(values) == 2
        assert values[0] < values[1] < converged, name
        assert (converged - values[1]) / converged < 0.002, name
    quads = sequences["2432 Gmsh unstructured quads"]["rows"]
    assert [r["cells"] for r in quads] == [76, 304]
    assert 0.0015 < (converged - quads[0]["delta_V"]) / converged < 0.0025
    assert "## Against the number of cells" in (table1[1] / "table1.md").read_text()
