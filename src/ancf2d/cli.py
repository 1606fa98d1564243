"""The ``ancf2d`` command line.

``ancf2d run SCENE.toml [--json] [--set KEY=VALUE ...] [--unset KEY ...] [--output FILE]``
``[--vtk DIR] [--png FILE] [--gif FILE] [--subdivide K] [--field NAME] [--scale S] [--fps N]``
``[--size WxH]``

``ancf2d advise SCENE.toml --tol REL [--probe NAME] [--json] [--write OUT.toml] ...``

``ancf2d warmup``: compile the solver loops ahead of the first run (see :mod:`ancf2d.warmup`).
``ancf2d sweep FILE [FILE ...] --vary KEY=V1,V2,... [--zip] [--out DIR] [--json]``
``[--workers N] [--scheduler ADDRESS] [--dashboard]`` (see :mod:`ancf2d.sweeps`)

Exit status: 0 success; 2 bad input (one line ``error: ...`` on stderr naming the key, value or
file); 3 the solver failed (the message says what was last converged). Heavy modules are
imported only when a command needs them, so that ``ancf2d --help`` starts at once.
"""

import argparse
import json
import signal
import sys

from .errors import one_line

EXIT_INPUT = 2
EXIT_SOLVER = 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # a subcommand's parser points to its own help (``ancf2d run --help``)
        self.exit(EXIT_INPUT, one_line(f"error: {message} (see '{self.prog} --help')") + "\n")


#: The subcommands.
_COMMANDS = ("run", "advise", "warmup", "sweep", "elements")

#: Colour fields of --png/--gif (kept here so that --help needs no pyvista).
_COLOR_FIELDS = ("von_mises", "displacement", "Sxx", "Syy", "Sxy", "Exx", "Eyy", "Exy")


