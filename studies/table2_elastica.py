"""Table 2 and Fig. 4 of the paper: the cantilever under large bending (the elastica).

The strip of Table 1 (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2 MPa, ν = 0.3), clamped at x = 0,
carries a dead vertical tip load P = p EI/L² (EI = E b h³/12 = 0.2083 N m², so P = 0.8333 p N)
for p = 1, 2, 3, 4, 5, 10. On the plane elements the load is split into two equal forces at the
corners (L, 0) and (L, h) of the free end and the probe is the free end's centroid (L, h/2); the
1222 beam (line of height h) takes one force at (L, 0) and is probed there. We report the
horizontal shortening δ_H = L - x_tip and the deflection δ_V of that point, in m and over L,
for 2432 with n = 1 … 16 elements along and ny = 1, 2, 4 across, 1222 with n = 1 … 32, 2332
on unstructured Gmsh triangles, and 2412/2312 on two meshes to show that they lock.
``load_steps = ceil(p)`` equal increments of the load (the solver cuts back by itself).

References (differences: reference minus ours, in % of the reference, as the paper)
--------------------------------------------------------------------------------
* **EP**, the exact inextensible, shear-rigid elastica (Bisshopp & Drucker): the paper's
  reference. A strip with L/h = 10 is thick; shear and stretching move it by about 1 %.
* **Reissner**, the extensible and shear-deformable beam with β_a = EI/(EA L²) = h²/(12 L²)
  and β_s = EI/(kGA L²) = 2(1+ν) h²/(12 k L²), k = 5/6: the beam model closest to a plane
  continuum (the 1222 beam has no shear; it converges to the same model with β_s = 0, the
  *extensible* elastica, also stored in the JSON).
* **converged**, the converged plane-stress solution of this very model (the same clamp, which
  holds every point of x = 0, and the same corner forces): 2432 on meshes refined by two in both
  directions ((32, 4), (64, 8), (128, 16); quick mode (8, 1), (16, 2), (32, 4)), extrapolated
  by Richardson with the order observed in the last three, per p and per component. The
  estimated error is |extrapolated - finest| / ratio of the last two differences. In the
  small-load limit the asymptotic order is 2λ₁ = 1.52, with λ₁ = 0.758 the leading Williams
  exponent of the clamped-free right-angle corners (plane stress, ν = 0.3; see
  tests/test_convergence.py); on these levels the observed orders (1.2 … 3.3 per p and
  component) are still pre-asymptotic. The estimated errors are at most 1.2e-5 m (p = 10, δ_V:
  0.003 %), and 2332 on the finest Gmsh mesh (h/8) agrees with the extrapolated values to
  0.03 % at every p: an independent element on unstructured meshes.

What the table shows
--------------------
The continuum differs from the Reissner beam even when converged (p = 10: δ_V 0.33 % and δ_H
1.7 % larger). At large p the fibres at the clamp are strained by ±κh/2 (±22 % at p = 10,
κ = θ'(0)/L = sqrt(2 p sin θ_tip)/L), where plane-stress St. Venant-Kirchhoff is far from the
linear force-strain laws of the beam models (its bending stiffness falls by about 0.3 (κh)², 6 %
at the clamp); the clamp also holds the wall section's lateral contraction, the section warps
and the load acts at two points. The 1222 beam converges to the extensible elastica instead
(n = 16: within 2e-6). Two 2432 elements already follow the elastica within a few percent (Fig. 4);
coarse meshes with one element across are stiff because of the clamp boundary layer (Table 1).
2412 and 2312 lock: far too stiff at small p; at large p their error shrinks because the tip
deflection saturates, not because they stop locking.

Usage: ``python studies/table2_elastica.py [--quick] [--out DIR]``; writes ``table2.json``,
``table2.md`` and ``fig4_elastica.png`` into DIR (default ``results/``).
"""

import argparse
import copy
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from ancf2d import problem_from_scene
from ancf2d.mesh import generate_strip
from ancf2d.references import (
    beam_parameters,
    elastica_inextensible,
    elastica_inextensible_shape,
    elastica_reissner,
)
from ancf2d.results import write_json_atomic
from ancf2d.scene import validate_scene

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "elastica.toml"
FIGURE_P = (1, 2, 5, 10)


