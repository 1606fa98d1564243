"""Side-by-side statics of the 1222 beam in ancf2d and Exudyn's ANCFCable2D.

The paper's beam (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2e6 Pa: EA = 1000 N,
EI = 0.2083 N m²), clamped at x = 0 (position and slope direction), a dead tip load
P = p EI / L² along -y with p = 10, as n = 4 … 64 cubic ANCF beam elements in both codes, with
10 equal load steps and with 1 load step. For every case: the tip displacement (ux, uy) of both
codes, their difference, the difference of each from the extensible elastica
(``ancf2d.references.elastica_reissner``), the Newton iteration counts, the solver times (best
of ``--repeat`` solves of an already built system; Exudyn with its default dense solver and
with EigenSparse) and the ratio t_ancf2d / t_Exudyn against the faster Exudyn solver.

Both codes use the same strain measures (ε = |r'| - 1, κ = (r' × r'')/|r'|², see
benchmarks/README.md), so the discrete solutions differ only by the quadrature: ancf2d
integrates the whole energy with 5 Gauss points, Exudyn (``useReducedOrderIntegration = 0``)
the axial work with 5 and the bending work with 3. The column "Δ matched" repeats the ancf2d
solve with Exudyn's split quadrature (built here from ancf2d's own kernel and law, 5 + 3 or
4 + 2 points) and shows that the two codes then agree to the solver tolerance.

Usage::

    python benchmarks/compare_exudyn.py [--n 4 8 16 32 64] [--steps 10 1] [--repeat 5]
                                        [--integration 0|1] [--out DIR] [--profile]

Writes ``compare_exudyn.json`` and ``compare_exudyn.md`` to ``--out`` (default
``benchmarks/results``) and prints the Markdown. Without Exudyn (``pip install ".[bench]"``)
only the ancf2d side is run. ``--profile`` adds where a Newton iteration of the ancf2d solve
(n = 16, 10 load steps) spends its time, and a cProfile top list.
"""

import argparse
import cProfile
import io
import pstats
import sys
import tempfile
import time
import types
import warnings
from pathlib import Path

import numpy as np

from ancf2d.build import build_static
from ancf2d.kernel import ElasticKernel
from ancf2d.laws import ThinBeam
from ancf2d.references import elastica_reissner
from ancf2d.results import write_json_atomic
from ancf2d.run import run_scene
from ancf2d.scene import load_scene
from ancf2d.solvers.static import StaticProblem

LENGTH, HEIGHT, THICKNESS, YOUNG, POISSON = 0.5, 0.05, 0.01, 2.0e6, 0.3
EA = YOUNG * THICKNESS * HEIGHT
EI = YOUNG * THICKNESS * HEIGHT**3 / 12.0
P_LOAD = 10.0
FORCE = P_LOAD * EI / LENGTH**2
TOLERANCE = 1e-10
DENSITY = 1000.0  # any: statics

SCENE = f"""\
title = "Cantilever under a dead tip load, 1222, p = {P_LOAD:g}"
[mesh]
element = "1222"
line = {{ length = {LENGTH!r}, n = 4, height = {HEIGHT!r} }}
[material]
E = {YOUNG!r}
nu = {POISSON!r}
thickness = {THICKNESS!r}
[[support]]
on = "left"
fix = "clamp"
[[load]]
at = [{LENGTH!r}, 0.0]
force = [0.0, {-FORCE!r}]
[analysis]
type = "static"
load_steps = 10
tolerance = {TOLERANCE!r}
[probes]
tip = [{LENGTH!r}, 0.0]
"""

# Exudyn's quadrature (Gauss points) for the axial and the bending work, by
# useReducedOrderIntegration (the documentation of ObjectANCFCable2D); 2 uses 3 Lobatto points
# for the axial work, which the matched ancf2d kernel does not reproduce.
EXUDYN_POINTS = {0: (5, 3), 1: (4, 2)}


def best_of(function, repeat):
    """Smallest wall time of ``repeat`` calls and the last call's value."""
    best, value = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return best, value


