"""``ancf2d sweep``: the options, and the command (plan, run, print, exit status)."""

from __future__ import annotations

import json
import sys

from ..errors import InputError
from .cases import (
    STATUS_INPUT,
    STATUS_SOLVER,
    SweepSpec,
    merge_vary,
    notes,
    parse_vary,
    plan,
    read_sweep_specs,
    value_text,
)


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
    parser.add_argument("scene", nargs="+", metavar="FILE",
                        help="scene file, or sweep file (scene = ..., [vary], zip; or "
                             "[[sweep]] parts); several files are one sweep on one cluster")
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2,...",
                        help="a scene key and its values, e.g. mesh.rectangle.nx=1,2,4 "
                             "(repeatable; for every base scene; replaces a sweep file's "
                             "list of that key)")
    parser.add_argument("--zip", action="store_true",
                        help="zip the value lists (the i-th of each) instead of their product")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a key of every base scene (repeatable)")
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


def specs_of_arguments(args) -> list[SweepSpec]:
    """The parts of the sweep: every FILE's, with the ``--vary`` lists and ``--zip``."""
    given = dict(parse_vary(text) for text in args.vary)
    return [SweepSpec(spec.scene, merge_vary(spec.vary, given), spec.zip or args.zip)
            for path in (args.scene if isinstance(args.scene, list) else [args.scene])
            for spec in read_sweep_specs(path)]


def run_sweep(args, stdout=None, stderr=None) -> int:
    """``ancf2d sweep``: returns the exit status (0, or 3 if a case failed in the solver, 2 if
    a case failed on its input)."""
    from ..progress import CountBar
    from .api import begin, run
    from .engine import check_dashboard, connect
    from .store import check_out_dir

    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    specs = specs_of_arguments(args)
    if args.dashboard:
        if args.scheduler:
            raise InputError("--dashboard: the dashboard of an existing cluster is its "
                             "scheduler's (dask scheduler serves it on port 8787)")
        check_dashboard()
    # the local cluster starts while the cases are checked (a bad case closes it unused);
    # with --scheduler none is started
    started = begin(specs, client=args.scheduler, out=args.out, workers=args.workers,
                    dashboard=args.dashboard, overrides=args.set)
    client = bar = None
    try:
        cases = plan(specs, overrides=args.set)
        for note in notes(cases):
            print(f"note: {note}", file=stderr)
        out = check_out_dir(args.out) if args.out else None
        bar = CountBar(len(cases), label="cases", enabled=False if args.json else None,
                       stream=stderr)
        client = connect(args.scheduler) if args.scheduler else None

        def announce(local):
            if args.dashboard:
                print(f"dashboard: {local.dashboard_link}", file=stderr)

        _, skipped, rows = run(cases, client, out, args.workers, args.dashboard,
                               progress=bar, announce=announce, started=started)
        started = None  # run() closed it
    finally:
        if started is not None:
            started.close()
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
    if args.json:
        json.dump(rows, stdout, indent=2, default=value_text)
        stdout.write("\n")
    else:
        from .table import format_table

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