def _base():
    data = tomllib.loads(SCENE.read_text())
    rect = data["mesh"]["rectangle"]
    material = data["material"]
    return data, rect["length"], rect["height"], material


BASE, L, H, MATERIAL = _base()
BEAM = beam_parameters(L, H, MATERIAL["thickness"], MATERIAL["E"], MATERIAL["nu"])


def load(p):
    """Total tip load P = p EI / L², N."""
    return p * BEAM["EI"] / L**2


def make_scene(element, p, nx=None, ny=None, n=None, file=None):
    """The scene of one model at load parameter p (the scene file with its mesh and load set).

    ``nx, ny``: structured strip (quads for 2432/2412, split quads for 2332/2312); ``n``: 1222
    line with n elements; ``file``: a mesh file (2332 on Gmsh triangles).
    """
    data = copy.deepcopy(BASE)
    force = load(p)
    data["analysis"]["load_steps"] = max(1, math.ceil(p))
    if element == "1222":
        data["mesh"] = {"element": "1222", "line": {"length": L, "n": n, "height": H}}
        data["load"] = [{"at": [L, 0.0], "force": [0.0, -force]}]
        data["probes"] = {"tip": [L, 0.0]}
    else:
        if file is not None:
            data["mesh"] = {"element": element, "file": str(file)}
        else:
            data["mesh"] = {"element": element,
                            "rectangle": {"length": L, "height": H, "nx": nx, "ny": ny}}
        for entry in data["load"]:
            entry["force"] = [0.0, -force / 2]
    data["title"] = f"Elastica cantilever, {element}, p = {p}"
    return validate_scene(data, SCENE)


def solve(scene):
    """Model, displacement u of all coordinates and solver stats (via problem_from_scene)."""
    problem = problem_from_scene(scene)
    return problem.model, problem.solve().displacement, problem.stats


def tip(element, p, **mesh):
    """δ_H, δ_V (m, positive), DOF and solver statistics of one model."""
    scene = make_scene(element, p, **mesh)
    model, u, stats = solve(scene)
    probe = np.array([scene.probes["tip"]])
    ux, uy = model.displacements(u, probe)[0]
    return {"delta_H": float(-ux), "delta_V": float(-uy), "dofs": int(model.n),
            "cells": int(model.mesh.t.shape[1]), "newton_iterations": stats.newton_iterations,
            "load_steps": stats.load_steps, "cutbacks": stats.cutbacks,
            "wall_time_s": stats.wall_time_s}


def richardson(values):
    """Extrapolate three values on meshes refined by two; returns value, order, est. error."""
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    ratio = d1 / d2 if d2 else math.inf
    if not math.isfinite(ratio) or ratio <= 1.0:  # not monotone: no extrapolation
        return {"value": values[-1], "order": None, "estimated_error": abs(d2)}
    extrapolated = values[-1] + d2 / (ratio - 1.0)
    return {"value": extrapolated, "order": math.log2(ratio),
            "estimated_error": abs(extrapolated - values[-1]) / ratio}


def converged_plane_stress(p, levels):
    """Richardson extrapolation of 2432 on (nx, ny) levels refined by two in both directions."""
    tips = [tip("2432", p, nx=nx, ny=ny) for nx, ny in levels]
    result = {"levels": [list(level) for level in levels]}
    for key in ("delta_H", "delta_V"):
        values = [t[key] for t in tips]
        result[key] = {"values": values, **richardson(values)}
    return result


def references(p):
    """Exact inextensible, extensible (β_s = 0) and Reissner tip values, m."""
    tips = {"inextensible": elastica_inextensible(p),
            "extensible": elastica_reissner(p, BEAM["beta_a"], 0.0),
            "reissner": elastica_reissner(p, BEAM["beta_a"], BEAM["beta_s"])}
    return {name: {"delta_H": t.delta_H_over_L * L, "delta_V": t.delta_V_over_L * L,
                   "theta_tip": t.theta_tip} for name, t in tips.items()}