# -- ancf2d ------------------------------------------------------------------------------------
def ancf2d_scene(path, n, steps):
    return load_scene(path, [(["mesh", "line", "n"], n), (["analysis", "load_steps"], steps)])


class SumKernel:
    """Force and tangent of several kernels on the same coordinates (split quadrature)."""

    def __init__(self, kernels):
        self.kernels = kernels

    def force(self, u):
        return sum(k.force(u) for k in self.kernels)

    def force_and_tangent(self, u):
        parts = [k.force_and_tangent(u) for k in self.kernels]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)

    def tangent(self, u):
        return self.force_and_tangent(u)[1]

    def force_and_magnitude(self, u):
        parts = [k.force_and_magnitude(u) for k in self.kernels]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)

    def reduced_pattern(self, elimination):
        return self.kernels[0].reduced_pattern(elimination)  # same mesh and DOF: same pattern

    def tangent_data(self, u):
        parts = [k.tangent_data(u) for k in self.kernels]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)


def split_quadrature_model(model, axial_points, bending_points):
    """A stand-in for ``model`` whose kernel integrates ½EAε² and ½EIκ² with their own
    number of Gauss points (as Exudyn's ANCFCable2D does)."""
    from skfem import CellBasis

    ea = model.material.young * model.section_area
    ei = model.material.young * model.material.thickness * model.section_height**3 / 12.0

    def kernel(points, law):
        basis = CellBasis(model.mesh, model.family.make_scalar(), intorder=2 * points - 1)
        assert np.array_equal(basis.element_dofs, model.basis.element_dofs)
        fields = [b[0] for b in basis.basis]
        d = np.stack([np.stack([f.grad[0], f.hess[0, 0]], axis=-1) for f in fields], axis=-1)
        return ElasticKernel(d, basis.dx, basis.element_dofs.T, basis.N, law)

    split = SumKernel([kernel(axial_points, ThinBeam(ea, 0.0)),
                       kernel(bending_points, ThinBeam(0.0, ei))])
    return types.SimpleNamespace(kernel=split, n=model.n, mesh=model.mesh)


def tip_displacement(model, names, points, u):
    return model.displacements(u, points)[names.index("tip")]


def run_ancf2d(path, n, steps, repeat, matched_points=None):
    """Solve with ancf2d: the results of ``run_scene`` and the best time of the solve alone."""
    scene = ancf2d_scene(path, n, steps)
    results = run_scene(scene)  # the public path (also the warm-up)
    model, elimination, force, (names, points) = build_static(scene)
    a = scene.analysis

    def solve(on=model):
        problem = StaticProblem(on, elimination, force, load_steps=a.load_steps,
                                tolerance=a.tolerance, max_iterations=a.max_iterations)
        return problem.solve(), problem.stats

    seconds, (u, stats) = best_of(solve, repeat)
    out = {"dofs": int(model.n), "free_dofs": int(elimination.T.shape[1]),
           "tip": [float(v) for v in results["probes"]["tip"]["displacement"]],
           "tip_rerun": [float(v) for v in tip_displacement(model, names, points, u)],
           "newton_iterations": stats.newton_iterations, "load_steps_done": stats.load_steps,
           "cutbacks": stats.cutbacks, "results_wall_time_s": results["stats"]["wall_time_s"],
           "solve_s": seconds}
    if matched_points is not None:
        split = split_quadrature_model(model, *matched_points)
        u_m, stats_m = solve(split)
        out["matched"] = {"points": list(matched_points),
                          "tip": [float(v) for v in tip_displacement(model, names, points, u_m)],
                          "newton_iterations": stats_m.newton_iterations}
    return out


# -- Exudyn ------------------------------------------------------------------------------------
def import_exudyn():
    try:
        import exudyn
    except ImportError:
        return None
    return exudyn


def _set(obj, names, value):
    """Set the first of the dotted attribute paths that exists (Exudyn renamed settings)."""
    for name in names:
        *head, last = name.split(".")
        target = obj
        try:
            for part in head:
                target = getattr(target, part)
            if hasattr(target, last):
                setattr(target, last, value)
                return
        except AttributeError:
            continue
    raise AttributeError(f"none of {names} in {type(obj).__name__}")


