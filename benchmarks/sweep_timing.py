"""Wall time of a parameter study: a loop of ``ancf2d run --json`` against ``ancf2d sweep``.

Two sets of cases of the cantilever (``studies/scenes/load_deflection*.toml``, end traction
with resultant p EI/L²):

* ``small``: 32 cases, the 1222 beam (n = 2, 4, 8, 16) and the 2432 strip (nx = 2, 4, 8, 16)
  at p = 1, 2, 5, 10 (10 load steps): 0.02-0.1 s of solving each, so a process per case
  spends most of its time starting up;
* ``large``: 8 cases of 2432 on 64 x 4 and 64 x 8 at p = 2, 5, 8, 10 (1-4 s each).

Each set runs (1) as a loop of one ``ancf2d run --json --set ...`` process per case, one after
the other (what a shell loop does), and (2) as one ``ancf2d sweep SWEEP.toml --workers N
--json``, the sweep file holding one ``[[sweep]]`` part per base scene (the 1222 and 2432
cases have different base scenes), timing the whole commands, cluster start-up and shut-down
included; also the CPU seconds of the commands and their workers (less sensitive to a shared
machine's load than wall time). The numbers of both must agree to the last digit (checked).
With ``--compare-src OLD/src`` each round also runs the sweep of another source tree
(PYTHONPATH=OLD/src; a tree without several base scenes per sweep runs one ``ancf2d sweep``
per base scene, as before), the order of the two sweeps alternating from round to round.
The load average (1 min) is recorded before and after every command: the machine may be
shared.

``--profile`` instead runs each set's sweep once in a fresh process (per source tree),
through the same functions as ``ancf2d sweep``, and reports where its wall time goes: the
imports, validating and hashing the cases (the cluster starting meanwhile, where the tree
does that), importing distributed, starting the LocalCluster (what is left of it),
the workers' warm-up, the cases (and, from dask's task stream, the sum of the cases' times on
the workers and the span from the first start to the last end, summed over the clusters),
the table, the shut-down and the rest of the process (interpreter start and exit).

Results go to ``benchmarks/results/sweep_timing.json``.

Usage: ``python benchmarks/sweep_timing.py [--set small|large|both] [--workers N]
[--repeat R] [--compare-src OLD/src] [--profile]``.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLANE = ROOT / "studies" / "scenes" / "load_deflection.toml"
BEAM = ROOT / "studies" / "scenes" / "load_deflection_1222.toml"
EI_OVER_L2_BH = 2.0e6 * 0.01 * 0.05**3 / 12 / 0.5**2 / (0.01 * 0.05)  # traction per unit p, Pa


def traction(p):
    return f"[0.0, {-p * EI_OVER_L2_BH!r}]"


def case_sets(name):
    """{set: [(scene, {key: [values as --set text]}), ...]}: one part per base scene."""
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


def _env(src):
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _product(vary):
    import itertools

    keys = list(vary)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*vary.values())]


def sweep_file(parts, folder):
    """A sweep file of one ``[[sweep]]`` part per (scene, vary); returns its path."""
    lines = []
    for scene, vary in parts:
        lines += ["[[sweep]]", f"scene = {json.dumps(str(scene))}", "[sweep.vary]"]
        lines += [f'"{key}" = [{", ".join(values)}]' for key, values in vary.items()]
    path = Path(folder) / "sweep.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _several_scenes(src):
    """Whether the tree at ``src`` runs several base scenes in one sweep."""
    done = subprocess.run([sys.executable, "-c", "import ancf2d.sweeps as s; "
                           "print(hasattr(s, 'read_sweep_specs'))"],
                          capture_output=True, text=True, env=_env(src), check=True)
    return done.stdout.strip() == "True"


def _cpu():
    """CPU seconds (user + system) of this process's finished children and theirs."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_loop(parts):
    """One process per case; returns (seconds, [tip displacement per case], CPU seconds)."""
    tips = []
    cpu = _cpu()
    start = time.perf_counter()
    for scene, vary in parts:
        for case in _product(vary):
            sets = [a for key, value in case.items() for a in ("--set", f"{key}={value}")]
            done = subprocess.run([*_ancf2d(), "run", str(scene), "--json", *sets],
                                  capture_output=True, text=True, check=True)
            tips.append(json.loads(done.stdout)["probes"]["tip"]["displacement"])
    return time.perf_counter() - start, tips, _cpu() - cpu


