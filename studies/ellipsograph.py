"""Figs. 7-9 of the paper: the flexible ellipsograph (Sec. 4.4).

A heavy elastic strip (L = 1 m, h = 0.02 m, b = 0.01 m, E = 10⁸ Pa, ν = 0.3, ρ = 7800 kg/m³)
lies from (0, 0) to (1, 0) (plane model: the strip [0, 1] × [0, h], the axis at y = h/2). The
centroid of its left end slides along its initial line (vertical displacement held), the
centroid of its right end along x = 1 (horizontal displacement held). Released from rest under
gravity (9.81 m/s², −y) it falls through the vertical and over to the other side within the
second. We follow the centroid of the middle cross-section: the horizontal (Fig. 8) and vertical
(Fig. 9) displacement over 1 s, for two 2432 elements (the paper's model, Fig. 7) and for the
planar ANCF thin beam 1222 with n = 2, 4, 8, 16 elements, the paper's check.

Scenes: ``studies/scenes/ellipsograph.toml`` (2432; supports at (0, h/2) "y" and (1, h/2) "x",
probe (0.5, h/2)) and ``studies/scenes/ellipsograph_1222.toml`` (the beam on the axis; supports
at its ends, probe (0.5, 0)); generalized-α, ρ∞ = 0.9, h = 1 ms, no damping. The runs go through
``ancf2d.problem_from_scene`` and keep the trajectory, so that the whole displacement field is at
hand for the outlines of Fig. 7.

Reference and how it is established
-----------------------------------
* **Converged plane model.** 2432 on (8, 2), (16, 4), (32, 8), refined along and across at
  the cells' aspect ratio (quick mode: (4, 1), (8, 2), (16, 4), over 0.3 s), same time step;
  the finest is the reference. Its estimated error is the largest difference over time between
  the two finest levels (the last increment) plus the time-step error of the middle level (its
  difference from a run with dt/2): 6.1e-5 + 5.1e-5 ≈ 1.1e-4 m over the second (the increments
  fall by a factor of about 5 per level, 3.1e-4 then 6.1e-5 m, so the spatial tail is a
  fraction of the last one). Unlike the flying lasagna this strip is stiff (strains ~1e-4, min
  det F 0.99) and nothing inverts; the point supports are singular too (Flamant), but their
  reactions (~mg/2 ≈ 8 N) move the solution by only 2F ln 2/(π E b) ≈ 3e-6 m per halving of
  the mesh.
* **Converged beam.** 1222 with n = 32, to show that the beam converges (at order h⁴ in space)
  to its own limit, which is not quite the plane model's.
* **Rigid ellipsograph.** The midpoint of a rigid bar moves on the circle of radius L/2 about
  (1, 0): θ'' = (g L/2) cos θ / (L²/3 + h²/12) (the compound pendulum); drawn as a guide, it
  shows how much the flexibility matters.

Beam against plane
------------------
The 1222 beam converges fast (max over the second from n = 32: 2.1e-2, 3.9e-3, 3.6e-4, 1.8e-5 m
for n = 2, 4, 8, 16) but to a limit 7.5e-4 m (max over the second, in u_y; 0.15 % of the 0.5 m
fall) from the plane model's, several times the reference's estimated error. The beam has
neither shear deformation nor the rotary inertia of its sections. The first flexible
eigenfrequency at the undeformed state (computed by the study: the first mode after the
mechanism's zero) shows it: in bending the straight ellipsograph is a pinned-free beam, whose
first flexible mode (βL = 3.9266) has 1.6042 Hz by Euler-Bernoulli theory, what 1222 gives to
6 digits; the plane model's 1.6025 Hz is 0.103 % lower, and the Timoshenko estimate of the drop,
½ (βL)² (h²/12L²)(1 + E/(kG)) with k = 5/6, is 0.106 %. The rigid rotary inertia alone
(h²/12 in the bar's moment of inertia) accounts for only ~7e-5 m. So 1222 with n ≥ 8 agrees
with the converged 2432 to within the modelling difference between a thin beam and a plane
continuum (max deviation from the reference 4.4e-3, 1.1e-3, 7.6e-4 m for n = 4, 8, 16); two
2432 elements are 2.5 cm off (Δu at 1 s: 4 mm and 4 mm), about like two 1222 elements (2.1 cm).

Usage: ``python studies/ellipsograph.py [--quick] [--out DIR]``; writes ``ellipsograph.json``,
``ellipsograph.md``, ``fig7_ellipsograph_positions.png``, ``fig8_ellipsograph_ux.png`` and
``fig9_ellipsograph_uy.png`` into DIR (default ``results/``).
"""

