"""Cost growth of plane statics with the number of unknowns, for each sparse backend.

The small cantilever of ``studies/scenes/small_cantilever.toml`` (0.5 m x 0.05 m, clamped left,
tip load 0.025 N, one load step, tolerance 1e-10) meshed with square-ish cells, nx = 10 ny, from
~1e3 to ``--max`` unknowns, for 2432 and 2332. Every case runs in a fresh process (after
warm-up processes, a band and a csr case for each backend, so that numba's cache is filled),
one at a time, and reports

* ``setup_s``: ``problem_from_scene`` (kernel, elimination, reduced pattern, loading the
  compiled code);
* ``solve_s``: the static solve (``stats.wall_time_s``) and its Newton iterations;
* ``iteration_s``: one Newton iteration at the answer, warm, best of three: tangent, its
  reduction, factorisation, solve, residual at the update (the first factorisation of the
  pattern, with CHOLMOD's symbolic analysis, is ``first_factorization_s``; the factorisation
  alone in the iteration ``factorization_s``), and its CPU time (all threads)
  ``iteration_cpu_s``, less inflated than the wall time on a loaded machine;
* ``setup_peak_gb`` and ``peak_gb``: the process's peak resident memory after the set-up and
  after the solve (the interpreter with numpy, scipy, scikit-fem and numba is ~0.12 GB of
  it);
* ``load``: the 1-minute load average when the case started (the machine may be shared).

Backends: ``superlu`` (always) and CHOLMOD through each installed provider (``cvxopt``,
``sksparse-minimal``; ``pip install ".[fast]"``), chosen by ``ANCF2D_SPARSE_SOLVER``. The
exponent p of t ~ N^p is fitted by least squares to the cases with at least 1e4 unknowns
(where fixed costs no longer dominate). Writes ``scaling.json``, ``scaling.md`` and
``scaling.png`` (log-log) to ``--out``.

    python benchmarks/scaling.py [--max 3e5] [--min N] [--elements 2432 2332] [--backends ...]
                                 [--mesh NXxNY ...] [--out DIR] [--append]
"""

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENE = HERE.parent / "studies" / "scenes" / "small_cantilever.toml"
UNKNOWNS_PER_NODE = {"2432": 6, "2332": 6}  # three vector coordinates r, r_x, r_y per node
FITTED = ("iteration_s", "solve_s", "setup_s", "peak_gb")
PROVIDERS = {"cvxopt": "cvxopt", "sksparse-minimal": "sksparse_minimal"}

CHILD = """
import json, os, resource, sys, time
import numpy as np
from ancf2d import load_scene, problem_from_scene
from ancf2d.linalg import Factorization

def peak_gb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6

element, nx, ny, scene_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
scene = load_scene(scene_path).replace({"mesh.element": element, "mesh.rectangle.nx": nx,
                                        "mesh.rectangle.ny": ny})
load = os.getloadavg()[0]
problem = problem_from_scene(scene)
setup_peak = peak_gb()
result = problem.solve()
stats = result.stats
peak = peak_gb()  # before the timed iteration below adds a second set of factors

# one Newton iteration at the answer u: tangent, reduction, factorisation, solve, residual
kernel, elimination = problem.model.kernel, problem.elimination
pattern = kernel.reduced_pattern(elimination)
u = result.displacement
start = time.perf_counter()
factorization = Factorization(pattern, pattern.reduce(kernel.tangent_data(u)[1])).factorize()
first = time.perf_counter() - start

factorizing = []

def iteration():
    force, data = kernel.tangent_data(u)
    factorization.storage = pattern.reduce(data)
    start = time.perf_counter()
    factorization.factorize()
    factorizing.append(time.perf_counter() - start)
    step = factorization.solve(elimination.reduce_vector(force - problem.external_force))
    kernel.force(elimination.expand(elimination.restrict(u) - step))

times, cpu = [], []
for _ in range(3):
    start, start_cpu = time.perf_counter(), time.process_time()
    iteration()
    times.append(time.perf_counter() - start)
    cpu.append(time.process_time() - start_cpu)
print(json.dumps({"unknowns": int(elimination.T.shape[1]), "storage": pattern.kind,
                  "setup_s": stats["setup_s"], "solve_s": stats["wall_time_s"],
                  "newton": stats["newton_iterations"], "iteration_s": min(times),
                  "iteration_cpu_s": min(cpu), "factorization_s": min(factorizing),
                  "first_factorization_s": first,
                  "tip": [float(v) for v in result.probes["tip"].displacement],
                  "load": load, "setup_peak_gb": setup_peak, "peak_gb": peak}))
"""


def backends():
    names = ["superlu"]
    for name, module in PROVIDERS.items():
        if subprocess.run([sys.executable, "-c", f"import {module}"],
                          capture_output=True).returncode == 0:
            names.append(name)
    if len(names) == 1:
        print("no CHOLMOD provider is installed (pip install '.[fast]'): SuperLU only",
              file=sys.stderr)
    return names


def meshes(element, largest):
    """(nx, ny) with nx = 10 ny from ~1e3 unknowns up to ``largest``, about 2x apart, the last
    with at least ``largest`` unknowns."""
    per_cell = 10 * UNKNOWNS_PER_NODE[element]  # unknowns ~ 10 ny² x 6 (nodes ~ cells)
    out, target = [], 1e3
    while target <= largest * 1.01:
        ny = max(1, round(math.sqrt(target / per_cell)))
        if not out or out[-1][1] != ny:
            out.append((10 * ny, ny))
        target *= 2
    if out and per_cell * out[-1][1] ** 2 < 0.95 * largest:
        out.append((10 * math.ceil(math.sqrt(largest / per_cell)),
                    math.ceil(math.sqrt(largest / per_cell))))
    return out


