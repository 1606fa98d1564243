"""Shear locking against slenderness, and 2432 on distorted quadrilaterals.

Part 1, locking. A cantilever strip of length L = 0.5 m and height h = L/s for the slenderness
s = L/h = 5, 10, 20, 50, 100 (b = 0.01 m, E = 2 MPa, ν = 0.3), clamped at x = 0 (every point
of the edge held), carries a small dead tip load P = p EI/L², p = 0.03 (nearly linear), as two
equal forces at the corners (L, 0), (L, h). The deflection δ_V of the free end's centroid
(L, h/2) on nx = 8 elements along and ny = 1 or 2 across (triangles: every quad split along its
lower-left to upper-right diagonal) is divided by the Timoshenko beam value
δ_T = P L³/(3EI) + P L/(kGA), k = 5/6. A fine 2432 mesh (nx = 3.2 s, ny = 4, cells about
1.25 : 1; itself a few hundredths of a percent stiff) gives the plane-stress value of the same
strip. It lies below δ_T by 0.6 % at s = 5, 0.25 % at s = 10 and 0.03 % at s = 100: the clamp
restrains the wall section, and beam shear (k = 5/6) is not plane stress.

* 2412 (bilinear) and 2312 (linear triangles) lock: a bilinear element cannot bend without
  parasitic shear strain, whose energy grows like (element length / h)², so at a fixed number
  of elements the deflection ratio falls roughly like 1/(1 + c s²) — to a few percent at
  s = 100 (2312 much earlier: a constant-strain triangle has no bending mode at all).
* 2332 (Specht, complete quadratics) and 2432 (ACM, incomplete cubics with x³y, xy³) represent
  linearly varying bending strains, so they do not lock; their ratios stay near 1 for all s.

Part 2, distortion (2432 only). The paper's strip (s = 10) with square cells
(nx, ny) = (10k, k), refined by two, in four shapes:

* ``rectangle``: the reference mesh;
* ``parallelogram``: the strip sheared by φ = 30° (x → x + (y − h/2) tan φ: clamp and loaded
  end slanted), all cells parallelograms; a different body, whose reference is 2332 on the same
  parallelograms split into triangles (a conforming element), extrapolated by Richardson;
* ``trapezoid``: every interior vertical grid line zig-zags, node (i, j) moved by
  ±a·dx/2 alternating in i and j (a = 0.5): all cells are trapezoids of the same shape at every
  level (edge widths dx(1 ∓ a));
* ``random``: every interior node moved by uniform random fractions of ±a/2 of the cell size in x
  and y (a = 0.5, fixed seed), fresh at every level.

2432 is the Adini / ACM space on each cell's bilinear map of the reference square, with the
slopes along the cell's own edge directions as local coordinates (``ancf2d.elements.acm_quad``):
conforming on any convex quad, exact in the patch test, a contained global polynomial degree
of three on parallelograms and one on general quads. What that does to the cantilever (full
run, δ_V over the converged value of the body):

* every mesh converges monotonically from below, as a conforming displacement method must:
  rectangles 0.99859 → 0.99997 and parallelograms 0.99171 → 0.99986 from 20 x 2 to 320 x 32
  (the parallelogram body against 2332 on the same cells split into triangles);
* trapezoids (all of one shape at every level, a = 0.5) 0.99341 → 0.99994, orders 1.5 … 1.8;
  random quads (fresh at every level, a = 0.5) 0.99851 → 0.99997, as fast as rectangles
  (orders 1.3 … 1.5, the clamp corners' rate). The former 2432 (12 global monomials,
  nonconforming on skew edges) was 24 % → 4.9 % too flexible on the trapezoids and stalled
  about 1 % too flexible on the random quads;
* at one mesh (40 x 4) distortion costs little: trapezoids 0.99953 (a = 0) → 0.99773
  (a = 0.5) → 0.99587 (a = 0.6), random quads 0.99953 → 0.99941.

So 2432 may be used on any convex quad mesh, structured or not.

Usage: ``python studies/locking.py [--quick] [--out DIR]``; writes ``locking.json``,
``locking.md`` and ``locking.png`` into DIR (default ``results/``).
"""

import math
from pathlib import Path

import numpy as np
import skfem
from _cli import study_main

