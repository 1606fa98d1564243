"""Work-precision chart: tip-displacement error against solver time on the p = 5 cantilever.

The strip of Table 1 (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2 MPa, ν = 0.3), clamped at
x = 0, carries a dead tip load P = p EI/L² with p = 5 (EI = E b h³/12, P = 4.1667 N): the free
end turns by about 70°, a strongly geometrically nonlinear response. Plane elements (2432,
2332, 2412, 2312 on the rectangle) take P as two equal corner forces at (L, 0) and (L, h) and
are probed at the end's centroid (L, h/2); the beam 1222 (line of height h) takes P at (L, 0)
and is probed there.

Every model is solved twice: by Newton with 5 equal load steps (``analysis.type = "static"``)
and by damped dynamic relaxation (``"relaxation"``, the paper's Eqs. 23-24, eigen period, 20
steps per period). Both converge to the same equilibrium (relative residual 1e-10), so their
displacements agree to round-off; what differs is the time (``stats.wall_time_s``, the
solver's assembly and solves; best of 3 runs in full mode, 1 in quick mode).

Errors
------
* Against the converged plane-stress solution of this strip (the same clamp and corner
  forces): 2432 on meshes (16, 2), (32, 4), (64, 8) (quick: (8, 1), (16, 2), (32, 4)),
  extrapolated component-wise by Richardson with the observed order. The error of a model is
  ``|u - u_ref| / |u_ref|`` for the tip displacement vector u.
* 1222 also against its own limit, the extensible shear-rigid elastica
  (:func:`ancf2d.references.elastica_reissner` with β_a = h²/(12 L²), β_s = 0), tip displacement
  (-δ_H, -δ_V). Against the plane-stress reference the beam's error levels off at the model
  difference, about 1.2 % (shear flexibility and the clamp's Poisson constraint of the
  plane strip, which the shear-rigid beam lacks).

What the chart shows: 2432 converges fast in nx (cubic fields in bending); 2332 on the split
quads is close behind; 2412 and 2312 lock in shear, so at equal time they are orders of
magnitude less accurate; 1222 reaches its own limit at tiny cost. Relaxation costs about ten
times Newton for the same answer (tens of pseudo-time steps with a Newton solve each; Newton's
iterations run compiled, relaxation's step loop in Python).

Where a run does not meet the 1e-10 residual (round-off floor, e.g. 1222 with many short
elements, whose axial stiffness EA/ℓ is huge next to the bending), it is retried with
tolerance 1e-8 and the tolerance used is recorded; a run that still fails is recorded with
its message and left out of the chart.

Usage: ``python studies/work_precision.py [--quick] [--out DIR]``; writes
``work_precision.json``, ``work_precision.md`` and ``work_precision.png`` into DIR (default
``results/``).
"""

import math
from pathlib import Path

from _cli import study_main

from ancf2d.errors import SolverError
from ancf2d.references import elastica_reissner
from ancf2d.results import write_json_atomic
from ancf2d.run import run_scene
from ancf2d.scene import validate_scene

L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E * B * H**3 / 12
P_LOAD = 5.0
P = P_LOAD * EI / L**2
SOLVERS = ("newton", "relaxation")
TOLERANCES = (1e-10, 1e-8)


def scene(element, n, ny=1, solver="newton", tolerance=1e-10):
    """The validated scene of one model."""
    if element == "1222":
        mesh = {"element": element, "line": {"length": L, "n": n, "height": H}}
        loads = [{"at": [L, 0.0], "force": [0.0, -P]}]
        probe = [L, 0.0]
    else:
        mesh = {"element": element, "rectangle": {"length": L, "height": H, "nx": n, "ny": ny}}
        loads = [{"at": [L, 0.0], "force": [0.0, -P / 2]},
                 {"at": [L, H], "force": [0.0, -P / 2]}]
        probe = [L, H / 2]
    if solver == "newton":
        analysis = {"type": "static", "load_steps": 5, "tolerance": tolerance}
    else:
        analysis = {"type": "relaxation", "tolerance": tolerance}
    data = {"title": f"work-precision {element} n={n} ny={ny} {solver}", "mesh": mesh,
            "material": {"E": E, "nu": NU, "thickness": B},
            "support": [{"on": "left", "fix": "clamp"}], "load": loads,
            "analysis": analysis, "probes": {"tip": probe}}
    return validate_scene(data)


