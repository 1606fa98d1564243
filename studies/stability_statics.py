"""Statics where load control fails: the p = 100 cantilever's path, buckling loads, post-buckling.

(a) The paper's cantilever at p = PL²/(EI) = 100 (Table 2 beam: L = 0.5 m, h = 0.05 m,
b = 0.01 m, E = 2e6 Pa, ν = 0.3; two dead corner forces of 41.67 N; 2432 on 16 x 2, 5 initial
load steps). Load control stops at λ = 0.325 (a limit point: see docs/statics.md), arc-length
(Crisfield, cylindrical) and "auto" trace the path through its limit points to λ = 1, where they
agree with dynamic relaxation (full load from the start). Chart: λ against the tip's vertical
displacement, with the unstable states (a negative eigenvalue of the tangent) marked; table:
the cost of each.

(b) Linear buckling of the clamped-free column (L = 1 m, b = 0.01 m, E = 1e7 Pa, ν = 0.3) under
an axial tip load: 1222 (h = 0.001 m) against Euler's P_cr = π²EI/(4L²); 2432 and 2332 strips
(h = 0.05 m, L/h = 20, uniform end traction) against Engesser's shear-corrected
P_E/(1 + P_E/κGA), κ = 5/6 (Timoshenko & Gere 1961, Sec. 2.17), refined by two in both
directions, with a Richardson estimate of the mesh-converged value.

(c) Post-buckling: the same column with a lateral imperfection load of 1e-3 P_cr at the tip,
traced by arc-length to P = 2 P_cr, against Euler's elastica (elliptic integrals,
``ancf2d.references.column_elastica``): tip deflection and tip rotation against P/P_cr, for
1222 (n = 16, h = 0.01 m) and 2432 (32 x 2, h = 0.05 m; P/P_cr with the strip's own computed
critical load).

Usage::

    python studies/stability_statics.py [--quick] [--out DIR]

Writes ``stability_statics.json``, ``stability_statics.md`` and ``stability_statics.png``.
"""

import json
import math
import time
from pathlib import Path

import numpy as np
from _cli import study_main

from ancf2d.errors import SolverError
from ancf2d.problem import problem_from_scene
from ancf2d.references import (
    column_elastica,
    column_elastica_load,
    engesser_critical_load,
    euler_critical_load,
)
from ancf2d.scene import validate_scene
from ancf2d.solvers.buckling import linear_buckling

L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
CL, CE = 1.0, 1.0e7


def cantilever(nx, ny, analysis):
    force = 100.0 * E * B * H**3 / 12 / L**2
    return validate_scene({
        "mesh": {"element": "2432", "rectangle": {"length": L, "height": H, "nx": nx, "ny": ny}},
        "material": {"E": E, "nu": NU, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, 0.0], "force": [0.0, -force / 2]},
                 {"at": [L, H], "force": [0.0, -force / 2]}],
        # at p = 100 the root's lower fibre of this h/L = 0.1 strip is compressed past
        # det F = 0 (bending strain p h/(2L) = 5): the answer is accepted explicitly
        "analysis": {**analysis, "allow_inverted": True}, "probes": {"tip": [L, H / 2]}})


def column(element, n, ny, h, axial, lateral, analysis):
    if element == "1222":
        mesh = {"element": element, "line": {"length": CL, "n": n, "height": h}}
        loads = [{"at": [CL, 0.0], "force": [-axial, lateral]}]
        probes = {"tip": [CL, 0.0]}
    else:
        mesh = {"element": element, "rectangle": {"length": CL, "height": h, "nx": n, "ny": ny}}
        loads = [{"on": "right", "traction": [-axial / (h * B), lateral / (h * B)]}]
        probes = {"tip": [CL, h / 2], "bottom": [CL, 0.0], "top": [CL, h]}
    return validate_scene({"mesh": mesh, "material": {"E": CE, "nu": NU, "thickness": B},
                           "support": [{"on": "left", "fix": "clamp"}], "load": loads,
                           "analysis": analysis, "probes": probes})


