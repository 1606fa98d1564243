"""Stability and cost of the three time integrators on the flying lasagna as the model stiffens.

Model: the pendulum of ``studies/scenes/pendulum.toml`` (Sec. 4.3, model I: two 2432 elements,
L = 0.5 m, H = 0.1 m, b = 0.01 m, ρ = 7800 kg/m³, ν = 0.3, pinned at the centroid of its left
end, released from rest horizontal under gravity), **undamped** (``analysis.damping = 0``).
Errors are those of point A = (L, H/2), the centroid of the free end, against a tight rk45 run
of the same model (rtol 1e-8, atol 1e-11; its own error, estimated from a run at rtol 1e-9 on
the softest model, is printed with the tables: 4e-12 m, below every error quoted; the smallest,
rk45 at rtol 1e-6 on the stiffest model, ~1e-10 m, it resolves to some ten per cent).

(a) Central difference below and above its critical step
--------------------------------------------------------
The explicit central difference (velocity Verlet) applied to a linear mode z'' = -ω² z has the
amplification matrix with eigenvalues λ, λ² - (2 - h²ω²) λ + 1 = 0: for h ω < 2 both lie on the
unit circle (no growth, no numerical damping); for h ω > 2 one of them is real with
|λ| = h²ω²/2 - 1 + h ω √(h²ω²/4 - 1) > 1, and that mode grows geometrically from whatever
excites it. The stable step of the discrete system is therefore dt_crit = 2/ω_max, ω_max the
highest eigenfrequency of the constrained mass and tangent stiffness
(``DynamicProblem.critical_step()``, at the undeformed state). The run at E = 2e5 Pa
(t_end = 1 s) is repeated with dt/dt_crit in {0.5, 0.9, 0.99, 1.0, 1.01, 1.0101, 1.02, 1.05,
1.1, 2}. A run that blows up stops with :class:`~ancf2d.errors.SolverError` (the CLI's exit
3) once its total energy exceeds a hundred times the energy scale of the run (or turns
non-finite); the study records the time of that detection, the number of steps it took and |λ|
predicted from h ω_max.

The problem is nonlinear: the tangent, hence ω_max, changes with the deformed state (stretching
stiffens the St. Venant-Kirchhoff body, compression softens it). The study evaluates the
instantaneous critical step 2/ω_max(u(t)) along the reference trajectory: on this run it stays
within a few per cent of dt_crit(0) (0.991 ... 1.038, the minimum near t = 0.8 s). Between those
bounds the outcome depends on how long the state spends where the local critical step is below
dt, and on the phase of the stiff mode: 1.01 dt_crit(0) is caught only at t ≈ 0.92 s, after the
state has passed that minimum, and 1.0101 dt_crit(0) (dt larger by 1e-4 relative) survives the
second, though with an energy drift thirty times that of the stable runs. 0.99 dt_crit(0) is
safely inside everywhere. Far above (1.05 ... 2) the blow-up is caught within a few dozen steps,
sooner the larger |λ|. The detection lags the onset: the stiff mode starts from a tiny amplitude
and must grow until the energy test trips.

(b) rk45 as the stiffness grows
-------------------------------
Dormand-Prince 5(4) (scipy's RK45) is explicit, so it has a bounded stability region; the
undamped elastic modes have eigenvalues ±iω on the imaginary axis, where its stability function
satisfies |R(iy)| ≤ 1 only for |y| up to about 1 (the study evaluates R from scipy's tableau:
weak growth beyond, |R| = 1.03 at y = 2, strong beyond 3). E = 1e5 ... 1e9 Pa, t_end = 0.5 s,
rtol in {1e-3, 1e-6} and the reference's 1e-8 (atol = 1e-3 rtol). ω_max ∝ √(E/ρ)/ℓ (the axial
and shear waves of the elements), while the motion that matters — the swing, with periods of a
second, and the bending — hardly changes with E. Three regimes, in order of growing E: (1) the
step resolves the slow motion and does not depend on E (below this range); (2) it resolves the
stiff vibration that the release excites and nothing damps: its amplitude a falls like the
static strain, ∝ 1/E, and a fifth-order step that keeps a mode of frequency ω and amplitude a
within the tolerance has h ω ∝ (rtol/a)^(1/5), so steps ∝ ω (a/rtol)^(1/5) ∝ E^(1/2 - 1/5) =
E^0.3 (×2.0 per decade) and ∝ rtol^(-1/5) — accuracy-limited; (3) once that h ω would exceed the
stability bound, the error estimator sees the stiff modes grow and cuts the step (the rejected
steps) until h ω_max settles near 1: steps ∝ ω_max ∝ √E (×√10 ≈ 3.2 per decade), whatever rtol
is — stability-limited. Measured: rtol 1e-8 stays in (2) (×2.2 ... 2.5 per decade, h ω_max 0.17
... 0.5; 1e-6 to 1e-8 costs 2.6 times the steps at E = 1e5, 100^(1/5) = 2.5); rtol 1e-6 moves
from (2) into (3) (×2.2, 2.4, 2.5, then 3.1; mean h ω_max 0.43 → 1.03); rtol 1e-3 is
stability-limited throughout (h ω_max 1.7 → 1.2: it tolerates the weak growth just beyond y =
1). At E = 1e9 rtol 1e-3 costs 0.9 times what rtol 1e-6 costs, with an error at point A of ~1e-8
m, far below what it asked for: the accuracy bought is not wanted, it is forced by stability.

(c) generalized-α across the same range
---------------------------------------
The implicit generalized-α (ρ∞ = 0.8 and 1.0, fixed dt = 1e-3 s) is unconditionally stable for
linear problems, so its step count does not change with E. What does change is the Newton
work: the effective tangent M/(β h²) + K is dominated by the mass for soft models (one
factorisation serves the whole run) and by K for stiff ones, whose stiff axial part rotates with
the body, so a tangent kept from an earlier state contracts poorly and is rebuilt more often
(``jacobian_evaluations`` grows with E; Newton iterations stay about 3-5 per step). Its error at
fixed dt is that of the slow motion (second order in dt) and hardly depends on E; the stiff modes
are not resolved (ρ∞ = 0.8 damps them out, ρ∞ = 1 keeps them with a wrong period), which costs
nothing in accuracy at point A because their amplitude is tiny. The central difference at
0.9 dt_crit(E) is shown for comparison: its step count grows like rk45's stability-limited one
(∝ √E), with one force evaluation per step instead of six.

Usage: ``python studies/stability.py [--quick] [--out DIR]``; writes ``stability.json``,
``stability.md``, ``stability_cd.png`` (central-difference stability) and ``stability_cost.png``
(cost vs E) into DIR (default ``results/``).
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from ancf2d import SolverError, load_scene, problem_from_scene
from ancf2d.results import write_json_atomic

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "pendulum.toml"
POINT_A = (0.5, 0.05)
G = 9.81
L = 0.5
E_PENDULUM = 2.0e5
REFERENCE_RTOL = 1e-8
REFERENCE_CHECK_RTOL = 1e-9
RATIOS = (0.5, 0.9, 0.99, 1.0, 1.01, 1.0101, 1.02, 1.05, 1.1, 2.0)
YOUNGS = (1e5, 1e6, 1e7, 1e8, 1e9)
RK45_RTOLS = (1e-3, 1e-6)
GA_RHOS = (0.8, 1.0)
GA_DT = 1e-3
CD_FRACTION = 0.9


def plan(quick):
    """The run parameters of the full and the quick study."""
    if quick:
        return {"cd_t_end": 0.3, "ratios": (0.5, 0.9, 1.1, 2.0), "youngs": (1e5, 1e6, 1e7),
                "t_end": 0.05, "reference_rtol": 1e-8, "reference_check_rtol": 1e-9}
    return {"cd_t_end": 1.0, "ratios": RATIOS, "youngs": YOUNGS, "t_end": 0.5,
            "reference_rtol": REFERENCE_RTOL, "reference_check_rtol": REFERENCE_CHECK_RTOL}


def simulate(young, **analysis):
    """One undamped run of the pendulum through the front door (``load_scene`` with overrides,
    ``problem_from_scene``); a failed run still reports its counters and the time the blow-up
    was detected (``SolverError.time``), and point A is evaluated with one shape matrix for all
    samples. Returns a dictionary: ``ok``, ``stats``,
    and either ``t``, ``A`` (samples, m), ``energy_drift`` (max |ΔE_total| / (m g L/2)) or
    ``message`` and ``detected_t`` (the time at which the blow-up was detected, s).
    """
    overrides = [f"material.E={young!r}", "analysis.damping=0.0"]
    overrides += [f"analysis.{key}={value!r}" if not isinstance(value, str)
                  else f'analysis.{key}="{value}"' for key, value in analysis.items()]
    problem = problem_from_scene(load_scene(SCENE, overrides))
    model = problem.model
    run = {"problem": problem.solver}
    try:
        trajectory = problem.solve().trajectory
    except SolverError as error:
        run.update(ok=False, message=str(error), stats=problem.stats.as_dict(),
                   detected_t=error.time)
        return run
    shape = model.shape_matrix([POINT_A])
    total = np.array(trajectory.total) + np.array(trajectory.dissipated)
    scale = model.total_mass * G * L / 2
    run.update(ok=True, stats=problem.stats.as_dict(), t=np.array(trajectory.t),
               A=np.array([(shape @ u.reshape(-1, 2))[0] for u in trajectory.displacement]),
               trajectory=trajectory,
               energy_drift=float(np.abs(total - total[0]).max() / scale))
    return run


def rk45(young, t_end, rtol):
    return simulate(young, integrator="rk45", t_end=t_end, rtol=rtol, atol=1e-3 * rtol,
                    dt=1e-5, output_dt=0.01)


def errors(run, reference):
    """|ΔA| at the end and its maximum over the common samples, m."""
    difference = np.linalg.norm(run["A"] - reference["A"], axis=1)
    return float(difference[-1]), float(difference.max())


def omega_max(problem, displacement):
    """Highest eigenfrequency (rad/s) of the constrained tangent at a state."""
    import scipy.linalg as la
    import scipy.sparse.linalg as spla

    stiffness = problem.elimination.reduce_matrix(problem.model.kernel.tangent(displacement))
    if stiffness.shape[0] <= 400:
        omega2 = la.eigh(stiffness.toarray(), problem.mass.toarray(), eigvals_only=True)[-1]
    else:
        omega2 = spla.eigsh(stiffness, k=1, M=problem.mass, which="LM",
                            return_eigenvectors=False)[0]
    return math.sqrt(omega2)


def amplification(h_omega):
    """Largest |λ| of the undamped central difference at h ω (1 for h ω ≤ 2)."""
    half = h_omega**2 / 2 - 1
    return 1.0 if h_omega <= 2 else half + math.sqrt(half**2 - 1)


def rk45_imaginary_limit():
    """Largest y with |R(i y')| ≤ 1 + 1e-9 for all 0 < y' ≤ y, R the stability function of
    scipy's RK45 (Dormand-Prince 5), and |R(i y)| at a few y."""
    from scipy.integrate import RK45

    b = RK45.B
    n = len(b)
    a = np.zeros((n, n))
    a[:, : RK45.A.shape[1]] = RK45.A

    def modulus(y):
        z = 1j * y
        return abs(1 + z * b @ np.linalg.solve(np.eye(n) - z * a, np.ones(n)))

    ys = np.linspace(1e-3, 4.0, 4000)
    values = np.array([modulus(y) for y in ys])
    limit = float(ys[np.argmax(values > 1 + 1e-9)])
    return limit, {f"{y:g}": float(modulus(y)) for y in (1.0, 1.5, 2.0, 2.5, 3.0)}


def study_central_difference(p, reference):
    """Part (a): central difference at multiples of dt_crit, E = 2e5 Pa."""
    problem = reference["problem"]
    critical = problem.critical_step()
    omega = 2.0 / critical
    local = [2.0 / omega_max(problem, u) / critical for u in reference["trajectory"].displacement]
    history = {"t": [float(t) for t in reference["t"]], "ratio": local,
               "min": float(min(local)), "max": float(max(local)),
               "t_min": float(reference["t"][int(np.argmin(local))])}
    rows = []
    for ratio in p["ratios"]:
        dt = ratio * critical
        run = simulate(E_PENDULUM, integrator="central-difference", t_end=p["cd_t_end"], dt=dt,
                       output_dt=0.01)
        row = {"ratio": ratio, "dt": dt, "stable": run["ok"], "steps": run["stats"]["steps"],
               "wall_time_s": run["stats"]["wall_time_s"],
               "amplification": amplification(dt * omega)}
        if run["ok"]:
            row["error_end"], row["error_max"] = errors(run, reference)
            row["energy_drift"] = run["energy_drift"]
        else:
            row["detected_t"] = run["detected_t"]
            row["message"] = run["message"]
        rows.append(row)
    return {"E": E_PENDULUM, "t_end": p["cd_t_end"], "critical_step": critical,
            "omega_max": omega, "critical_history": history, "rows": rows}


def cost_row(method, young, run, reference, omega, t_end):
    stats = run["stats"]
    row = {"method": method, "E": young, "ok": run["ok"], **{key: stats[key] for key in (
        "steps", "rejected_steps", "force_evaluations", "newton_iterations",
        "jacobian_evaluations", "wall_time_s")}}
    if run["ok"]:
        row["error_end"], row["error_max"] = errors(run, reference)
        row["mean_step_times_omega_max"] = t_end / max(stats["steps"], 1) * omega
    else:
        row["message"] = run["message"]
    return row


def study_stiffness(p):
    """Parts (b) and (c): rk45, generalized-α and central difference for E in the range."""
    t_end = p["t_end"]
    rows, references, runs = [], [], {}
    for young in p["youngs"]:
        reference = runs[young] = rk45(young, t_end, p["reference_rtol"])
        problem = reference["problem"]
        omega = 2.0 / problem.critical_step()
        references.append({"E": young, "omega_max": omega, "critical_step": 2.0 / omega,
                           "rtol": p["reference_rtol"], "steps": reference["stats"]["steps"],
                           "wall_time_s": reference["stats"]["wall_time_s"]})
        rows.append(cost_row(f"rk45 rtol={p['reference_rtol']:.0e}", young, reference,
                             reference, omega, t_end))
        for rtol in RK45_RTOLS:
            rows.append(cost_row(f"rk45 rtol={rtol:.0e}", young, rk45(young, t_end, rtol),
                                 reference, omega, t_end))
        for rho in GA_RHOS:
            run = simulate(young, integrator="generalized-alpha", t_end=t_end, dt=GA_DT,
                           rho_inf=rho, output_dt=0.01)
            rows.append(cost_row(f"generalized-alpha rho_inf={rho:g}", young, run, reference,
                                 omega, t_end))
        dt = CD_FRACTION * 2.0 / omega
        run = simulate(young, integrator="central-difference", t_end=t_end, dt=dt,
                       output_dt=0.01)
        rows.append(cost_row(f"central-difference dt={CD_FRACTION:g} dt_crit", young, run,
                             reference, omega, t_end))
    softest = p["youngs"][0]
    check = rk45(softest, t_end, p["reference_check_rtol"])
    tight = next(r for r in rows if r["E"] == softest and r["method"].startswith(
        f"rk45 rtol={p['reference_rtol']:.0e}"))
    reference_error = float(np.linalg.norm(check["A"] - runs[softest]["A"], axis=1).max())
    # the critical step scales as 1/sqrt(E): fit dt_crit = c / sqrt(E)
    c = float(np.mean([r["critical_step"] * math.sqrt(r["E"]) for r in references]))
    return {"t_end": t_end, "ga_dt": GA_DT, "references": references, "rows": rows,
            "reference_error_estimate": {"E": softest, "rtol": p["reference_rtol"],
                                         "check_rtol": p["reference_check_rtol"],
                                         "max_difference": reference_error,
                                         "steps": tight["steps"]},
            "critical_step_constant": c,
            "cd_fails_at_ga_dt_above_E": (c / GA_DT) ** 2}


def growth(rows, method):
    """Step-count ratio per decade of E between consecutive models of a method."""
    series = sorted((r["E"], r["steps"]) for r in rows if r["method"] == method and r["ok"])
    return [(b / a) ** (1.0 / math.log10(eb / ea))
            for (ea, a), (eb, b) in zip(series, series[1:], strict=False)]


def run(quick=False, out=Path("results")):
    """Compute the study. Returns the results dictionary and writes JSON, Markdown and PNGs."""
    p = plan(quick)
    for integrator in ("rk45", "generalized-alpha", "central-difference"):  # imports, compilation
        simulate(E_PENDULUM, integrator=integrator, t_end=0.01, dt=1e-3, output_dt=0.01)
    reference = rk45(E_PENDULUM, p["cd_t_end"], p["reference_rtol"])
    central = study_central_difference(p, reference)
    central["reference"] = {"rtol": p["reference_rtol"], "steps": reference["stats"]["steps"]}
    stiffness = study_stiffness(p)
    limit, moduli = rk45_imaginary_limit()
    stiffness["rk45_imaginary_axis_limit"] = limit
    stiffness["rk45_stability_modulus"] = moduli
    stiffness["step_growth_per_decade"] = {
        method: growth(stiffness["rows"], method)
        for method in sorted({r["method"] for r in stiffness["rows"]})}
    results = {"central_difference": central, "stiffness": stiffness, "quick": quick,
               "summary": summary(central, stiffness)}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "stability.json", results)
    (out / "stability.md").write_text(markdown(results))
    plot_central_difference(results, out / "stability_cd.png")
    plot_cost(results, out / "stability_cost.png")
    return results


