"""Work-precision of the time integrators: error of point A at t = 1 s against solver time.

Model: the pendulum of ``studies/scenes/pendulum.toml`` (Sec. 4.3, model I: two 2432 elements,
E = 2e5 Pa, pinned at the centroid of its left end, released from rest horizontal under
gravity), **undamped** (``analysis.damping = 0``, not the scene's α = 0.5): without physical
damping nothing hides the integrators' errors — the phase and amplitude errors of the swing and
of the bending accumulate over the second instead of decaying — and the numerical dissipation
of generalized-α with ρ∞ < 1 shows as an error of its own. The measured error is
|A - A_ref| at t = 1 s, A = (L, H/2) the centroid of the free end (its displacement is about
0.8 m there); the max over the samples (every 0.01 s) is also recorded.

Reference: rk45 (Dormand-Prince 5(4)) at rtol 1e-11, atol 1e-14. Its error is estimated by
comparing it with a run at rtol 1e-10 (atol 1e-13): the difference bounds the error of the
looser run, which is larger than the reference's, so it is a conservative estimate (5e-14 m, a
tenth of the smallest error on the chart, rk45 at rtol 1e-9).

Methods
-------
* ``generalized-alpha``, dt in {0.02, 0.01, 0.005, 0.002, 0.001, 5e-4, 2e-4, 1e-4} s, with
  ρ∞ = 1.0 (no numerical dissipation) and ρ∞ = 0.8. Second order: the error falls by ~4 per
  halving of dt (observed order 2.0-2.2) for dt ≤ 10 ms; from 20 to 10 ms only by 2. The
  stiffest mode of this model has ω_max = 693 rad/s (period 9 ms), so dt ≥ 5 ms does not
  resolve it; with ρ∞ = 0.8 it is damped, with ρ∞ = 1 it is kept at its amplitude with a
  wrong period; either way it barely affects point A (its amplitude there is small).
  ρ∞ = 0.8 costs accuracy through the damping of the bending modes it partly resolves: at
  equal dt (the same work) its error is 3-8 % larger.
* ``rk45``, rtol in {1e-3 ... 1e-9}, atol = 1e-3 rtol (in m and m/s). Fifth order with a
  fourth-order error estimate: the global error follows the tolerance roughly proportionally,
  not exactly (the controller keeps local error estimates near rtol; the global error is their
  propagated, partly cancelling sum), so the points need not fall strictly with rtol — the test
  asks that no step of the sweep loses more than a factor 2 of error (a band for this
  non-monotonicity) and that the whole sweep gains at least the square root of its rtol range.
  Measured: the error follows rtol^1.05 from 1e-4 down; at rtol 1e-3 the step is already
  limited by the stability of the stiff modes (h ω_max ≈ 1.5, see ``studies/stability.py``),
  so 1e-3 costs nearly what 1e-4 does. At this soft E = 2e5 Pa its loosest run (0.13 s) is
  already at 3e-7 m: rk45 is the cheapest way to errors below about 5e-7 m, the finest the
  central difference reaches on this chart.
* ``central-difference`` at dt/dt_crit in {0.9, 0.5, 0.25, 0.1, 0.05}, dt_crit = 2/ω_max =
  2.886 ms: one force evaluation per step, second order; the cheapest from 2e-4 down to
  5e-7 m (0.015-0.05 s). At equal error it costs about what generalized-α costs near 2e-4 m
  and 3-4 times less below 1e-5 m (generalized-α's Newton iterations cost several force
  evaluations per step), but it cannot take a step above dt_crit ∝ 1/√E (see
  ``studies/stability.py``). Both step loops are compiled; rk45 is scipy's, driven from
  Python (its six force evaluations per step are compiled calls).

Wall time is the solver's (``stats.wall_time_s``: assembly, factorisations and solves, not the
set-up); the best of three repeats (fewer once a run has spent three seconds in all). On a
shared machine the timings still carry a noise of tens of per cent; the force evaluations
(Newton iterations + 1 per generalized-α step, its tangents counted apart as Jacobians; six
per rk45 attempt; one per central-difference step) are shown as a machine-independent cost.

Usage: ``python studies/work_precision_dynamics.py [--quick] [--out DIR]``; writes
``work_precision_dynamics.json``, ``.md`` and ``.png`` into DIR (default ``results/``).
"""

