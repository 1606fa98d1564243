"""The ``--out`` folder of a sweep: one file per finished case, named by its hash, and the table.

For a case that ran, ``OUT/<hash>.json`` is its results JSON (what ``ancf2d run --json``
prints) plus a ``"sweep"`` entry ``{"hash", "status", "message", "wall_time_s", "values"}``; a
failed case's file has ``"sweep"`` and ``"scene"`` only. Every file is written atomically as
soon as its case is back, so a rerun with the same folder takes every case whose file exists
with its hash (:func:`load_done`) and a sweep killed at any point loses at most the cases in
flight. ``OUT/sweep.csv`` is written at the end. Only the client touches the folder.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import InputError
from .cases import STATUS_OK, Case

TABLE_FILE = "sweep.csv"


def check_out_dir(out) -> Path:
    """``out`` as a Path, created if needed; an InputError if it cannot be a folder.

    Temporaries left there by a killed sweep are removed (once, here, not at every write).
    """
    from ..io.atomic import remove_stale

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"--out {out}: cannot create the folder: "
                         f"{error.strerror or error}") from None
    if not os.access(out, os.W_OK):
        raise InputError(f"--out {out}: the folder is not writable")
    remove_stale(out)
    return out


def record_file(out: Path, case: Case) -> Path:
    """Where ``case``'s file lives in ``out``."""
    return out / f"{case.hash}.json"


def case_file(case: Case, outcome: dict) -> dict:
    """What ``OUT/<hash>.json`` holds for a finished case."""
    sweep = {"hash": case.hash, "status": outcome["status"], "message": outcome["message"],
             "wall_time_s": outcome["wall_time_s"], "values": case.values}
    if outcome["results"] is None:
        return {"sweep": sweep, "scene": case.scene.raw}
    return {**outcome["results"], "sweep": sweep}


def outcome_of(data: dict) -> dict:
    """The worker's outcome back from a case file."""
    sweep = data["sweep"]
    results = None
    if sweep["status"] == STATUS_OK:
        results = {k: v for k, v in data.items() if k != "sweep"}
    return {"status": sweep["status"], "message": sweep["message"],
            "wall_time_s": sweep["wall_time_s"], "results": results}


def load_done(out: Path, case: Case):
    """The outcome stored for ``case`` in ``out``, or ``None`` (absent, unreadable, stale)."""
    try:
        data = json.loads(record_file(out, case).read_text())
        if data["sweep"]["hash"] == case.hash:
            return outcome_of(data)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


def write_case(out: Path, case: Case, outcome: dict) -> None:
    """Write ``case``'s file atomically (the folder was tidied by :func:`check_out_dir`)."""
    from ..results import write_json_atomic

    write_json_atomic(record_file(out, case), case_file(case, outcome), tidy=False)


def write_table(out: Path, text: str) -> None:
    """Write ``OUT/sweep.csv`` atomically."""
    from ..io.atomic import write_text_atomic

    write_text_atomic(Path(out) / TABLE_FILE, text, tidy=False)