def _pct(reference, value):
    return 100.0 * (reference - value) / reference


def gmsh_meshes(folder, sizes):
    """Unstructured Frontal-Delaunay triangle meshes of the strip, one per target size."""
    paths = []
    for k, size in enumerate(sizes):
        paths.append(generate_strip(Path(folder) / f"strip_{k}.msh", L, H, 1, 1, cells="tri",
                                    structured=False, mesh_size=size))
    return paths


def model_list(quick, folder):
    """(element, label, mesh keywords) of every row of the table."""
    ns_2432 = (1, 2, 4) if quick else (1, 2, 4, 8, 16)
    nys = (1, 2) if quick else (1, 2, 4)
    ns_1222 = (1, 2, 4, 8, 16) if quick else (1, 2, 4, 8, 16, 32)
    fractions = (1, 2) if quick else (1, 2, 4, 8)
    locking = ((8, 1),) if quick else ((8, 1), (32, 4))
    models = [("2432", f"{nx} x {ny}", {"nx": nx, "ny": ny}) for ny in nys for nx in ns_2432]
    models += [("1222", f"{n}", {"n": n}) for n in ns_1222]
    paths = gmsh_meshes(folder, [H / f for f in fractions])
    models += [("2332", f"Gmsh h/{f}", {"file": path}) for f, path in zip(fractions, paths,
                                                                          strict=True)]
    models += [(el, f"{nx} x {ny}", {"nx": nx, "ny": ny}) for el in ("2412", "2312")
               for nx, ny in locking]
    return models


def run(quick=False, out=Path("results")):
    """Compute the table and the figure. Returns the results dictionary; writes the files."""
    ps = (1, 10) if quick else (1, 2, 3, 4, 5, 10)
    levels = ((8, 1), (16, 2), (32, 4)) if quick else ((32, 4), (64, 8), (128, 16))
    out = Path(out)
    cases = []
    with tempfile.TemporaryDirectory() as folder:
        models = model_list(quick, folder)
        for p in ps:
            refs = references(p)
            converged = converged_plane_stress(p, levels)
            refs["converged"] = {key: converged[key]["value"] for key in ("delta_H", "delta_V")}
            rows = []
            for element, label, mesh in models:
                row = {"element": element, "mesh": label, **tip(element, p, **mesh)}
                for key in ("delta_H", "delta_V"):
                    row[f"{key}_over_L"] = row[key] / L
                    for name in ("inextensible", "reissner", "converged"):
                        row[f"diff_{name}_{key}_pct"] = _pct(refs[name][key], row[key])
                rows.append(row)
            cases.append({"p": p, "P": load(p), "references": refs,
                          "converged_plane_stress": converged, "rows": rows})
    finest = (4, 2) if quick else (16, 4)
    figure = out / "fig4_elastica.png"
    shapes = plot_shapes(figure, finest)
    results = {"beam": {"L": L, "h": H, **MATERIAL, **BEAM}, "quick": quick, "cases": cases,
               "figure": {"file": figure.name, "finest": list(finest), "max_offset": shapes}}
    write_json_atomic(out / "table2.json", results)
    (out / "table2.md").write_text(markdown(results))
    return results


def deformed_lines(nx, ny, p, s):
    """Deformed lines y = 0, h/2, h of 2432 (nx x ny) at p, relative to the clamp centre (0, h/2).

    Returns a dict ``{y: (x, y)}`` of arrays at the reference abscissae ``s L``.
    """
    model, u, _ = solve(make_scene("2432", p, nx=nx, ny=ny))
    lines = {}
    for level in (0.0, H / 2, H):
        points = np.column_stack([s * L, np.full_like(s, level)])
        moved = points + model.displacements(u, points)
        lines[level] = (moved[:, 0], moved[:, 1] - H / 2)
    return lines