import argparse
import importlib.util
import math
import sys
from pathlib import Path

from ancf2d.results import write_json_atomic

HERE = Path(__file__).resolve().parent


def _stability():
    """The run helpers of ``studies/stability.py`` (same folder, loaded by path)."""
    spec = importlib.util.spec_from_file_location("_stability_study", HERE / "stability.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


STABILITY = _stability()
E = STABILITY.E_PENDULUM
NAME = "work_precision_dynamics"


def plan(quick):
    if quick:
        return {"t_end": 0.2, "ga_dts": (4e-3, 2e-3, 1e-3), "rhos": (1.0, 0.8),
                "rtols": (1e-3, 1e-5, 1e-7), "cd_ratios": (0.5, 0.25),
                "reference_rtol": 1e-9, "check_rtol": 1e-8, "repeats": 1}
    return {"t_end": 1.0, "ga_dts": (2e-2, 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4),
            "rhos": (1.0, 0.8), "rtols": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9),
            "cd_ratios": (0.9, 0.5, 0.25, 0.1, 0.05), "reference_rtol": 1e-11,
            "check_rtol": 1e-10, "repeats": 3}


def timed(repeats, **settings):
    """Run up to ``repeats`` times (stopping once three seconds are spent); best time."""
    best, spent, run = None, 0.0, None
    for _ in range(repeats):
        run = STABILITY.simulate(E, output_dt=0.01, **settings)
        seconds = run["stats"]["wall_time_s"]
        best = seconds if best is None else min(best, seconds)
        spent += seconds
        if not run["ok"] or spent > 3.0:
            break
    return run, best


def row(method, parameter, value, run, best, reference):
    stats = run["stats"]
    result = {"method": method, parameter: value, "ok": run["ok"], "wall_time_s": best,
              **{key: stats[key] for key in ("steps", "rejected_steps", "force_evaluations",
                                             "newton_iterations", "jacobian_evaluations")}}
    if run["ok"]:
        result["error"], result["error_max"] = STABILITY.errors(run, reference)
    else:
        result["message"] = run["message"]
    return result


def observed_orders(rows, parameter):
    """log(e1/e2)/log(p1/p2) between consecutive runs of one series."""
    points = [(r[parameter], r["error"]) for r in rows if r["ok"]]
    return [math.log(e1 / e2) / math.log(p1 / p2)
            for (p1, e1), (p2, e2) in zip(points, points[1:], strict=False)]


def run(quick=False, out=Path("results")):
    """Compute the chart data. Returns the results dictionary and writes JSON, Markdown, PNG."""
    p = plan(quick)
    t_end = p["t_end"]
    for integrator in ("rk45", "generalized-alpha", "central-difference"):  # imports, compilation
        STABILITY.simulate(E, integrator=integrator, t_end=0.01, dt=1e-3, output_dt=0.01)
    reference = STABILITY.rk45(E, t_end, p["reference_rtol"])
    check = STABILITY.rk45(E, t_end, p["check_rtol"])
    reference_info = {"rtol": p["reference_rtol"], "atol": 1e-3 * p["reference_rtol"],
                      "steps": reference["stats"]["steps"],
                      "wall_time_s": reference["stats"]["wall_time_s"],
                      "A_end": [float(v) for v in reference["A"][-1]],
                      "check_rtol": p["check_rtol"],
                      "estimated_error": STABILITY.errors(check, reference)[0],
                      "estimated_error_max": STABILITY.errors(check, reference)[1]}
    critical = reference["problem"].critical_step()
    series = {}
    for rho in p["rhos"]:
        name = f"generalized-alpha rho_inf={rho:g}"
        series[name] = [row(name, "dt", dt, *timed(p["repeats"], integrator="generalized-alpha",
                                                    t_end=t_end, dt=dt, rho_inf=rho), reference)
                        for dt in p["ga_dts"]]
    series["rk45"] = [row("rk45", "rtol", rtol, *timed(p["repeats"], integrator="rk45",
                                                       t_end=t_end, rtol=rtol, atol=1e-3 * rtol,
                                                       dt=1e-5), reference)
                      for rtol in p["rtols"]]
    cd = []
    for ratio in p["cd_ratios"]:
        entry = row("central-difference", "dt", ratio * critical,
                    *timed(p["repeats"], integrator="central-difference", t_end=t_end,
                           dt=ratio * critical), reference)
        entry["ratio"] = ratio
        cd.append(entry)
    series["central-difference"] = cd
    orders = {name: observed_orders(rows, "rtol" if name == "rk45" else "dt")
              for name, rows in series.items()}
    results = {"E": E, "damping": 0.0, "t_end": t_end, "point": list(STABILITY.POINT_A),
               "critical_step": critical, "reference": reference_info, "series": series,
               "observed_orders": orders, "quick": quick}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / f"{NAME}.json", results)
    (out / f"{NAME}.md").write_text(markdown(results))
    plot(results, out / f"{NAME}.png")
    return results