def cantilever_paths(nx, ny):
    """(a): every control on the p = 100 cantilever."""
    rows = {}
    for name, analysis in (("load", {"type": "static", "load_steps": 5}),
                           ("line search", {"type": "static", "load_steps": 5,
                                            "line_search": True}),
                           ("arc-length", {"type": "static", "load_steps": 5,
                                           "control": "arc-length"}),
                           ("auto", {"type": "static", "load_steps": 5, "control": "auto"}),
                           ("relaxation", {"type": "relaxation"})):
        start = time.perf_counter()
        try:
            result, message = problem_from_scene(cantilever(nx, ny, analysis)).solve(), ""
        except SolverError as error:
            result, message = error.result, str(error)
        row = {"completed": result.completed, "message": message,
               "wall_time_s": result.stats["wall_time_s"],
               "elapsed_s": time.perf_counter() - start,
               "newton_iterations": result.stats["newton_iterations"],
               "load_factor": result.load_factor,
               "tip": [float(v) for v in result.probes["tip"].displacement]}
        if result.path is not None:
            row["path"] = {"load_factor": result.path["load_factor"].tolist(),
                           "tip": result.path["probes"]["tip"].tolist(),
                           "stable": result.path["stable"].tolist(),
                           "changes": [list(c) for c in result.path["changes"]]}
            row["arc_length_steps"] = result.stats.get("arc_length_steps", 0)
        rows[name] = row
    return rows


def buckling_loads(quick):
    """(b): critical loads against refinement."""
    out = {}
    h = 0.001
    euler = euler_critical_load(CE, B * h**3 / 12, CL)
    beam = []
    for n in ((4, 8, 16) if quick else (4, 8, 16, 32)):
        problem = problem_from_scene(column("1222", n, 1, h, 1.0, 0.0, {"type": "buckling"}))
        factor = linear_buckling(problem.model, problem.elimination, problem.external_force)
        beam.append({"n": n, "dofs": problem.model.n, "P_cr": float(factor.load_factors[0]),
                     "relative_to_euler": float(factor.load_factors[0] / euler - 1)})
    out["1222"] = {"h": h, "euler": euler, "rows": beam}
    h = 0.05
    euler = euler_critical_load(CE, B * h**3 / 12, CL)
    shear = 5.0 / 6.0 * CE / (2 * (1 + NU)) * B * h
    engesser = engesser_critical_load(euler, shear)
    levels = ((8, 1), (16, 1)) if quick else ((16, 1), (32, 2), (64, 4), (128, 8))
    for element in ("2432", "2332"):
        rows = []
        for nx, ny in levels:
            problem = problem_from_scene(column(element, nx, ny, h, 1.0, 0.0,
                                                {"type": "buckling"}))
            start = time.perf_counter()
            factor = linear_buckling(problem.model, problem.elimination, problem.external_force)
            rows.append({"nx": nx, "ny": ny, "dofs": problem.model.n,
                         "P_cr": float(factor.load_factors[0]),
                         "relative_to_engesser": float(factor.load_factors[0] / engesser - 1),
                         "seconds": time.perf_counter() - start})
        entry = {"h": h, "euler": euler, "engesser": engesser, "shear_stiffness": shear,
                 "rows": rows}
        if len(rows) >= 3:  # Richardson with the observed order from the last three
            a, b, c = (r["P_cr"] for r in rows[-3:])
            ratio = (a - b) / (b - c) if b != c else float("nan")
            order = math.log2(ratio) if ratio > 1 else float("nan")
            entry["observed_order"] = order
            if math.isfinite(order):
                converged = c + (c - b) / (2**order - 1)
                entry["converged"] = converged
                entry["converged_relative_to_engesser"] = converged / engesser - 1
        out[element] = entry
    return out