from ancf2d.constraints import Constraints, boundary_rows, eliminate
from ancf2d.elements import get_element
from ancf2d.mesh import create_rectangle
from ancf2d.model import Material, Model
from ancf2d.references import timoshenko_tip_deflection
from ancf2d.restraint import check_restrained
from ancf2d.results import write_json_atomic
from ancf2d.solvers.static import StaticProblem

L = 0.5
B, E, NU = 0.01, 2.0e6, 0.3
P_SMALL = 0.03
SLENDERNESS = (5, 10, 20, 50, 100)
ELEMENTS = ("2412", "2312", "2332", "2432")
SHEAR_DEG = 30.0
DISTORTION = 0.5
SEED = 20240101
# Newton's residual is measured relative to the external load, which is tiny here (p = 0.03 and
# h³ small): the residual of a converged state stagnates at up to 2e-8 of it (2432 320 x 4 and
# 2332 8 x 1 at L/h = 100), about L/h times the solver's own round-off floor estimate. 1e-7
# is met by the iterate after the one at 1e-6 (Newton converges quadratically), so the tip
# deflections are converged to about 1e-8 relative.
TOLERANCE = 1e-7


def tip_load(height):
    """P = p EI / L² for the small-load parameter p = 0.03, N."""
    return P_SMALL * E * B * height**3 / 12 / L**2


def solve(mesh, element, height, shift=0.0):
    """δ_V (m, along the load) of the free end's centroid (L, h/2) and the DOF of one model.

    The mesh has a boundary "left" (clamped); the loaded end runs from (L - shift, 0) to
    (L + shift, h), with shift = (h/2) tan φ for a sheared strip.
    """
    model = Model(mesh, get_element(element), Material(E, NU, B))
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp on left")
    check_restrained(model, constraints.matrix)
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    half = tip_load(height) / 2
    force = (model.point_force([L - shift, 0.0], [0.0, -half])
             + model.point_force([L + shift, height], [0.0, -half]))
    problem = StaticProblem(model, elimination, force, load_steps=1, tolerance=TOLERANCE)
    u = problem.solve()
    return float(-model.displacements(u, [[L, height / 2]])[0, 1]), int(model.n)


# -- part 1: slenderness --------------------------------------------------------------------
def slenderness_study(nys):
    rows = []
    for s in SLENDERNESS:
        height = L / s
        timoshenko = timoshenko_tip_deflection(tip_load(height), L, E, NU, B, height)
        fine = (round(3.2 * s), 4)
        fine_value, _ = solve(create_rectangle(L, height, *fine), "2432", height)
        row = {"slenderness": s, "height": height, "P": tip_load(height),
               "timoshenko": timoshenko, "fine_2432": {"mesh": list(fine), "delta_V": fine_value,
                                                       "ratio": fine_value / timoshenko},
               "models": []}
        for element in ELEMENTS:
            cells = "quad" if get_element(element).cell == "quad" else "tri"
            for ny in nys:
                value, dofs = solve(create_rectangle(L, height, 8, ny, cells=cells), element,
                                    height)
                row["models"].append({"element": element, "nx": 8, "ny": ny, "dofs": dofs,
                                      "delta_V": value, "ratio": value / timoshenko,
                                      "ratio_fine": value / fine_value})
        rows.append(row)
    return rows


# -- part 2: distorted meshes ---------------------------------------------------------------
def grid_points(nx, ny, kind, a, height=L / 10, seed=SEED):
    """Grid points (2, (nx+1)(ny+1)) of the strip, row by row, in one of the four shapes."""
    dx, dy = L / nx, height / ny
    x, y = np.meshgrid(np.linspace(0.0, L, nx + 1), np.linspace(0.0, height, ny + 1))
    if kind == "parallelogram":
        x = x + (y - height / 2) * math.tan(math.radians(a))
    elif kind == "trapezoid":
        sign_i = (-1.0) ** np.arange(nx + 1)
        sign_i[[0, -1]] = 0.0  # the clamped and loaded ends stay straight
        sign_j = (-1.0) ** np.arange(ny + 1)
        x = x + a * dx / 2 * sign_j[:, None] * sign_i[None, :]
    elif kind == "random":
        rng = np.random.default_rng(seed)
        inner = (slice(1, -1), slice(1, -1))
        x[inner] += a * dx / 2 * rng.uniform(-1.0, 1.0, x[inner].shape)
        y[inner] += a * dy / 2 * rng.uniform(-1.0, 1.0, y[inner].shape)
    elif kind != "rectangle":
        raise ValueError(f"unknown mesh kind {kind!r}")
    return np.vstack([x.ravel(), y.ravel()])