def _cable(eii, **kwargs):
    """ObjectANCFCable2D with the current parameter names, or the older physics* ones."""
    try:
        return eii.ObjectANCFCable2D(**kwargs)
    except TypeError:
        old = {"length": "physicsLength", "massPerLength": "physicsMassPerLength",
               "bendingStiffness": "physicsBendingStiffness",
               "axialStiffness": "physicsAxialStiffness"}
        return eii.ObjectANCFCable2D(**{old.get(k, k): v for k, v in kwargs.items()})


def build_exudyn(exu, n, steps, integration):
    """The cantilever as n ANCFCable2D elements, clamped by CoordinateConstraints on x, y and
    the slope's y component of the first node; a LoadForceVector at the last node."""
    import exudyn.itemInterface as eii

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = [mbs.AddNode(eii.NodePoint2DSlope1(referenceCoordinates=[LENGTH * i / n, 0.0,
                                                                      1.0, 0.0]))
             for i in range(n + 1)]
    for i in range(n):
        mbs.AddObject(_cable(eii, nodeNumbers=[nodes[i], nodes[i + 1]], length=LENGTH / n,
                             massPerLength=DENSITY * THICKNESS * HEIGHT,
                             bendingStiffness=EI, axialStiffness=EA,
                             useReducedOrderIntegration=integration))
    ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    ground_marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for coordinate in (0, 1, 3):  # x, y, slope_y of node 0
        marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[0],
                                                        coordinate=coordinate))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[ground_marker, marker]))
    tip = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=nodes[-1]))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=tip, loadVector=[0.0, -FORCE, 0.0]))
    mbs.Assemble()

    settings = exu.SimulationSettings()
    _set(settings, ["solution.file.write", "solutionSettings.writeSolutionToFile"], False)
    _set(settings, ["show.computationTime", "displayComputationTime"], False)
    settings.staticSolver.numberOfLoadSteps = steps
    settings.staticSolver.newton.relativeTolerance = TOLERANCE
    settings.staticSolver.newton.absoluteTolerance = TOLERANCE
    settings.staticSolver.verboseMode = 0
    return sc, mbs, nodes, settings


LINEAR_SOLVERS = ("EXUdense", "EigenSparse")  # Exudyn's default and its sparse LU


def run_exudyn(exu, n, steps, repeat, integration):
    """Solve with Exudyn, once per linear solver: tip, Newton counts, best solve time.

    Newton's relative tolerance is 1e-10; where Exudyn's residual (absolute coordinates) cannot
    reach it (round-off, n = 64 with 10 steps) the solve is repeated with 1e-9 and the row says
    so."""
    out = {"ode2_coordinates": 4 * (n + 1), "constraints": 3}
    for name in LINEAR_SOLVERS:
        for rtol in (TOLERANCE, 10 * TOLERANCE):
            sc, mbs, nodes, settings = build_exudyn(exu, n, steps, integration)
            settings.staticSolver.newton.relativeTolerance = rtol
            _set(settings, ["linearSolver.solverType", "linearSolverType"],
                 getattr(exu.LinearSolverType, name))

            def solve(mbs=mbs, settings=settings):
                if not exu.SolveStatic(mbs, settings):  # recent versions raise instead
                    raise RuntimeError("SolveStatic returned False")
                return mbs.sys["staticSolver"].it

            console = getattr(exu, "SetWriteToConsole", lambda flag: None)
            console(False)  # hide the failure banner of a too tight tolerance
            try:
                solve()  # warm-up
                ok = True
            except Exception:  # exudyn.SolverError, or ValueError in older versions
                ok = False
            finally:
                console(True)
            if ok:
                break
        else:
            raise RuntimeError(f"Exudyn SolveStatic failed (n = {n}, {steps} steps, {name})")
        seconds, it = best_of(solve, repeat)
        tip = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Displacement)
        out[name] = {"tip": [float(tip[0]), float(tip[1])], "relative_tolerance": rtol,
                     "newton_iterations": int(it.newtonStepsCount),
                     "jacobians": int(it.newtonJacobiCount),
                     "load_steps_done": int(it.currentStepIndex) - 1, "solve_s": seconds}
        del sc
    best = min(LINEAR_SOLVERS, key=lambda k: out[k]["solve_s"])
    out.update({k: out["EigenSparse"][k] for k in ("tip", "newton_iterations", "jacobians",
                                                    "load_steps_done", "relative_tolerance")})
    out["best_linear_solver"] = best
    out["solve_s"] = out[best]["solve_s"]
    return out


