"""Figs. 5 and 6 of the paper: the flexible pendulum ("flying lasagna", Sec. 4.3).

A soft plate (L = 0.5 m, h = 0.1 m, b = 0.01 m, E = 2·10⁵ Pa, ν = 0.3, ρ = 7800 kg/m³) is pinned
at the centroid of its left end (0, h/2) and released from rest, horizontal, under gravity
9.81 m/s² along −y. We follow point A, the free end's centroid (L, h/2), for 1 s, with
mass-proportional damping D = α M, α = 0.5 1/s (Fig. 6) and undamped (Fig. 5), for the paper's
three models:

* model I: two 2432 elements (2 × 1 rectangles);
* model II: four 2412 elements. The paper does not say how they are arranged; we take
  4 × 1 (one element across, like models I and III, whose 8 triangles are the 4 × 1
  rectangles split along their diagonals), and report 2 × 2 as the variant II'.
* model III: eight 2312 elements (4 × 1 rectangles, each split along its lower-left to
  upper-right diagonal).

Every run integrates Eq. (22) with generalized-α (ρ∞ = 0.9, h = 1 ms, Newton to 1e-8), the
scene ``studies/scenes/pendulum.toml`` with overrides; the integration goes through
``ancf2d.problem_from_scene`` and keeps the trajectory (also of a failed run) so that the whole
displacement field is at hand for the outlines of Fig. 5 and for the monitor of det F below.

Reference and what limits it
----------------------------
The reference is 2432 on the finest of three meshes refined by two in both directions, (8, 2),
(16, 4), (32, 8) (quick mode (4, 1), (8, 2), (16, 4), over 0.3 s), with the same time step. Its
estimated error is the largest difference of u_A between the two finest levels over time (the
last increment) plus the time-step error of the middle level (the difference of a run with dt
halved); the ratio of the last two increments and the geometric tail increment/(ratio − 1) are
reported as well. The pendulum has no clean converged limit, for two reasons that the study
measures rather than hides:

* **The point pin is a singularity of the plane continuum.** The pin holds one material point;
  the force it transmits (the weight plus the centripetal force, up to about 2.5 mg ≈ 95 N) is a
  point force, under which a linear plane-stress solid has a logarithmically infinite
  displacement (Flamant: u grows by about 2F ln 2/(π E b) per halving of the mesh). Checked
  offline on a static analogue (a small gravity along +x, A held in y, so the plate hangs
  straight from the pin): the
  displacement of A grows by 7.8e-5 m per halving against 8.4e-5 m predicted, while the
  displacement of A *relative to* the point (L/2, h/2) converges to 8 digits. In the pendulum
  the increments of u_A shrink only by a factor of about 1.23 per level (full study: 9.5 mm,
  then 7.7 mm, damped, over the regular window; offline, (32, 8) → (64, 16) gives 5.9 mm).
* **The plate folds, and St. Venant-Kirchhoff collapses in compression.** Swinging back up
  (t ≈ 0.8 s) the free half whips round and the plate folds at mid-length. The St.
  Venant-Kirchhoff law loses stability in strong compression (its nominal stress in uniaxial
  compression peaks at a stretch 1/√3 and falls to zero at total compression), so the fold
  localises on meshes fine enough to resolve it and elements *invert* (det F < 0 at quadrature
  points; the strain energy stays finite): undamped at t ≈ 0.84-0.88 s on all three reference
  levels; damped only on (32, 8), at t ≈ 0.94 s. From then on the refined solutions depend on
  the mesh and on the time step (undamped (32, 8), dt = 1 ms against 0.5 ms, offline: 7e-5 m
  before 0.8 s, 8e-3 m at 1 s; the (64, 16) mesh stops, Newton failing, at 0.877 s). The
  coarse models I-III cannot represent the fold and stay regular (min det F ≥ 0.56).

So every model's deviation from the reference is reported twice: over the whole run, and over
the *regular window* [0, t_r], t_r the last sample before any reference level inverts (damped
0.93 s, undamped 0.83 s). Over it the reference is good to about the last increment (8-9 mm),
perhaps 3-4 cm if the increments keep falling geometrically at the observed ratio. Models I-III
deviate from it by (max |Δu_A| over the regular window, damped / undamped) 4.5 / 5.2 cm
(model I), 12.0 / 12.3 cm (II), 13.3 / 15.5 cm (III), 13.3 / 13.8 cm (II', 2 × 2): two 2432
elements are the closest, but their error is not much above the reference's own uncertainty;
the translational elements, one across and stiff in bending, swing back visibly early (Fig. 6).
The time-step error (7e-5 m) is negligible against all of this.

Usage: ``python studies/pendulum.py [--quick] [--out DIR]``; writes ``pendulum.json``,
``pendulum.md``, ``fig6_pendulum_damped.png``, ``fig6_pendulum_undamped.png`` and
``fig5_pendulum_positions.png`` into DIR (default ``results/``).
"""