def distorted_mesh(nx, ny, kind, a, cells="quad", height=L / 10):
    """A MeshQuad1 (or MeshTri1, every quad split) of the strip with the boundary "left"."""
    p = grid_points(nx, ny, kind, a, height)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    n00 = (j * (nx + 1) + i).ravel()
    n10, n01 = n00 + 1, n00 + nx + 1
    n11 = n01 + 1
    if cells == "quad":
        mesh = skfem.MeshQuad1(p, np.vstack([n00, n10, n11, n01]))  # counter-clockwise
    else:
        t = np.hstack([np.vstack([n00, n10, n11]), np.vstack([n00, n11, n01])])
        mesh = skfem.MeshTri1(p, t, sort_t=False)
    left_nodes = np.arange(ny + 1) * (nx + 1)
    facets = mesh.boundary_facets()
    on_left = np.all(np.isin(mesh.facets[:, facets], left_nodes), axis=0)
    return mesh.with_boundaries({"left": facets[on_left]})


def richardson(values):
    """Extrapolate the last three values of a sequence refined by two."""
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    ratio = d1 / d2 if d2 else math.inf
    if not math.isfinite(ratio) or ratio <= 1.0:
        return {"value": values[-1], "order": None, "estimated_error": abs(d2)}
    value = values[-1] + d2 / (ratio - 1.0)
    return {"value": value, "order": math.log2(ratio),
            "estimated_error": abs(value - values[-1]) / ratio}


def distortion_study(levels, sweep_level, sweep):
    height = L / 10
    shift = height / 2 * math.tan(math.radians(SHEAR_DEG))
    params = {"rectangle": 0.0, "parallelogram": SHEAR_DEG, "trapezoid": DISTORTION,
              "random": DISTORTION}
    sequences = {}
    for kind, a in params.items():
        values = [solve(distorted_mesh(nx, ny, kind, a), "2432", height,
                        shift if kind == "parallelogram" else 0.0)[0] for nx, ny in levels]
        sequences[kind] = values
    triangles = [solve(distorted_mesh(nx, ny, "parallelogram", SHEAR_DEG, cells="tri"), "2332",
                       height, shift)[0] for nx, ny in levels]
    references = {"rectangle": {"source": "2432 rectangles, Richardson",
                                **richardson(sequences["rectangle"])},
                  "parallelogram": {"source": "2332 on the split parallelograms, Richardson",
                                    "values_2332": triangles, **richardson(triangles)}}
    references["trapezoid"] = references["random"] = references["rectangle"]
    rows = []
    for kind, values in sequences.items():
        ref = references[kind]["value"]
        rows.append({"kind": kind, "parameter": params[kind], "levels": [list(v) for v in levels],
                     "delta_V": values, "ratio": [v / ref for v in values],
                     "richardson": richardson(values)})
    sweep_rows = []
    for kind in ("trapezoid", "random"):
        values = [solve(distorted_mesh(*sweep_level, kind, a), "2432", height)[0]
                  for a in sweep]
        sweep_rows.append({"kind": kind, "a": list(sweep), "delta_V": values,
                           "ratio": [v / references[kind]["value"] for v in values]})
    return {"height": height, "shear_deg": SHEAR_DEG, "distortion": DISTORTION, "seed": SEED,
            "references": {k: references[k] for k in ("rectangle", "parallelogram")},
            "rows": rows, "sweep": {"level": list(sweep_level), "rows": sweep_rows}}