import argparse
import math
import sys
import time
from itertools import pairwise
from pathlib import Path

import numpy as np
import scipy.linalg as la
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ancf2d import load_scene, problem_from_scene
from ancf2d.kinematics import deformation_jacobian
from ancf2d.results import write_json_atomic

HERE = Path(__file__).resolve().parent
SCENE_2432 = HERE / "scenes" / "ellipsograph.toml"
SCENE_1222 = HERE / "scenes" / "ellipsograph_1222.toml"
L, H, GRAVITY = 1.0, 0.02, 9.81
MODEL = ("2432", 2, 1)
BEAMS = (2, 4, 8, 16)
FLOOR = 1e-7  # m, the floor of the log-scaled deviation panels


def settings(quick):
    """End time, reference levels and sampling of the full and quick studies."""
    if quick:
        return {"t_end": 0.3, "levels": ((4, 1), (8, 2), (16, 4)), "beam_limit": 32,
                "dt": 1e-3, "output_dt": 0.01, "snapshots": [0.05 * k for k in range(7)]}
    return {"t_end": 1.0, "levels": ((8, 2), (16, 4), (32, 8)), "beam_limit": 32, "dt": 1e-3,
            "output_dt": 0.01, "snapshots": [0.1 * k for k in range(11)]}


def make_scene(element, mesh, t_end, dt, output_dt):
    """The 2432 scene with mesh (nx, ny), or the 1222 scene with n = mesh."""
    timing = [f"analysis.t_end={t_end}", f"analysis.dt={dt}", f"analysis.output_dt={output_dt}"]
    if element == "1222":
        return load_scene(SCENE_1222, [f"mesh.line.n={mesh}", *timing])
    nx, ny = mesh
    return load_scene(SCENE_2432, [f'mesh.element="{element}"', f"mesh.rectangle.nx={nx}",
                                   f"mesh.rectangle.ny={ny}", *timing])


def simulate(element, mesh, t_end, dt, output_dt):
    """One run. Returns a dict with model, trajectory, the midpoint's series and stats."""
    problem = problem_from_scene(make_scene(element, mesh, t_end, dt, output_dt))
    model, constraints, elimination = problem.model, problem.constraints, problem.elimination
    points = problem.probe_points
    start = time.perf_counter()
    trajectory = problem.solve().trajectory
    wall = time.perf_counter() - start
    probe = model.shape_matrix(points)  # the probe lies on the axis (beam) or in the plane
    midpoint = np.array([(probe @ u.reshape(-1, 2))[0] for u in trajectory.displacement])
    min_det = None
    if not model.is_beam:
        min_det = min(float(np.min(deformation_jacobian(h[..., 0, 0], h[..., 0, 1], h[..., 1, 0],
                                                        h[..., 1, 1])))
                      for h in map(model.kernel.gradients, trajectory.displacement))
    total = np.array(trajectory.total)
    return {"element": element, "mesh": mesh, "dofs": int(model.n), "model": model,
            "elimination": elimination, "trajectory": trajectory,
            "t": np.array(trajectory.t), "mid": midpoint, "min_det_F": min_det,
            "energy_drift": float(np.abs(total - total[0]).max()),
            "stats": {**problem.stats.as_dict(), "wall_time_s": wall},
            "constraint_residual": max(float(np.abs(constraints.matrix @ u).max(initial=0.0))
                                       for u in trajectory.displacement)}