def markdown(results):
    ref = results["reference"]
    lines = [
        f"# Work-precision of the integrators: undamped pendulum (2 x 2432, E = "
        f"{results['E']:g} Pa), point A at t = {results['t_end']:g} s",
        "",
        f"Reference: rk45 rtol {ref['rtol']:.0e}, atol {ref['atol']:.0e} ({ref['steps']} "
        f"steps), A displaced by ({ref['A_end'][0]:.9f}, {ref['A_end'][1]:.9f}) m; estimated "
        f"error {ref['estimated_error']:.1e} m (difference to rtol {ref['check_rtol']:.0e}; max "
        f"over the run {ref['estimated_error_max']:.1e} m). dt_crit = 2/omega_max = "
        f"{results['critical_step']:.6g} s.",
        "",
        "| method | dt s / rtol | steps | rejected | force evals | Newton its | Jacobians | "
        "wall s | |dA| at t_end m | max |dA| m |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, rows in results["series"].items():
        for r in rows:
            if name == "rk45":
                parameter = f"rtol {r['rtol']:.0e}"
            elif "ratio" in r:
                parameter = f"{r['dt']:.4e} ({r['ratio']:g} dt_crit)"
            else:
                parameter = f"{r['dt']:g}"
            errors = (f"{r['error']:.2e} | {r['error_max']:.2e}" if r["ok"]
                      else f"failed: {r['message']} |")
            lines.append(f"| {name} | {parameter} | {r['steps']} | {r['rejected_steps']} | "
                         f"{r['force_evaluations']} | {r['newton_iterations']} | "
                         f"{r['jacobian_evaluations']} | {r['wall_time_s']:.4f} | {errors} |")
    lines += ["", "Observed orders between consecutive runs (in dt; for rk45 in rtol):", ""]
    for name, values in results["observed_orders"].items():
        lines.append(f"* {name}: " + ", ".join(f"{v:.2f}" for v in values))
    return "\n".join(lines) + "\n"


def plot(results, path):
    """Log-log error against solver time (left) and against force evaluations (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    markers = {"rk45": "s", "central-difference": "^"}
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    floor = results["reference"]["estimated_error"]
    for ax, key, label in ((axes[0], "wall_time_s", "solver wall time (s)"),
                           (axes[1], "force_evaluations", "force evaluations")):
        for index, (name, rows) in enumerate(results["series"].items()):
            points = [(r[key], r["error"]) for r in rows if r["ok"]]
            if not points:
                continue
            xs, ys = zip(*points, strict=True)
            ax.loglog(xs, [max(y, 1e-16) for y in ys], "-", marker=markers.get(name, "o"),
                      color=f"C{index}", label=name)
            for r, x, y in zip((r for r in rows if r["ok"]), xs, ys, strict=True):
                text = (f"{r['rtol']:.0e}" if name == "rk45" else
                        f"{r['ratio']:g}" if "ratio" in r else f"{r['dt']:g}")
                ax.annotate(text, (x, max(y, 1e-16)), fontsize=6, xytext=(3, 3),
                            textcoords="offset points", color=f"C{index}")
        if floor > 0:
            ax.axhline(floor, color="k", ls=":", lw=0.8, label="reference's estimated error")
        ax.set_xlabel(label)
        ax.set_ylabel(f"|A - A_ref| at t = {results['t_end']:g} s (m)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Work-precision, undamped pendulum (2 x 2432, E = {results['E']:g} Pa); "
                 "labels: dt (s), rtol, or dt/dt_crit" + (" (quick)" if results["quick"] else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs only (for tests)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))


if __name__ == "__main__":
    main()
