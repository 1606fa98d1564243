"""Cold start: set-up plus first solve, and the whole process, in fresh interpreters.

The two problems of ``compare_exudyn.py`` (the 1222 cantilever, n = 16, 10 load steps; the
flexible pendulum, n = 16, 1 s, dt = 1e-3), each solved once in a fresh Python process:

* **ancf2d**: ``problem_from_scene`` (``stats.setup_s``: model, patterns, loading the compiled
  code from numba's cache) and ``Problem.solve`` (``stats.wall_time_s``);
* **Exudyn**: building the system (``compare_exudyn.build_exudyn`` / ``build_exudyn_pendulum``,
  ``mbs.Assemble()``) and its first ``SolveStatic`` / ``SolveDynamic``; its import, like
  ancf2d's, is outside that time;
* **whole process**: ``ancf2d run beam.toml --json`` against a standalone Exudyn script that
  builds, solves and prints the tip as JSON; and the floor of ancf2d's mandated stack, a process
  that only imports numpy, numba, scipy.sparse and scikit-fem, plus ``python -c pass``.

The variants run interleaved (one of each per round, ``--rounds`` rounds) so that load from
other processes hits all alike; the table gives medians and the median of the per-round
ratios, of wall time and of CPU time (the children's own ``time.process_time`` over set-up
plus solve; user plus system time of whole processes): on a machine shared with other jobs
the CPU time is the steadier of the two. Bytecode is written (``PYTHONDONTWRITEBYTECODE`` is
dropped for the children) and one untimed round runs first, so that no child compiles Python
source or numba code.

    python benchmarks/startup.py [--rounds 7] [--out DIR] [--compare-src OLD/src]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

ANCF2D_CHILD = """
import json, sys, time
start = time.perf_counter()
try:
    from ancf2d import load_scene, problem_from_scene
except ImportError:  # a version before problem_from_scene (--compare-src)
    problem_from_scene = None
    from ancf2d.run import run_scene
    from ancf2d.scene import load_scene
imported, cpu = time.perf_counter(), time.process_time()
if problem_from_scene is not None:
    problem = problem_from_scene(load_scene(sys.argv[1]))
    stats = problem.solve().stats
    setup, solve = stats["setup_s"], stats["wall_time_s"]
else:  # no setup_s: the first run_scene call less its wall_time_s
    solve = run_scene(load_scene(sys.argv[1], []))["stats"]["wall_time_s"]
    setup = time.perf_counter() - imported - solve
done = time.perf_counter()
print(json.dumps({"import_s": imported - start, "setup_s": setup, "solve_s": solve,
                  "total_s": done - imported, "cpu_s": time.process_time() - cpu}))
"""

# what the console script runs (``ancf2d.cli.console``; ``main`` in versions before it)
CLI = "import sys; import ancf2d.cli as c; sys.exit(getattr(c, 'console', c.main)())"

EXUDYN_CHILD = """
import json, sys, time, warnings
sys.path.insert(0, sys.argv[2])
warnings.simplefilter("ignore")
import compare_exudyn as c  # imports ancf2d too: outside the timed part
import exudyn as exu
kind = sys.argv[1]
start, cpu = time.perf_counter(), time.process_time()
if kind == "static":
    sc, mbs, nodes, settings = c.build_exudyn(exu, 16, 10, 0)
    built = time.perf_counter()
    exu.SolveStatic(mbs, settings)
else:
    sc, mbs, nodes, settings = c.build_exudyn_pendulum(exu, 16, 1e-3, 0.9, 1e-8, "EigenSparse")
    built = time.perf_counter()
    exu.SolveDynamic(mbs, settings, solverType=exu.DynamicSolverType.GeneralizedAlpha)
done = time.perf_counter()
print(json.dumps({"setup_s": built - start, "solve_s": done - built, "total_s": done - start,
                  "cpu_s": time.process_time() - cpu}))
"""

# The cantilever of compare_exudyn.build_exudyn (n = 16, 10 load steps, EigenSparse), standalone
# so that the process imports Exudyn and nothing else; prints the tip like ``--json`` would.
EXUDYN_PROCESS = """
import json
import exudyn as exu
import exudyn.itemInterface as eii
L, H, B, E, n, steps = 0.5, 0.05, 0.01, 2.0e6, 16, 10
EA, EI = E * B * H, E * B * H**3 / 12
sc = exu.SystemContainer()
mbs = sc.AddSystem()
nodes = [mbs.AddNode(eii.NodePoint2DSlope1(referenceCoordinates=[L * i / n, 0, 1, 0]))
         for i in range(n + 1)]
for i in range(n):
    mbs.AddObject(eii.ObjectANCFCable2D(nodeNumbers=[nodes[i], nodes[i + 1]], length=L / n,
                                        massPerLength=1000 * B * H, bendingStiffness=EI,
                                        axialStiffness=EA))
ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0, 0, 0]))
gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
for k in (0, 1, 3):
    m = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=k))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, m]))
