"""ancf2d advise on the paper's four scenes: the cheapest trusted model per tolerance.

For the small cantilever (Sec. 4.1), the elastica at p = 10 (Sec. 4.2), the damped flying
lasagna pendulum (Sec. 4.3) and the flexible ellipsograph (Sec. 4.4) we run
:func:`ancf2d.advise.advise` with tol = 1e-2, 1e-3, 1e-4 (quick mode: 1e-2 only, short
dynamics) and record the chosen element, mesh and step, its DOF, estimated error, solver time
and the time the advice took; then the chosen model's **true** error against an independent
reference of the same scene:

* statics: 2432 on four meshes refined by two both ways (cantilever: elements 2.5 : 1,
  (8, 2) ... (64, 16), full (16, 4) ... (128, 32); elastica: 1.25 : 1, (8, 1) ... (64, 8),
  full (16, 2) ... (128, 16)), estimated by :func:`ancf2d.advise.analyse_sequence` (it must be
  trusted); the finest level's estimated error is reported as the reference's uncertainty;
* dynamics: four meshes at a short step (dt = 2.5e-4 s quick, 5e-4 s full), the pendulum with
  2432 (2x2 ... 16x16: the plate is 5 : 1), the ellipsograph with 2332 (8x1 ... 64x8,
  independent of advise's 2432 candidates, whose sequence at the fixed step settles only to a
  few 1e-5, see below); where the reference sequence is not trusted, or a run fails, the true
  error is not available and the reason is recorded.

The paper's choices: two 2432 elements for the bending problems (cantilever, elastica, and
the ellipsograph), 2412 and 2312 for the pendulum (models II and III; model I is two 2432).
The Markdown says where our choice differs and why, with the paper's model's own estimated
error where advise computed it.

What the full run shows (``advise.md``; about 15 minutes on two cores)
--------------------------------------------------------------------
* The paper's two-element 2432 models are 3.7 % off for the small cantilever (the clamp's
  Poisson boundary layer) and for the elastica: they meet none of the tolerances.
* Small cantilever: 1e-2 -> the 1222 beam, n = 2 (estimated 6.2e-3, true 5.9e-3: the beam's
  model error against plane stress, 0.59 %, is below the tolerance; 0.2 ms); 1e-3 -> 2432
  16x8 (918 DOF, estimated 7.1e-4, true 6.1e-4); 1e-4 -> none within 50 000 DOF (2432 64x32 is
  at 7.6e-5, but certifying it needs 128x64).
* Elastica p = 10: 1e-2 -> 2432 4x2 (6.9e-3, true 6.8e-3; the beam is 1.5 % off); 1e-3 ->
  2432 16x8 (3.9e-4, true 3.1e-4); 1e-4 -> none within 50 000 DOF.
* Pendulum (t = 1 s): no plane family converges at point A: the pin carries the weight, the
  plane-stress displacement near a point force is logarithmic, and A's displacement relative
  to the pin keeps growing by millimetres per halving (observed orders 0.35 ... 0.9 for 2432,
  2332, 2412; 2312 converges from its locked side at 1.2 and is trusted but nothing confirms
  it); advise exits 3 at every tolerance, and the beam (which converges, order 3) cannot be
  measured against a plane reference. Over a short time (quick mode, t_end = 0.1 s: the plate
  falls nearly freely, the pin force is small) 2412 8x2 at dt = 4 ms is the cheapest trusted
  model (7.0e-3, true 6.3e-3): the paper's family.
* Ellipsograph (t = 1 s): 1e-2 -> the 1222 beam with n = 4 at dt = 2 ms (estimated 5.2e-3,
  true 4.0e-3 against the 2332 reference; 20 DOF, 12 ms). 1e-3 and 1e-4 -> none: 2332 on
  64x8 is estimated at 9.5e-5 (true 5.3e-5; at dt = 0.25 ms 1.6e-5) but no second family
  confirms it within the budget of 8000 DOF: 2412 and 2312 lock (their limits carry 1.7e-3
  and more), and 2432's sequence (8x1 ... 64x8 at dt = 1 ms) does not settle below a few 1e-5
  (increments at the end time 1.2e-4, 2.0e-5, 2.6e-5; at this level, below the run's
  time-step error of ~5e-5, the cause is not isolated), so it is not trusted. Up to
  t = 0.1 s (quick mode) the 1222 beam with n = 4 is the cheapest (estimated 1.1e-3 against
  2432, true 7.6e-4 against 2332).

Usage: ``python studies/advise.py [--quick] [--out DIR]``; writes ``advise.json`` and
``advise.md`` into DIR (default ``results/``).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ancf2d import advise as adv
from ancf2d.elements import get_element
from ancf2d.errors import SolverError
from ancf2d.results import write_json_atomic
from ancf2d.scene import load_scene, validate_scene

HERE = Path(__file__).resolve().parent
SCENES = HERE / "scenes"
NAMES = ("small_cantilever", "elastica", "pendulum", "ellipsograph")
PAPER = {
    "small_cantilever": ("2432", "2x1", "two 2432 elements (Table 1)"),
    "elastica": ("2432", "2x1", "two 2432 elements (Table 2)"),
    "pendulum": ("2412", None, "2412 and 2312 (models II and III; model I: two 2432)"),
    "ellipsograph": ("2432", "2x1", "two 2432 elements"),
}
P_ELASTICA = 10.0


def elastica_raw():
    """The elastica scene: studies/scenes/elastica.toml, or built from the small cantilever."""
    path = SCENES / "elastica.toml"
    if path.is_file():
        return load_scene(path).raw
    raw = load_scene(SCENES / "small_cantilever.toml").raw
    m, r = raw["material"], raw["mesh"]["rectangle"]
    ei = m["E"] * m["thickness"] * r["height"] ** 3 / 12
    force = P_ELASTICA * ei / r["length"] ** 2 / 2
    raw["title"] = f"Elastica cantilever, p = {P_ELASTICA:g}"
    raw["load"] = [{"at": list(load["at"]), "force": [0.0, -force]} for load in raw["load"]]
    raw["analysis"] = dict(raw["analysis"], load_steps=10)
    return raw


def scene_raw(name, quick):
    raw = elastica_raw() if name == "elastica" else load_scene(SCENES / f"{name}.toml").raw
    if quick and name == "pendulum":
        raw["analysis"] = dict(raw["analysis"], t_end=0.1)
    if quick and name == "ellipsograph":
        raw["analysis"] = dict(raw["analysis"], t_end=0.1)
    return raw


def budget(name, quick):
    """advise options per scene and mode."""
    dynamic = name in ("pendulum", "ellipsograph")
    if quick:
        options = {"max_time": 120.0, "max_dofs": 600 if dynamic else 20_000}
        if name == "ellipsograph":
            options.update(max_dofs=4000)
        return options
    return {"max_time": 300.0, "max_dofs": 8_000 if dynamic else 50_000}


def reference(name, raw, quick):
    """Independent reference: (limit (samples, 2) or None, uncertainty, description)."""
    analysis = raw["analysis"]
    if analysis["type"] == "dynamic":
        element = "2332" if name == "ellipsograph" else "2432"
        if name == "pendulum":
            meshes = [(2, 2), (4, 4), (8, 8), (16, 16)]
        else:
            meshes = [(8, 1), (16, 2), (32, 4), (64, 8)]
        step = 2.5e-4 if quick else 5e-4
    else:
        element, step = "2432", None
        meshes = [(8, 1), (16, 2), (32, 4), (64, 8)] if name == "elastica" else \
            [(8, 2), (16, 4), (32, 8), (64, 16)]
        if not quick:
            meshes = meshes[1:] + [(2 * meshes[-1][0], 2 * meshes[-1][1])]
    probe = next(iter(raw["probes"]))
    values = []
    for nx, ny in meshes:
        data = {**raw, "mesh": {"element": element,
                                "rectangle": dict(raw["mesh"]["rectangle"], nx=nx, ny=ny)}}
        if step is not None:
            data["analysis"] = dict(analysis, dt=step)
        try:
            values.append(adv.solve_probe(validate_scene(data), probe)[0])
        except SolverError as error:
            return None, None, f"{element} {nx}x{ny} failed: {error}"
    est = adv.analyse_sequence(values, 2.0, get_element(element).order_band,
                               adv.NOISE[analysis["type"]])
    text = (f"{element} {', '.join(f'{a}x{b}' for a, b in meshes)}"
            f"{f' at dt = {step:g} s' if step else ''}: {est.method}"
            f"{f', order {est.order:.2f}' if est.order is not None else ''}")
    if not est.trusted:
        return None, None, text + f" (not trusted: {'; '.join(est.reasons)}; no reference)"
    return est.limit, est.errors[-1], text


def paper_level(advisor, name):
    """The paper's model among advise's levels: (label, step, estimate) or None."""
    element, label, _ = PAPER[name]
    for c in advisor.candidates:
        if c.element != element or label is None:
            continue
        for run, e in zip(c.space_sequence(), c.errors, strict=False):
            if run.spec.mesh_label == label:
                return {"label": label, "step": run.spec.step_label, "estimated_error": e,
                        "value": run.value}
    return None


def run(quick=False, out=Path("results")):
    """Advise every scene at every tolerance; write JSON and Markdown; return the results."""
    tols = (1e-2,) if quick else (1e-2, 1e-3, 1e-4)
    rows = []
    references = {}
    for name in NAMES:
        raw = scene_raw(name, quick)
        start = time.perf_counter()
        limit, uncertainty, how = reference(name, raw, quick)
        references[name] = {"description": how, "uncertainty": uncertainty,
                            "seconds": time.perf_counter() - start}
        for tol in tols:
            start = time.perf_counter()
            advisor = adv.advise(validate_scene(raw), tol, **budget(name, quick))
            seconds = time.perf_counter() - start
            report = advisor.report()
            row = {"scene": name, "tol": tol, "status": report["status"],
                   "advise_seconds": seconds, "chosen": report["chosen"],
                   "best": report["best"], "notes": report["notes"],
                   "reference": report["reference"]}
            level = advisor.best or advisor.best_effort()
            if level is not None and limit is not None:
                row["true_error"] = adv.relative_distance(level[2].value, limit)
                # below a few times the reference's own uncertainty the value is not resolved
                row["true_error_resolved"] = row["true_error"] > 3 * uncertainty
            paper = paper_level(advisor, name)
            if paper is not None:
                value = paper.pop("value")
                if limit is not None:
                    paper["true_error"] = adv.relative_distance(value, limit)
            row["paper_model"] = paper
            row["candidates"] = [
                {"element": c["element"], "trusted": c["trusted"], "method": c["method"],
                 "order": c["order"], "status": c["status"], "flags": c["flags"],
                 "levels": [{k: lv[k] for k in ("label", "step", "dofs", "estimated_error",
                                                "trusted", "eligible", "wall_time_s",
                                                "failed")} for lv in c["levels"]]}
                for c in report["candidates"]]
            row["remark"] = remark(name, row)
            rows.append(row)
    results = {"quick": quick, "tolerances": list(tols), "references": references,
               "rows": rows}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "advise.json", _plain(results))
    (out / "advise.md").write_text(markdown(results))
    return results


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _model(m):
    if m is None:
        return "—"
    a = m["analysis"]
    step = ""
    if a.get("type") == "dynamic":
        step = f", rtol {a['rtol']:.0e}" if a["integrator"] == "rk45" else f", dt {a['dt']:g}"
    return f"{m['element']} {m['label']}{step}"


def remark(name, row):
    """Where our choice differs from the paper's, and why."""
    element, label, text = PAPER[name]
    chosen, paper = row["chosen"], row["paper_model"]
    parts = []
    if chosen is None:
        parts.append("no model meets the tolerance within the budget")
        flags = [f for c in row["candidates"] for f in c["flags"]]
        if name == "pendulum" and any("singular point" in f for f in flags):
            parts.append("the plane families do not converge at A (the pin carries the "
                         "weight: a point force, a logarithmic displacement)")
        if any("failed" in (c["status"] or "") for c in row["candidates"]):
            parts.append("finer meshes failed Newton")
    elif chosen["element"] == element and (label is None or chosen["label"] == label):
        parts.append(f"same as the paper ({text})")
    else:
        parts.append(f"differs from the paper ({text})")
        if chosen["kind"] == "beam":
            parts.append("the slender strip's beam is cheaper and its model error "
                         f"is below tol (estimate {chosen['estimated_error']:.1e})")
        elif name == "pendulum":
            parts.append(f"{chosen['element']} is the cheapest trusted family here")
    if paper is None and label is not None:
        aspect = get_element(element).base_aspect
        parts.append(f"the paper's {element} {label} is not among advise's meshes (its "
                     f"sequence starts from cells of aspect <= {aspect:g})")
    if paper is not None and paper["estimated_error"] is not None:
        e = paper["estimated_error"]
        verdict = "above" if e > row["tol"] else "within"
        true = f", true {paper['true_error']:.1e}" if "true_error" in paper else ""
        parts.append(f"the paper's {element} {label}: estimated error {e:.1e}{true} "
                     f"({verdict} tol)")
    return "; ".join(parts)