def first_flexible_frequency(run):
    """Lowest non-zero eigenfrequency (Hz) at the undeformed state; the first is the
    mechanism's zero."""
    model, elimination = run["model"], run["elimination"]
    stiffness = elimination.reduce_matrix(model.kernel.tangent(np.zeros(model.n))).toarray()
    mass = elimination.reduce_matrix(model.mass_matrix).toarray()
    _, modes = la.eigh(stiffness, mass, subset_by_index=[0, 1])
    # the Rayleigh quotient of the computed mode: its error is second order in the mode's,
    # where eigh's eigenvalue carries ~2e-8 of round-off next to the mechanism's zero
    mode = modes[:, 1]
    omega2 = (mode @ stiffness @ mode) / (mode @ mass @ mode)
    return math.sqrt(max(omega2, 0.0)) / (2 * math.pi)


def beam_frequencies():
    """The first flexible frequency (Hz) of the straight strip from beam theory.

    In bending the ellipsograph's start position is a pinned-free beam (left end: transverse
    displacement held; right end: free transversely; both rotations free): after the rigid
    rotation its first mode has βL = 3.9266 (tan βL = tanh βL), ω = (βL)² √(EI/(ρA L⁴)).
    Timoshenko (shear, k = 5/6, and rotary inertia) lowers it by about
    ½ (βL)² (r/L)² (1 + E/(kG)), r² = h²/12.
    """
    young, nu, rho, b = 1.0e8, 0.3, 7800.0, 0.01
    beta = brentq(lambda x: math.tan(x) - math.tanh(x), 3.8, 3.95)
    inertia, area = b * H**3 / 12, b * H
    euler_bernoulli = beta**2 * math.sqrt(young * inertia / (rho * area * L**4)) / (2 * math.pi)
    correction = 0.5 * beta**2 * (H**2 / 12 / L**2) * (1 + 2 * (1 + nu) / (5 / 6))
    return {"beta_L": beta, "euler_bernoulli_hz": euler_bernoulli,
            "timoshenko_relative_drop": correction}


