"""Table 1 of the paper: the small cantilever, tip deflection against the number of elements.

The strip (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2 MPa, ν = 0.3) is clamped at x = 0 and
loaded by two dead forces of 0.0125 N at the corners of the free end (total P = 0.025 N,
p = P L²/(EI) = 0.03, so the response is nearly linear). We read the vertical deflection δ_V of
the free end's centroid (L, h/2) for n = 1, 2, 4, 8, 16, 32 elements along the length (one
across) with 2432, and next to it 2412, 2312 and 2332 on the same strip (for the triangles each
quad is split along its lower-left to upper-right diagonal).

References
----------
* Timoshenko beam, Eq. (25): δ_V = P L³/(3EI) + P L/(kGA), k = 5/6: 0.005039 m.
* Plane stress: docs/paper_notes.md quotes 0.005030 m for this clamped strip (parabolic end
  traction).
  The study also computes the converged plane-stress value of *this* model (the same clamp and
  corner forces) from 2432 rectangles refined by two in both directions, (8, 1) … (256, 32).
  The rate is set by the two clamped-free corners (Williams' λ₁ = 0.758: the tip deflection
  converges like h^(2 λ₁) = h^1.52 asymptotically; observed 1.36 … 1.42 in this range, rising
  slowly towards it because a smooth h² term of the other sign has not died out), so the last
  three values are extrapolated twice, with the observed order (Richardson) and with the
  exponents 1.517 and 2 of the corner expansion; the value is their mean and the error band
  their difference (the true order lies between the two). Full run: 0.0050292 m (see
  README.md; a 512 x 64 run in tests/test_convergence.py gives 0.005029176 ± 3e-9 m). The
  former value 0.0050288 m came from Richardson on (16, 2) … (64, 8) with a pre-asymptotic
  order 1.84 and was 8e-5 too low.
* Gmsh meshes: the same model on a Gmsh unstructured quad mesh (Frontal-Delaunay + blossom
  recombination, mesh size h/2, 76 cells) and on an unstructured triangle mesh of the same size,
  each refined by splitting every cell into four (nested), for 2432 and 2332, next to 2432 on
  rectangles: tip deflection against the number of cells. All three converge to the same limit
  from below at the corners' rate (orders 1.4-1.5).
* The paper's own 2432 values (n = 1, 2, 4, 8), which scatter by ±0.5 % and do not converge
  monotonically (the authors blame round-off in their analytically integrated forces).

Why coarse meshes are stiff: the clamp holds every point of the edge x = 0, so the section there
cannot contract or expand laterally (the Poisson effect, ν ε_x); near the wall the strip is in a
state closer to plane strain, stiffer by up to 1/(1-ν²) ≈ 1.10 in bending. A fine mesh confines
this to a boundary layer about one height long; one element along the length spreads it over
the whole beam, which is why n = 1 is several percent stiff. 2432 converges monotonically from
below, as a conforming displacement method must on rectangles. 2412 and 2312 lock in shear
(parasitic shear strains of the bilinear and linear fields in bending): their deflections are
far too small and converge slowly.

Usage: ``python studies/table1_small_cantilever.py [--quick] [--out DIR]``; writes
``table1.json`` and ``table1.md`` into DIR (default ``results/``).
"""

import math
import tempfile
from pathlib import Path

import numpy as np
from _cli import study_main

from ancf2d.mesh import generate_strip, load_mesh
from ancf2d.references import timoshenko_tip_deflection
from ancf2d.results import write_json_atomic
from ancf2d.run import run_scene
from ancf2d.scene import load_scene, validate_scene

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "small_cantilever.toml"
PAPER_2432 = {1: 0.00504148, 2: 0.00501289, 4: 0.00506385, 8: 0.00505015}
NOTES_PLANE_STRESS = 0.005030
ELEMENTS = ("2432", "2332", "2412", "2312")
# Williams' first exponent of a clamped-free right-angle corner in plane stress (ν = 0.3):
# displacements ~ r^λ₁, the tip deflection converges like h^(2 λ₁)
CORNER_ORDER = 2 * 0.75834


def _tip(results):
    return -results["probes"]["tip"]["displacement"][1], results["dofs"], \
        results["stats"]["wall_time_s"]


