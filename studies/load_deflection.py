"""Load-deflection curves of the cantilever from p = 0 to 100, run as a parameter sweep.

The strip of Tables 1-2 (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2 MPa, ν = 0.3), clamped at
x = 0, under a dead shear traction on its free end with resultant P = p EI/L² (scenes
``studies/scenes/load_deflection.toml`` and ``load_deflection_1222.toml``), for 2432 on several
meshes, 2332 and the 1222 beam. Every (model, p) is one case of :func:`ancf2d.sweep`: the
cases of a model vary ``load.0.traction`` and ``analysis.load_steps`` together (``zip``;
ceil(p / 5) load steps, the solver cuts back by itself), all models run on one dask client, and
the case files in ``OUT/cases/`` make a rerun resume where it stopped. Against the exact
curves of :mod:`ancf2d.references`: the inextensible shear-rigid elastica, the extensible
elastica (β_a = h²/(12 L²), the beam model of 1222) and the Reissner beam (β_a and shear
β_s = 2(1+ν) h²/(12 k L²), k = 5/6).

Displacements of the tip (the free end's centroid; the beam's axis end): δ_V = -u_y and
δ_H = -u_x, over L.

Usage: ``python studies/load_deflection.py [--quick] [--out DIR] [--workers N | --scheduler
ADDRESS]``; writes ``load_deflection.json``, ``load_deflection.md`` and
``load_deflection.png`` into DIR (default ``results/load_deflection``).
"""

import argparse
import math
import sys
from pathlib import Path

import ancf2d
from ancf2d.references import (
    beam_parameters,
    elastica_inextensible,
    elastica_reissner,
)
from ancf2d.results import write_json_atomic

HERE = Path(__file__).resolve().parent
PLANE = HERE / "scenes" / "load_deflection.toml"
BEAM = HERE / "scenes" / "load_deflection_1222.toml"
L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E * B * H**3 / 12.0

P_FULL = (0, 1, 2, 3, 5, 7.5, 10, 15, 20, 30, 40, 50, 60, 70, 80, 90, 100)
P_QUICK = (0, 10, 50, 100)
#: (label, scene, overrides) of every model; quick: the first two 2432 meshes, 2332, 1222.
MODELS_FULL = (
    ("2432 2x1", PLANE, ("mesh.rectangle.nx=2", "mesh.rectangle.ny=1")),
    ("2432 8x1", PLANE, ("mesh.rectangle.nx=8", "mesh.rectangle.ny=1")),
    ("2432 16x2", PLANE, ("mesh.rectangle.nx=16", "mesh.rectangle.ny=2")),
    ("2432 32x4", PLANE, ("mesh.rectangle.nx=32", "mesh.rectangle.ny=4")),
    ("2332 16x2", PLANE, ("mesh.element=2332", "mesh.rectangle.nx=16", "mesh.rectangle.ny=2")),
    ("1222 n=16", BEAM, ("mesh.line.n=16",)),
)
MODELS_QUICK = (
    ("2432 2x1", PLANE, ("mesh.rectangle.nx=2", "mesh.rectangle.ny=1")),
    ("2432 8x1", PLANE, ("mesh.rectangle.nx=8", "mesh.rectangle.ny=1")),
    ("2332 4x1", PLANE, ("mesh.element=2332", "mesh.rectangle.nx=4", "mesh.rectangle.ny=1")),
    ("1222 n=4", BEAM, ("mesh.line.n=4",)),
)


def traction(p):
    """End traction [tx, ty] in Pa with resultant P = p EI/L² (downwards) on the b × h end."""
    return [0.0, -p * EI / L**2 / (B * H)]


def load_steps(p):
    """Equal load increments: one per 5 of p (at least one)."""
    return max(1, math.ceil(p / 5))


def vary(ps):
    """The varied keys of one model's sweep (zipped)."""
    return {"load.0.traction": [traction(p) for p in ps],
            "analysis.load_steps": [load_steps(p) for p in ps]}


def references(ps):
    """δ_V/L and δ_H/L of the exact curves at ``ps``."""
    beam = beam_parameters(L, H, B, E, NU)
    curves = {"inextensible elastica": lambda p: elastica_inextensible(p),
              "extensible elastica": lambda p: elastica_reissner(p, beam["beta_a"]),
              "Reissner": lambda p: elastica_reissner(p, beam["beta_a"], beam["beta_s"])}
    out = {}
    for name, curve in curves.items():
        tips = [curve(p) for p in ps]
        out[name] = {"p": list(ps), "delta_V_over_L": [t.delta_V_over_L for t in tips],
                     "delta_H_over_L": [t.delta_H_over_L for t in tips]}
    return out