def run_sweep(parts, workers, src=None, one=True):
    """The whole set as ``ancf2d sweep`` (one command with a sweep file of every part, or one
    command per part); returns (seconds, tips, summed case wall times, commands, CPU seconds
    of the commands and their workers)."""
    tips, busy = [], 0.0
    with tempfile.TemporaryDirectory() as folder:
        if one:
            commands = [[str(sweep_file(parts, folder))]]
        else:
            commands = [[str(scene), *[a for key, values in vary.items()
                                       for a in ("--vary", f"{key}={','.join(values)}")]]
                        for scene, vary in parts]
        cpu = _cpu()
        start = time.perf_counter()
        for arguments in commands:
            done = subprocess.run([*_ancf2d(), "sweep", *arguments, "--workers", str(workers),
                                   "--json"], capture_output=True, text=True, env=_env(src))
            if done.returncode != 0:
                raise SystemExit(f"ancf2d sweep failed ({done.returncode}): {done.stderr}")
            rows = json.loads(done.stdout)
            tips += [[r["tip.ux"], r["tip.uy"]] for r in rows]
            busy += sum(r["wall_time_s"] for r in rows)
        seconds = time.perf_counter() - start
    return seconds, tips, busy, len(commands), _cpu() - cpu


# ------------------------------------------------------------------------------------------
# --profile: where one sweep's wall time goes
# ------------------------------------------------------------------------------------------


def profile_one(which, workers):
    """Run in a fresh process (``--profile-one``): each phase of the set's sweep, as the
    command line does it; prints the phases as JSON."""
    start = time.perf_counter()
    phases = []

    def phase(name):
        now = time.perf_counter()
        phases.append([name, now - mark[0]])
        mark[0] = now

    mark = [start]
    import ancf2d.cli  # noqa: F401
    from ancf2d import sweeps

    phase("import ancf2d.cli, ancf2d.sweeps")
    parts = [(scene, {k: [sweeps.parse_vary(f"{k}={v}")[1][0] for v in values]
                      for k, values in vary.items()})
             for scene, vary in case_sets(which)[which]]
    several = hasattr(sweeps, "read_sweep_specs")
    started = None
    if several:  # the cluster starts in the background while the cases are checked
        from ancf2d.sweeps.api import begin
        from ancf2d.sweeps.cases import specs_of

        specs = specs_of(parts)
        started = begin(specs, workers=workers)
        phase("check the first cases, import distributed, start the cluster in a thread")
        groups = [sweeps.plan(specs)]
    else:  # one sweep per base scene
        groups = [sweeps.plan(scene, vary) for scene, vary in parts]
    phase("validate and hash the cases")
    import distributed

    if several:
        from ancf2d.sweeps.worker import WarmUp, samples
    else:
        from ancf2d.sweep_worker import WarmUp

        def samples(scenes):
            found = {}
            for s in scenes:
                found.setdefault(sweeps._signature(s.raw), (s.raw, sweeps._path(s)))
            return list(found.values())
    phase("import distributed")
    spans = []
    for cases in groups:
        if started is not None:
            client = started.client()
        else:
            cluster = sweeps.local_cluster(workers)
            client = distributed.Client(cluster)
        phase("start the LocalCluster and client (the rest of it)")
        client.register_plugin(WarmUp(samples(c.scene for c in cases)))
        phase("warm-up on the workers")
        with tempfile.TemporaryDirectory() as out, distributed.get_task_stream(client) as stream:
            outcomes, _ = sweeps.execute(cases, client, out)
            phase("run the cases (written to --out)")
            rows = sweeps.table_rows(cases, outcomes)
            json.dumps(rows, default=str)
            (Path(out) / "sweep.csv").write_text(sweeps.csv_text(rows))
            phase("table (sweep.csv, JSON)")
        spans.append([s for t in stream.data if str(t["key"]).startswith("ancf2d-case-")
                      for s in t["startstops"] if s["action"] == "compute"])
        if started is not None:
            started.close()
        else:
            client.close()
            cluster.close()
        phase("shut down (client, cluster)")
    print(json.dumps({"phases": phases, "inside_s": time.perf_counter() - start,
                      "cases_on_workers_s": sum(s["stop"] - s["start"] for g in spans
                                                for s in g),
                      "first_start_to_last_end_s": sum(max(s["stop"] for s in g)
                                                       - min(s["start"] for s in g)
                                                       for g in spans),
                      "clusters": len(groups)}))