def summary(central, stiffness):
    """Where each method fails and what it costs, one sentence each."""
    ordered = sorted((r["ratio"], r["stable"]) for r in central["rows"])
    # all runs up to `safe` were stable, all runs from `caught` on blew up
    safe = max((ratio for ratio, _ in ordered
                if all(ok for other, ok in ordered if other <= ratio)), default=float("nan"))
    caught = min((ratio for ratio, _ in ordered
                  if not any(ok for other, ok in ordered if other >= ratio)),
                 default=float("nan"))
    between = [f"{ratio:g} {'stable' if ok else 'unstable'}" for ratio, ok in ordered
               if safe < ratio < caught]
    h = central["critical_history"]
    rows = stiffness["rows"]
    youngs = sorted({r["E"] for r in rows})

    def steps(method, young):
        return next(r["steps"] for r in rows if r["method"] == method and r["E"] == young)

    def hw(method, young):
        return next(r["mean_step_times_omega_max"] for r in rows
                    if r["method"] == method and r["E"] == young)

    def ratio(young):
        return steps("rk45 rtol=1e-03", young) / steps("rk45 rtol=1e-06", young)

    ga = [r for r in rows if r["method"].startswith("generalized-alpha") and r["ok"]]
    per_step = [r["newton_iterations"] / r["steps"] for r in ga]
    jacobians = [r["jacobian_evaluations"] for r in ga]
    ga_errors = [r["error_end"] for r in ga]
    stiff = youngs[-1]
    return {
        "central-difference": (
            f"every run with dt/dt_crit <= {safe:g} is stable, every run from {caught:g} on "
            f"is caught as unstable" + (f", in between {', '.join(between)}" if between
                                        else "") + f"; dt_crit = 2/omega_max = "
            f"{central['critical_step']:.4g} s at E = {central['E']:g} Pa; the local critical "
            f"step along the run is {h['min']:.3f} ... {h['max']:.3f} dt_crit; dt_crit ~ "
            f"{stiffness['critical_step_constant']:.3g}/sqrt(E), so at the implicit step "
            f"{stiffness['ga_dt']:g} s it fails for E > "
            f"{stiffness['cd_fails_at_ga_dt_above_E']:.3g} Pa"),
        "rk45": (
            f"never fails, but at E = {stiff:g} Pa takes {steps('rk45 rtol=1e-03', stiff)} "
            f"steps at rtol 1e-3 and {steps('rk45 rtol=1e-06', stiff)} at rtol 1e-6 over "
            f"{stiffness['t_end']:g} s (ratio {ratio(stiff):.2f}: stability-limited, mean "
            f"h omega_max = {hw('rk45 rtol=1e-06', stiff):.2f}), against "
            f"{steps('rk45 rtol=1e-03', youngs[0])} and {steps('rk45 rtol=1e-06', youngs[0])} "
            f"at E = {youngs[0]:g} Pa (ratio {ratio(youngs[0]):.2f}: rtol 1e-6 accuracy-limited)"),
        "generalized-alpha": (
            f"{steps('generalized-alpha rho_inf=0.8', stiff)} steps at every E "
            f"(dt = {stiffness['ga_dt']:g} s), {min(per_step):.1f} ... {max(per_step):.1f} "
            f"Newton iterations per step; the Newton work grows only through the Jacobian "
            f"refreshes ({min(jacobians)} ... {max(jacobians)}); |dA| at t_end "
            f"{min(ga_errors):.1e} ... {max(ga_errors):.1e} m, not dependent on E"),
    }