# -- report ------------------------------------------------------------------------------------
def reference_tip():
    ref = elastica_reissner(P_LOAD, beta_a=HEIGHT**2 / (12.0 * LENGTH**2), beta_s=0.0)
    return [-ref.delta_H_over_L * LENGTH, -ref.delta_V_over_L * LENGTH]


def markdown(rows, meta):
    ref = meta["reference_tip"]
    have_exu = meta["exudyn"] is not None
    head = (f"Cantilever, p = {P_LOAD:g} (P = {FORCE:.6g} N), EA = {EA:g} N, EI = {EI:.7g} N m², "
            f"tolerance {TOLERANCE:g}; extensible elastica: ux = {ref[0]:.10f} m, "
            f"uy = {ref[1]:.10f} m.")
    if have_exu:
        head += (f" Exudyn {meta['exudyn']} ANCFCable2D, useReducedOrderIntegration = "
                 f"{meta['integration']}.")
    lines = [head, "", "**Tip displacement** (m; " + ("Δ = ancf2d − Exudyn; " if have_exu else "")
             + "ref = elastica)", ""]
    if have_exu:
        lines += ["| steps | n | uy ancf2d | uy Exudyn | ux ancf2d | ux Exudyn | Δuy | Δux | "
                  "Δ matched | uy−ref ancf2d | uy−ref Exudyn | ux−ref ancf2d | ux−ref Exudyn |",
                  "|---" * 13 + "|"]
    else:
        lines += ["| steps | n | uy ancf2d | ux ancf2d | uy−ref | ux−ref |", "|---" * 6 + "|"]
    for r in rows:
        ua = r["ancf2d"]["tip"]
        if not have_exu:
            lines.append(f"| {r['steps']} | {r['n']} | {ua[1]:.10f} | {ua[0]:.10f} | "
                         f"{ua[1] - ref[1]:.2e} | {ua[0] - ref[0]:.2e} |")
            continue
        ue = r["exudyn"]["tip"]
        matched = r["ancf2d"].get("matched")
        dm = (f"{max(abs(matched['tip'][0] - ue[0]), abs(matched['tip'][1] - ue[1])):.1e}"
              if matched else "–")
        lines.append(f"| {r['steps']} | {r['n']} | {ua[1]:.10f} | {ue[1]:.10f} | {ua[0]:.10f} | "
                     f"{ue[0]:.10f} | {ua[1] - ue[1]:.2e} | {ua[0] - ue[0]:.2e} | {dm} | "
                     f"{ua[1] - ref[1]:.2e} | {ue[1] - ref[1]:.2e} | {ua[0] - ref[0]:.2e} | "
                     f"{ue[0] - ref[0]:.2e} |")
    lines += ["", f"**Solver** (best of {meta['repeat']} solves of a built system, ms; Newton = "
              "iterations over all load steps)", ""]
    if have_exu:
        lines += ["| steps | n | unknowns ancf2d / Exudyn | Newton ancf2d | Newton Exudyn | "
                  "t ancf2d | t Exudyn dense | t Exudyn sparse | t_ancf2d / t_Exudyn |",
                  "|---" * 9 + "|"]
    else:
        lines += ["| steps | n | unknowns | Newton | t ancf2d |", "|---" * 5 + "|"]
    loosened = False
    for r in rows:
        a = r["ancf2d"]
        if not have_exu:
            lines.append(f"| {r['steps']} | {r['n']} | {a['free_dofs']} | "
                         f"{a['newton_iterations']} | {1e3 * a['solve_s']:.2f} |")
            continue
        e = r["exudyn"]
        mark = ""
        if any(e[k]["relative_tolerance"] > TOLERANCE for k in LINEAR_SOLVERS):
            mark, loosened = "†", True
        lines.append(f"| {r['steps']} | {r['n']} | {a['free_dofs']} / "
                     f"{e['ode2_coordinates'] + e['constraints']} | {a['newton_iterations']} | "
                     f"{e['newton_iterations']}{mark} | {1e3 * a['solve_s']:.2f} | "
                     f"{1e3 * e['EXUdense']['solve_s']:.2f} | "
                     f"{1e3 * e['EigenSparse']['solve_s']:.2f} | {r['time_ratio']:.1f} |")
    if have_exu:
        lines += ["", "Δ matched: max |Δ| with ancf2d integrating the axial and the bending work "
                  "with Exudyn's numbers of Gauss points. t_ancf2d / t_Exudyn against the faster "
                  "of Exudyn's linear solvers (EXUdense, its default, or EigenSparse). Exudyn's "
                  "unknowns include 3 Lagrange multipliers of the clamp."]
        if loosened:
            lines.append("† Exudyn's Newton could not reach the relative tolerance 1e-10 "
                         "(round-off of its residual in absolute coordinates); solved with 1e-9.")
    return "\n".join(lines)


