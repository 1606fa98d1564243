"""The ``ancf2d`` command line.

``ancf2d run SCENE.toml [--json] [--set KEY=VALUE ...] [--output FILE]``

Exit status: 0 success; 2 bad input (one line ``error: ...`` on stderr naming the key, value or
file); 3 the solver failed (the message says what was last converged). Heavy modules are
imported only when a command needs them, so that ``ancf2d --help`` starts at once.
"""

import argparse
import json
import sys

EXIT_INPUT = 2
EXIT_SOLVER = 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(EXIT_INPUT, f"error: {message} (see 'ancf2d --help')\n")


def _parser():
    from . import __version__

    parser = _Parser(prog="ancf2d", description="Planar ANCF finite elements: solve scenes.")
    parser.add_argument("--version", action="version", version=f"ancf2d {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = commands.add_parser("run", help="solve a scene file and report the results")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--json", action="store_true", help="print only the results JSON")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scene key, e.g. mesh.rectangle.nx=8 (repeatable)")
    run.add_argument("-o", "--output", metavar="FILE", help="also write the results JSON here")
    commands.add_parser("elements", help="list the element families")
    return parser


def _summary(results):
    lines = []
    if results.get("title"):
        lines.append(results["title"])
    stats = results["stats"]
    head = (f"element {results['element']}, {results['dofs']} DOF, "
            f"{results['mesh']['cells']} cells; {results['analysis']}: ")
    if results["analysis"] == "dynamic":
        lines.append(head + f"{results['integrator']}, {stats['steps']} steps "
                     f"({stats['rejected_steps']} rejected), {stats['newton_iterations']} "
                     f"Newton iterations, {stats['wall_time_s']:.3f} s")
        lines.append(f"{'probe':<12} {'t':>8} {'ux':>14} {'uy':>14}   (at the end time)")
        for name, probe in results["probes"].items():
            ux, uy = probe["displacement"][-1]
            lines.append(f"{name:<12} {probe['t'][-1]:8.4g} {ux:14.8g} {uy:14.8g}")
        return "\n".join(lines)
    if results["analysis"] == "relaxation":
        lines.append(head + f"{stats['pseudo_time_steps']} pseudo-time steps, period "
                     f"{stats['period_s']:.4g} s, {stats['wall_time_s']:.3f} s")
    else:
        lines.append(head + f"{stats['load_steps']} load steps, {stats['newton_iterations']} "
                     f"Newton iterations, {stats['cutbacks']} cut-backs, "
                     f"{stats['wall_time_s']:.3f} s")
    if results["probes"]:
        lines.append(f"{'probe':<12} {'x':>12} {'y':>12} {'ux':>14} {'uy':>14}")
        for name, probe in results["probes"].items():
            x, y = probe["reference"]
            ux, uy = probe["displacement"]
            lines.append(f"{name:<12} {x:12.6g} {y:12.6g} {ux:14.8g} {uy:14.8g}")
    return "\n".join(lines)


def _run(args):
    from .progress import ProgressBar
    from .results import write_json_atomic
    from .run import run_scene
    from .scene import load_scene

    scene = load_scene(args.scene, args.set)
    bar = None
    if scene.analysis.type == "dynamic":
        bar = ProgressBar(scene.analysis.t_end, label="t", enabled=None if not args.json else False)
    try:
        results = run_scene(scene, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    if args.output:
        write_json_atomic(args.output, results)
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(_summary(results))


def _elements():
    from .elements import ELEMENTS

    for code, family in ELEMENTS.items():
        print(f"{code}  {family.cell:<5} {family.description}")


def main(argv=None):
    """Entry point of the console script; returns the exit status."""
    args = _parser().parse_args(argv)
    from .errors import InputError, SolverError

    try:
        if args.command == "run":
            _run(args)
        elif args.command == "elements":
            _elements()
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_INPUT
    except SolverError as error:
        print(f"error: solver failed: {error}", file=sys.stderr)
        return EXIT_SOLVER
    return 0


if __name__ == "__main__":
    sys.exit(main())