def run(quick=False, out=Path("results")):
    """Both parts, the chart and the tables. Returns the results dictionary."""
    nys = (1,) if quick else (1, 2)
    levels = ((20, 2), (40, 4), (80, 8)) if quick else ((20, 2), (40, 4), (80, 8), (160, 16),
                                                         (320, 32))
    sweep = (0.0, 0.25, 0.5) if quick else (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    results = {"L": L, "b": B, "E": E, "nu": NU, "p": P_SMALL, "quick": quick,
               "slenderness": slenderness_study(nys),
               "distortion": distortion_study(levels, (40, 4), sweep)}
    out = Path(out)
    figure = out / "locking.png"
    plot(figure, results)
    results["figure"] = figure.name
    write_json_atomic(out / "locking.json", results)
    (out / "locking.md").write_text(markdown(results))
    return results


def plot(path, results):
    """Three panels: ratio against L/h; error against refinement; ratio against distortion."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15.0, 4.6), dpi=110)
    ax = axes[0]
    rows = results["slenderness"]
    s = [r["slenderness"] for r in rows]
    for model in rows[0]["models"]:
        key = (model["element"], model["ny"])
        ratios = [next(m["ratio"] for m in r["models"] if (m["element"], m["ny"]) == key)
                  for r in rows]
        family = get_element(key[0])
        ax.semilogx(s, ratios, marker=family.marker, color=family.color,
                    ls="-" if key[1] == 1 else "--", label=f"{key[0]}, 8 x {key[1]}")
    ax.semilogx(s, [r["fine_2432"]["ratio"] for r in rows], "k:", label="2432 fine")
    ax.set_xlabel("slenderness L/h")
    ax.set_ylabel("δ_V / δ_Timoshenko")
    ax.set_title("Locking at nx = 8")
    ax.set_ylim(0.0, 1.1)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)

    ax = axes[1]
    d = results["distortion"]
    for row in d["rows"]:
        n = [level[0] for level in row["levels"]]
        error = [max(abs(r - 1.0), 1e-7) for r in row["ratio"]]
        ax.loglog(n, error, "o-", label=f"{row['kind']}")
    # the meshes' own cell counts as plain ticks (log minor labels overlapped: "3 x 10¹4 x ...")
    ax.set_xticks(n, [str(v) for v in n])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("cells along the length")
    ax.set_ylabel("|δ_V / δ_converged − 1|")
    ax.set_title("2432 on distorted meshes (L/h = 10)")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)

    ax = axes[2]
    for row in d["sweep"]["rows"]:
        ax.plot(row["a"], row["ratio"], "o-", label=row["kind"])
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("distortion a")
    ax.set_ylabel("δ_V / δ_converged")
    level = d["sweep"]["level"]
    ax.set_title(f"2432, {level[0]} x {level[1]} cells")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def markdown(results):
    """Both tables as Markdown."""
    rows = results["slenderness"]
    lines = ["# Locking and distortion", "",
             f"## δ_V / δ_Timoshenko at nx = 8 (p = {results['p']})", "",
             "| element | ny | " + " | ".join(f"L/h = {r['slenderness']}" for r in rows) + " |",
             "|---|---|" + "---|" * len(rows)]
    for k, model in enumerate(rows[0]["models"]):
        lines.append(f"| {model['element']} | {model['ny']} | "
                     + " | ".join(f"{r['models'][k]['ratio']:.4f}" for r in rows) + " |")
    lines.append("| 2432 fine | 4 | " + " | ".join(f"{r['fine_2432']['ratio']:.4f}"
                                                    for r in rows) + " |")
    d = results["distortion"]
    lines += ["", "## 2432 on distorted meshes of the strip L/h = 10: δ_V / converged", ""]
    for kind, ref in d["references"].items():
        order = "none" if ref["order"] is None else f"{ref['order']:.2f}"
        lines.append(f"* converged {kind} body: {ref['value']:.9f} m ({ref['source']}, order "
                     f"{order}, est. error {ref['estimated_error']:.1e} m)")
    levels = d["rows"][0]["levels"]
    lines += ["", "| mesh | " + " | ".join(f"{nx} x {ny}" for nx, ny in levels) + " |",
              "|---|" + "---|" * len(levels)]
    for row in d["rows"]:
        lines.append(f"| {row['kind']} ({row['parameter']:g}) | "
                     + " | ".join(f"{r:.5f}" for r in row["ratio"]) + " |")
    sweep = d["sweep"]
    lines += ["", f"## Distortion sweep at {sweep['level'][0]} x {sweep['level'][1]}: "
              "δ_V / converged", "",
              "| mesh | " + " | ".join(f"a = {a:g}" for a in sweep["rows"][0]["a"]) + " |",
              "|---|" + "---|" * len(sweep["rows"][0]["a"])]
    for row in sweep["rows"]:
        lines.append(f"| {row['kind']} | " + " | ".join(f"{r:.5f}" for r in row["ratio"]) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    study_main(__doc__, run, markdown, argv)


if __name__ == "__main__":
    main()