# -- profile -----------------------------------------------------------------------------------
class Timed:
    """Wrap a callable and add its wall time to ``totals[name]``."""

    def __init__(self, function, name, totals):
        self.function, self.name, self.totals = function, name, totals

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.totals[self.name] = self.totals.get(self.name, 0.0) + time.perf_counter() - start


def profile(path, n=16, steps=10, repeat=20):
    """Where a Newton iteration of the ancf2d solve spends its time (n = 16, 10 load steps).

    The parts are timed in place during ``repeat`` solves (the quickest of 5 passes) by
    wrapping the law, the kernel, the reduction Tᵀ K T and the LU factorisation and solve
    (about 1 µs of overhead per wrapped call); the rest of the solve time is the Newton loop
    itself (residual products, norms, Python). Then a cProfile of the same solves lists the
    top functions by own time."""
    import scipy.sparse.linalg as spla

    scene = ancf2d_scene(path, n, steps)
    model, elimination, force, _ = build_static(scene)
    a = scene.analysis

    def solve():
        problem = StaticProblem(model, elimination, force, load_steps=a.load_steps,
                                tolerance=a.tolerance, max_iterations=a.max_iterations)
        problem.solve()
        return problem.stats

    solve()
    plain, stats = best_of(solve, repeat)
    totals = {}
    kernel, law = model.kernel, model.kernel.law

    class TimedLaw:  # the law is a frozen dataclass: wrap it instead of patching it
        def __init__(self):
            self.second = Timed(law.second, "law", totals)

        def __getattr__(self, name):
            return getattr(law, name)

    class TimedLU:
        def __init__(self, lu):
            self.solve = Timed(lu.solve, "lu solve", totals)

    splu = spla.splu
    saved = (kernel.law, kernel.force_and_tangent, elimination.reduce_matrix)
    object.__setattr__(kernel, "law", TimedLaw())
    kernel.force_and_tangent = Timed(kernel.force_and_tangent, "kernel", totals)
    object.__setattr__(elimination, "reduce_matrix",  # a frozen dataclass: set it anyway
                       Timed(elimination.reduce_matrix, "reduce", totals))
    spla.splu = Timed(lambda m: TimedLU(splu(m)), "splu", totals)
    try:
        best = (np.inf, None, 0)
        for _ in range(5):  # the quietest of 5 passes (other processes share the cores)
            totals.clear()
            start = time.perf_counter()
            iterations = sum(solve().newton_iterations for _ in range(repeat))
            elapsed = time.perf_counter() - start
            if elapsed < best[0]:
                best = (elapsed, dict(totals), iterations)
        wrapped, totals, iterations = best
    finally:
        spla.splu = splu
        object.__setattr__(kernel, "law", saved[0])
        del kernel.force_and_tangent
        object.__delattr__(elimination, "reduce_matrix")
    parts = [("law: ThinBeam.second (ε, κ and their 1st, 2nd derivatives)", totals["law"]),
             ("kernel rest: gather, einsum, matmul, bincount, csr_matrix",
              totals["kernel"] - totals["law"]),
             ("Tᵀ K T: elimination.reduce_matrix (2 sparse products, tocsc)", totals["reduce"]),
             ("splu (SuperLU factorisation, COLAMD)", totals["splu"]),
             ("LU solve", totals["lu solve"])]
    parts.append(("Newton loop rest: Tᵀ(Q − λQₑ), expand, norms, Python",
                  wrapped - sum(v for _, v in parts)))
    out = io.StringIO()
    out.write(f"\n\n**Profile of ancf2d**, n = {n}, {steps} load steps "
              f"({elimination.T.shape[1]} unknowns, {model.mesh.t.shape[1] * 5} quadrature "
              f"points): {1e3 * plain:.2f} ms per solve, {stats.newton_iterations} Newton "
              f"iterations, {1e6 * plain / stats.newton_iterations:.0f} µs per iteration "
              f"(timed in place: {1e6 * wrapped / iterations:.0f} µs)\n\n")
    out.write("| part of a Newton iteration | µs | share |\n|---|---|---|\n")
    for name, value in parts:
        out.write(f"| {name} | {1e6 * value / iterations:.0f} | {value / wrapped:.0%} |\n")

    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(repeat):
        solve()
    profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(12)
    body = [line for line in text.getvalue().splitlines()[6:] if line.strip()]
    out.write(f"\ncProfile, {repeat} solves, top functions by own time:\n\n```\n")
    out.write("\n".join(body) + "\n```\n")
    return out.getvalue()