def tip_rotation(result, element):
    """Rotation of the tip: the beam's slope; the strip's end face (bottom to top corner)."""
    model = result.model
    if element == "1222":
        slope = model.shape_matrix([[CL, 0.0]], derivative=0) @ \
            result.displacement.reshape(-1, 2)
        return float(math.atan2(slope[0, 1], 1.0 + slope[0, 0]))
    top = result.probes["top"].position
    bottom = result.probes["bottom"].position
    face = top - bottom
    return float(math.atan2(-face[0], face[1]))


def post_buckling(quick):
    """(c): arc-length past P_cr with an imperfection, against the elastica."""
    out = {}
    cases = (("1222", 16, 1, 0.01), ("2432", 32, 2, 0.05))
    for element, n, ny, h in cases:
        base = column(element, n, ny, h, 1.0, 0.0, {"type": "buckling"})
        problem = problem_from_scene(base)
        pcr = float(linear_buckling(problem.model, problem.elimination,
                                    problem.external_force).load_factors[0])
        top = 1.6 if quick else 2.0
        scene = column(element, n, ny, h, top * pcr, 1e-3 * pcr,
                       {"type": "static", "control": "arc-length", "load_steps": 10})
        problem = problem_from_scene(scene)
        start = time.perf_counter()
        result = problem.solve()
        rows = []
        for point in problem.solver.path:
            u = problem.elimination.expand(point.z)
            state = type(result)(result.scene, result.model, result.analysis, u,
                                 _probes(result.model, problem, u), {})
            ratio = top * point.load_factor
            rows.append({"load_ratio": ratio,
                         "deflection_over_L": float(state.probes["tip"].displacement[1] / CL),
                         "rotation": tip_rotation(state, element)})
        out[element] = {"n": n, "ny": ny, "h": h, "P_cr": pcr, "top_ratio": top,
                        "seconds": time.perf_counter() - start, "rows": rows,
                        "arc_length_steps": result.stats["arc_length_steps"]}
    return out


def _probes(model, problem, u):
    from ancf2d.result import ProbeResult

    moved = model.displacements(u, problem.probe_points)
    return {name: ProbeResult(problem.probe_points[i], moved[i],
                              problem.probe_points[i] + moved[i])
            for i, name in enumerate(problem.probe_names)}


def run(quick=False, out=Path("results")):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = {"quick": quick, "cantilever": {"mesh": [16, 2], "p": 100.0,
                                              "controls": cantilever_paths(16, 2)},
               "buckling": buckling_loads(quick), "post_buckling": post_buckling(quick)}
    text = json.dumps(results, indent=2, default=lambda value: value.item())
    (out / "stability_statics.json").write_text(text + "\n")
    (out / "stability_statics.md").write_text(markdown(results))
    plot(results, out / "stability_statics.png")
    return results


