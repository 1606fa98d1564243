"""The work-precision study runs in quick mode: files, solver agreement, convergence, locking."""

import math
from pathlib import Path

import pytest
from _studies import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("work_precision")
    results = load_study("work_precision").run(quick=True, out=out)
    return results, out


def test_files_written(study):
    _, out = study
    for name in ("work_precision.json", "work_precision.md", "work_precision.png"):
        assert (out / name).is_file(), name
    assert (out / "work_precision.png").stat().st_size > 10_000


def test_no_failures(study):
    assert all("failed" not in r for r in study[0]["rows"])


def test_newton_and_relaxation_agree(study):
    by_model = {}
    for r in study[0]["rows"]:
        by_model.setdefault((r["element"], r["n"], r["ny"]), {})[r["solver"]] = r
    assert by_model
    for model, solvers in by_model.items():
        u, v = solvers["newton"]["displacement"], solvers["relaxation"]["displacement"]
        assert math.dist(u, v) <= 1e-6 * math.hypot(*u), model


def errors(results, family, solver="newton"):
    return {r["n"]: r["error_plane_stress"] for r in results["rows"]
            if r["family"] == family and r["solver"] == solver}


def test_2432_error_decreases_with_nx(study):
    for family in ("2432 ny=1", "2432 ny=2"):
        values = [e for _, e in sorted(errors(study[0], family).items())]
        assert len(values) >= 2
        assert all(b < a for a, b in zip(values, values[1:], strict=False)), family


def test_2412_locks(study):
    e2412 = errors(study[0], "2412")
    assert e2412[max(e2412)] > errors(study[0], "2432 ny=1")[4]


def test_1222_converges_to_elastica(study):
    own = {r["n"]: r["error_elastica"] for r in study[0]["rows"]
           if r["element"] == "1222" and r["solver"] == "newton"}
    assert own[max(own)] < 1e-4