def rigid_midpoint(times):
    """Midpoint displacement of the rigid ellipsograph (a bar L x h)."""
    inertia = L**2 / 3 + H**2 / 12  # per unit mass: m (L/2)² + I_c, I_c = m (L² + h²)/12

    def rhs(_, y):
        return [y[1], GRAVITY * (L / 2) * math.cos(y[0]) / inertia]

    solution = solve_ivp(rhs, (0.0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-12,
                         atol=1e-14, method="DOP853")
    theta = solution.y[0]
    return np.column_stack([L / 2 - (L / 2) * np.cos(theta), -(L / 2) * np.sin(theta)])


def deviation(run, reference):
    """Largest deviation of the midpoint from the reference's, over the common samples."""
    count = min(len(run["t"]), len(reference["t"]))
    diff = run["mid"][:count] - reference["mid"][:count]
    norm = np.linalg.norm(diff, axis=1)
    return {"max_norm": float(norm.max()), "max_abs_ux": float(np.abs(diff[:, 0]).max()),
            "max_abs_uy": float(np.abs(diff[:, 1]).max()),
            "t_of_max": float(reference["t"][int(norm.argmax())]),
            "at_end": [float(v) for v in diff[-1]]}


def summary(run, reference=None):
    """The JSON-able facts of one run (and its deviation from the reference)."""
    mesh = run["mesh"] if run["element"] == "1222" else list(run["mesh"])
    result = {"element": run["element"], "mesh": mesh, "dofs": run["dofs"],
              "mid_end": [float(v) for v in run["mid"][-1]],
              "series": {"ux": [float(v) for v in run["mid"][:, 0]],
                         "uy": [float(v) for v in run["mid"][:, 1]]},
              "min_uy": float(run["mid"][:, 1].min()),
              "t_min_uy": float(run["t"][int(run["mid"][:, 1].argmin())]),
              "min_det_F": run["min_det_F"], "energy_drift": run["energy_drift"],
              "first_flexible_frequency_hz": first_flexible_frequency(run),
              "constraint_residual": run["constraint_residual"], "stats": run["stats"]}
    if reference is not None:
        result["deviation"] = deviation(run, reference)
    return result


def run(quick=False, out=Path("results")):
    """Run the study. Returns the results dictionary; writes JSON, Markdown and figures."""
    start = time.perf_counter()
    config = settings(quick)
    t_end, dt, output_dt = config["t_end"], config["dt"], config["output_dt"]
    levels = [simulate("2432", mesh, t_end, dt, output_dt) for mesh in config["levels"]]
    reference = levels[-1]
    halved = simulate("2432", config["levels"][-2], t_end, dt / 2, output_dt)
    increments = [deviation(fine, coarse) for coarse, fine in pairwise(levels)]
    ratio = increments[0]["max_norm"] / max(increments[1]["max_norm"], 1e-300)
    model = simulate(*MODEL[:1], MODEL[1:], t_end, dt, output_dt)
    beams = {n: simulate("1222", n, t_end, dt, output_dt) for n in BEAMS}
    beam_limit = simulate("1222", config["beam_limit"], t_end, dt, output_dt)
    times = reference["t"]
    rigid = rigid_midpoint(times)
    results = {
        "quick": quick, "t_end": t_end, "dt": dt, "t": [float(v) for v in times],
        "reference": {**summary(reference), "levels": [list(m) for m in config["levels"]],
                      "level_runs": [summary(lv, reference) for lv in levels[:-1]],
                      "increments": increments, "increment_ratio": ratio,
                      "estimated_error": increments[-1]["max_norm"]
                      + deviation(halved, levels[-2])["max_norm"],
                      "geometric_estimate": (increments[-1]["max_norm"] / (ratio - 1.0)
                                             if ratio > 1.0 else None),
                      "dt_check": {"mesh": list(config["levels"][-2]), "dt": dt / 2,
                                   **deviation(halved, levels[-2])}},
        "model_2432": summary(model, reference),
        "beams": {str(n): {**summary(b, reference), "deviation_from_beam_limit":
                           deviation(b, beam_limit)} for n, b in beams.items()},
        "beam_limit": summary(beam_limit, reference),
        "beam_theory": beam_frequencies(),
        "rigid": {"series": {"ux": [float(v) for v in rigid[:, 0]],
                             "uy": [float(v) for v in rigid[:, 1]]},
                  "deviation_of_reference": deviation(
                      reference, {"t": times, "mid": rigid})},
    }
    out = Path(out)
    for component, figure in ((0, "fig8_ellipsograph_ux.png"), (1, "fig9_ellipsograph_uy.png")):
        plot_component(out / figure, component, results)
    plot_positions(out / "fig7_ellipsograph_positions.png", model, beams[BEAMS[-1]],
                   config["snapshots"])
    results["wall_time_s"] = time.perf_counter() - start
    write_json_atomic(out / "ellipsograph.json", results)
    (out / "ellipsograph.md").write_text(markdown(results))
    return results


# -- figures ---------------------------------------------------------------------------------
BEAM_STYLE = {2: dict(color="tab:orange", ls="none", marker="o", ms=4, mfc="none"),
              4: dict(color="tab:green", ls="none", marker="x", ms=5),
              8: dict(color="tab:blue", ls="--", lw=1.0),
              16: dict(color="tab:purple", ls=":", lw=1.4)}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_component(path, component, results):
    """Fig. 8 (component 0, horizontal) or Fig. 9 (1, vertical) with the deviations below."""
    plt = _pyplot()
    key = ("ux", "uy")[component]
    t = np.array(results["t"])
    ref = results["reference"]
    ref_series = np.array(ref["series"][key])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 7.0), dpi=120, sharex=True,
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(t, results["rigid"]["series"][key], color="0.6", lw=1, ls="--", label="rigid bar")
    top.plot(t, ref_series, color="k", lw=2.2,
             label=f"reference, 2432 {ref['mesh'][0]} x {ref['mesh'][1]}")
    every = max(len(t) // 40, 1)
    curves = [("2 x 2432 (paper's model)", results["model_2432"],
               dict(color="tab:red", lw=1.6))]
    curves += [(f"1222, n = {n}", results["beams"][str(n)], dict(BEAM_STYLE[n])) for n in BEAMS]
    for label, run_, style in curves:
        if "marker" in style:
            style["markevery"] = every
        series = np.array(run_["series"][key])
        top.plot(t, series, label=label, **style)
        bottom.plot(t, np.maximum(np.abs(series - ref_series), FLOOR), **style)
    limit = results["beam_limit"]
    bottom.plot(t, np.maximum(np.abs(np.array(limit["series"][key]) - ref_series), FLOOR),
                color="tab:brown", lw=1.0, label=f"1222, n = {limit['mesh']} (beam limit)")
    levels = ref["level_runs"]
    bottom.plot(t, np.maximum(np.abs(np.array(levels[-1]["series"][key]) - ref_series), FLOOR),
                color="0.5", lw=0.8, ls="-.",
                label=f"2432 {levels[-1]['mesh'][0]} x {levels[-1]['mesh'][1]} "
                      "(reference's error estimate)")
    bottom.set_yscale("log")
    bottom.set_ylim(FLOOR, None)
    for ax in (top, bottom):
        ax.grid(True, lw=0.3)
    name = ("horizontal", "vertical")[component]
    top.set_ylabel(f"{name} displacement of the midpoint, {key} (m)")
    bottom.set_ylabel(f"|{key} - {key},ref| (m)")
    bottom.set_xlabel("t (s)")
    top.set_title(f"Flexible ellipsograph: {name} displacement of the midpoint "
                  f"(Fig. {8 + component})")
    top.legend(fontsize=8, loc="best")
    bottom.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def plot_positions(path, model_run, beam_run, snapshots):
    """Fig. 7: outlines of the 2 x 2432 strip at several instants, the 1222 axis over them."""
    plt = _pyplot()
    s = np.linspace(0.0, 1.0, 81)
    edge = np.linspace(0.0, 1.0, 5)
    boundary = np.concatenate([np.column_stack([s * L, 0 * s]),
                               np.column_stack([L + 0 * edge, edge * H]),
                               np.column_stack([L - s * L, H + 0 * s]),
                               np.column_stack([0 * edge, H - edge * H])])
    model = model_run["model"]
    outline = model.shape_matrix(boundary)
    middle = np.column_stack([np.full(5, L / 2), edge * H])
    inner = model.shape_matrix(middle)
    axis = np.column_stack([s * L, 0 * s])
    beam_axis = beam_run["model"].shape_matrix(axis)
    fig, ax = plt.subplots(figsize=(9.0, 5.0), dpi=120)
    cmap = plt.get_cmap("viridis")
    times = [float(when) for when in snapshots]
    norm = plt.Normalize(min(times), max(times) if max(times) > min(times) else min(times) + 1)
    ax.axhline(H / 2, color="0.5", lw=0.8, ls="--")
    ax.axvline(L, color="0.5", lw=0.8, ls="--")
    for k, when in enumerate(snapshots):
        index = int(np.argmin(np.abs(model_run["t"] - when)))
        if abs(model_run["t"][index] - when) > 1e-9:
            continue
        colour = cmap(norm(when))
        u = model_run["trajectory"].displacement[index].reshape(-1, 2)
        moved = boundary + outline @ u
        ax.fill(moved[:, 0], moved[:, 1], color=colour, alpha=0.35, lw=0)
        ax.plot(moved[:, 0], moved[:, 1], color=colour, lw=1.0)
        moved = middle + inner @ u
        ax.plot(moved[:, 0], moved[:, 1], color=colour, lw=0.8)
        ub = beam_run["trajectory"].displacement[index].reshape(-1, 2)
        moved = axis + beam_axis @ ub
        ax.plot(moved[:, 0], moved[:, 1] + H / 2, color="k", lw=0.6, ls=":",
                label=f"1222 axis, n = {beam_run['mesh']}" if k == 0 else None)
    path_mid = model_run["mid"] + (L / 2, H / 2)
    ax.plot(path_mid[:, 0], path_mid[:, 1], color="tab:red", lw=0.8, label="path of the midpoint")
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Flexible ellipsograph, 2 x 2432: positions (Fig. 7); sliders dashed")
    ax.legend(fontsize=8, loc="lower left")
    # the instants: a colour bar (time) instead of one legend entry per outline
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    cax = make_axes_locatable(ax).append_axes("right", size="2.5%", pad=0.12)
    bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax,
                       ticks=times[::2] if len(times) > 6 else times)
    bar.set_label("t (s)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight", pad_inches=0.05)
    plt.close(fig)