def solve(element, n, ny=1, solver="newton", repeats=1):
    """Tip displacement, DOF, best solver time and tolerance used; retries at 1e-8."""
    error = None
    for tolerance in TOLERANCES:
        try:
            best = None
            for _ in range(repeats):
                results = run_scene(scene(element, n, ny, solver, tolerance))
                seconds = results["stats"]["wall_time_s"]
                best = seconds if best is None else min(best, seconds)
            return {"displacement": list(results["probes"]["tip"]["displacement"]),
                    "dofs": results["dofs"], "wall_time_s": best, "tolerance": tolerance}
        except SolverError as exc:
            error = str(exc)
    return {"failed": error}


def converged_plane_stress(levels):
    """Component-wise Richardson extrapolation of 2432 on meshes refined by 2 both ways."""
    values = [solve("2432", nx, ny)["displacement"] for nx, ny in levels]
    value, orders = [], []
    for k in range(2):
        d1 = values[1][k] - values[0][k]
        d2 = values[2][k] - values[1][k]
        ratio = d1 / d2
        orders.append(math.log2(ratio))
        value.append(values[2][k] + d2 / (ratio - 1.0))
    estimated = math.dist(value, values[2]) / math.hypot(*value)
    return {"levels": [list(level) for level in levels], "values": values, "orders": orders,
            "value": value, "estimated_relative_error": estimated}


def relative_error(u, reference):
    return math.dist(u, reference) / math.hypot(*reference)


def models(quick):
    """(family, element, n, ny) of every model in the chart."""
    if quick:
        plan = [("2432 ny=1", "2432", (1, 2, 4, 8), 1), ("2432 ny=2", "2432", (2, 4), 2),
                ("2332", "2332", (2, 4), 1), ("2412", "2412", (4, 8), 1),
                ("2312", "2312", (4, 8), 1), ("1222", "1222", (2, 4, 8), 1)]
    else:
        plan = [("2432 ny=1", "2432", (1, 2, 4, 8, 16), 1),
                ("2432 ny=2", "2432", (1, 2, 4, 8, 16), 2),
                ("2332", "2332", (2, 4, 8, 16), 1), ("2412", "2412", (4, 8, 16, 32), 1),
                ("2312", "2312", (4, 8, 16, 32), 1),
                ("1222", "1222", (2, 4, 8, 16, 32, 64), 1)]
    return [(family, element, n, ny) for family, element, ns, ny in plan for n in ns]


def run(quick=False, out=Path("results")):
    """Compute the chart data. Returns the results dictionary and writes JSON, Markdown, PNG."""
    repeats = 1 if quick else 3
    levels = ((8, 1), (16, 2), (32, 4)) if quick else ((16, 2), (32, 4), (64, 8))
    converged = converged_plane_stress(levels)
    tip = elastica_reissner(P_LOAD, beta_a=H**2 / (12 * L**2), beta_s=0.0)
    elastica = [-tip.delta_H_over_L * L, -tip.delta_V_over_L * L]
    rows = []
    for family, element, n, ny in models(quick):
        for solver in SOLVERS:
            row = {"family": family, "element": element, "n": n, "ny": ny, "solver": solver}
            row.update(solve(element, n, ny, solver, repeats))
            if "displacement" in row:
                row["error_plane_stress"] = relative_error(row["displacement"],
                                                           converged["value"])
                if element == "1222":
                    row["error_elastica"] = relative_error(row["displacement"], elastica)
            rows.append(row)
    results = {"p": P_LOAD, "P": P, "converged_plane_stress": converged,
               "elastica_1222": elastica, "rows": rows, "quick": quick}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "work_precision.json", results)
    (out / "work_precision.md").write_text(markdown(results))
    plot(results, out / "work_precision.png")
    return results