def _subdivide(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= 64:
        raise argparse.ArgumentTypeError(f"{value} is out of range 1 ... 64")
    return value


def _positive(text, upper, what):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 < value <= upper:
        raise argparse.ArgumentTypeError(f"{text} is out of range: {what}")
    return value


def _scale(text):
    return _positive(text, 1e9, "a magnification > 0")


def _fps(text):
    return _positive(text, 50.0, "frames per second in (0, 50] (GIF players show no more)")


def _parser(command=None):
    """The command line's parser; with ``command`` (the subcommand given), the other
    subcommands get their names and help but not their arguments, so that ``ancf2d run``
    does not import the advice and sweep modules."""
    from . import __version__

    parser = _Parser(prog="ancf2d", description="Planar ANCF finite elements: solve scenes.")
    parser.add_argument("--version", action="version", version=f"ancf2d {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = commands.add_parser(
        "run", help="solve a scene file and report the results",
        description="Solve a TOML scene file (statics, relaxation or dynamics) and print a "
                    "summary, or the results JSON with --json; optionally write ParaView files "
                    "and pictures.")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--json", action="store_true", help="print only the results JSON")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scene key, e.g. mesh.rectangle.nx=8 (repeatable)")
    run.add_argument("--unset", action="append", default=[], metavar="KEY",
                     help="remove a scene key before the overrides, e.g. analysis.load_steps "
                          "(repeatable)")
    run.add_argument("-o", "--output", metavar="FILE", help="also write the results JSON here")
    out = run.add_argument_group("pictures and files (see README, 'Output')")
    out.add_argument("--vtk", metavar="DIR",
                     help="write the deformed state(s) for ParaView into DIR: SCENE.vtu "
                          "(statics: and SCENE_path.pvd over the load steps), or SCENE.pvd "
                          "with one .vtu per output sample (dynamic)")
    out.add_argument("--png", metavar="FILE",
                     help="picture of the deformed shape over the undeformed outline (dynamic: "
                          "several instants in one picture)")
    out.add_argument("--gif", metavar="FILE",
                     help="animation of a dynamic run in real time (see --fps) (.gif; .mp4 "
                          "with imageio-ffmpeg)")
    out.add_argument("--subdivide", metavar="K", type=_subdivide, default=None,
                     help="draw each element as K x K sub-cells (beam: K along the axis); "
                          "default: from the curvature (pictures: and the cells' size in "
                          "pixels)")
    out.add_argument("--field", default="von_mises", choices=_COLOR_FIELDS,
                     help="colour of --png/--gif (default von_mises: von Mises of the Cauchy "
                          "stress, Pa)")
    out.add_argument("--scale", metavar="S", type=_scale, default=1.0,
                     help="magnify the displacements of --png/--gif by S (stated in the "
                          "caption); default 1, true scale")
    out.add_argument("--fps", metavar="N", type=_fps, default=None,
                     help="frames per second of --gif (every output sample shown); default: "
                          "real time, at most 50 frames/s (samples skipped where needed)")
    out.add_argument("--size", "--png-size", dest="size", metavar="WxH", default=None,
                     help="pixels of --png (default 1200x600) and --gif (default 800x400)")
    advise = commands.add_parser(
        "advise", help="find the cheapest model that meets an accuracy target",
        description="Refine every element family that fits the scene, estimate each level's "
                    "error from the sequence, and report the cheapest trusted model.")
    if command in (None, "advise"):
        from .advise import add_arguments as add_advise_arguments

        add_advise_arguments(advise)
    commands.add_parser(
        "warmup", help="compile the solver ahead of the first run",
        description="Compile (or load from numba's cache) every compiled solver loop by "
                    "solving tiny scenes: the first run after installing then starts at once.")
    sweep = commands.add_parser(
        "sweep", help="solve many variants of scenes on dask (a local or existing cluster)",
        description="Run every combination of the varied scene keys of one or several base "
                    "scenes as a case on dask.distributed; --out keeps each case's results "
                    "and the table, and a rerun runs only the missing cases.")
    if command in (None, "sweep"):
        from .sweeps import add_arguments as add_sweep_arguments

        add_sweep_arguments(sweep)
    commands.add_parser("elements", help="list the element families",
                        description="List the element families by dncm code: cells and "
                                    "nodal coordinates.")
    parser.commands = commands.choices  # name -> its parser, for errors in its own words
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
    if results["analysis"] == "buckling":
        lines.append(head + f"{stats['modes']} critical load factors, "
                     f"{stats['wall_time_s']:.3f} s")
        for index, factor in enumerate(results["buckling"]["load_factors"], 1):
            lines.append(f"mode {index}: critical load factor {factor:.10g}")
        return "\n".join(lines)
    if results["analysis"] == "relaxation":
        lines.append(head + f"{stats['pseudo_time_steps']} pseudo-time steps, period "
                     f"{stats['period_s']:.4g} s, {stats['wall_time_s']:.3f} s")
    else:
        lines.append(head + f"{stats['load_steps']} load steps, {stats['newton_iterations']} "
                     f"Newton iterations, {stats['cutbacks']} cut-backs, "
                     f"{stats['wall_time_s']:.3f} s")
        if stats.get("arc_length_steps"):
            lines.append(f"{stats['control']}: {stats['arc_length_steps']} arc-length steps")
        if stats.get("stable") is False:
            lines.append(f"unstable: the tangent has {stats['negative_eigenvalues']} negative "
                         "eigenvalue(s) at this equilibrium")
    if results["probes"]:
        lines.append(f"{'probe':<12} {'x':>12} {'y':>12} {'ux':>14} {'uy':>14}")
        for name, probe in results["probes"].items():
            x, y = probe["reference"]
            ux, uy = probe["displacement"]
            lines.append(f"{name:<12} {x:12.6g} {y:12.6g} {ux:14.8g} {uy:14.8g}")
    return "\n".join(lines)