def markdown(results):
    lines = ["# Statics where load control fails", "",
             "## (a) p = 100 cantilever, 2432 16 x 2", "",
             "| control | reached λ | tip (ux, uy) m | Newton iterations | arc-length steps | "
             "solver s |", "|---|---|---|---|---|---|"]
    for name, row in results["cantilever"]["controls"].items():
        ux, uy = row["tip"]
        lines.append(f"| {name} | {row['load_factor']:.6g} | ({ux:.8f}, {uy:.8f}) | "
                     f"{row['newton_iterations']} | {row.get('arc_length_steps', '')} | "
                     f"{row['wall_time_s']:.3f} |")
    lines += ["", "## (b) Critical loads against refinement", "",
              "| element | mesh | DOF | P_cr N | relative to reference |", "|---|---|---|---|---|"]
    b = results["buckling"]
    for r in b["1222"]["rows"]:
        lines.append(f"| 1222 (Euler) | {r['n']} | {r['dofs']} | {r['P_cr']:.8g} | "
                     f"{r['relative_to_euler']:+.2e} |")
    for element in ("2432", "2332"):
        for r in b[element]["rows"]:
            lines.append(f"| {element} (Engesser) | {r['nx']}x{r['ny']} | {r['dofs']} | "
                         f"{r['P_cr']:.8g} | {r['relative_to_engesser']:+.2e} |")
        if "converged" in b[element]:
            lines.append(f"| {element} Richardson (order {b[element]['observed_order']:.2f}) "
                         f"| | | {b[element]['converged']:.8g} | "
                         f"{b[element]['converged_relative_to_engesser']:+.2e} |")
    lines += ["", f"Euler (h = 0.05 m) {b['2432']['euler']:.8g} N, Engesser "
              f"{b['2432']['engesser']:.8g} N.", "",
              "## (c) Post-buckling against the elastica", "",
              "| element | P/P_cr | δ/L | exact | α rad | exact |", "|---|---|---|---|---|---|"]
    for element, entry in results["post_buckling"].items():
        for r in entry["rows"]:
            if r["load_ratio"] > 1.05:
                exact = column_elastica_load(r["load_ratio"])
                lines.append(f"| {element} | {r['load_ratio']:.4f} | "
                             f"{r['deflection_over_L']:.5f} | {exact.deflection_over_L:.5f} | "
                             f"{r['rotation']:.5f} | {exact.tip_rotation:.5f} |")
    return "\n".join(lines) + "\n"


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    ax = axes[0]
    for name, style in (("load", "o-"), ("arc-length", ".-"), ("auto", "x:")):
        row = results["cantilever"]["controls"][name]
        if "path" not in row:
            continue
        tip = -np.array(row["path"]["tip"])[:, 1]
        lam = np.array(row["path"]["load_factor"])
        ax.plot(tip, lam, style, label=f"{name} ({row['wall_time_s']:.2f} s)", ms=4)
        unstable = ~np.array(row["path"]["stable"])
        if name == "arc-length":
            ax.plot(tip[unstable], lam[unstable], "rs", mfc="none", ms=7, label="unstable")
    relaxed = results["cantilever"]["controls"]["relaxation"]
    ax.plot(-relaxed["tip"][1], 1.0, "k*", ms=12,
            label=f"relaxation ({relaxed['wall_time_s']:.2f} s)")
    ax.set_xlabel("tip deflection -u_y (m)")
    ax.set_ylabel("load factor λ (p = 100 λ)")
    ax.set_title("p = 100 cantilever, 2432 16 x 2")
    ax.legend(fontsize=8)
    ax = axes[1]
    b = results["buckling"]
    ax.loglog([r["dofs"] for r in b["1222"]["rows"]],
              [abs(r["relative_to_euler"]) for r in b["1222"]["rows"]], "o-",
              label="1222 vs Euler (h/L = 1e-3)")
    for element in ("2432", "2332"):
        ax.loglog([r["dofs"] for r in b[element]["rows"]],
                  [abs(r["relative_to_engesser"]) for r in b[element]["rows"]], "s-",
                  label=f"{element} vs Engesser (L/h = 20)")
    ax.set_xlabel("DOF")
    ax.set_ylabel("|P_cr / reference - 1|")
    ax.set_title("linear buckling, clamped-free column")
    ax.legend(fontsize=8)
    ax = axes[2]
    alpha = np.linspace(0.02, 2.4, 200)
    exact = [column_elastica(a) for a in alpha]
    ax.plot([e.load_ratio for e in exact], [e.deflection_over_L for e in exact], "k-",
            label="elastica δ/L")
    ax.plot([e.load_ratio for e in exact], [e.tip_rotation / math.pi for e in exact], "k--",
            label="elastica α/π")
    for element, marker in (("1222", "o"), ("2432", "s")):
        rows = results["post_buckling"][element]["rows"]
        ax.plot([r["load_ratio"] for r in rows], [r["deflection_over_L"] for r in rows],
                marker, mfc="none", label=f"{element} δ/L")
        ax.plot([r["load_ratio"] for r in rows], [r["rotation"] / math.pi for r in rows],
                marker, label=f"{element} α/π", ms=4)
    ax.set_xlim(0.8, 2.05)
    ax.set_xlabel("P / P_cr")
    ax.set_title("post-buckling, imperfection 1e-3 P_cr")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    study_main(__doc__, run, markdown, argv)


if __name__ == "__main__":
    main()