tip = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=nodes[-1]))
mbs.AddLoad(eii.LoadForceVector(markerNumber=tip, loadVector=[0, -10 * EI / L**2, 0]))
mbs.Assemble()
s = exu.SimulationSettings()
s.solutionSettings.writeSolutionToFile = False
s.staticSolver.numberOfLoadSteps = steps
s.staticSolver.newton.relativeTolerance = s.staticSolver.newton.absoluteTolerance = 1e-10
s.staticSolver.verboseMode = 0
s.linearSolverType = exu.LinearSolverType.EigenSparse
exu.SolveStatic(mbs, s)
u = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Displacement)
print(json.dumps({"tip": {"displacement": [float(u[0]), float(u[1])]}}))
"""

FLOOR = "import numpy, numba, scipy.sparse, skfem"


def child_env():
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # a user's interpreter writes bytecode
    return env


def timed(command, env):
    """(wall seconds of the process, its CPU seconds (user + system), its stdout)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        child = subprocess.Popen(command, env=env, stdout=out, stderr=err)
        if hasattr(os, "wait4"):
            _, status, usage = os.wait4(child.pid, 0)
            child.returncode = os.waitstatus_to_exitcode(status)
            cpu = usage.ru_utime + usage.ru_stime
        else:  # no per-child usage here
            child.wait()
            cpu = float("nan")
        seconds = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read().decode(), err.read().decode()
    if child.returncode != 0:
        raise RuntimeError(f"{command[:3]} failed: {stderr[-2000:]}")
    return seconds, cpu, stdout


def have_exudyn():
    return subprocess.run([sys.executable, "-c", "import exudyn"],
                          capture_output=True).returncode == 0


def variants(folder, exudyn, compare_src=None):
    """name -> (command, PYTHONPATH or None); the JSON-printing children report their own
    phases."""
    sys.path.insert(0, str(HERE))
    import compare_exudyn as c

    beam, pendulum = folder / "beam.toml", folder / "pendulum.toml"
    beam.write_text(c.SCENE.replace("n = 4,", "n = 16,"))
    pendulum.write_text(c.PENDULUM)
    py = sys.executable
    out = {"ancf2d static": ([py, "-c", ANCF2D_CHILD, str(beam)], None),
           "ancf2d dynamic": ([py, "-c", ANCF2D_CHILD, str(pendulum)], None),
           "ancf2d run --json (process)": ([py, "-c", CLI, "run", str(beam), "--json"], None),
           "floor: numpy+numba+scipy.sparse+skfem (process)": ([py, "-c", FLOOR], None),
           "python -c pass (process)": ([py, "-c", "pass"], None)}
    if compare_src is not None:
        src = str(compare_src.resolve())
        out.update({"other ancf2d static": ([py, "-c", ANCF2D_CHILD, str(beam)], src),
                    "other ancf2d dynamic": ([py, "-c", ANCF2D_CHILD, str(pendulum)], src),
                    "other ancf2d run --json (process)":
                        ([py, "-c", CLI, "run", str(beam), "--json"], src)})
    if exudyn:
        out.update({"Exudyn static": ([py, "-c", EXUDYN_CHILD, "static", str(HERE)], None),
                    "Exudyn dynamic": ([py, "-c", EXUDYN_CHILD, "dynamic", str(HERE)], None),
                    "Exudyn script (process)": ([py, "-c", EXUDYN_PROCESS], None)})
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--compare-src", type=Path, default=None, metavar="DIR",
                        help="also run the ancf2d package found in DIR (e.g. an older "
                             "version's src/, from git archive), interleaved")
    args = parser.parse_args(argv)
    exudyn = have_exudyn()
    if not exudyn:
        print("Exudyn is not installed (pip install '.[bench]'): ancf2d only", file=sys.stderr)
    env = child_env()
    samples = {}
    with tempfile.TemporaryDirectory() as folder:
        commands = variants(Path(folder), exudyn, args.compare_src)

        def environment(path):
            return env if path is None else {**env, "PYTHONPATH": path}

        for command, path in commands.values():  # bytecode, numba's cache: untimed
            timed(command, environment(path))
        for _ in range(args.rounds):
            for name, (command, path) in commands.items():
                seconds, cpu, stdout = timed(command, environment(path))
                row = {"process_s": seconds, "process_cpu_s": cpu}
                if "(process)" not in name:
                    row.update(json.loads(stdout))
                elif "run --json" in name or name.startswith("Exudyn script"):
                    row["tip"] = json.loads(stdout)["probes" if "ancf2d" in name
                                                    else "tip"]
                samples.setdefault(name, []).append(row)
    report = summarise(samples, exudyn)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "startup.json").write_text(json.dumps({"samples": samples, "summary": report},
                                                      indent=2) + "\n")
    print(markdown(report))


