"""Wall time of a parameter study: a loop of ``ancf2d run --json`` against ``ancf2d sweep``.

Two sets of cases of the cantilever (``studies/scenes/load_deflection*.toml``, end traction
with resultant p EI/L²):

* ``small``: 32 cases, the 1222 beam (n = 2, 4, 8, 16) and the 2432 strip (nx = 2, 4, 8, 16)
  at p = 1, 2, 5, 10 (10 load steps): 0.05-0.3 s of solving each, so a process per case
  spends most of its time starting up;
* ``large``: 8 cases of 2432 on 64 x 4 and 64 x 8 at p = 2, 5, 8, 10 (1-4 s each).

Each set runs (1) as a loop of one ``ancf2d run --json --set ...`` process per case, one after
the other (what a shell loop does), and (2) as ``ancf2d sweep --workers N --json`` (one command
per scene: the 1222 and 2432 cases have different base scenes), timing the whole commands,
cluster start-up and shut-down included. The numbers of both must agree to the last digit
(checked). Results go to ``benchmarks/results/sweep_timing.json``.

Usage: ``python benchmarks/sweep_timing.py [--set small|large|both] [--workers N]
[--repeat R]``.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLANE = ROOT / "studies" / "scenes" / "load_deflection.toml"
BEAM = ROOT / "studies" / "scenes" / "load_deflection_1222.toml"
EI_OVER_L2_BH = 2.0e6 * 0.01 * 0.05**3 / 12 / 0.5**2 / (0.01 * 0.05)  # traction per unit p, Pa


def traction(p):
    return f"[0.0, {-p * EI_OVER_L2_BH!r}]"


def case_sets(name):
    """{set: [(scene, {key: [values]}), ...]}: one sweep per scene, its product of values."""
    loads = lambda ps: [traction(p) for p in ps]  # noqa: E731
    sets = {
        "small": [(BEAM, {"mesh.line.n": ["2", "4", "8", "16"],
                          "load.0.traction": loads((1, 2, 5, 10))}),
                  (PLANE, {"mesh.rectangle.nx": ["2", "4", "8", "16"],
                           "load.0.traction": loads((1, 2, 5, 10))})],
        "large": [(PLANE, {"mesh.rectangle.nx": ["64"], "mesh.rectangle.ny": ["4", "8"],
                           "load.0.traction": loads((2, 5, 8, 10))})],
    }
    return {k: v for k, v in sets.items() if name in (k, "both")}


def _ancf2d():
    return [sys.executable, "-m", "ancf2d.cli"]


def _product(vary):
    import itertools

    keys = list(vary)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*vary.values())]


def run_loop(sweeps):
    """One process per case; returns (seconds, [tip displacement per case])."""
    tips = []
    start = time.perf_counter()
    for scene, vary in sweeps:
        for case in _product(vary):
            sets = [a for key, value in case.items() for a in ("--set", f"{key}={value}")]
            done = subprocess.run([*_ancf2d(), "run", str(scene), "--json", *sets],
                                  capture_output=True, text=True, check=True)
            tips.append(json.loads(done.stdout)["probes"]["tip"]["displacement"])
    return time.perf_counter() - start, tips


def run_sweep(sweeps, workers):
    """One ``ancf2d sweep`` per scene; returns (seconds, tips, summed case wall times)."""
    tips, busy = [], 0.0
    start = time.perf_counter()
    for scene, vary in sweeps:
        args = [a for key, values in vary.items() for a in ("--vary", f"{key}={','.join(values)}")]
        done = subprocess.run([*_ancf2d(), "sweep", str(scene), *args, "--workers",
                               str(workers), "--json"], capture_output=True, text=True,
                              check=True)
        rows = json.loads(done.stdout)
        tips += [[r["tip.ux"], r["tip.uy"]] for r in rows]
        busy += sum(r["wall_time_s"] for r in rows)
    return time.perf_counter() - start, tips, busy


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", dest="which", default="both", choices=("small", "large", "both"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=1,
                        help="alternate loop and sweep this many times (the load of a shared "
                             "machine drifts); each pair's ratio is reported")
    parser.add_argument("--out", type=Path,
                        default=ROOT / "benchmarks" / "results" / "sweep_timing.json")
    args = parser.parse_args(argv)
    report = {"workers": args.workers, "cores": os.cpu_count(), "sets": {}}
    # warm the numba cache on disk first, so that neither side pays for compiling
    subprocess.run([*_ancf2d(), "run", str(PLANE), "--json"], capture_output=True, check=True)
    subprocess.run([*_ancf2d(), "run", str(BEAM), "--json"], capture_output=True, check=True)
    for name, sweeps in case_sets(args.which).items():
        pairs = []
        for _ in range(args.repeat):
            load_before = os.getloadavg()[0]
            loop_s, loop_tips = run_loop(sweeps)
            sweep_s, sweep_tips, busy = run_sweep(sweeps, args.workers)
            if loop_tips != sweep_tips:
                raise SystemExit(f"{name}: the sweep's numbers differ from ancf2d run's")
            cases = len(loop_tips)
            entry = {"cases": cases, "loop_s": loop_s, "sweep_s": sweep_s,
                     "speed_up": loop_s / sweep_s, "per_case_loop_s": loop_s / cases,
                     "case_wall_time_in_workers_s": busy / cases,
                     "load_average_before": load_before,
                     "load_average_after": os.getloadavg()[0]}
            pairs.append(entry)
            print(f"{name}: {cases} cases, loop {loop_s:.1f} s, sweep ({args.workers} workers) "
                  f"{sweep_s:.1f} s: speed-up {entry['speed_up']:.2f} (mean case in a worker "
                  f"{entry['case_wall_time_in_workers_s']:.3f} s; load average "
                  f"{load_before:.1f} -> {entry['load_average_after']:.1f})", flush=True)
        report["sets"][name] = pairs
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
