"""``ancf2d.sweep``: plan the cases, run them on a dask client, write and return the table."""

from __future__ import annotations

from pathlib import Path

from . import engine
from .cases import check_first, expand, plan, specs_of
from .store import check_out_dir, write_table
from .table import as_table, csv_text, table_rows


def sweep(scene, vary=None, client=None, out=None, zip=False, overrides=(), workers=None,
          progress=None, results="json"):
    """Run a parameter sweep of one or several scenes on dask.distributed.

    Parameters
    ----------
    scene : path-like, Scene, (scene, vary) or list of them
        The base scene: a scene file, a validated :class:`~ancf2d.scene.Scene` or a sweep file
        (its base scenes and varied keys); or a list of these, each with its own cases, run
        on one client as one sweep (a ``(scene, vary)`` pair varies its own keys besides
        ``vary``). The table then has a ``scene`` column naming each case's base scene.
    vary : dict, optional
        Dotted scene key -> list of values, e.g. ``{"mesh.rectangle.nx": [1, 2, 4]}``, for
        every base scene (it replaces a sweep file's or pair's list of the same key).
    client : distributed.Client, optional
        Where the cases run; by default a LocalCluster of ``workers`` processes (default: as
        many as cores) started for this call and closed after it.
    out : path-like, optional
        Folder of the case files and ``sweep.csv``; a rerun with the same folder runs only the
        cases missing there.
    zip : bool
        Zip the value lists instead of their Cartesian product.
    overrides : iterable
        ``--set``-style overrides of every base scene.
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
        One row per case (see :func:`~ancf2d.sweeps.table.table_rows`); a DataFrame if pandas
        is installed.
    results : list of dict or Result
        Each case's results dictionary or Result (see ``results``), ``None`` for a failed
        case.

    Raises
    ------
    InputError
        A case is invalid (before any case runs), ``out`` is not a writable folder.
    """
    if results not in ("json", "objects"):
        raise ValueError(f"results = {results!r}: must be 'json' or 'objects'")
    objects = results == "objects"
    specs = specs_of(scene, vary, zip)
    started = begin(specs, client, out, workers, keep_results=objects, overrides=overrides)
    try:
        cases = plan(specs, overrides=overrides)
        if out is not None:
            out = check_out_dir(out)
    except BaseException:
        if started is not None:
            started.close()
        raise
    outcomes, _, rows = run(cases, client, out, workers, progress=progress,
                            keep_results=objects, started=started)
    return as_table(rows), [o["result" if objects else "results"] for o in outcomes]


def _case_files(out) -> int:
    try:
        return sum(1 for entry in Path(out).iterdir()
                   if entry.suffix == ".json" and not entry.name.startswith("."))
    except OSError:  # absent, not a folder: checked later
        return 0


def begin(specs, client=None, out=None, workers=None, dashboard=False, keep_results=False,
          overrides=()):
    """Start the sweep's own LocalCluster in the background (:class:`~.engine.LocalStart`)
    once the base scenes and the first case of every part are valid, before the other cases
    are validated and hashed; ``None`` where it may not be needed: a ``client`` (or a
    scheduler's address) is given, or
    ``out`` already holds at least as many case files as the sweep has cases (a rerun of a
    finished sweep; :func:`run` then starts one only if a case is missing).

    distributed is imported here, in the calling thread: the cluster's thread then spawns
    the workers at once, instead of sharing the interpreter with the validation first.

    Raises
    ------
    InputError
        A base scene or a part's first case is invalid, ``zip`` with lists of different
        lengths (before anything starts).
    """
    check_first(specs, overrides)
    if client is not None:
        return None
    count = sum(len(expand(spec.vary, spec.zip)) for spec in specs)
    if out is not None and not keep_results and _case_files(out) >= count:
        return None
    import distributed  # noqa: F401

    return engine.LocalStart(workers, dashboard)


def run(cases, client, out, workers=None, dashboard=False, progress=None, announce=None,
        keep_results=False, started=None):
    """Run ``cases`` on ``client``, or on a LocalCluster of its own (``started`` by
    :func:`begin`, or started here) when some case is not in ``out`` yet; returns (outcomes,
    how many were taken from ``out``, rows) and writes ``out/sweep.csv``.
    ``announce(client)`` is called once a cluster of its own is up; ``started`` is closed in
    any case."""
    done = engine.pending(cases, out, keep_results)
    own = None
    try:
        if client is None and done[1]:
            own, started = started or engine.LocalStart(workers, dashboard), None
            client = own.client()
            if announce is not None:
                announce(client)
        outcomes, skipped = engine.execute(cases, client, out, progress, keep_results, done)
    finally:
        for start in (own, started):
            if start is not None:
                start.close()
    rows = table_rows(cases, outcomes)
    if out is not None:
        write_table(Path(out), csv_text(rows))
    return outcomes, skipped, rows
