"""Does the Newton line search slow the paper's static benchmarks? Iterations and solve time
with ``line_search`` off and on.

Cases: the beam of ``benchmarks/compare_exudyn.py`` (1222, L = 0.5 m, h = 0.05 m, b = 0.01 m,
E = 2e6 Pa, clamped, tip load p = 10 as in Table 2) with n = 4 … 64 and 10 or 1 load steps;
the strips of ``studies/work_precision.py`` (2432 and 2332, p = 5, 5 load steps) and of
``studies/table2_elastica.py`` (2432, p = 10, 10 load steps); and the p = 100 cantilever of
issue 13 on 2432 8 x 1 and 32 x 4 (5 load steps), where load control converges.
Best of ``--repeat`` solves of a built problem.

Usage::

    python benchmarks/line_search.py [--repeat 3] [--out DIR]

Writes ``line_search.json`` and ``line_search.md`` to ``--out`` (default
``benchmarks/results``) and prints the Markdown.
"""

import argparse
import json
import time
from pathlib import Path

from ancf2d import SolverError, problem_from_scene
from ancf2d.scene import validate_scene

L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E * B * H**3 / 12


def scene(element, nx, ny, p, steps):
    """The clamped cantilever with tip load P = p EI / L² (two corner forces on strips)."""
    load = p * EI / L**2
    if element == "1222":
        mesh = {"element": element, "line": {"length": L, "n": nx, "height": H}}
        loads = [{"at": [L, 0.0], "force": [0.0, -load]}]
    else:
        mesh = {"element": element, "rectangle": {"length": L, "height": H, "nx": nx, "ny": ny}}
        loads = [{"at": [L, 0.0], "force": [0.0, -load / 2]},
                 {"at": [L, H], "force": [0.0, -load / 2]}]
    return validate_scene({"mesh": mesh, "material": {"E": E, "nu": NU, "thickness": B},
                           "support": [{"on": "left", "fix": "clamp"}], "load": loads,
                           "analysis": {"type": "static", "load_steps": steps}})


CASES = ([("1222", n, 1, 10, s) for s in (10, 1) for n in (4, 8, 16, 32, 64)]
         + [("2432", n, ny, 5, 5) for n, ny in ((4, 1), (8, 1), (16, 2), (32, 4))]
         + [("2332", n, ny, 5, 5) for n, ny in ((8, 1), (16, 2))]
         + [("2432", n, ny, 10, 10) for n, ny in ((2, 1), (8, 2), (16, 4))]
         + [("2432", n, ny, 100, 5) for n, ny in ((8, 1), (32, 4))])


def measure(case, line_search, repeat):
    """Best solver time of ``repeat`` fresh problems (built outside the timing)."""
    case_scene = scene(*case).replace("analysis.line_search", line_search)
    best, stats = float("inf"), None
    for _ in range(repeat):
        problem = problem_from_scene(case_scene).solver
        start = time.perf_counter()
        try:
            problem.solve()
        except SolverError:
            return {"failed": True, "newton_iterations": problem.stats.newton_iterations}
        best = min(best, time.perf_counter() - start)
        stats = problem.stats
    return {"failed": False, "solve_s": best, "newton_iterations": stats.newton_iterations,
            "cutbacks": stats.cutbacks}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    args = parser.parse_args(argv)
    measure(CASES[0], True, 1)  # compile
    rows = []
    for case in CASES:
        off, on = measure(case, False, args.repeat), measure(case, True, args.repeat)
        rows.append({"element": case[0], "nx": case[1], "ny": case[2], "p": case[3],
                     "load_steps": case[4], "off": off, "on": on})
    lines = ["| element | mesh | p | load steps | iterations off / on | time off / on s | "
             "ratio |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        off, on = r["off"], r["on"]
        mesh = f"{r['nx']}" if r["element"] == "1222" else f"{r['nx']}x{r['ny']}"
        if off["failed"] or on["failed"]:
            cells = (f"{'fail' if off['failed'] else off['newton_iterations']} / "
                     f"{'fail' if on['failed'] else on['newton_iterations']}", "", "")
        else:
            cells = (f"{off['newton_iterations']} / {on['newton_iterations']}",
                     f"{off['solve_s']:.4f} / {on['solve_s']:.4f}",
                     f"{on['solve_s'] / off['solve_s']:.2f}")
        lines.append(f"| {r['element']} | {mesh} | {r['p']} | {r['load_steps']} | "
                     + " | ".join(cells) + " |")
    text = "\n".join(lines)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "line_search.json").write_text(json.dumps(rows, indent=2) + "\n")
    (args.out / "line_search.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