def tip_deflection(element, nx, ny=1):
    """Vertical deflection (positive down, m), DOF and solver time of one model."""
    overrides = [f"mesh.element={element}", f"mesh.rectangle.nx={nx}", f"mesh.rectangle.ny={ny}"]
    return _tip(run_scene(load_scene(SCENE, overrides)))


def tip_deflection_file(element, path):
    """As :func:`tip_deflection`, on the mesh file ``path``."""
    data = tomllib.loads(SCENE.read_text())
    data["mesh"] = {"element": element, "file": str(path)}
    return _tip(run_scene(validate_scene(data, SCENE)))


def extrapolate(hs, values):
    """Two extrapolations of the last three values of a sequence refined by two.

    Richardson with the observed order, and the fit v∞ + a h^1.517 + b h² (the clamp corners'
    expansion) through the same three values. Returns their mean as the value and their
    difference as the error band (the true order lies between the observed and the
    asymptotic one), with both estimates and the observed order.
    """
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    ratio = d1 / d2
    order = math.log2(ratio)
    richardson = values[-1] + d2 / (ratio - 1.0)
    h = np.asarray(hs[-3:], float) / hs[-1]
    system = np.column_stack([np.ones(3), h**CORNER_ORDER, h**2])
    corner_fit = float(np.linalg.solve(system, np.asarray(values[-3:]))[0])
    return {"value": 0.5 * (richardson + corner_fit), "error_band": abs(richardson - corner_fit),
            "richardson": richardson, "observed_order": order, "corner_fit": corner_fit,
            "corner_exponents": [CORNER_ORDER, 2.0]}


def converged_plane_stress(levels):
    """The converged value of this model from 2432 on rectangles (nx, ny) refined by two."""
    values = [tip_deflection("2432", nx, ny)[0] for nx, ny in levels]
    return {"levels": [list(level) for level in levels], "values": values,
            **extrapolate([1.0 / nx for nx, _ in levels], values)}


def observed_orders(values, limit):
    errors = [limit - v for v in values]
    return [math.log2(a / b) if a > 0 and b > 0 else None
            for a, b in zip(errors, errors[1:], strict=False)]


def gmsh_sequences(refinements, levels, converged):
    """Tip deflection against cells: 2432 rectangles, 2432 and 2332 on nested Gmsh meshes."""
    sequences = []
    rows = []
    for nx, ny in levels:
        value, dofs, seconds = tip_deflection("2432", nx, ny)
        rows.append({"cells": nx * ny, "dofs": dofs, "delta_V": value, "wall_time_s": seconds})
    sequences.append({"model": "2432 rectangles", "mesh": "(8k, k) structured", "rows": rows})
    with tempfile.TemporaryDirectory() as folder:
        for element, cells, name in (("2432", "quad", "2432 Gmsh unstructured quads"),
                                     ("2332", "tri", "2332 Gmsh unstructured triangles")):
            rows = []
            for k in range(refinements):
                path = generate_strip(Path(folder) / f"{cells}{k}.msh", 0.5, 0.05, 20, 2,
                                      cells=cells, structured=False, mesh_size=0.025,
                                      refinements=k)
                ncells = int(load_mesh(path).t.shape[1])
                value, dofs, seconds = tip_deflection_file(element, path)
                rows.append({"cells": ncells, "dofs": dofs, "delta_V": value,
                             "wall_time_s": seconds, "refinements": k})
            sequences.append({"model": name, "mesh": "Gmsh, mesh size h/2, refined by splitting",
                              "rows": rows})
    for sequence in sequences:
        values = [r["delta_V"] for r in sequence["rows"]]
        sequence["orders"] = observed_orders(values, converged["value"])
        for row in sequence["rows"]:
            row["diff_converged_pct"] = 100 * (converged["value"] - row["delta_V"]) \
                / converged["value"]
        if len(values) >= 3:
            cells = [r["cells"] for r in sequence["rows"]]
            sequence["extrapolated"] = extrapolate([c**-0.5 for c in cells], values)
    return sequences