def _run(args, session):
    from .io.atomic import Outputs, writing
    from .progress import ProgressBar
    from .scene import load_scene

    activity = session.activity
    activity("reading the scene")
    scene = load_scene(args.scene, args.set, unset=args.unset)
    session.notes += [one_line(f"note: {note}") for note in scene.notes]  # printed on success
    _check_output_args(args, scene)
    analysis = scene.analysis.type
    total, label = {"dynamic": (getattr(scene.analysis, "t_end", 0.0), "t"),
                    "static": (1.0, "load factor"),
                    "relaxation": (1.0, "relaxation")}.get(analysis, (0.0, ""))
    bar = ProgressBar(total, label=label, enabled=None if not args.json else False)

    def progress(value, *rest, **options):
        if analysis == "dynamic":  # where an interrupt finds the run
            activity.at = f"at t = {value:.6g} s of {total:.6g} s"
        return bar(value, *rest, **options)

    progress.enabled = bar.enabled  # no line drawn: the solvers skip their iteration reports

    activity("setting up the model")
    from .problem import problem_from_scene  # heavy (numba): only once the input is valid

    try:
        problem = problem_from_scene(scene, progress=progress)
        resume_collector()  # the set-up's objects frozen: the solve's collections skip them
        activity(f"solving {scene.analysis.type}")
        solver = problem.solver
        if hasattr(solver, "load_factor"):  # statics: the last converged load factor
            activity.at = lambda: f"last converged load factor {solver.load_factor:.6g}"
        elif hasattr(solver, "stats") and hasattr(solver.stats, "pseudo_time_steps"):
            activity.at = lambda: f"after {solver.stats.pseudo_time_steps} pseudo-time steps"
        result = problem.solve()
        path = _equilibrium_path(problem) if args.vtk else None
    finally:
        bar.close()
    results, model = result.to_json(), result.model
    state = result.trajectory if result.is_transient else result.displacement
    text = _strict_json(results)
    frames = result.mode_frames()  # buckling: every mode into --vtk
    if frames is not None and len(frames.t) == 1:
        frames = None
    with Outputs():  # every output is renamed at the end of this block, or none is written
        if args.output:
            activity(f"writing --output {args.output}")
            from .io.atomic import write_text_atomic

            with writing("--output", args.output):
                write_text_atomic(args.output, text)
        written = _write_outputs(args, scene, model, state, activity, results, path, frames)
        activity("committing the outputs")
    activity.written = True
    activity("printing the results")
    if args.json:
        sys.stdout.write(text)
    else:
        print(_summary(results))
        for line in written:
            print(line)


