"""studies/advise.py in quick mode: files, a choice per scene, honest estimates."""

import importlib.util
import json
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def load_study(name):
    spec = importlib.util.spec_from_file_location(f"study_{name}", STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("advise")
    return load_study("advise").run(quick=True, out=out), out


def test_files_written(study):
    results, out = study
    saved = json.loads((out / "advise.json").read_text())
    assert [r["scene"] for r in saved["rows"]] == [r["scene"] for r in results["rows"]]
    text = (out / "advise.md").read_text()
    assert "| scene | tol | chosen |" in text and "## References" in text


def test_every_scene_gets_a_model(study):
    rows = {r["scene"]: r for r in study[0]["rows"]}
    assert set(rows) == {"small_cantilever", "elastica", "pendulum", "ellipsograph"}
    for name, row in rows.items():
        assert row["chosen"] is not None, (name, row["status"])
        assert row["chosen"]["estimated_error"] <= row["tol"]


def test_chosen_models_are_honest(study):
    for row in study[0]["rows"]:
        if "true_error" not in row or row["chosen"] is None:
            continue
        assert row["true_error"] <= row["tol"], row["scene"]
        ratio = row["chosen"]["estimated_error"] / row["true_error"]
        assert 1 / 3 <= ratio <= 3, (row["scene"], ratio)


def test_paper_two_element_models_above_tol(study):
    rows = {r["scene"]: r for r in study[0]["rows"]}
    for name in ("small_cantilever", "elastica"):
        paper = rows[name]["paper_model"]
        assert paper["label"] == "2x1" and paper["estimated_error"] > 1e-2
        assert "differs from the paper" in rows[name]["remark"]
    # the elastica's beam is 1.5 % off plane stress: not chosen at 1e-2
    assert rows["elastica"]["chosen"]["element"] != "1222"