def profile(which, workers, src):
    """One profiled sweep in a fresh process; adds the process's time outside the phases."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--profile-one",
                           which, "--workers", str(workers)], capture_output=True, text=True,
                          env=_env(src), check=True)
    whole = time.perf_counter() - start
    report = json.loads(done.stdout.strip().splitlines()[-1])
    report["whole_process_s"] = whole
    report["phases"].append(["interpreter start and exit", whole - report["inside_s"]])
    return report


def _load():
    return round(os.getloadavg()[0], 2)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", dest="which", default="both", choices=("small", "large", "both"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=1,
                        help="rounds of loop and sweep(s) (the load of a shared machine "
                             "drifts); each round's ratios are reported")
    parser.add_argument("--compare-src", type=Path, default=None, metavar="DIR",
                        help="also time the sweep of the ancf2d source tree DIR, interleaved")
    parser.add_argument("--profile", action="store_true",
                        help="where the sweep's wall time goes, phase by phase (no loop)")
    parser.add_argument("--profile-one", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path,
                        default=ROOT / "benchmarks" / "results" / "sweep_timing.json")
    args = parser.parse_args(argv)
    if args.profile_one:
        return profile_one(args.profile_one, args.workers)
    trees = {"this": None}
    if args.compare_src is not None:
        trees["compare"] = args.compare_src.resolve()
    report = {"workers": args.workers, "cores": os.cpu_count(), "trees":
              {k: None if v is None else str(v) for k, v in trees.items()}, "sets": {}}
    # warm the numba cache on disk first, so that neither side pays for compiling
    for src in trees.values():
        for scene in (PLANE, BEAM):
            subprocess.run([*_ancf2d(), "run", str(scene), "--json"], capture_output=True,
                           check=True, env=_env(src))
    one = {name: _several_scenes(src) for name, src in trees.items()}
    for name, parts in case_sets(args.which).items():
        rounds = []
        for number in range(args.repeat):
            entry = {"round": number}
            if args.profile:
                for tree, src in trees.items():
                    entry[tree] = {"load_before": _load(), **profile(name, args.workers, src),
                                   "load_after": _load()}
                    phases = ", ".join(f"{p} {s:.2f}" for p, s in entry[tree]["phases"])
                    print(f"{name} [{tree}] {entry[tree]['whole_process_s']:.2f} s: {phases}; "
                          f"cases on workers {entry[tree]['cases_on_workers_s']:.2f} s, span "
                          f"{entry[tree]['first_start_to_last_end_s']:.2f} s (load "
                          f"{entry[tree]['load_before']} -> {entry[tree]['load_after']})",
                          flush=True)
                rounds.append(entry)
                continue
            load = _load()
            loop_s, loop_tips, loop_cpu = run_loop(parts)
            entry["loop"] = {"s": loop_s, "cpu_s": loop_cpu, "load_before": load,
                             "load_after": _load()}
            order = list(trees) if number % 2 == 0 else list(reversed(trees))
            for tree in order:
                load = _load()
                sweep_s, tips, busy, commands, cpu = run_sweep(parts, args.workers,
                                                               trees[tree], one[tree])
                if tips != loop_tips:
                    raise SystemExit(f"{name} [{tree}]: the sweep's numbers differ from "
                                     f"ancf2d run's")
                entry[tree] = {"s": sweep_s, "speed_up": loop_s / sweep_s, "commands": commands,
                               "cpu_s": cpu,
                               "case_wall_time_in_workers_s": busy / len(tips),
                               "load_before": load, "load_after": _load()}
            entry["cases"] = len(loop_tips)
            rounds.append(entry)
            sweeps = "; ".join(
                f"sweep [{t}] {entry[t]['s']:.1f} s, {entry[t]['cpu_s']:.1f} s CPU "
                f"({entry[t]['commands']} command(s), load "
                f"{entry[t]['load_before']} -> {entry[t]['load_after']}): speed-up "
                f"{entry[t]['speed_up']:.2f}, mean case in a worker "
                f"{entry[t]['case_wall_time_in_workers_s']:.3f} s" for t in trees)
            print(f"{name}: {entry['cases']} cases, loop {loop_s:.1f} s, {loop_cpu:.1f} s CPU "
                  f"(load "
                  f"{entry['loop']['load_before']} -> {entry['loop']['load_after']}); {sweeps}",
                  flush=True)
        report["sets"][name] = rounds
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