def plot_shapes(path, finest):
    """Fig. 4: deformed strips of 2 x 2432 and the finest 2432 over the exact elastica.

    Returns, per p, the largest distance (m) of each model's centre line from the exact
    inextensible elastica at the same reference arclength.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.linspace(0.0, 1.0, 101)
    fig, ax = plt.subplots(figsize=(7.5, 6.5), dpi=120)
    ax.fill_between([0, L], [-H / 2] * 2, [H / 2] * 2, color="0.85", label="undeformed")
    offsets = {}
    finest_label = f"{finest[0]} x {finest[1]} 2432"
    for p in FIGURE_P:
        x_exact, v_exact, _ = elastica_inextensible_shape(p, s)
        x_exact, y_exact = x_exact * L, -v_exact * L
        two = deformed_lines(2, 1, p, s)
        fine = deformed_lines(*finest, p, s)
        outline = np.concatenate([np.column_stack(two[0.0]),
                                  np.column_stack(two[H])[::-1]])
        ax.fill(outline[:, 0], outline[:, 1], color="tab:red", alpha=0.15, lw=0,
                label="2 x 2432 strip" if p == 1 else None)
        ax.plot(x_exact, y_exact, color="k", lw=1.6,
                label="exact inextensible elastica" if p == 1 else None)
        ax.plot(*two[H / 2], "o--", color="tab:red", ms=3.5, lw=1, markevery=10,
                label="2 x 2432 centre line" if p == 1 else None)
        ax.plot(*fine[H / 2], "-", color="tab:blue", lw=1,
                label=f"{finest_label} centre line" if p == 1 else None)
        ax.annotate(f"p = {p}", (x_exact[-1], y_exact[-1]), textcoords="offset points",
                    xytext=(8, -4), fontsize=9)
        offsets[str(p)] = {
            name: float(np.max(np.hypot(lines[H / 2][0] - x_exact, lines[H / 2][1] - y_exact)))
            for name, lines in (("2 x 2432", two), (finest_label, fine))}
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m), from the clamp's centre")
    ax.set_title("Cantilever under a dead tip load P = p EI/L² (Fig. 4)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="lower left", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight", pad_inches=0.05)  # no empty bands (equal aspect)
    plt.close(fig)
    return offsets


def markdown(results):
    """The table as Markdown (differences: reference minus ours, in % of the reference)."""
    lines = ["# Table 2: cantilever under large bending, free-end centroid", "",
             "Differences in % (reference − ours)/reference for δ_H / δ_V: EP exact inextensible "
             "elastica, R Reissner (extensible + shear, k = 5/6), C converged plane stress of "
             "this model (2432, Richardson).", ""]
    for case in results["cases"]:
        refs, conv = case["references"], case["converged_plane_stress"]
        lines.append(f"## p = {case['p']} (P = {case['P']:.6g} N)")
        lines.append("")
        for name, label in (("inextensible", "EP"), ("extensible", "extensible elastica"),
                            ("reissner", "Reissner")):
            r = refs[name]
            lines.append(f"* {label}: δ_H = {r['delta_H']:.8f} m, δ_V = {r['delta_V']:.8f} m")
        for key in ("delta_H", "delta_V"):
            c = conv[key]
            order = "none" if c["order"] is None else f"{c['order']:.2f}"
            lines.append(f"* converged plane stress {key}: {c['value']:.8f} m (levels "
                         f"{conv['levels']}, order {order}, est. error "
                         f"{c['estimated_error']:.1e} m)")
        lines += ["", "| element | mesh | DOF | δ_H m | δ_H/L | δ_V m | δ_V/L | Δ EP % | "
                  "Δ R % | Δ C % |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in case["rows"]:
            diffs = [f"{r[f'diff_{n}_delta_H_pct']:+.3f} / {r[f'diff_{n}_delta_V_pct']:+.3f}"
                     for n in ("inextensible", "reissner", "converged")]
            lines.append(f"| {r['element']} | {r['mesh']} | {r['dofs']} | {r['delta_H']:.6f} | "
                         f"{r['delta_H_over_L']:.6f} | {r['delta_V']:.6f} | "
                         f"{r['delta_V_over_L']:.6f} | " + " | ".join(diffs) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few loads and meshes (for tests)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))


if __name__ == "__main__":
    main()
