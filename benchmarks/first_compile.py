"""First-run compilation: CPU seconds of the first static and the first dynamic scene.

Each round runs, in fresh Python processes with an empty numba cache (``NUMBA_CACHE_DIR`` in a
temporary folder: what a new installation meets):

* the small cantilever (``studies/scenes/small_cantilever.toml``, 2432) then, in the same
  process, the pendulum (``studies/scenes/pendulum.toml``): the first static scene, then what
  the first dynamic one adds;
* the 1222 beam of ``compare_exudyn.py`` (its ``SCENE``) alone.

The figure is the process's CPU time (``time.process_time``) of ``problem_from_scene`` and
``solve``, i.e. compiling (or loading) and solving; wall time in brackets. With
``--compare-src OLD/src`` the same runs alternate with that source tree (interleaved, so that
other jobs on the machine load both alike) and the table gives both.

``--profile`` instead runs the two scenes once and splits the compilation into numba's front
end (bytecode, typing, lowering: its compiler passes) and LLVM (function passes when a function
is added, the module passes and the machine code of every library), per compiled function,
each without the functions it compiles in turn.

    python benchmarks/first_compile.py [--rounds 3] [--compare-src OLD/src] [--profile]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENES = [str(ROOT / "studies/scenes/small_cantilever.toml"),
          str(ROOT / "studies/scenes/pendulum.toml")]

CHILD = """
import json, sys, time
from ancf2d import load_scene, problem_from_scene
out = []
for path in sys.argv[1:]:
    cpu, wall = time.process_time(), time.perf_counter()
    problem_from_scene(load_scene(path)).solve()
    out.append((time.process_time() - cpu, time.perf_counter() - wall))
print(json.dumps(out))
"""

PROFILE = """
import collections, sys, time
from numba.core import codegen, event
times = collections.defaultdict(float)  # (function, phase) -> CPU s, callees excluded
stack = []  # [function or phase, start, time of the frames inside]


def push(name):
    stack.append([name, time.thread_time(), 0.0])


def pop(phase=None):
    name, start, inner = stack.pop()
    spent = time.thread_time() - start
    if stack:
        stack[-1][2] += spent
    function = next((f[0] for f in reversed(stack + [[name]]) if not f[0].startswith("@")),
                    "-")
    times[function, phase or "numba (front end)"] += spent - inner


def timed(owner, method, phase):
    original = getattr(owner, method)

    def run(self, *args, **kwargs):
        push("@" + phase)
        try:
            return original(self, *args, **kwargs)
        finally:
            pop(phase)

    setattr(owner, method, run)


timed(codegen.CPUCodeLibrary, "_optimize_functions", "LLVM function passes")
timed(codegen.CPUCodeLibrary, "_optimize_final_module", "LLVM module passes")
timed(codegen.JITCodeLibrary, "_finalize_specific", "LLVM machine code")


class Compiling(event.Listener):
    def on_start(self, ev):
        function = getattr(ev.data["dispatcher"], "py_func", None)
        push(function.__qualname__ if function else "?")

    def on_end(self, ev):
        pop()


event.register("numba:compile", Compiling())
from ancf2d import load_scene, problem_from_scene
for path in sys.argv[1:]:
    times.clear()
    cpu = time.process_time()
    problem_from_scene(load_scene(path)).solve()
    cpu = time.process_time() - cpu
    phases = collections.defaultdict(float)
    functions = collections.defaultdict(float)
    for (function, phase), spent in times.items():
        phases[phase] += spent
        functions[function] += spent
    print(f"{path}: {cpu:.2f} s CPU; " + ", ".join(
        f"{phase} {spent:.2f} s" for phase, spent in sorted(phases.items(), key=lambda x: -x[1])))
    for function, spent in sorted(functions.items(), key=lambda x: -x[1])[:12]:
        print(f"    {function:44s} {spent:5.2f} s")
"""


def run(code, src, paths):
    env = {key: value for key, value in os.environ.items() if not key.startswith("NUMBA_")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        if src is not None:
            env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")])
        done = subprocess.run([sys.executable, "-c", code, *paths], env=env, cwd=ROOT,
                              capture_output=True, text=True, timeout=1200)
    if done.returncode:
        raise RuntimeError(done.stderr)
    return done.stdout


def beam_scene(folder):
    sys.path.insert(0, str(HERE))
    import compare_exudyn

    path = Path(folder) / "beam_1222.toml"
    path.write_text(compare_exudyn.SCENE)
    return str(path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--compare-src", type=Path, default=None, metavar="DIR")
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args(argv)
    if args.profile:
        print(run(PROFILE, None, SCENES), end="")
        return
    trees = [("this tree", None)] + ([("compared", args.compare_src)] if args.compare_src
                                     else [])
    rows = {name: [] for name, _ in trees}
    with tempfile.TemporaryDirectory() as folder:
        beam = beam_scene(folder)
        for _ in range(args.rounds):
            for name, src in trees:
                static, dynamic = json.loads(run(CHILD, src, SCENES))
                (alone,) = json.loads(run(CHILD, src, [beam]))
                rows[name].append((static, dynamic, alone))
    print("| tree | first static (2432) | then first dynamic | 1222 beam alone |")
    print("|---|---|---|---|")
    for name, values in rows.items():
        cells = []
        for k in range(3):
            cpu = [v[k][0] for v in values]
            wall = [v[k][1] for v in values]
            cells.append(" / ".join(f"{c:.1f}" for c in cpu)
                         + f" s ({statistics.median(wall):.1f} s)")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"\nCPU seconds of each of {args.rounds} rounds, median wall time in brackets; "
          f"load average {os.getloadavg()[0]:.1f} at the end.")


if __name__ == "__main__":
    main()
