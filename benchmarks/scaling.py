"""Cost growth of plane statics with the number of unknowns, for each sparse backend.

The small cantilever of ``studies/scenes/small_cantilever.toml`` (0.5 m x 0.05 m, clamped left,
tip load 0.025 N, one load step, tolerance 1e-10) meshed with square-ish cells, nx = 10 ny, from
~1e3 to ``--max`` unknowns, for 2432 and 2332. Every case runs in a fresh process (after one
warm-up process, so that numba's cache is filled) and reports

* ``setup_s``: ``problem_from_scene`` (basis, kernel pattern, reduced pattern, loading the
  compiled code), and, inside it, the scikit-fem basis of the element (``CellBasis``);
* ``solve_s``: the static solve (``stats.wall_time_s``) and its Newton iterations; one Newton
  iteration is ``solve_s / iterations`` (each iteration: tangent, reduction, factorisation,
  solve, residual);
* ``peak_gb``: the process's peak resident memory.

Backends: ``superlu`` (always) and ``cholmod`` (with ``pip install ".[fast]"``), chosen by
``ANCF2D_SPARSE_SOLVER``. The exponent p of t ~ N^p is fitted by least squares to the cases
with at least 1e4 unknowns (where fixed costs no longer dominate). Writes ``scaling.json``,
``scaling.md`` and ``scaling.png`` (log-log) to ``--out``.

    python benchmarks/scaling.py [--max 3e5] [--elements 2432 2332] [--out DIR]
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

CHILD = """
import json, resource, sys, time
import ancf2d.model
from ancf2d import load_scene, problem_from_scene

basis_s = [0.0]
original = ancf2d.model.CellBasis
def timed_basis(*args, **kwargs):
    start = time.perf_counter()
    basis = original(*args, **kwargs)
    basis_s[0] += time.perf_counter() - start
    return basis
ancf2d.model.CellBasis = timed_basis
element, nx, ny, scene_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
scene = load_scene(scene_path).replace({"mesh.element": element, "mesh.rectangle.nx": nx,
                                        "mesh.rectangle.ny": ny})
problem = problem_from_scene(scene)
result = problem.solve()
stats = result.stats
print(json.dumps({"unknowns": int(problem.elimination.T.shape[1]),
                  "storage": problem.solver._pattern.kind,
                  "setup_s": stats["setup_s"], "basis_s": basis_s[0],
                  "solve_s": stats["wall_time_s"], "newton": stats["newton_iterations"],
                  "tip": [float(v) for v in result.probes["tip"].displacement],
                  "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6}))
"""


def backends():
    names = ["superlu"]
    if subprocess.run([sys.executable, "-c", "import sksparse_minimal"],
                      capture_output=True).returncode == 0:
        names.append("cholmod")
    else:
        print("sksparse-minimal is not installed (pip install '.[fast]'): SuperLU only",
              file=sys.stderr)
    return names


def meshes(element, largest):
    """(nx, ny) with nx = 10 ny from ~1e3 unknowns up to ``largest``, about 2x apart."""
    out, target = [], 1e3
    while target <= largest * 1.01:
        ny = max(1, round(math.sqrt(target / (10 * UNKNOWNS_PER_NODE[element]))))
        if not out or out[-1][1] != ny:
            out.append((10 * ny, ny))
        target *= 2
    return out


def run_case(element, nx, ny, backend):
    env = {**os.environ, "ANCF2D_SPARSE_SOLVER": backend}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    run = subprocess.run([sys.executable, "-c", CHILD, element, str(nx), str(ny), str(SCENE)],
                         env=env, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        raise RuntimeError(f"{element} {nx}x{ny} {backend}: {run.stderr[-2000:]}")
    row = json.loads(run.stdout.splitlines()[-1])
    row.update(element=element, nx=nx, ny=ny, backend=backend,
               iteration_s=row["solve_s"] / max(row["newton"], 1))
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
    lines = ["| element | backend | mesh | unknowns | storage | setup_s | of it basis | solve_s "
             "| Newton | one iteration, s | peak memory, GB |", "|---" * 11 + "|"]
    for r in rows:
        lines.append(f"| {r['element']} | {r['backend']} | {r['nx']} x {r['ny']} | "
                     f"{r['unknowns']} | {r['storage']} | {r['setup_s']:.3f} | "
                     f"{r['basis_s']:.3f} | {r['solve_s']:.3f} | {r['newton']} | "
                     f"{r['iteration_s']:.4f} | {r['peak_gb']:.2f} |")
    lines += ["", "| element | backend | exponent: one iteration | whole solve | set-up |",
              "|---|---|---|---|---|"]
    for (element, backend), f in fits.items():
        lines.append(f"| {element} | {backend} | " + " | ".join(
            "–" if f[k] is None else f"{f[k]:.2f}" for k in ("iteration_s", "solve_s",
                                                             "setup_s")) + " |")
    return "\n".join(lines)


def chart(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, key, title in zip(axes, ("iteration_s", "solve_s", "setup_s"),
                              ("one Newton iteration", "whole static solve", "set-up"),
                              strict=True):
        for element in sorted({r["element"] for r in rows}):
            for backend in sorted({r["backend"] for r in rows}):
                mine = [r for r in rows if r["element"] == element and r["backend"] == backend]
                if mine:
                    ax.loglog([r["unknowns"] for r in mine], [r[key] for r in mine], "o-",
                              label=f"{element} {backend}")
        ax.set_xlabel("unknowns")
        ax.set_ylabel("s")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max", type=float, default=3e5, help="largest unknowns (about)")
    parser.add_argument("--elements", nargs="+", default=["2432", "2332"])
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args(argv)
    names = backends()
    run_case(args.elements[0], 10, 1, names[0])  # fills numba's cache
    rows = []
    for element in args.elements:
        for nx, ny in meshes(element, args.max):
            for backend in names:
                row = run_case(element, nx, ny, backend)
                rows.append(row)
                print(f"{element} {nx}x{ny} {backend}: {row['unknowns']} unknowns, set-up "
                      f"{row['setup_s']:.2f} s, solve {row['solve_s']:.2f} s "
                      f"({row['newton']} iterations), {row['peak_gb']:.2f} GB", file=sys.stderr)
    fits = {}
    for element in args.elements:
        for backend in names:
            mine = [r for r in rows if r["element"] == element and r["backend"] == backend]
            fits[(element, backend)] = {k: fit_exponent(mine, k)
                                        for k in ("iteration_s", "solve_s", "setup_s")}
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