def markdown(results):
    c = results["central_difference"]
    s = results["stiffness"]
    h = c["critical_history"]
    e = s["reference_error_estimate"]
    lines = [
        "# Stability of the integrators: the undamped pendulum (model I, 2 x 2432)",
        "",
        f"## (a) Central difference, E = {c['E']:g} Pa, t_end = {c['t_end']:g} s",
        "",
        f"dt_crit = 2/omega_max = {c['critical_step']:.6g} s (omega_max = "
        f"{c['omega_max']:.6g} rad/s, undeformed state). Along the reference run the local "
        f"2/omega_max(u(t)) ranges over {h['min']:.4f} ... {h['max']:.4f} dt_crit (minimum at "
        f"t = {h['t_min']:g} s). Reference: rk45 rtol {c['reference']['rtol']:.0e}. |lambda|: "
        "growth factor per step predicted from h omega_max (undeformed).",
        "",
        "| dt/dt_crit | dt s | outcome | steps | detected at t s | abs(lambda) | |dA| end m | "
        "max |dA| m | energy drift | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in c["rows"]:
        if r["stable"]:
            tail = (f"stable | {r['steps']} | | {r['amplification']:.3g} | "
                    f"{r['error_end']:.2e} | {r['error_max']:.2e} | {r['energy_drift']:.1e}")
        else:
            tail = (f"**unstable** (SolverError) | {r['steps']} | {r['detected_t']:.4g} | "
                    f"{r['amplification']:.3g} | | | ")
        lines.append(f"| {r['ratio']:g} | {r['dt']:.4e} | {tail} | {r['wall_time_s']:.3f} |")
    lines += [
        "",
        f"## (b, c) Cost against stiffness, t_end = {s['t_end']:g} s",
        "",
        f"Reference per E: rk45 rtol {e['rtol']:.0e}; at E = {e['E']:g} Pa it differs from "
        f"rtol {e['check_rtol']:.0e} by at most {e['max_difference']:.1e} m. rk45's stability "
        f"function satisfies |R(iy)| <= 1 for y <= {s['rk45_imaginary_axis_limit']:.3f} "
        f"(|R(iy)| at y = 1.5, 2, 3: {s['rk45_stability_modulus']['1.5']:.4f}, "
        f"{s['rk45_stability_modulus']['2']:.4f}, {s['rk45_stability_modulus']['3']:.3f}). "
        f"dt_crit = {s['critical_step_constant']:.4g}/sqrt(E).",
        "",
        "| E Pa | omega_max rad/s | method | steps | rejected | force evals | Newton its | "
        "Jacobians | wall s | |dA| end m | max |dA| m | mean h x omega_max |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    omegas = {r["E"]: r["omega_max"] for r in s["references"]}
    for r in s["rows"]:
        if r["ok"]:
            tail = (f"{r['error_end']:.2e} | {r['error_max']:.2e} | "
                    f"{r['mean_step_times_omega_max']:.3g}")
        else:
            tail = "failed | | "
        lines.append(f"| {r['E']:.0e} | {omegas[r['E']]:.4g} | {r['method']} | {r['steps']} | "
                     f"{r['rejected_steps']} | {r['force_evaluations']} | "
                     f"{r['newton_iterations']} | {r['jacobian_evaluations']} | "
                     f"{r['wall_time_s']:.3f} | {tail} |")
    lines += ["", "Step-count growth per decade of E (sqrt(10) = 3.16 when stability-limited):",
              ""]
    for method, factors in s["step_growth_per_decade"].items():
        lines.append(f"* {method}: " + ", ".join(f"{f:.2f}" for f in factors))
    lines += ["", "## Where each method fails and what it costs", ""]
    lines += [f"* **{method}**: {text}." for method, text in results["summary"].items()]
    return "\n".join(lines) + "\n"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_central_difference(results, path):
    """Left: error (stable) and detection time (unstable) against dt/dt_crit. Right: the
    local critical step along the reference run, with the tested ratios."""
    plt = _pyplot()
    c = results["central_difference"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    stable = [r for r in c["rows"] if r["stable"]]
    unstable = [r for r in c["rows"] if not r["stable"]]
    left.semilogy([r["ratio"] for r in stable], [r["error_max"] for r in stable], "o-",
                  label="stable: max |ΔA| over the run (m)")
    left.semilogy([r["ratio"] for r in stable], [r["error_end"] for r in stable], "s--",
                  label=f"stable: |ΔA| at t = {c['t_end']:g} s (m)")
    left.axvline(1.0, color="k", lw=0.8)
    left.axvspan(c["critical_history"]["min"], c["critical_history"]["max"], color="0.85",
                 label="range of the local 2/ω_max(u(t))")
    left.set_xlabel("dt / dt_crit (dt_crit = 2/ω_max, undeformed)")
    left.set_ylabel("error of point A vs rk45 reference (m)")
    left.grid(True, which="both", alpha=0.3)
    if unstable:
        twin = left.twinx()
        twin.plot([r["ratio"] for r in unstable], [r["detected_t"] for r in unstable], "rx",
                  ms=10, mew=2, label="unstable: blow-up detected at t (s)")
        twin.set_ylabel("time of blow-up detection (s)", color="r")
        twin.set_ylim(0, c["t_end"])
        twin.legend(loc="upper right", fontsize=8)
    left.legend(loc="center right", fontsize=8)
    left.set_title(f"Central difference, E = {c['E']:g} Pa"
                   + (" (quick)" if results["quick"] else ""))
    h = c["critical_history"]
    right.plot(h["t"], h["ratio"], "-", label="2/ω_max(u(t)) / dt_crit")
    for r in c["rows"]:
        if 0.97 <= r["ratio"] <= 1.06:
            right.axhline(r["ratio"], color="r" if not r["stable"] else "g", lw=0.8, ls=":")
    right.set_xlabel("t (s)")
    right.set_ylabel("local critical step / dt_crit(0)")
    right.set_title("critical step along the reference trajectory\n(dotted: tested dt, green "
                    "stable, red unstable)")
    right.grid(True, alpha=0.3)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_cost(results, path):
    """Steps, wall time and error against E for every method."""
    plt = _pyplot()
    s = results["stiffness"]
    methods = sorted({r["method"] for r in s["rows"]})
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    keys = (("steps", "steps"), ("wall_time_s", "solver wall time (s)"),
            ("error_end", f"|ΔA| at t = {s['t_end']:g} s (m)"))
    for ax, (key, label) in zip(axes, keys, strict=True):
        for index, method in enumerate(methods):
            points = sorted((r["E"], r[key]) for r in s["rows"] if r["method"] == method
                            and r["ok"] and r.get(key, 0) > 0)
            if points:
                xs, ys = zip(*points, strict=True)
                ax.loglog(xs, ys, "o-", color=f"C{index}", label=method)
        ax.set_xlabel("Young's modulus E (Pa)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    youngs = np.array(sorted({r["E"] for r in s["rows"]}))
    stiff = [r for r in s["rows"] if r["method"] == "rk45 rtol=1e-06" and r["E"] == youngs[-1]]
    if stiff:
        anchor = stiff[0]["steps"]
        axes[0].loglog(youngs, anchor * np.sqrt(youngs / youngs[-1]), "k:", label="∝ √E")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Undamped pendulum (2 x 2432), t_end = {s['t_end']:g} s: cost against "
                 "stiffness" + (" (quick)" if results["quick"] else ""))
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