def run(quick=False, out=Path("results") / "load_deflection", client=None, workers=None):
    """Run the sweep and write the files; returns the results dictionary.

    ``client`` (a :class:`distributed.Client`) runs the cases; without it a LocalCluster of
    ``workers`` processes (default: one per core) is started for the study.
    """
    ps = P_QUICK if quick else P_FULL
    models = MODELS_QUICK if quick else MODELS_FULL
    out = Path(out)
    own = None
    if client is None:
        from distributed import Client

        from ancf2d.sweeps import local_cluster

        own = local_cluster(workers)
        client = Client(own)
    curves, failures = [], 0
    try:
        for label, scene, overrides in models:
            table, results = ancf2d.sweep(scene, vary(ps), client=client, zip=True,
                                          overrides=overrides, out=out / "cases")
            rows = table if isinstance(table, list) else table.to_dict("records")
            ok = [r["status"] == "ok" for r in rows]
            failures += ok.count(False)
            curves.append({
                "model": label, "element": label.split()[0], "dofs": rows[0]["dofs"],
                "p": [p for p, good in zip(ps, ok, strict=True) if good],
                "delta_V_over_L": [-r["tip.uy"] / L for r, good in zip(rows, ok, strict=True)
                                   if good],
                "delta_H_over_L": [-r["tip.ux"] / L for r, good in zip(rows, ok, strict=True)
                                   if good],
                "newton_iterations": [r["newton_iterations"] for r in rows],
                "min_jacobian": [r.get("min_jacobian") for r, good in zip(rows, ok, strict=True)
                                 if good],
                "failed": [{"p": p, "message": r["message"]}
                           for p, r, good in zip(ps, rows, ok, strict=True) if not good]})
    finally:
        if own is not None:
            client.close()
            own.close()
    dense = [100.0 * i / 100 for i in range(101)]
    results = {"quick": quick, "beam": {"L": L, "h": H, "b": B, "E": E, "nu": NU, "EI": EI},
               "p": list(ps), "models": curves, "references": references(dense),
               "references_at_p": references(ps), "failed_cases": failures,
               "figure": "load_deflection.png"}
    out.mkdir(parents=True, exist_ok=True)
    plot(out / "load_deflection.png", results)
    write_json_atomic(out / "load_deflection.json", results)
    (out / "load_deflection.md").write_text(markdown(results))
    return results


def plot(path, results):
    """δ_V/L and δ_H/L against p: every model (markers) over the exact curves (lines)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    styles = {"inextensible elastica": "k-", "extensible elastica": "k--", "Reissner": "k:"}
    markers = "osD^v<>"
    for ax, key, name in zip(axes, ("delta_V_over_L", "delta_H_over_L"),
                             ("δ_V / L (deflection)", "δ_H / L (shortening)"), strict=True):
        for ref, curve in results["references"].items():
            ax.plot(curve["p"], curve[key], styles[ref], lw=1.2, label=ref)
        inverted = [[], []]
        for index, model in enumerate(results["models"]):
            ax.plot(model["p"], model[key], markers[index % len(markers)], ms=4.5, mfc="none",
                    label=f"{model['model']} ({model['dofs']} DOF)")
            for p, value, det in zip(model["p"], model[key], model["min_jacobian"], strict=True):
                if model["element"] != "1222" and det is not None and det <= 0:
                    inverted[0].append(p)
                    inverted[1].append(value)
        if inverted[0]:
            ax.plot(*inverted, "rx", ms=6, label="det F ≤ 0 at the clamp (SVK inverted)")
        ax.set_xlabel("p = P L² / (E I)")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    figure.suptitle("Cantilever under a dead end load, L/h = 10: load-deflection curves")
    figure.savefig(path, dpi=110)
    plt.close(figure)


def markdown(results):
    """δ_V/L of every model and reference at every p, with the model's difference to
    Reissner in %."""
    refs = results["references_at_p"]
    lines = ["| p | " + " | ".join(refs) + " | "
             + " | ".join(m["model"] for m in results["models"]) + " |",
             "|---" * (1 + len(refs) + len(results["models"])) + "|"]
    reissner = dict(zip(results["p"], refs["Reissner"]["delta_V_over_L"], strict=True))
    for index, p in enumerate(results["p"]):
        cells = [f"{refs[name]['delta_V_over_L'][index]:.5f}" for name in refs]
        for model in results["models"]:
            if p in model["p"]:
                at = model["p"].index(p)
                value = model["delta_V_over_L"][at] + 0.0  # no -0
                diff = (value / reissner[p] - 1) * 100 if reissner[p] else 0.0
                det = model["min_jacobian"][at]
                mark = " †" if model["element"] != "1222" and det is not None and det <= 0 else ""
                cells.append(f"{value:.5f} ({diff:+.2f} %){mark}")
            else:
                cells.append("failed")
        lines.append(f"| {p:g} | " + " | ".join(cells) + " |")
    return ("δ_V / L of the tip; in brackets the difference to the Reissner beam; † marks an "
            "equilibrium with elements turned inside out (det F ≤ 0 at the clamp corners: St. "
            "Venant-Kirchhoff past its compression limit, not a physical answer).\n\n"
            + "\n".join(lines) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 loads, 4 small models")
    parser.add_argument("--out", type=Path, default=Path("results") / "load_deflection")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    where.add_argument("--scheduler", help="address of an existing dask scheduler")
    args = parser.parse_args(argv)
    client = None
    if args.scheduler:
        from ancf2d.sweeps import connect

        client = connect(args.scheduler)
    results = run(args.quick, args.out, client=client, workers=args.workers)
    if results["failed_cases"]:
        print(f"{results['failed_cases']} cases failed (see load_deflection.json)",
              file=sys.stderr)


if __name__ == "__main__":
    main()