import argparse
import math
import sys
import time
from itertools import pairwise
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from ancf2d import SolverError, load_scene, problem_from_scene
from ancf2d.kinematics import deformation_jacobian
from ancf2d.results import write_json_atomic

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "pendulum.toml"
L, H, GRAVITY = 0.5, 0.1, 9.81
POINT_A = (L, H / 2)
PIN = (0.0, H / 2)
MODELS = {"I": ("2432", 2, 1), "II": ("2412", 4, 1), "III": ("2312", 4, 1)}
VARIANTS = {"II'": ("2412", 2, 2)}
CASES = {"damped": 0.5, "undamped": 0.0}


def settings(quick):
    """End time, reference levels and sampling of the full and quick studies."""
    if quick:
        return {"t_end": 0.3, "levels": ((4, 1), (8, 2), (16, 4)), "dt": 1e-3,
                "output_dt": 0.01, "snapshots": [0.05 * k for k in range(7)]}
    return {"t_end": 1.0, "levels": ((8, 2), (16, 4), (32, 8)), "dt": 1e-3,
            "output_dt": 0.01, "snapshots": [0.1 * k for k in range(11)]}


def outline_points(count=40):
    """Material points around the plate's boundary, counter-clockwise from (0, 0)."""
    s = np.linspace(0.0, 1.0, count, endpoint=False)
    t = np.linspace(0.0, 1.0, max(count // 4, 2), endpoint=False)
    return np.concatenate([np.column_stack([s * L, 0 * s]), np.column_stack([L + 0 * t, t * H]),
                           np.column_stack([L - s * L, H + 0 * s]),
                           np.column_stack([0 * t, H - t * H]), [[0.0, 0.0]]])


def simulate(element, nx, ny, damping, t_end, dt, output_dt):
    """One run of the scene with this mesh and damping.

    Returns a dict with the model, the trajectory, the series of A's displacement, the smallest
    det F at the quadrature points per sample, the stats and ``failed_at`` (None, or the time at
    which Newton gave up; the trajectory then stops at the last converged sample).
    """
    overrides = [f'mesh.element="{element}"', f"mesh.rectangle.nx={nx}",
                 f"mesh.rectangle.ny={ny}", f"analysis.damping={damping}",
                 f"analysis.t_end={t_end}", f"analysis.dt={dt}",
                 f"analysis.output_dt={output_dt}"]
    problem = problem_from_scene(load_scene(SCENE, overrides))
    model, constraints = problem.model, problem.constraints
    start = time.perf_counter()
    failed_at = None
    try:
        trajectory = problem.solve().trajectory
    except SolverError as error:
        trajectory = error.result.trajectory
        failed_at = trajectory.t[-1] + dt
    wall = time.perf_counter() - start
    min_det, worst = [], []
    centroids = model.mesh.p[:, model.mesh.t].mean(axis=1).T
    for u in trajectory.displacement:  # det F at the quadrature points, where W is evaluated
        h = model.kernel.gradients(u)  # h[e, q, i, c] = ∂u_c/∂x_i
        det = deformation_jacobian(h[..., 0, 0], h[..., 0, 1], h[..., 1, 0], h[..., 1, 1])
        cell = int(np.argmin(det.min(axis=1)))
        min_det.append(float(det[cell].min()))
        worst.append(centroids[cell])
    probe = model.shape_matrix([POINT_A, PIN])  # plane model: u(X) = S(X) u_nodal
    moved = np.array([probe @ u.reshape(-1, 2) for u in trajectory.displacement])
    point_a, pin = moved[:, 0], float(np.abs(moved[:, 1]).max())
    return {"element": element, "mesh": [nx, ny], "dofs": int(model.n), "model": model,
            "trajectory": trajectory, "t": np.array(trajectory.t), "A": point_a,
            "min_det_F": np.array(min_det), "worst_cell": np.array(worst), "pin_drift": pin,
            "failed_at": failed_at,
            "stats": {**problem.stats.as_dict(), "wall_time_s": wall},
            "constraint_residual": max(float(np.abs(constraints.matrix @ u).max(initial=0.0))
                                       for u in trajectory.displacement)}


def rigid_point_a(times, damping):
    """Point A of the rigid L x H plate pinned at (0, H/2) (same damping D = α M)."""
    inertia = L**2 / 3 + H**2 / 12  # per unit mass, about the pin

    def rhs(_, y):
        return [y[1], -GRAVITY * (L / 2) * math.cos(y[0]) / inertia - damping * y[1]]

    solution = solve_ivp(rhs, (0.0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-12,
                         atol=1e-14, method="DOP853")
    theta = solution.y[0]
    return np.column_stack([L * np.cos(theta) - L, L * np.sin(theta)])


def deviation(run, reference, window):
    """Largest deviation of ``run``'s A from the reference's over the samples ``< window``."""
    count = min(len(run["t"]), len(reference["t"]), window)
    diff = run["A"][:count] - reference["A"][:count]
    norm = np.linalg.norm(diff, axis=1)
    return {"until_t": float(reference["t"][count - 1]),
            "max_norm": float(norm.max()), "max_abs_ux": float(np.abs(diff[:, 0]).max()),
            "max_abs_uy": float(np.abs(diff[:, 1]).max()),
            "t_of_max": float(reference["t"][int(norm.argmax())]),
            "at_end": [float(v) for v in diff[-1]]}


def series(run):
    return {"ux": [float(v) for v in run["A"][:, 0]], "uy": [float(v) for v in run["A"][:, 1]]}


def energy(run):
    traj = run["trajectory"]
    return {key: [float(v) for v in getattr(traj, key)]
            for key in ("kinetic", "strain", "gravity", "dissipated", "total")}


def summary(run, window=None):
    """The JSON-able facts of one run (and its smallest det F in the first ``window``
    samples, with the centroid of the element where it occurs)."""
    extra = {}
    if window is not None:
        k = int(np.argmin(run["min_det_F"][:window]))
        extra = {"min_det_F_regular": float(run["min_det_F"][k]),
                 "min_det_F_regular_t": float(run["t"][k]),
                 "min_det_F_regular_cell": [float(v) for v in run["worst_cell"][k]]}
    return {**extra, "element": run["element"], "mesh": run["mesh"], "dofs": run["dofs"],
            "A_end": [float(v) for v in run["A"][-1]], "t_end": float(run["t"][-1]),
            "min_det_F": float(run["min_det_F"].min()),
            "first_inversion_t": first_inversion(run), "failed_at": run["failed_at"],
            "pin_drift": run["pin_drift"], "constraint_residual": run["constraint_residual"],
            "stats": run["stats"], "series": series(run), "energy": energy(run)}


def first_inversion(run):
    bad = np.flatnonzero(run["min_det_F"] <= 0.0)
    return float(run["t"][bad[0]]) if bad.size else None


def run_case(name, damping, config):
    """Models, variants, reference levels and the dt check for one damping value."""
    t_end, dt, output_dt = config["t_end"], config["dt"], config["output_dt"]
    levels = [simulate("2432", nx, ny, damping, t_end, dt, output_dt)
              for nx, ny in config["levels"]]
    reference, check = levels[-1], levels[-2]
    halved = simulate("2432", *config["levels"][-2], damping, t_end, dt / 2, output_dt)
    samples = len(reference["t"])
    inverted = [k for lv in levels for k in np.flatnonzero(lv["min_det_F"] <= 0.0)[:1]]
    failed = [int(np.searchsorted(lv["t"], lv["failed_at"])) for lv in levels
              if lv["failed_at"] is not None]
    window = min([samples, *inverted, *failed])  # samples [0, window) are regular
    increments = [deviation(fine, coarse, window) for coarse, fine in pairwise(levels)]
    ratio = increments[0]["max_norm"] / max(increments[1]["max_norm"], 1e-300)
    runs = {key: simulate(*spec, damping, t_end, dt, output_dt)
            for key, spec in {**MODELS, **VARIANTS}.items()}
    times = reference["t"]
    rigid = rigid_point_a(times, damping)
    models = {}
    for key, run in runs.items():
        models[key] = {**summary(run, window), "deviation": deviation(run, reference, samples),
                       "deviation_regular": deviation(run, reference, window)}
    case = {
        "damping": damping, "t": [float(v) for v in times],
        "regular_until_t": float(times[window - 1]),
        "reference": {**summary(reference, window), "levels": [list(lv) for lv in config["levels"]],
                      "level_runs": [summary(lv, window) for lv in levels[:-1]],
                      "increments_regular": increments,
                      "increments_full": [deviation(f, c, samples)
                                          for c, f in pairwise(levels)],
                      "increment_ratio": ratio,
                      "estimated_error": increments[-1]["max_norm"]
                      + deviation(halved, check, window)["max_norm"],
                      "geometric_estimate": (increments[-1]["max_norm"] / (ratio - 1.0)
                                             if ratio > 1.0 else None),
                      "dt_check": {"mesh": list(config["levels"][-2]), "dt": dt / 2,
                                   "regular": deviation(halved, check, window),
                                   "full": deviation(halved, check, samples)}},
        "rigid": {"series": {"ux": [float(v) for v in rigid[:, 0]],
                             "uy": [float(v) for v in rigid[:, 1]]}},
        "models": models,
    }
    return case, runs, reference


def run(quick=False, out=Path("results")):
    """Run the study. Returns the results dictionary; writes JSON, Markdown and figures."""
    start = time.perf_counter()
    config = settings(quick)
    out = Path(out)
    cases, shapes = {}, {}
    for name, damping in CASES.items():
        cases[name], runs, reference = run_case(name, damping, config)
        plot_fig6(out / f"fig6_pendulum_{name}.png", name, cases[name])
        shapes[name] = (runs["I"], reference)
    plot_fig5(out / "fig5_pendulum_positions.png", *shapes["undamped"], config["snapshots"])
    results = {"quick": quick, "t_end": config["t_end"], "dt": config["dt"],
               "models": {k: list(v) for k, v in {**MODELS, **VARIANTS}.items()},
               "cases": cases, "wall_time_s": time.perf_counter() - start}
    write_json_atomic(out / "pendulum.json", results)
    (out / "pendulum.md").write_text(markdown(results))
    return results


# -- figures ---------------------------------------------------------------------------------
STYLE = {"I": dict(color="tab:red", lw=1.6, ls="-"),
         "II": dict(color="tab:blue", ls="none", marker="x", ms=5),
         "III": dict(color="tab:green", ls="none", marker="o", ms=4, mfc="none"),
         "II'": dict(color="tab:purple", lw=0.9, ls=":")}
LABEL = {"I": "model I, 2 x 2432", "II": "model II, 4 x 2412 (4 x 1)",
         "III": "model III, 8 x 2312", "II'": "variant II', 4 x 2412 (2 x 2)"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig6(path, name, case):
    """u_y of A against t for models I-III and the reference; below, the deviations."""
    plt = _pyplot()
    t = np.array(case["t"])
    ref = case["reference"]
    ref_label = f"reference, 2432 {ref['mesh'][0]} x {ref['mesh'][1]}"
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 7.0), dpi=120, sharex=True,
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(t, case["rigid"]["series"]["uy"], color="0.6", lw=1, ls="--",
             label="rigid plate")
    top.plot(t, ref["series"]["uy"], color="k", lw=2.2, label=ref_label)
    every = max(len(t) // 40, 1)
    for key, model in case["models"].items():
        style = dict(STYLE[key])
        if "marker" in style:
            style["markevery"] = every
        top.plot(t, model["series"]["uy"], label=LABEL[key], **style)
        dev = np.array(model["series"]["uy"]) - np.array(ref["series"]["uy"])
        bottom.plot(t, dev, **style)
    coarse = np.array(ref["level_runs"][-1]["series"]["uy"])
    band = np.abs(np.array(ref["series"]["uy"]) - coarse)
    bottom.fill_between(t, -band, band, color="0.8",
                        label="reference: |finest - next coarser|")
    for ax in (top, bottom):
        if case["regular_until_t"] < t[-1]:
            ax.axvline(case["regular_until_t"], color="0.4", lw=0.8, ls="-.")
        ax.grid(True, lw=0.3)
    if case["regular_until_t"] < t[-1]:
        top.annotate("reference elements invert\n(fold, det F < 0)",
                     (case["regular_until_t"], top.get_ylim()[0]), xytext=(-120, 12),
                     textcoords="offset points", fontsize=8)
    top.set_ylabel("vertical displacement of A, u_y (m)")
    bottom.set_ylabel("u_y - u_y,ref (m)")
    bottom.set_xlabel("t (s)")
    damping = f"α = {case['damping']:g} 1/s" if case["damping"] else "undamped"
    top.set_title(f"Flying lasagna: point A (L, h/2), {damping} (Fig. 6)")
    top.legend(fontsize=8, loc="best")
    bottom.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def plot_fig5(path, model_run, reference, snapshots):
    """Fig. 5: outlines of the pendulum at several instants, model I next to the reference."""
    plt = _pyplot()
    boundary = outline_points()
    lines = np.concatenate([np.column_stack([np.full(11, x), np.linspace(0.0, H, 11)])
                            for x in np.linspace(0.0, L, model_run["mesh"][0] + 1)[1:-1]])
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 5.6), dpi=120, sharex=True, sharey=True)
    cmap = plt.get_cmap("viridis")
    runs = ((axes[0], model_run, "model I, 2 x 2432"),
            (axes[1], reference, f"reference, 2432 {reference['mesh'][0]} x "
                                 f"{reference['mesh'][1]}"))
    for ax, run_, title in runs:
        model, traj, times = run_["model"], run_["trajectory"], run_["t"]
        outline = model.shape_matrix(boundary)
        inner = model.shape_matrix(lines) if run_ is model_run else None
        for k, when in enumerate(snapshots):
            index = int(np.argmin(np.abs(times - when)))
            if abs(times[index] - when) > 1e-9:
                continue
            u = traj.displacement[index]
            colour = cmap(k / max(len(snapshots) - 1, 1))
            moved = boundary + outline @ u.reshape(-1, 2)
            ax.plot(moved[:, 0], moved[:, 1], color=colour, lw=1.3,
                    label=f"t = {when:.2f} s")
            if inner is not None:  # the element edges inside model I
                moved = (lines + inner @ u.reshape(-1, 2)).reshape(-1, 11, 2)
                for edge in moved:
                    ax.plot(edge[:, 0], edge[:, 1], color=colour, lw=0.6)
        path_a = run_["A"] + POINT_A
        ax.plot(path_a[:, 0], path_a[:, 1], color="0.5", lw=0.7, ls=":", label="path of A")
        ax.plot(*PIN, "k^", ms=8, label="pin")
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3)
        ax.set_title(title)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle("Flying lasagna, undamped: positions (Fig. 5)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


# -- report ----------------------------------------------------------------------------------
def markdown(results):
    lines = ["# Flying lasagna (Figs. 5-6): point A = (L, h/2)", "",
             f"t_end = {results['t_end']:g} s, generalized-α ρ∞ = 0.9, dt = "
             f"{results['dt']:g} s. Deviations are model − reference of A's displacement, "
             "m (max over time of |Δu|, |Δu_x|, |Δu_y|; Δu at the end).", ""]
    for name, case in results["cases"].items():
        ref = case["reference"]
        window = case["regular_until_t"]
        lines += [f"## {name} (α = {case['damping']:g} 1/s)", ""]
        lines.append(f"* reference: 2432 {ref['mesh'][0]} x {ref['mesh'][1]} ({ref['dofs']} DOF)"
                     f", u_A(t_end) = ({ref['A_end'][0]:.6f}, {ref['A_end'][1]:.6f}) m, "
                     f"{ref['stats']['wall_time_s']:.1f} s")
        inc = ", ".join(f"{a['max_norm']:.2e}" for a in ref["increments_regular"])
        geometric = ref["geometric_estimate"]
        lines.append(f"* levels {ref['levels']}: increments (max |Δu_A| over [0, {window:.2f}] s)"
                     f" {inc} m, ratio {ref['increment_ratio']:.2f}; estimated error of the "
                     f"reference {ref['estimated_error']:.1e} m (last increment + time-step "
                     "difference"
                     + (f"; geometric tail {geometric:.1e} m)" if geometric else ")"))
        full = ", ".join(f"{a['max_norm']:.2e}" for a in ref["increments_full"])
        lines.append(f"* increments over the whole run: {full} m")
        check = ref["dt_check"]
        lines.append(f"* time step: {check['mesh']} with dt/2 differs by "
                     f"{check['regular']['max_norm']:.1e} m over [0, {window:.2f}] s, "
                     f"{check['full']['max_norm']:.1e} m over the whole run")
        inversions = [(lv["mesh"], lv["first_inversion_t"]) for lv in
                      [*ref["level_runs"], ref]]
        lines.append("* first element inversion (det F ≤ 0) per level: " + ", ".join(
            f"{m[0]}x{m[1]}: {'none' if t is None else f'{t:.2f} s'}" for m, t in inversions))
        lines.append("* smallest det F before t_r per level: " + ", ".join(
            f"{lv['mesh'][0]}x{lv['mesh'][1]}: {lv['min_det_F_regular']:.2f} at "
            f"t = {lv['min_det_F_regular_t']:.2f} s, element at "
            f"({lv['min_det_F_regular_cell'][0]:.3f}, {lv['min_det_F_regular_cell'][1]:.3f})"
            for lv in [*ref["level_runs"], ref]))
        if any(lv["failed_at"] for lv in [*ref["level_runs"], ref]):
            lines.append("* a reference level stopped (Newton failed); compared up to its "
                         "last sample")
        lines += ["", "| model | element | mesh | DOF | u_A(t_end) m | max Δ | max Δu_x | "
                  "max Δu_y | Δu_A(t_end) | max Δ regular | min det F | s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for key, m in case["models"].items():
            d, r = m["deviation"], m["deviation_regular"]
            lines.append(f"| {key} | {m['element']} | {m['mesh'][0]} x {m['mesh'][1]} | "
                         f"{m['dofs']} | ({m['A_end'][0]:.5f}, {m['A_end'][1]:.5f}) | "
                         f"{d['max_norm']:.4f} | {d['max_abs_ux']:.4f} | {d['max_abs_uy']:.4f} "
                         f"| ({d['at_end'][0]:+.4f}, {d['at_end'][1]:+.4f}) | "
                         f"{r['max_norm']:.4f} | {m['min_det_F']:.2f} | "
                         f"{m['stats']['wall_time_s']:.2f} |")
        lines.append("")
    lines.append(f"Wall time of the study: {results['wall_time_s']:.1f} s.")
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