# -- main --------------------------------------------------------------------------------------
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[4, 8, 16, 32, 64])
    parser.add_argument("--steps", type=int, nargs="+", default=[10, 1])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--integration", type=int, choices=[0, 1], default=0,
                        help="Exudyn useReducedOrderIntegration (default 0, its default)")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    parser.add_argument("--profile", action="store_true",
                        help="also profile the ancf2d solve, n = 16, 10 load steps")
    args = parser.parse_args(argv)

    exu = import_exudyn()
    if exu is None:
        print("Exudyn is not installed (pip install 'ancf2d[bench]' or pip install exudyn): "
              "running the ancf2d side only.", file=sys.stderr)
    version = None
    if exu is not None:
        version = getattr(exu, "__version__", None)
        if version is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                version = exu.GetVersionString()

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cantilever.toml"
        path.write_text(SCENE)
        for steps in args.steps:
            for n in args.n:
                row = {"n": n, "steps": steps,
                       "ancf2d": run_ancf2d(path, n, steps, args.repeat,
                                            EXUDYN_POINTS[args.integration] if exu else None)}
                if exu is not None:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", DeprecationWarning)
                        row["exudyn"] = run_exudyn(exu, n, steps, args.repeat,
                                                   args.integration)
                    row["time_ratio"] = row["ancf2d"]["solve_s"] / row["exudyn"]["solve_s"]
                rows.append(row)
        profile_text = profile(path) if args.profile else ""

    meta = {"length": LENGTH, "height": HEIGHT, "thickness": THICKNESS, "E": YOUNG,
            "EA": EA, "EI": EI, "p": P_LOAD, "force": FORCE, "tolerance": TOLERANCE,
            "integration": args.integration, "repeat": args.repeat, "exudyn": version,
            "reference_tip": reference_tip()}
    text = markdown(rows, meta) + profile_text
    args.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(args.out / "compare_exudyn.json", {"meta": meta, "rows": rows})
    (args.out / "compare_exudyn.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
