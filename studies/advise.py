"""ancf2d advise on the paper's four scenes: the cheapest trusted model per tolerance.

For the small cantilever (Sec. 4.1), the elastica at p = 10 (Sec. 4.2), the damped flying
lasagna pendulum (Sec. 4.3) and the flexible ellipsograph (Sec. 4.4) we run
:func:`ancf2d.advise.advise` with tol = 1e-2, 1e-3, 1e-4 (quick mode: 1e-2 only, short
dynamics) and record the chosen element, mesh and step, its DOF, estimated error, solver time
and the time the advice took; then the chosen model's **true** error against an independent
reference of the same scene:

* statics: 2432 on meshes refined by two both ways (elements about 2.5 : 1; full
  (32, 8), (64, 16), (128, 32), quick (16, 4), (32, 8), (64, 16)), Richardson on the finest
  triple (:func:`ancf2d.advise.analyse_sequence`); its own estimated error is reported as the
  reference's uncertainty;
* dynamics: a fine mesh sequence at a short step (dt = 2.5e-4 s quick, 5e-4 s full), the
  pendulum with 2432 (2x2 ... 16x16: the plate is 5 : 1), the ellipsograph with 2332 (its 2432
  sequences do not settle at eight cells across, see below); where the reference sequence does
  not converge, or a run fails, the true error is not available and the reason is recorded.

The paper's choices: two 2432 elements for the bending problems (cantilever, elastica, and
the ellipsograph), 2412 and 2312 for the pendulum (models II and III; model I is two 2432).
The Markdown says where our choice differs and why, with the paper's model's own estimated
error where advise computed it.

What the full run shows (see ``advise.md``)
------------------------------------------
* The two-element 2432 models of the paper are 3.7 % off for the small cantilever (the clamp's
  Poisson boundary layer) and 3.7 % for the elastica: they meet none of the tolerances. At
  1e-2 the cantilever's cheapest model is the 1222 beam (its model error against plane stress
  is 0.59 %, below 1e-2), the elastica's a 2432 4x2 mesh (the beam is 1.5 % off there). At
  1e-3 and 1e-4: 2432 on finer meshes; the locking families never win.
* The pendulum pinned at a point has no mesh-converged plane-stress answer at t = 1 s: the pin
  carries the weight, the displacement near a point force is logarithmic, and point A's
  displacement relative to the pin grows by a few millimetres per halving of the mesh. advise
  refuses every plane family (orders below 1) and cannot measure the beam's model error:
  exit 3. Over a short time (quick mode, t_end = 0.1 s) the plate falls nearly freely, the
  pin force is small, and 2412 on a few elements is the cheapest trusted choice, as in the
  paper.
* The ellipsograph: finer plane meshes with four or more cells across fail Newton after the
  strip passes the vertical (t = 0.52 ... 0.62 s, whatever the step), so no plane sequence is
  long enough to be trusted over the full second and advise exits 3; see the JSON.

Usage: ``python studies/advise.py [--quick] [--out DIR]``; writes ``advise.json`` and
``advise.md`` into DIR (default ``results/``).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ancf2d import advise as adv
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
    return {"max_time": 600.0, "max_dofs": 8_000 if dynamic else 50_000}


def reference(name, raw, quick):
    """Independent reference: (limit (samples, 2) or None, uncertainty, description)."""
    analysis = raw["analysis"]
    if analysis["type"] == "dynamic":
        element = "2332" if name == "ellipsograph" else "2432"
        if name == "pendulum":
            meshes = [(2, 2), (4, 4), (8, 8), (16, 16)]
        else:
            meshes = [(16, 2), (32, 4), (64, 8)] if quick else [(8, 1), (16, 2), (32, 4)]
        step = 2.5e-4 if quick else 5e-4
    else:
        element, step = "2432", None
        if name == "elastica":
            meshes = [(16, 2), (32, 4), (64, 8)] if quick else [(32, 4), (64, 8), (128, 16)]
        else:
            meshes = [(16, 4), (32, 8), (64, 16)] if quick else [(32, 8), (64, 16), (128, 32)]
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
    est = adv.analyse_sequence(values, 2.0, adv.ORDER_BAND[element], adv.NOISE[analysis["type"]])
    text = (f"{element} {', '.join(f'{a}x{b}' for a, b in meshes)}"
            f"{f' at dt = {step:g} s' if step else ''}: {est.method}"
            f"{f', order {est.order:.2f}' if est.order is not None else ''}")
    if est.method == "finest" or est.errors[-1] is None:
        return None, None, text + " (does not converge: no reference)"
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
            paper = paper_level(advisor, name)
            if paper is not None:
                value = paper.pop("value")
                if limit is not None:
                    paper["true_error"] = adv.relative_distance(value, limit)
            row["paper_model"] = paper
            row["candidates"] = [{"element": c["element"], "trusted": c["trusted"],
                                  "method": c["method"], "order": c["order"],
                                  "status": c["status"], "flags": c["flags"]}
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
        parts.append(f"the paper's {element} {label} is not among advise's meshes (its "
                     f"sequence starts from cells of aspect <= {adv.BASE_ASPECT[element]:g})")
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
        true = f"{r['true_error']:.2e}" if "true_error" in r else "n/a"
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