def markdown(results):
    lines = ["# ancf2d advise on the paper's scenes"
             + (" (quick: tol 1e-2, short dynamics)" if results["quick"] else ""), "",
             "True error: against an independent converged reference of the same scene "
             "(uncertainty in the last column of the references table).", "",
             "| scene | tol | chosen | DOF | est. error | true error | solver s | advise s "
             "| status | remark |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results["rows"]:
        m = r["chosen"] or r["best"]
        dof = m["dofs"] if m else ""
        est = f"{m['estimated_error']:.2e}" if m else ""
        wall = f"{m['wall_time_s']:.4f}" if m else ""
        true = "n/a"
        if "true_error" in r:
            true = f"{r['true_error']:.2e}"
            if not r["true_error_resolved"]:
                ref = results["references"][r["scene"]]["uncertainty"]
                true += f" (unresolved: reference ±{ref:.0e})"
        chosen = _model(r["chosen"]) if r["chosen"] else f"none (best: {_model(r['best'])})"
        lines.append(f"| {r['scene']} | {r['tol']:g} | {chosen} | {dof} | {est} | {true} | "
                     f"{wall} | {r['advise_seconds']:.1f} | {r['status']} | {r['remark']} |")
    lines += ["", "## References", "", "| scene | reference | uncertainty | seconds |",
              "|---|---|---|---|"]
    for name, ref in results["references"].items():
        u = f"{ref['uncertainty']:.1e}" if ref["uncertainty"] is not None else "n/a"
        lines.append(f"| {name} | {ref['description']} | {u} | {ref['seconds']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tol 1e-2, short dynamics")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))


if __name__ == "__main__":
    main()