def run(quick=False, out=Path("results")):
    """Compute the table. Returns the results dictionary and writes JSON and Markdown."""
    ns = (1, 2, 4, 8) if quick else (1, 2, 4, 8, 16, 32)
    scene = load_scene(SCENE)
    m = scene.material
    timoshenko = timoshenko_tip_deflection(0.025, 0.5, m.E, m.nu, m.thickness, 0.05)
    levels = ((8, 1), (16, 2), (32, 4)) if quick else ((8, 1), (16, 2), (32, 4), (64, 8),
                                                       (128, 16), (256, 32))
    converged = converged_plane_stress(levels)
    gmsh = gmsh_sequences(2 if quick else 4, levels[:2] if quick else levels[:5], converged)
    rows = []
    for element in ELEMENTS:
        for n in ns:
            deflection, dofs, seconds = tip_deflection(element, n)
            row = {"element": element, "n": n, "dofs": dofs, "delta_V": deflection,
                   "diff_timoshenko_pct": 100 * (timoshenko - deflection) / timoshenko,
                   "diff_notes_plane_stress_pct":
                       100 * (NOTES_PLANE_STRESS - deflection) / NOTES_PLANE_STRESS,
                   "diff_converged_pct": 100 * (converged["value"] - deflection)
                   / converged["value"],
                   "wall_time_s": seconds}
            if element == "2432" and n in PAPER_2432:
                row["paper"] = PAPER_2432[n]
                row["diff_paper_pct"] = 100 * (PAPER_2432[n] - deflection) / PAPER_2432[n]
            rows.append(row)
    results = {"timoshenko": timoshenko, "notes_plane_stress": NOTES_PLANE_STRESS,
               "converged_plane_stress": converged, "rows": rows, "gmsh": gmsh, "quick": quick}
    out = Path(out)
    write_json_atomic(out / "table1.json", results)
    (out / "table1.md").write_text(markdown(results))
    return results


def markdown(results):
    """The table as Markdown (differences: reference minus ours, in % of the reference)."""
    c = results["converged_plane_stress"]
    lines = [
        "# Table 1: small cantilever, vertical tip deflection (m)",
        "",
        f"Timoshenko beam {results['timoshenko']:.6f} m; plane stress (paper notes) "
        f"{results['notes_plane_stress']:.6f} m; converged plane stress of this model "
        f"{c['value']:.7f} m ± {c['error_band']:.1e} m (2432 rectangles up to "
        f"{c['levels'][-1][0]} x {c['levels'][-1][1]}: Richardson with the observed order "
        f"{c['observed_order']:.2f} {c['richardson']:.8f} m, corner fit (h^1.517, h²) "
        f"{c['corner_fit']:.8f} m).",
        "",
        "Δ = (reference − δ_V) / reference, in %: the paper's convention (its Δ_T of Table 1, "
        "-0.049 % for n = 1); positive when ancf2d's deflection is below the reference "
        "(stiffer).",
        "",
        "| element | n | DOF | δ_V ancf2d | Δ Timoshenko % | Δ plane stress % | "
        "Δ converged % | paper | Δ paper % |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results["rows"]:
        paper = f"{r['paper']:.8f} | {r['diff_paper_pct']:+.3f}" if "paper" in r else " | "
        lines.append(f"| {r['element']} | {r['n']} | {r['dofs']} | {r['delta_V']:.8f} | "
                     f"{r['diff_timoshenko_pct']:+.3f} | {r['diff_notes_plane_stress_pct']:+.3f} "
                     f"| {r['diff_converged_pct']:+.3f} | {paper} |")
    lines += ["", "## Against the number of cells: rectangles and Gmsh unstructured meshes", "",
              "| model | cells | DOF | δ_V | Δ converged % | order |", "|---|---|---|---|---|---|"]
    for sequence in results["gmsh"]:
        orders = [None] + sequence["orders"]
        for row, order in zip(sequence["rows"], orders, strict=True):
            shown = "" if order is None else f"{order:.2f}"
            lines.append(f"| {sequence['model']} | {row['cells']} | {row['dofs']} | "
                         f"{row['delta_V']:.8f} | {row['diff_converged_pct']:+.4f} | {shown} |")
        if "extrapolated" in sequence:
            e = sequence["extrapolated"]
            lines.append(f"| {sequence['model']}: extrapolated | | | {e['value']:.8f} ± "
                         f"{e['error_band']:.1e} | | {e['observed_order']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    study_main(__doc__, run, markdown, argv)


if __name__ == "__main__":
    main()
