"""The ``ancf2d advise`` command line: its arguments and the run that prints and writes.

``ancf2d advise SCENE.toml --tol REL [--probe NAME] [--json] [--write OUT.toml] [--chart PNG]
[--max-dofs N] [--max-time S] [--elements LIST] [--set KEY=VALUE ...] [--workers N |
--scheduler ADDRESS]``; see the package
docstring. Only the standard library is imported at the top, so that ``ancf2d --help`` starts
at once.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from .budget import DEFAULT_MAX_DOFS, DEFAULT_MAX_TIME

__all__ = ["EXIT_NO_CANDIDATE", "add_arguments", "run_advise"]

#: exit status when no model meets the tolerance within the budget
EXIT_NO_CANDIDATE = 3


def _elements_list(text):
    return [part for part in text.split(",") if part.strip()]


def add_arguments(parser):
    """Add the ``advise`` options to an argparse (sub)parser."""
    parser.add_argument("scene", help="scene file (TOML)")
    parser.add_argument("--tol", type=float, required=True, metavar="REL",
                        help="relative accuracy target of the probe displacement, 0 < REL < 1")
    parser.add_argument("--probe", metavar="NAME", help="probe to advise on (default: the first)")
    parser.add_argument("--json", action="store_true", help="print only the JSON report")
    parser.add_argument("--write", metavar="OUT.toml",
                        help="write the chosen scene here (and the chart next to it)")
    parser.add_argument("--chart", metavar="FILE.png", help="write the work-precision chart here")
    parser.add_argument("--max-dofs", type=int, default=DEFAULT_MAX_DOFS, metavar="N",
                        help=f"largest model to try (default {DEFAULT_MAX_DOFS})")
    parser.add_argument("--max-time", type=float, default=DEFAULT_MAX_TIME, metavar="S",
                        help=f"total seconds of runs (default {DEFAULT_MAX_TIME:g})")
    parser.add_argument("--elements", type=_elements_list, metavar="LIST",
                        help="comma-separated families to consider, e.g. 2432,1222")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene key before advising (repeatable)")
    from ..sweeps import positive_int

    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, metavar="N",
                       help="run each round's candidate runs together on a local dask cluster "
                            "of N worker processes (see 'ancf2d sweep')")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run them on an existing dask cluster, e.g. tcp://10.0.0.5:8786")
    return parser


def run_advise(args, stdout=None):
    """Do the advice for parsed arguments; return the exit status (0, or 3 if none qualifies).

    Raises :class:`~ancf2d.errors.InputError` for bad input.
    """
    from ..io.atomic import Outputs, check_file_target, writing
    from ..io.shell import about_option
    from ..progress import ProgressBar
    from ..scene import load_scene
    from .report import format_table, plot_chart, write_scene
    from .search import advise

    stdout = stdout or sys.stdout
    scene = load_scene(args.scene, args.set)
    chart = args.chart
    if chart is None and args.write:
        chart = str(Path(args.write).with_suffix(".png"))
    if args.write is not None:  # checked before the runs, not after them
        with about_option("--write"):
            check_file_target(args.write)
    if chart is not None:
        with about_option("--chart"):
            check_file_target(chart)
    bar = ProgressBar(None, label="advise", enabled=False if args.json else None,
                      unit="levels done")
    done = [0]  # the levels run so far: their number is not known in advance

    def progress(elapsed, label):
        done[0] += 1
        bar.label = f"advise {label}:"
        bar(done[0])

    from ..sweeps.engine import client_for

    try:
        with client_for(getattr(args, "workers", None), getattr(args, "scheduler", None)) as client:
            advisor = advise(scene, args.tol, probe=args.probe, elements=args.elements,
                             max_dofs=args.max_dofs, max_time=args.max_time,
                             progress=progress, client=client)
    finally:
        bar.close()
    report = advisor.report()
    with Outputs():  # the scene and the chart are renamed together at the end, or neither
        if args.write and advisor.best is not None:
            raw = advisor.chosen_scene()
            chosen = report["chosen"]
            comment = (f"written by ancf2d advise from {scene.path}\n"
                       f"probe {report['probe']}, tol {report['tol']:g}: estimated error "
                       f"{chosen['estimated_error']:.3e}, solver time "
                       f"{chosen['wall_time_s']:.4g} s")
            with writing("--write", args.write):
                write_scene(args.write, raw, comment)
            report["written"] = str(args.write)
        if chart:
            with writing("--chart", chart):
                plot_chart(report, chart)
            report["chart"] = str(chart)
    if args.json:
        json.dump(report, stdout, indent=2)
        stdout.write("\n")
    else:
        stdout.write(format_table(report) + "\n")
        if args.write and advisor.best is None:
            stdout.write(f"nothing written to {args.write}: no model qualifies\n")
    return 0 if advisor.best is not None else EXIT_NO_CANDIDATE
