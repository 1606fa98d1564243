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
  corner forces) from 2432 meshes refined along and across, extrapolated by Richardson with the
  observed order, and states its estimated error.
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

import argparse
import math
import sys
from pathlib import Path

from ancf2d.references import timoshenko_tip_deflection
from ancf2d.results import write_json_atomic
from ancf2d.run import run_scene
from ancf2d.scene import load_scene

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "small_cantilever.toml"
PAPER_2432 = {1: 0.00504148, 2: 0.00501289, 4: 0.00506385, 8: 0.00505015}
NOTES_PLANE_STRESS = 0.005030
ELEMENTS = ("2432", "2332", "2412", "2312")


def tip_deflection(element, nx, ny=1):
    """Vertical deflection (positive down, m), DOF and solver time of one model."""
    overrides = [f"mesh.element={element}", f"mesh.rectangle.nx={nx}", f"mesh.rectangle.ny={ny}"]
    results = run_scene(load_scene(SCENE, overrides))
    return -results["probes"]["tip"]["displacement"][1], results["dofs"], \
        results["stats"]["wall_time_s"]


def converged_plane_stress(levels):
    """Richardson extrapolation of 2432 on meshes (nx, ny) refined by 2 in both directions.

    Returns the extrapolated value, the observed order and the estimated error of the value
    (the difference between the extrapolation and the finest mesh, times the ratio of the last
    two steps: a conservative bound when the sequence is in its asymptotic range).
    """
    values = [tip_deflection("2432", nx, ny)[0] for nx, ny in levels]
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    ratio = d1 / d2
    order = math.log2(ratio)
    extrapolated = values[-1] + d2 / (ratio - 1.0)
    return {"levels": [list(level) for level in levels], "values": values, "order": order,
            "value": extrapolated, "estimated_error": abs(extrapolated - values[-1]) / ratio}


def run(quick=False, out=Path("results")):
    """Compute the table. Returns the results dictionary and writes JSON and Markdown."""
    ns = (1, 2, 4, 8) if quick else (1, 2, 4, 8, 16, 32)
    scene = load_scene(SCENE)
    m = scene.material
    timoshenko = timoshenko_tip_deflection(0.025, 0.5, m.E, m.nu, m.thickness, 0.05)
    levels = ((8, 1), (16, 2), (32, 4)) if quick else ((16, 2), (32, 4), (64, 8))
    converged = converged_plane_stress(levels)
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
               "converged_plane_stress": converged, "rows": rows, "quick": quick}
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
        f"{c['value']:.7f} m (Richardson, order {c['order']:.2f}, est. error "
        f"{c['estimated_error']:.1e} m).",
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
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarse meshes only (for tests)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    results = run(quick=args.quick, out=args.out)
    sys.stdout.write(markdown(results))


if __name__ == "__main__":
    main()