def run_case(element, nx, ny, backend):
    env = {**os.environ, "ANCF2D_SPARSE_SOLVER": backend}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    run = subprocess.run([sys.executable, "-c", CHILD, element, str(nx), str(ny), str(SCENE)],
                         env=env, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        raise RuntimeError(f"{element} {nx}x{ny} {backend}: {run.stderr[-2000:]}")
    row = json.loads(run.stdout.splitlines()[-1])
    row.update(element=element, nx=nx, ny=ny, backend=backend)
    return row


def fit_exponent(rows, key, smallest=1e4):
    points = [(math.log(r["unknowns"]), math.log(r[key])) for r in rows
              if r["unknowns"] >= smallest and r[key] > 0]
    if len(points) < 2:
        return None
    mx = sum(x for x, _ in points) / len(points)
    my = sum(y for _, y in points) / len(points)
    return (sum((x - mx) * (y - my) for x, y in points)
            / sum((x - mx) ** 2 for x, _ in points))


def markdown(rows, fits):
    lines = ["| element | backend | mesh | unknowns | storage | setup_s | solve_s | Newton "
             "| one iteration, s (CPU s) | its factorisation, s | first factorisation, s "
             "| peak after set-up, GB | peak, GB | load |", "|---" * 14 + "|"]
    for r in rows:
        lines.append(f"| {r['element']} | {r['backend']} | {r['nx']} x {r['ny']} | "
                     f"{r['unknowns']} | {r['storage']} | {r['setup_s']:.3f} | "
                     f"{r['solve_s']:.3f} | {r['newton']} | {r['iteration_s']:.4f} "
                     f"({r['iteration_cpu_s']:.4f}) | "
                     f"{r.get('factorization_s', float('nan')):.4f} | "
                     f"{r['first_factorization_s']:.4f} | {r['setup_peak_gb']:.3f} | "
                     f"{r['peak_gb']:.3f} | {r['load']:.1f} |")
    lines += ["", "| element | backend | exponent: one iteration (its CPU time) | whole solve "
              "| set-up | peak memory |", "|---|---|---|---|---|---|"]
    for (element, backend), f in fits.items():
        cells = ["–" if f[k] is None else f"{f[k]:.2f}" for k in FITTED]
        cells[0] += "" if f["iteration_cpu_s"] is None else f" ({f['iteration_cpu_s']:.2f})"
        lines.append(f"| {element} | {backend} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def chart(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(20, 4.5))
    for ax, key, title in zip(axes, FITTED, ("one Newton iteration, s", "whole static solve, s",
                                             "set-up, s", "peak memory, GB"), strict=True):
        for element in sorted({r["element"] for r in rows}):
            for backend in sorted({r["backend"] for r in rows}):
                mine = [r for r in rows if r["element"] == element and r["backend"] == backend]
                if mine:
                    ax.loglog([r["unknowns"] for r in mine], [r[key] for r in mine], "o-",
                              label=f"{element} {backend}")
        ax.set_xlabel("unknowns")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max", type=float, default=3e5, help="largest unknowns (about)")
    parser.add_argument("--min", type=float, default=0.0, help="smallest unknowns (about)")
    parser.add_argument("--elements", nargs="+", default=["2432", "2332"])
    parser.add_argument("--mesh", nargs="+", default=None, metavar="NXxNY",
                        help="these meshes (e.g. 500x20) instead of the series")
    parser.add_argument("--backends", nargs="+", default=None,
                        help="superlu, cvxopt, sksparse-minimal (default: those installed)")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--append", action="store_true",
                        help="add the cases to those of OUT/scaling.json (large ones one run "
                             "at a time), replacing a case run again")
    args = parser.parse_args(argv)
    names = args.backends or backends()
    for backend in names:  # fill numba's cache for the band and csr storages, each backend
        run_case(args.elements[0], 10, 1, backend)
        run_case(args.elements[0], 16, 8, backend)
    rows = []
    if args.append and (args.out / "scaling.json").exists():
        rows = json.loads((args.out / "scaling.json").read_text())["rows"]
    for element in args.elements:
        series = ([tuple(int(v) for v in m.lower().split("x")) for m in args.mesh]
                  if args.mesh else meshes(element, args.max))
        for nx, ny in series:
            if 10 * ny * ny * UNKNOWNS_PER_NODE[element] < 0.9 * args.min:
                continue
            for backend in names:
                row = run_case(element, nx, ny, backend)
                rows = [r for r in rows if (r["element"], r["nx"], r["ny"], r["backend"])
                        != (element, nx, ny, backend)] + [row]
                print(f"{element} {nx}x{ny} {backend}: {row['unknowns']} unknowns, set-up "
                      f"{row['setup_s']:.2f} s, solve {row['solve_s']:.2f} s "
                      f"({row['newton']} iterations), one iteration {row['iteration_s']:.3f} s, "
                      f"{row['peak_gb']:.2f} GB, load {row['load']:.1f}", file=sys.stderr)
    rows.sort(key=lambda r: (r["element"], r["unknowns"]))
    fits = {}
    for element in sorted({r["element"] for r in rows}):
        for backend in sorted({r["backend"] for r in rows}):
            mine = [r for r in rows if r["element"] == element and r["backend"] == backend]
            fits[(element, backend)] = {k: fit_exponent(mine, k)
                                        for k in FITTED + ("iteration_cpu_s",)}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "scaling.json").write_text(json.dumps(
        {"rows": rows, "exponents": [{"element": e, "backend": b, **f}
                                     for (e, b), f in fits.items()]}, indent=2) + "\n")
    text = markdown(rows, fits)
    (args.out / "scaling.md").write_text(text + "\n")
    chart(rows, args.out / "scaling.png")
    print(text)


if __name__ == "__main__":
    main()