# -- report ----------------------------------------------------------------------------------
def markdown(results):
    ref = results["reference"]
    theory = results["beam_theory"]
    beam_hz = results["beam_limit"]["first_flexible_frequency_hz"]
    geometric = ref["geometric_estimate"]
    lines = ["# Flexible ellipsograph (Figs. 7-9): midpoint of the strip", "",
             f"t_end = {results['t_end']:g} s, generalized-α ρ∞ = 0.9, dt = {results['dt']:g} s, "
             "undamped. Deviations: model − reference of the midpoint's displacement, m (max "
             "over time of |Δu|, |Δu_x|, |Δu_y|; Δu at the end).", "",
             f"* reference: 2432 {ref['mesh'][0]} x {ref['mesh'][1]} ({ref['dofs']} DOF), "
             f"u(t_end) = ({ref['mid_end'][0]:.6f}, {ref['mid_end'][1]:.6f}) m, lowest u_y "
             f"{ref['min_uy']:.6f} m at {ref['t_min_uy']:.2f} s, "
             f"{ref['stats']['wall_time_s']:.1f} s",
             f"* levels {ref['levels']}: increments "
             + ", ".join(f"{i['max_norm']:.2e}" for i in ref["increments"])
             + f" m, ratio {ref['increment_ratio']:.2f}; estimated error of the reference "
             f"{ref['estimated_error']:.1e} m (last increment + time-step difference"
             + (f"; geometric tail {geometric:.1e} m)" if geometric else ")"),
             f"* time step: {ref['dt_check']['mesh']} with dt/2 differs by "
             f"{ref['dt_check']['max_norm']:.1e} m",
             f"* rigid bar against the reference: max |Δu| "
             f"{results['rigid']['deviation_of_reference']['max_norm']:.3f} m",
             f"* first flexible frequency: reference {ref['first_flexible_frequency_hz']:.5f} Hz, "
             f"1222 n = {results['beam_limit']['mesh']} "
             f"{results['beam_limit']['first_flexible_frequency_hz']:.5f} Hz; pinned-free "
             f"Euler-Bernoulli beam {theory['euler_bernoulli_hz']:.5f} Hz; plane below beam by "
             f"{100 * (1 - ref['first_flexible_frequency_hz'] / beam_hz):.3f} %"
             f", Timoshenko estimate {100 * theory['timoshenko_relative_drop']:.3f} %", "",
             "| model | mesh | DOF | u(t_end) m | max Δ | max Δu_x | max Δu_y | Δu(t_end) | "
             "max Δ from beam limit | f₁ Hz | s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = [("2432", f"{results['model_2432']['mesh'][0]} x {results['model_2432']['mesh'][1]}",
             results["model_2432"], None)]
    rows += [("1222", f"n = {n}", b, b["deviation_from_beam_limit"]["max_norm"])
             for n, b in results["beams"].items()]
    rows.append(("1222", f"n = {results['beam_limit']['mesh']}", results["beam_limit"], 0.0))
    rows += [("2432", f"{lv['mesh'][0]} x {lv['mesh'][1]}", lv, None)
             for lv in ref["level_runs"]]
    for element, mesh, r, from_limit in rows:
        d = r["deviation"]
        limit = "" if from_limit is None else f"{from_limit:.2e}"
        lines.append(f"| {element} | {mesh} | {r['dofs']} | ({r['mid_end'][0]:.5f}, "
                     f"{r['mid_end'][1]:.5f}) | {d['max_norm']:.2e} | {d['max_abs_ux']:.2e} | "
                     f"{d['max_abs_uy']:.2e} | ({d['at_end'][0]:+.2e}, {d['at_end'][1]:+.2e}) | "
                     f"{limit} | {r['first_flexible_frequency_hz']:.4f} | "
                     f"{r['stats']['wall_time_s']:.2f} |")
    lines += ["", f"Wall time of the study: {results['wall_time_s']:.1f} s."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.3 s, coarse meshes (tests)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))


if __name__ == "__main__":
    main()