def _strict_json(results):
    """The results as strict JSON text; non-finite numbers are a solver failure (exit 3)."""
    from .errors import SolverError

    try:
        return json.dumps(results, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise SolverError("the solution holds non-finite numbers (NaN or inf); nothing "
                          "written") from None


def _equilibrium_path(problem):
    """Statics: (load factors, displacements u) from the undeformed state through every
    converged step of the solver's path; None for other analyses."""
    import numpy as np

    points = getattr(problem.solver, "path", None) if problem.analysis == "static" else None
    if not points:
        return None
    expand = problem.elimination.expand
    loads = [0.0] + [point.load_factor for point in points]
    states = [np.zeros(problem.model.n)] + [expand(point.z) for point in points]
    return loads, states


def _check_output_args(args, scene):
    """Fail fast (exit 2), before solving, on output flags that cannot be honoured."""
    import importlib.util

    from .errors import InputError
    from .io.atomic import check_file_target
    from .io.shell import about_option

    for flag in ("output", "vtk", "png", "gif"):
        if getattr(args, flag) is not None and not getattr(args, flag).strip():
            raise InputError(f"--{flag}: empty file name")
    given = [(f"--{flag}", getattr(args, flag)) for flag in ("output", "vtk", "png", "gif")
             if getattr(args, flag) is not None]
    import os

    for index, (flag, path) in enumerate(given):
        for other, other_path in given[:index]:
            if os.path.abspath(path) == os.path.abspath(other_path):
                raise InputError(f"{other} and {flag} name the same path {one_line(path)}")
    if args.output is not None:
        with about_option("--output"):
            check_file_target(args.output)
    if args.gif and scene.analysis.type != "dynamic":
        raise InputError(f"--gif needs a dynamic analysis (analysis.type = "
                         f"{scene.analysis.type!r})")
    if args.vtk is not None:
        from .output.vtk import check_output_dir

        with about_option("--vtk"):
            check_output_dir(args.vtk)
    if args.png is not None or args.gif is not None:
        from .output.render import ANIMATION_SUFFIXES, check_picture_path, parse_size

        if args.size is not None:
            with about_option("--size"):
                args.size = parse_size(args.size)
        if args.png is not None:
            with about_option("--png"):
                check_picture_path(args.png)
        if args.gif is not None:
            with about_option("--gif"):
                check_picture_path(args.gif, ANIMATION_SUFFIXES)
        for module, purpose in (("pyvista", "pictures"), ("imageio", "picture files")):
            if importlib.util.find_spec(module) is None:
                flag = "--png" if args.png else "--gif"
                raise InputError(f"{flag}: {purpose} need {module} (pip install {module})")


def _write_outputs(args, scene, model, state, activity, results, path=None, frames=None):
    """Write --vtk, --png, --gif (staged); returns one line per file for the summary.

    The pictures' caption says what ran, from ``results`` (the results JSON). ``path``
    (statics: load factors and displacements of the equilibrium path) also goes to --vtk as
    ``NAME_path.pvd``; ``frames`` (buckling with several modes) goes to --vtk instead of
    ``state``, one frame per mode."""
    from pathlib import Path

    from .io.atomic import writing

    dynamic = scene.analysis.type == "dynamic"
    name = Path(args.scene).stem
    title = scene.title or f"{Path(args.scene).name}: element {model.family.code}"
    lines = []
    if args.vtk:
        from .output.vtk import write_vtk

        activity(f"writing --vtk {args.vtk}")
        with writing("--vtk", args.vtk):
            if frames is not None:
                written = write_vtk(args.vtk, model, frames, name=name,
                                    subdivide=args.subdivide)
                lines.append(f"vtk: {written} ({len(frames.t)} modes)")
            else:
                written = write_vtk(args.vtk, model, state, name=name,
                                    subdivide=args.subdivide, path=path)
                count = f" ({len(state.displacement)} frames)" if dynamic else ""
                lines.append(f"vtk: {written}{count}")
        if path is not None:
            lines.append(f"vtk: {written.parent / (name + '_path.pvd')} (the undeformed "
                         f"state and {len(path[0]) - 1} converged steps)")
    if args.png or args.gif:
        from .output import render

        caption = render.caption_from_results(results, scale=args.scale)
        options = dict(field=args.field, title=title, subdivide=args.subdivide,
                       scale=args.scale, caption=caption,
                       markers=render.markers_from_scene(scene, model))
        if args.png:
            size = args.size or render.DEFAULT_SIZE
            activity(f"writing --png {args.png}")
            with writing("--png", args.png):
                if dynamic:
                    render.render_filmstrip(args.png, model, state, size=size, **options)
                else:
                    render.render_png(args.png, model, state, size=size, **options)
            lines.append(f"png: {args.png}")
        if args.gif:
            size = args.size or render.DEFAULT_ANIMATION_SIZE
            activity(f"writing --gif {args.gif}")
            with writing("--gif", args.gif):
                count = render.render_animation(args.gif, model, state, size=size,
                                                fps=args.fps, **options)
            lines.append(f"animation: {args.gif} ({count} frames)")
    return lines


def _elements():
    from .elements import ELEMENTS

    for code, family in ELEMENTS.items():
        print(f"{code}  {family.cell:<5} {family.description}")


def _warmup():
    from .warmup import warmup

    for analysis, integrator, seconds in warmup():
        print(f"{analysis + (' ' + integrator if integrator else ''):<30} {seconds:8.2f} s")


def main(argv=None):
    """Run the command line on ``argv`` (default: ``sys.argv[1:]``); returns the exit status.
    The console script calls it through :func:`console`.

    Signals, pipes, warnings and messages follow one policy (:mod:`ancf2d.io.shell`).
    """
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    given = next((a for a in argv if not a.startswith("-")), None)  # options come after it
    parser = _parser(given if given in _COMMANDS else None)
    args, extra = parser.parse_known_args(argv)
    if extra:  # argparse reports them from the top parser; point to the subcommand's help
        parser.commands.get(args.command, parser).error(
            f"unrecognized arguments: {' '.join(extra)}")
    from .errors import InputError, SolverError
    from .io.shell import EXIT_PIPE, Interrupted, PipeClosed, Session, StdoutError

    def fail(message, status):
        print(one_line(f"error: {message}"), file=sys.stderr)
        return status

    if args.command in ("run", "advise", "warmup"):
        from ._jit import announce_compilation

        announce_compilation()  # one line on stderr, only when something must be compiled

    if args.command != "run":  # run resumes it after its set-up
        resume_collector()
    with Session() as session:
        try:
            status = 0
            if args.command == "run":
                _run(args, session)
            elif args.command == "warmup":
                _warmup()
            elif args.command == "advise":
                from .advise import run_advise

                session.activity("advising")
                status = run_advise(args)
            elif args.command == "sweep":
                from .sweeps import run_sweep

                session.activity("sweeping")
                status = run_sweep(args)
            elif args.command == "elements":
                _elements()
            sys.stdout.flush()
        except InputError as error:
            return fail(error, EXIT_INPUT)
        except SolverError as error:
            return fail(f"solver failed: {error}", EXIT_SOLVER)
        except (Interrupted, KeyboardInterrupt) as error:
            signum = getattr(error, "signum", signal.SIGINT)
            done = "the outputs were written" if session.activity.written else \
                "no output written"
            return fail(f"interrupted by {signal.Signals(signum).name} while "
                        f"{session.activity.describe()}; {done}", 128 + signum)
        except MemoryError:
            return fail(f"out of memory while {session.activity.describe()}; use fewer cells",
                        EXIT_INPUT)
        except PipeClosed:
            session.silence_stdout()
            return EXIT_PIPE
        except StdoutError as error:
            session.silence_stdout()
            return fail(f"cannot write to standard output: "
                        f"{error.error.strerror or error.error}", EXIT_INPUT)
        lines = session.notes + [session.warning_line()]
    for line in filter(None, lines):  # a failed command prints its error line only
        print(line, file=sys.stderr)
    return status


#: Thresholds of CPython's cyclic garbage collector for the command's process once it runs
#: (default 700, 10, 10): its start leaves ~1e5 long-lived objects (numpy, scipy, scikit-fem,
#: numba), which the default young generation of 700 would collect over and over.
GC_THRESHOLDS = (50_000, 20, 20)

_collector_paused = False  # by console(), until resume_collector()


def resume_collector():
    """Switch the garbage collector that :func:`console` paused back on, with what exists
    now frozen (``gc.freeze``: later collections do not walk it) and :data:`GC_THRESHOLDS`;
    nothing where it was not paused (``main`` called from Python)."""
    global _collector_paused
    if _collector_paused:
        import gc

        gc.freeze()
        gc.set_threshold(*GC_THRESHOLDS)
        gc.enable()
        _collector_paused = False


def console(argv=None):
    """The ``ancf2d`` command in a process of its own (the console script, ``python -m
    ancf2d``): :func:`main` without garbage collections while it starts, and a quick end.

    Importing numpy, scipy, scikit-fem and numba and building a model allocate some 1e5
    objects that live as long as the process; collecting young objects among them, even
    with raised thresholds, took ~50 ms of a 0.6 s ``ancf2d run`` (7 collections). The
    collector is off until the command has set up (:func:`resume_collector`: ``run`` after
    building the problem, the other commands before they start), and what exists then is
    frozen. After :func:`main` has written and flushed everything, what is left is frozen too,
    so that the interpreter's shutdown (several full collections, ~0.2 s) does not walk it;
    the process frees it all the same. Returns the exit status.
    """
    import gc

    global _collector_paused
    if gc.isenabled():
        gc.disable()
        _collector_paused = True
    try:
        status = main(argv)
    finally:
        resume_collector()  # a failed set-up: collections on for whatever follows
    gc.freeze()
    return status


if __name__ == "__main__":
    sys.exit(console())