def markdown(results):
    c = results["converged_plane_stress"]
    lines = [
        f"# Work-precision: p = {results['p']:g} cantilever, tip displacement error vs time",
        "",
        f"Converged plane stress (2432 Richardson on {c['levels']}): u = "
        f"({c['value'][0]:.7f}, {c['value'][1]:.7f}) m, orders {c['orders'][0]:.2f}, "
        f"{c['orders'][1]:.2f}, est. rel. error {c['estimated_relative_error']:.1e}. "
        f"Extensible elastica (1222 limit): u = ({results['elastica_1222'][0]:.7f}, "
        f"{results['elastica_1222'][1]:.7f}) m.",
        "",
        "| family | n | solver | DOF | u_x | u_y | error vs plane stress | error vs elastica "
        "| wall time s | tolerance |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results["rows"]:
        if "failed" in r:
            lines.append(f"| {r['family']} | {r['n']} | {r['solver']} | | | | failed: "
                         f"{r['failed']} | | | |")
            continue
        own = f"{r['error_elastica']:.2e}" if "error_elastica" in r else ""
        lines.append(f"| {r['family']} | {r['n']} | {r['solver']} | {r['dofs']} | "
                     f"{r['displacement'][0]:.8f} | {r['displacement'][1]:.8f} | "
                     f"{r['error_plane_stress']:.2e} | {own} | {r['wall_time_s']:.4f} | "
                     f"{r['tolerance']:.0e} |")
    return "\n".join(lines) + "\n"


def plot(results, path):
    """Log-log error against solver time, one line per family and solver."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ancf2d.elements import get_element

    styles = {"newton": "-", "relaxation": "--"}
    series = {}
    for r in results["rows"]:
        if "failed" in r:
            continue
        series.setdefault((r["family"], r["solver"]), []).append(
            (r["wall_time_s"], r["error_plane_stress"]))
        if "error_elastica" in r:
            series.setdefault(("1222 vs elastica", r["solver"]), []).append(
                (r["wall_time_s"], r["error_elastica"]))
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(9.5, 6))
    families = sorted({family for family, _ in series})

    def style(family):  # the registry's chart style; hollow: the family's second series
        element = get_element(family.split()[0])
        hollow = family.endswith(("ny=2", "vs elastica"))
        return dict(marker=element.marker, color=element.color,
                    markerfacecolor="none" if hollow else element.color)

    for (family, solver), points in sorted(series.items()):
        times, errors = zip(*points, strict=True)
        ax.loglog(times, [max(e, 1e-16) for e in errors], styles[solver],
                  **style(family))
    ax.set_xlabel("solver wall time (s)")
    ax.set_ylabel("relative tip displacement error |Δu|/|u|")
    ax.set_title(f"Work-precision, cantilever p = {results['p']:g}"
                 + (" (quick)" if results["quick"] else ""))
    ax.grid(True, which="both", alpha=0.3)
    # two legends outside the axes, covering no curve: colour and marker = element, line = solver
    element_legend = ax.legend(
        [Line2D([], [], ls="none", **style(f)) for f in families], families, title="element",
        fontsize=8, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.add_artist(element_legend)
    solvers = sorted({solver for _, solver in series})
    ax.legend([Line2D([], [], color="0.3", ls=styles[s]) for s in solvers], solvers,
              title="solver", fontsize=8, title_fontsize=8, loc="lower left",
              bbox_to_anchor=(1.01, 0.0))
    fig.tight_layout()
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    study_main(__doc__, run, markdown, argv)


if __name__ == "__main__":
    main()
