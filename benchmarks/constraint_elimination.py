"""Time and memory of the support elimination and the hold check on over-constrained strips.

A strip of L = 20 m, H = 0.02 m on nx x 2 cells, clamped on its left, bottom and top sides
(issue 15's load case: 8k constraint rows for 2412 at nx = 2000, 16k for 2432), or on the left
only. For each case: the time of ``check_restrained`` and ``eliminate`` (the two steps that
were dense: a full SVD of the m x m product and a column-pivoted QR of all constrained
columns), the peak memory traced by ``tracemalloc`` in them, and the rank. Run from the
repository root::

    python benchmarks/constraint_elimination.py [--nx 250 500 1000 2000] [--codes 2412 2432]
                                                [--solve]

``--solve`` also times the whole static run of each case (a traction on the free end, one
load step, ``ancf2d.run.run_scene``) and reports the process's peak resident memory.

Output: a table on stdout and ``benchmarks/results/constraint_elimination.json``.
"""

import argparse
import json
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

from ancf2d.constraints import eliminate
from ancf2d.problem import build_constraints, build_model
from ancf2d.restraint import check_restrained
from ancf2d.run import run_scene
from ancf2d.scene import validate_scene


def scene(code, nx, sides):
    return validate_scene({
        "mesh": {"element": code, "rectangle": {"length": 20.0, "height": 0.02, "nx": nx,
                                                 "ny": 2}},
        "material": {"E": 2.0e11, "nu": 0.3, "thickness": 0.01},
        "support": [{"on": side, "fix": "clamp"} for side in sides],
        "load": [{"on": "right", "traction": [1e6, 0.0]}],
        "analysis": {"type": "static", "load_steps": 1},
    })


def measure(function, *args):
    tracemalloc.start()
    start = time.perf_counter()
    value = function(*args)
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return value, seconds, peak / 2**20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nx", type=int, nargs="+", default=[250, 500, 1000, 2000])
    parser.add_argument("--codes", nargs="+", default=["2412", "2432"])
    parser.add_argument("--solve", action="store_true", help="also time the whole static run")
    args = parser.parse_args()
    rows = []
    print(f"{'code':>5} {'nx':>5} {'sides':>18} {'rows':>6} {'check s':>8} {'check MiB':>9} "
          f"{'elim s':>8} {'elim MiB':>8} {'rank':>6}")
    for code in args.codes:
        for sides in (("left",), ("left", "bottom", "top")):
            for nx in args.nx:
                sc = scene(code, nx, sides)
                model = build_model(sc)
                matrix = build_constraints(model, sc).matrix
                _, check_s, check_mib = measure(check_restrained, model, matrix)
                elimination, elim_s, elim_mib = measure(eliminate, matrix,
                                                        np.zeros(matrix.shape[0]), model.n)
                row = {"code": code, "nx": nx, "sides": list(sides), "rows": int(matrix.shape[0]),
                       "n": int(model.n), "check_s": check_s, "check_mib": check_mib,
                       "eliminate_s": elim_s, "eliminate_mib": elim_mib,
                       "rank": int(elimination.rank)}
                if args.solve:
                    start = time.perf_counter()
                    stats = run_scene(sc)["stats"]
                    row.update(solve_total_s=time.perf_counter() - start,
                               setup_s=stats["setup_s"], newton_s=stats["wall_time_s"],
                               peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                               / 1024)
                rows.append(row)
                print(f"{code:>5} {nx:>5} {'+'.join(sides):>18} {row['rows']:>6} "
                      f"{check_s:8.3f} {check_mib:9.1f} {elim_s:8.3f} {elim_mib:8.1f} "
                      f"{elimination.rank:>6}"
                      + (f"  run {row['solve_total_s']:.2f} s, peak RSS "
                         f"{row['peak_rss_mib']:.0f} MiB" if args.solve else ""), flush=True)
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "constraint_elimination.json").write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
