"""Parameter sweeps on dask.distributed: many cases of one scene, warm workers, resumable.

One concept, the client side of a sweep (cases, hashes, the engine, the table and its
command line); what runs on a worker is :mod:`ancf2d.sweep_worker`.

``ancf2d sweep SCENE.toml --vary KEY=V1,V2,... [--vary ...] [--zip] [--out DIR] [--json]``
``[--workers N | --scheduler ADDRESS] [--dashboard] [--set KEY=VALUE ...]``

``ancf2d sweep SWEEP.toml [...]`` reads what varies from a *sweep file*::

    scene = "cantilever.toml"         # the base scene, relative to the sweep file
    zip = false                       # optional: zip the lists instead of their product
    [vary]                            # dotted scene keys -> lists of values
    "mesh.rectangle.nx" = [1, 2, 4, 8]
    "mesh.element" = ["2432", "2332"]

Cases
-----
Every case is the base scene with one value of each varied key set as by ``--set``
(:func:`ancf2d.scene.apply_override`): the Cartesian product of the lists, the last key
varying fastest, or with ``zip`` the i-th value of every list (the lists must be equally long).
Every case is validated before anything runs: a bad key or value raises
:class:`~ancf2d.errors.InputError` naming the case, so the command line exits with status 2
before any cluster starts.

Engine
------
The cases run as tasks on a :class:`distributed.Client`: by default on a
:class:`distributed.LocalCluster` of worker processes (one thread each, as many as cores,
``--workers N``) listening on 127.0.0.1 only, without a dashboard unless ``--dashboard``; or on
an existing cluster (``--scheduler ADDRESS``: ``dask scheduler`` / ``dask worker``,
dask-jobqueue). A worker plugin (:class:`WarmUp`) imports ancf2d on every worker and runs a
tiny model of every element family and analysis of the sweep once, so that the compiled
kernels are loaded before the first case. The client alone touches ``--out``: workers need no
shared file system.

Output and resuming
-------------------
With ``out``, every finished case is written at once, atomically, to ``OUT/<hash>.json``, the
hash being the SHA-256 of the validated scene (``Scene.raw``, with the content of a mesh file)
and the ancf2d version (:func:`case_hash`). For a case that ran, the file is its results JSON
(what ``ancf2d run --json`` prints) plus a ``"sweep"`` entry ``{"hash", "status", "message",
"wall_time_s", "values"}``; a failed case's file has ``"sweep"`` and ``"scene"`` only. A rerun
with the same ``out`` takes every case whose file exists with its hash from the file and runs
only the others, so a sweep killed at any point loses at most the cases in flight. At the end
``OUT/sweep.csv`` holds the table (:func:`table_rows`).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError

#: Row status of a case that ran, failed on its input (at build time) or in the solver.
STATUS_OK, STATUS_INPUT, STATUS_SOLVER = "ok", "input-error", "solver-failure"
SWEEP_FILE_KEYS = ("scene", "vary", "zip")
TABLE_FILE = "sweep.csv"


# ------------------------------------------------------------------------------------------
# What varies
# ------------------------------------------------------------------------------------------


def parse_vary(text: str) -> tuple[str, list]:
    """Split a ``--vary KEY=V1,V2,...`` argument into its dotted key and list of values.

    The values are read as the items of a TOML array (``1,2,4`` -> ints, ``"2432","2332"`` ->
    strings, ``[0,-1],[0,-2]`` -> lists, ``{nx=2,ny=1},{nx=4,ny=1}`` -> tables); if that is not
    valid TOML, they are split at the commas and each is read as by ``--set``
    (:func:`ancf2d.scene.parse_override`: ``clamp,pin`` -> two strings).

    Raises
    ------
    InputError
        No ``=``, an empty key or no values.
    """
    from .scene import parse_override, tomllib

    name, sep, rest = text.partition("=")
    key = name.strip()
    segments = [s.strip() for s in key.split(".")]
    if not sep or not all(segments):
        raise InputError(f"--vary {text!r}: expected KEY=V1,V2,... with a dotted KEY, e.g. "
                         f"mesh.rectangle.nx=1,2,4")
    key = ".".join(segments)
    try:
        parsed = tomllib.loads(f"v = [{rest}]")
        values = parsed["v"] if set(parsed) == {"v"} else None
    except tomllib.TOMLDecodeError:
        values = None
    if values is None:
        values = [parse_override(f"{key}={item}")[1] for item in rest.split(",")]
    if not values or (not rest.strip()):
        raise InputError(f"--vary {text!r}: no values")
    return key, values


def _flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """Dotted keys of the leaves of nested tables (TOML's bare ``a.b.c = [...]`` nests)."""
    flat = {}
    for name, value in table.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{key}."))
        else:
            flat[key] = value
    return flat


def _check_vary(vary: dict, where: str) -> dict[str, list]:
    checked = {}
    for key, values in vary.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise InputError(f"{where}{key}: expected a non-empty list of values, got "
                             f"{values!r}")
        checked[str(key)] = list(values)
    return checked


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the base scene file, the varied keys and how they combine."""

    scene: Path
    vary: dict
    zip: bool = False


def read_sweep_spec(path: str | os.PathLike) -> SweepSpec:
    """Read ``path``: a sweep file (a top-level ``scene`` key) or a plain scene file.

    A scene file gives ``SweepSpec(path, {}, False)``: the ``--vary`` arguments say what varies.

    Raises
    ------
    InputError
        The file is missing or not TOML, an unknown top-level key of a sweep file, ``scene`` not
        a string, ``zip`` not a boolean, a ``[vary]`` entry not a non-empty list.
    """
    from .scene import tomllib

    path = Path(path)
    try:
        with open(path, "rb") as stream:
            data = tomllib.load(stream)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    if "scene" not in data:
        return SweepSpec(path, {}, False)
    unknown = sorted(set(data) - set(SWEEP_FILE_KEYS))
    if unknown:
        raise InputError(f"{path}: unknown key {unknown[0]!r} in a sweep file (expected "
                         f"{', '.join(SWEEP_FILE_KEYS)})")
    if not isinstance(data["scene"], str):
        raise InputError(f"{path}: scene = {data['scene']!r}: expected a file name (a string)")
    zipped = data.get("zip", False)
    if not isinstance(zipped, bool):
        raise InputError(f"{path}: zip = {zipped!r}: expected true or false")
    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise InputError(f"{path}: vary: expected a table of dotted keys to lists")
    return SweepSpec(path.parent / data["scene"], _check_vary(_flatten(vary), f"{path}: vary."),
                     zipped)


def expand(vary: dict[str, list], zip: bool = False) -> list[dict[str, Any]]:
    """The cases' values: ``{key: value}`` per case, in order.

    The Cartesian product of the lists (the last key varies fastest), or with ``zip`` their
    i-th items; no varied key gives one case, the base scene.

    Raises
    ------
    InputError
        ``zip`` with lists of different lengths.
    """
    vary = _check_vary(dict(vary), "vary: ")
    keys = list(vary)
    if zip:
        lengths = {len(v) for v in vary.values()}
        if len(lengths) > 1:
            sizes = ", ".join(f"{k} has {len(v)}" for k, v in vary.items())
            raise InputError(f"zip: the varied keys need equally many values ({sizes})")
        combos = list(_zip(*vary.values()))
    else:
        combos = list(itertools.product(*vary.values()))
    return [dict(_zip(keys, combo)) for combo in combos]


_zip = zip  # the builtin, shadowed by the ``zip`` arguments


# ------------------------------------------------------------------------------------------
# Cases: validated scenes and their hashes
# ------------------------------------------------------------------------------------------


def case_hash(scene) -> str:
    """SHA-256 (hex) of the validated scene and the ancf2d version: the case's identity.

    ``scene.raw`` as canonical JSON (sorted keys, floats exactly), the content of a mesh file
    (so that editing the file is a new case) and ``ancf2d.__version__``.
    """
    from . import __version__

    digest = hashlib.sha256()
    digest.update(json.dumps({"ancf2d_version": __version__, "scene": scene.raw},
                             sort_keys=True, separators=(",", ":")).encode())
    mesh_file = scene.raw.get("mesh", {}).get("file")
    if mesh_file:
        digest.update(Path(mesh_file).read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class Case:
    """One case: its index, the varied values, the validated scene and its hash."""

    index: int
    values: dict
    scene: Any
    hash: str

    def describe(self) -> str:
        """``KEY=VALUE, ...`` of the varied keys."""
        return ", ".join(f"{k}={_text(v)}" for k, v in self.values.items()) or "base scene"


def _with_overrides(scene, pairs):
    """A validated copy of ``scene`` with ``(dotted key, value)`` pairs set, in order, as by
    ``--set`` (:meth:`ancf2d.scene.Scene.replace`: a key that selects a variant drops the keys
    the new variant does not take)."""
    pairs = list(pairs)
    return scene.replace(dict(pairs)) if pairs else scene


def plan(scene, vary: dict[str, list], zip: bool = False, overrides=()) -> list[Case]:
    """Validate every case of a sweep before anything runs.

    Parameters
    ----------
    scene : path-like or Scene
        The base scene: a scene file, or a validated :class:`~ancf2d.scene.Scene`.
    vary : dict
        Dotted key -> list of values.
    zip : bool
        Zip the lists instead of taking their product.
    overrides : iterable
        ``--set``-style overrides applied to the base scene first.

    Raises
    ------
    InputError
        The base scene or a case is invalid; the message names the case and its values.
    """
    from .scene import load_scene

    if isinstance(scene, (str, os.PathLike)):
        base = load_scene(scene, overrides)
    else:
        base = _with_overrides(scene, [_pair(o) for o in overrides])
    cases = []
    for index, values in enumerate(expand(vary, zip)):
        try:
            case_scene = _with_overrides(base, values.items())
        except InputError as error:
            text = ", ".join(f"{k}={_text(v)}" for k, v in values.items())
            raise InputError(f"case {index} ({text}): {error}") from None
        cases.append(Case(index, values, case_scene, case_hash(case_scene)))
    return cases


def notes(cases: list[Case]) -> list[str]:
    """What setting the varied keys dropped (:attr:`ancf2d.scene.Scene.notes`), each once."""
    return list(dict.fromkeys(note for case in cases for note in case.scene.notes))


def _pair(override):
    from .scene import parse_override

    if isinstance(override, str):
        key, value = parse_override(override)
        return ".".join(key), value
    return override


# ------------------------------------------------------------------------------------------
# On the workers
# ------------------------------------------------------------------------------------------


def _signature(raw: dict) -> tuple:
    analysis = raw["analysis"]
    return raw["mesh"]["element"], analysis.get("type", "static"), analysis.get("integrator")


# ------------------------------------------------------------------------------------------
# On the client
# ------------------------------------------------------------------------------------------


def _record_file(out: Path, case: Case) -> Path:
    return out / f"{case.hash}.json"


def _case_file(case: Case, outcome: dict) -> dict:
    """What ``OUT/<hash>.json`` holds for a finished case."""
    sweep = {"hash": case.hash, "status": outcome["status"], "message": outcome["message"],
             "wall_time_s": outcome["wall_time_s"], "values": case.values}
    if outcome["results"] is None:
        return {"sweep": sweep, "scene": case.scene.raw}
    return {**outcome["results"], "sweep": sweep}


def _outcome(data: dict) -> dict:
    """The worker's outcome back from a case file."""
    sweep = data["sweep"]
    results = None
    if sweep["status"] == STATUS_OK:
        results = {k: v for k, v in data.items() if k != "sweep"}
    return {"status": sweep["status"], "message": sweep["message"],
            "wall_time_s": sweep["wall_time_s"], "results": results}


def _load_done(out: Path, case: Case):
    """The outcome stored for ``case`` in ``out``, or ``None`` (absent, unreadable, stale)."""
    try:
        data = json.loads(_record_file(out, case).read_text())
        if data["sweep"]["hash"] == case.hash:
            return _outcome(data)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


def check_out_dir(out) -> Path:
    """``out`` as a Path, created if needed; an InputError if it cannot be a folder."""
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
    return out


def execute(cases: list[Case], client, out=None, progress=None,
            keep_results=False) -> tuple[list[dict], int]:
    """Run the cases not already in ``out`` on ``client``; returns (outcomes in case order,
    how many were taken from ``out``). With ``keep_results`` every case runs (none is taken
    from ``out``) and each outcome holds its :class:`~ancf2d.result.Result` (``"result"``).

    Each outcome is written to ``out`` (atomically) as soon as it arrives. ``progress``, if
    given, is called with ``(done, failed)`` after each case.
    """
    from distributed import KilledWorker, as_completed

    from . import __version__
    from .results import write_json_atomic
    from .sweep_worker import WarmUp, run_case

    out = None if out is None else Path(out)
    outcomes: list = [None] * len(cases)
    todo = []
    for case in cases:
        done = _load_done(out, case) if out is not None and not keep_results else None
        if done is None:
            todo.append(case)
        else:
            outcomes[case.index] = done
    skipped = len(cases) - len(todo)
    failed = sum(o["status"] != STATUS_OK for o in outcomes if o is not None)
    if progress is not None:
        progress(skipped, failed)
    if not todo:
        return outcomes, skipped
    samples = {}
    for case in todo:
        samples.setdefault(_signature(case.scene.raw), (case.scene.raw, _path(case.scene)))
    client.register_plugin(WarmUp(list(samples.values())))
    by_key: dict[str, list[Case]] = {}
    for case in todo:
        by_key.setdefault(f"ancf2d-case-{case.hash}", []).append(case)
    keys = list(by_key)
    first = [group[0] for group in by_key.values()]
    futures = client.map(run_case, [c.scene.raw for c in first], [_path(c.scene) for c in first],
                         [__version__] * len(first), [keep_results] * len(first),
                         key=keys if not keep_results else [f"{k}-result" for k in keys],
                         retries=0)
    done = skipped
    for future in as_completed(futures):
        try:
            outcome, keep = future.result(), True
        except KilledWorker as error:  # the case itself killed workers (memory?): not kept,
            outcome, keep = {"status": STATUS_SOLVER, "results": None, "wall_time_s": None,
                             "message": f"the case killed its worker repeatedly ({error})"}, \
                False  # so that a rerun tries again
        for case in by_key[future.key.removesuffix("-result")]:
            outcomes[case.index] = outcome
            if out is not None and keep:
                write_json_atomic(_record_file(out, case), _case_file(case, outcome))
            done += 1
            failed += outcome["status"] != STATUS_OK
        future.release()
        if progress is not None:
            progress(done, failed)
    return outcomes, skipped


def _path(scene) -> str | None:
    return None if scene.path is None else str(scene.path)


# ------------------------------------------------------------------------------------------
# The table
# ------------------------------------------------------------------------------------------


def _text(value) -> str:
    """A varied value as text: strings as they are, numbers exactly, lists/tables as JSON."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    return repr(value)


def _final(displacement):
    """The last [ux, uy] of a probe (dynamic results give a list of samples)."""
    if displacement and isinstance(displacement[0], list):
        return displacement[-1]
    return displacement


def table_rows(cases: list[Case], outcomes: list[dict]) -> list[dict]:
    """One row per case: the table of the sweep.

    Columns: ``case`` (index), the varied keys (dotted), ``status`` (``ok`` /
    ``input-error`` / ``solver-failure``), ``message`` (empty if ok), ``<probe>.ux`` and
    ``<probe>.uy`` for every probe (m; dynamic runs: at the end time), ``dofs``, the solver's
    stats by their results names except ``wall_time_s``, which is called ``solver_time_s`` here
    (s), ``wall_time_s`` (the case's whole time on its worker, s) and ``hash``. A value a row
    lacks (a failed case's probes) is ``None``.
    """
    rows, extra = [], {}
    for case, outcome in zip(cases, outcomes, strict=True):
        row = {"case": case.index, **case.values, "status": outcome["status"],
               "message": outcome["message"]}
        results = outcome["results"] or {}
        measured = {}
        for name, probe in results.get("probes", {}).items():
            ux, uy = _final(probe["displacement"])
            measured[f"{name}.ux"], measured[f"{name}.uy"] = ux, uy
        if results:
            measured["dofs"] = results["dofs"]
        for key, value in results.get("stats", {}).items():
            measured["solver_time_s" if key == "wall_time_s" else key] = value
        for key in measured:
            extra.setdefault(key, None)
        rows.append((row, measured, outcome["wall_time_s"], case.hash))
    table = []
    for row, measured, wall, digest in rows:
        table.append({**row, **{k: measured.get(k) for k in extra}, "wall_time_s": wall,
                      "hash": digest})
    return table


def csv_text(rows: list[dict]) -> str:
    """The table as CSV: numbers exactly (``repr``), lists as JSON, ``None`` empty."""
    if not rows:
        return ""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    columns = list(rows[0])
    writer.writerow(columns)
    for row in rows:
        writer.writerow(["" if row[c] is None else _text(row[c]) for c in columns])
    return buffer.getvalue()


def write_text_atomic(path: Path, text: str) -> None:
    """Write text through a temporary file in the same folder and a rename."""
    import tempfile

    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", newline="") as stream:
            stream.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def format_table(rows: list[dict]) -> str:
    """An aligned text table of the main columns (for a person)."""
    if not rows:
        return "(no cases)"
    skip = {"message", "hash"}
    columns = [c for c in rows[0] if c not in skip]

    def cell(value):
        if value is None:
            return "-"
        if isinstance(value, float):
            return f"{value:.8g}"
        return _text(value)

    cells = [[cell(row[c]) for c in columns] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    for row in rows:
        if row["message"]:
            lines.append(f"case {row['case']}: {row['status']}: {row['message']}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# Clusters
# ------------------------------------------------------------------------------------------


def default_workers() -> int:
    """As many workers as cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def local_cluster(workers=None, dashboard=False):
    """A LocalCluster of ``workers`` processes (one thread each) on 127.0.0.1.

    No dashboard unless ``dashboard`` (then on a free port of 127.0.0.1; it needs bokeh).
    """
    import logging

    from distributed import LocalCluster

    workers = default_workers() if workers is None else int(workers)
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                        host="127.0.0.1", scheduler_port=0,
                        dashboard_address="127.0.0.1:0" if dashboard else None,
                        silence_logs=logging.ERROR)


def connect(address, timeout=10):
    """A Client of the scheduler at ``address``; an InputError if it cannot be reached."""
    from distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(f"--scheduler {address}: cannot connect: {error}") from None


@contextlib.contextmanager
def engine(workers=None, scheduler=None):
    """A dask client for ``--workers N`` (a LocalCluster of its own, closed at the end) or
    ``--scheduler ADDRESS``; ``None`` when neither is given (run in this process)."""
    if scheduler is None and workers is None:
        yield None
        return
    from distributed import Client

    cluster = None
    if scheduler is not None:
        client = connect(scheduler)
    else:
        cluster = local_cluster(workers)
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def check_dashboard():
    """An InputError if the dashboard's package (bokeh) is missing."""
    import importlib.util

    if importlib.util.find_spec("bokeh") is None:
        raise InputError("--dashboard needs bokeh (pip install 'bokeh>=3.1')")


# ------------------------------------------------------------------------------------------
# Python entry point
# ------------------------------------------------------------------------------------------


def _as_table(rows):
    try:
        import pandas
    except ImportError:
        return rows
    return pandas.DataFrame(rows)


def sweep(scene, vary=None, client=None, out=None, zip=False, overrides=(), workers=None,
          progress=None, results="json"):
    """Run a parameter sweep of a scene on dask.distributed.

    Parameters
    ----------
    scene : path-like or Scene
        The base scene (a scene file or a validated scene).
    vary : dict, optional
        Dotted scene key -> list of values, e.g. ``{"mesh.rectangle.nx": [1, 2, 4]}``.
    client : distributed.Client, optional
        Where the cases run; by default a LocalCluster of ``workers`` processes (default: as
        many as cores) started for this call and closed after it.
    out : path-like, optional
        Folder of the case files and ``sweep.csv``; a rerun with the same folder runs only the
        cases missing there.
    zip : bool
        Zip the value lists instead of their Cartesian product.
    overrides : iterable
        ``--set``-style overrides of the base scene.
    progress : callable, optional
        Called with ``(done, failed)`` after each case.
    results : {"json", "objects"}
        What to return for each case: its results dictionary (as ``ancf2d run --json``;
        cases already in ``out`` are not run again), or its :class:`~ancf2d.result.Result`
        (sent back from the worker, with the whole field: ``field(points)``,
        ``to_pyvista()``; every case runs, since a stored results file holds no field).

    Returns
    -------
    table : pandas.DataFrame or list of dict
        One row per case (see :func:`table_rows`); a DataFrame if pandas is installed.
    results : list of dict or Result
        Each case's results dictionary or Result (see ``results``), ``None`` for a failed
        case.

    Raises
    ------
    InputError
        A case is invalid (before anything runs), ``out`` is not a writable folder.
    """
    if results not in ("json", "objects"):
        raise ValueError(f"results = {results!r}: must be 'json' or 'objects'")
    cases = plan(scene, vary or {}, zip, overrides)
    if out is not None:
        out = check_out_dir(out)
    objects = results == "objects"
    outcomes, _, rows = _run(cases, client, out, workers, progress=progress,
                             keep_results=objects)
    return _as_table(rows), [o["result" if objects else "results"] for o in outcomes]


def _run(cases, client, out, workers=None, dashboard=False, progress=None, announce=None,
         keep_results=False):
    """Run ``cases`` on ``client`` (or a LocalCluster of its own); returns (outcomes, skipped,
    rows) and writes ``out/sweep.csv``."""
    cluster = None
    needed = out is None or keep_results or any(_load_done(out, c) is None for c in cases)
    if client is None and needed:
        from distributed import Client

        cluster = local_cluster(workers, dashboard)
        client = Client(cluster)
        if announce is not None:
            announce(client)
    try:
        outcomes, skipped = execute(cases, client, out, progress, keep_results)
    finally:
        if cluster is not None:
            client.close()
            cluster.close()
    rows = table_rows(cases, outcomes)
    if out is not None:
        write_text_atomic(Path(out) / TABLE_FILE, csv_text(rows))
    return outcomes, skipped, rows


# ------------------------------------------------------------------------------------------
# Command line
# ------------------------------------------------------------------------------------------


def positive_int(text):
    """argparse type: an integer >= 1."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def add_arguments(parser):
    """The options of ``ancf2d sweep``."""
    parser.add_argument("scene", help="scene file, or sweep file (scene = ..., [vary], zip)")
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2,...",
                        help="a scene key and its values, e.g. mesh.rectangle.nx=1,2,4 "
                             "(repeatable; replaces the sweep file's list of that key)")
    parser.add_argument("--zip", action="store_true",
                        help="zip the value lists (the i-th of each) instead of their product")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a key of the base scene (repeatable)")
    parser.add_argument("--out", metavar="DIR",
                        help="write each case's results JSON (named by its hash) and sweep.csv "
                             "into DIR; a rerun runs only the cases missing there")
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, metavar="N",
                       help="worker processes of the local cluster (default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on an existing dask cluster, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--dashboard", action="store_true",
                        help="serve the dask dashboard of the local cluster on 127.0.0.1")


def run_sweep(args, stdout=None, stderr=None) -> int:
    """``ancf2d sweep``: returns the exit status (0, or 3 if a case failed in the solver, 2 if
    a case failed on its input)."""
    from .progress import CountBar

    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    spec = read_sweep_spec(args.scene)
    vary = dict(spec.vary)
    for text in args.vary:
        key, values = parse_vary(text)
        vary.pop(key, None)
        vary[key] = values
    cases = plan(spec.scene, vary, spec.zip or args.zip, args.set)
    for note in notes(cases):
        print(f"note: {note}", file=stderr)
    out = check_out_dir(args.out) if args.out else None
    if args.dashboard:
        if args.scheduler:
            raise InputError("--dashboard: the dashboard of an existing cluster is its "
                             "scheduler's (dask scheduler serves it on port 8787)")
        check_dashboard()
    bar = CountBar(len(cases), label="cases", enabled=False if args.json else None,
                   stream=stderr)
    client = connect(args.scheduler) if args.scheduler else None

    def announce(local):
        if args.dashboard:
            print(f"dashboard: {local.dashboard_link}", file=stderr)

    try:
        outcomes, skipped, rows = _run(cases, client, out, args.workers, args.dashboard,
                                       progress=bar, announce=announce)
    finally:
        bar.close()
        if client is not None:
            client.close()
    if args.json:
        json.dump(rows, stdout, indent=2, default=_text)
        stdout.write("\n")
    else:
        print(format_table(rows), file=stdout)
    if skipped:
        print(f"{skipped} of {len(cases)} cases taken from {out}", file=stderr)
    solver = sum(r["status"] == STATUS_SOLVER for r in rows)
    bad = sum(r["status"] == STATUS_INPUT for r in rows)
    if solver or bad:
        parts = [f"{n} {what}" for n, what in ((solver, "failed in the solver"),
                                                (bad, "failed on their input")) if n]
        print(f"error: {' and '.join(parts)} of {len(rows)} cases (see the table's message "
              f"column)", file=stderr)
    if solver:
        return 3
    if bad:
        return 2
    return 0