def _median(rows, key):
    return statistics.median(r[key] for r in rows)


def _ratio(a, b, key_a, key_b=None):
    """Median of the per-round ratios a/b."""
    key_b = key_b or key_a
    return statistics.median(x[key_a] / y[key_b] for x, y in zip(a, b, strict=True))


def summarise(samples, exudyn):
    report = {"cold": {}, "process": {}}
    prefixes = ["", "other "] if "other ancf2d static" in samples else [""]
    for prefix, kind in [(p, k) for p in prefixes for k in ("static", "dynamic")]:
        ours = samples[f"{prefix}ancf2d {kind}"]
        for row in ours:
            row["setup_plus_solve_s"] = row["setup_s"] + row["solve_s"]
        entry = {key: _median(ours, key) for key in ("import_s", "setup_s", "solve_s",
                                                      "setup_plus_solve_s", "cpu_s")}
        if exudyn:
            theirs = samples[f"Exudyn {kind}"]
            entry["exudyn"] = {key: _median(theirs, key) for key in ("setup_s", "solve_s",
                                                                      "total_s", "cpu_s")}
            entry["ratio"] = _ratio(ours, theirs, "setup_plus_solve_s", "total_s")
            entry["cpu_ratio"] = _ratio(ours, theirs, "cpu_s")
        report["cold"][prefix + kind] = entry
    for name, rows in samples.items():
        if "(process)" in name:
            report["process"][name] = _median(rows, "process_s")
            report.setdefault("process_cpu", {})[name] = _median(rows, "process_cpu_s")
    run = samples["ancf2d run --json (process)"]
    floor = samples["floor: numpy+numba+scipy.sparse+skfem (process)"]
    report["process_over_floor"] = _ratio(run, floor, "process_s")
    report["process_cpu_over_floor"] = _ratio(run, floor, "process_cpu_s")
    if "other ancf2d run --json (process)" in samples:
        report["other_process_over_floor"] = _ratio(
            samples["other ancf2d run --json (process)"], floor, "process_s")
        report["other_process_cpu_over_floor"] = _ratio(
            samples["other ancf2d run --json (process)"], floor, "process_cpu_s")
    if exudyn:
        report["process_ratio"] = _ratio(run, samples["Exudyn script (process)"], "process_s")
        ours = run[0]["tip"]["tip"]["displacement"]
        theirs = samples["Exudyn script (process)"][0]["tip"]["displacement"]
        report["tip_difference_m"] = max(abs(a - b) for a, b in zip(ours, theirs, strict=True))
    return report


def markdown(report):
    lines = ["| fresh process | ancf2d setup_s | ancf2d wall_time_s | ancf2d sum | "
             "Exudyn build | Exudyn first solve | Exudyn sum | ratio | CPU: ancf2d, Exudyn, "
             "ratio |", "|---" * 9 + "|"]
    for kind, e in report["cold"].items():
        x = e.get("exudyn", {})
        lines.append(f"| {kind} | {1e3 * e['setup_s']:.1f} ms | {1e3 * e['solve_s']:.1f} ms | "
                     f"{1e3 * e['setup_plus_solve_s']:.1f} ms | "
                     + (f"{1e3 * x['setup_s']:.1f} ms | {1e3 * x['solve_s']:.1f} ms | "
                        f"{1e3 * x['total_s']:.1f} ms | {e['ratio']:.2f} | "
                        f"{1e3 * e['cpu_s']:.1f} ms, {1e3 * x['cpu_s']:.1f} ms, "
                        f"{e['cpu_ratio']:.2f} |" if x else
                        f"– | – | – | – | {1e3 * e['cpu_s']:.1f} ms |"))
    lines += ["", "| whole process | median, s | CPU, s |", "|---|---|---|"]
    lines += [f"| {name.replace(' (process)', '')} | {s:.3f} | "
              f"{report['process_cpu'][name]:.3f} |" for name, s in report["process"].items()]
    lines.append("")
    if "other_process_over_floor" in report:
        lines.append(f"other `ancf2d run` / floor: {report['other_process_over_floor']:.2f} "
                     f"(CPU {report['other_process_cpu_over_floor']:.2f}); ")
    lines.append(f"`ancf2d run` / floor: {report['process_over_floor']:.2f} "
                 f"(CPU {report['process_cpu_over_floor']:.2f})"
                 + (f"; `ancf2d run` / Exudyn script: {report['process_ratio']:.2f} (tips "
                    f"agree to {report['tip_difference_m']:.1e} m)"
                    if "process_ratio" in report else ""))
    return "\n".join(lines)


if __name__ == "__main__":
    main()
