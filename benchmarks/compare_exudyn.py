"""Side-by-side statics and dynamics of the 1222 beam in ancf2d and Exudyn's ANCFCable2D.

**Statics.** The paper's beam (L = 0.5 m, h = 0.05 m, b = 0.01 m, E = 2e6 Pa: EA = 1000 N,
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

**Dynamics.** The flexible pendulum of docs/paper_notes.md (L = 0.5 m, h = 0.1 m, b = 0.01 m,
E = 2e5 Pa, ν = 0.3, ρ = 7800 kg/m³: EA = 200 N, EI = 0.1667 N m², ρbh = 7.8 kg/m) as a 1222
beam, pinned
at x = 0 (position held, slope free), released horizontal from rest under gravity (-9.81 y),
generalized-α with the same ρ∞ (``--rho-inf``, 0.9) and Newton tolerance (``--dyn-tolerance``,
1e-8 relative) in both codes, t = 0 … 1 s, for the ``--cases`` N:DT (default 16:1e-3, then
16:5e-4, 16:2e-3, 8:1e-3, 32:1e-3). ancf2d: the scene TOML through ``run_scene`` (its
``stats.wall_time_s``), then ``DynamicProblem.solve()`` of problems built beforehand as
``ancf2d.problem_from_scene`` builds them. Exudyn: ``ObjectANCFCable2D`` elements on
``NodePoint2DSlope1`` nodes, ``CoordinateConstraint`` s on x and y of the first node,
``LoadMassProportional`` on a ``MarkerBodyMass`` per element, ``exu.SolveDynamic`` with
``DynamicSolverType.GeneralizedAlpha`` (otherwise its default settings: index-3 constraints,
modified Newton) of the assembled system, with EXUdense and EigenSparse. Best of
``--dyn-repeat`` solves, interleaved between the codes. Reported: the tip position at 1 s in
both, their difference, Newton iterations and Jacobians, the times and their ratio.

Usage::

    python benchmarks/compare_exudyn.py [--part static dynamic] [--n 4 8 16 32 64]
        [--steps 10 1] [--repeat 5] [--integration 0|1] [--cases 16:1e-3 ...]
        [--dyn-repeat 3] [--rho-inf 0.9] [--dyn-tolerance 1e-8] [--out DIR] [--profile]

Writes ``compare_exudyn.json`` and ``compare_exudyn.md`` to ``--out`` (default
``benchmarks/results``) and prints the Markdown. Without Exudyn (``pip install ".[bench]"``)
only the ancf2d side is run. ``--profile`` adds where the ancf2d solves spend their time: a
Newton iteration of the static solve (n = 16, 10 load steps), and the dynamic solve of the first
case (parts timed in place, microbenchmarks, a leaner prototype of the step loop, cProfile).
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

from ancf2d import problem_from_scene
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


def built_static(scene):
    """Model, elimination, load, probes and solver settings of a static scene, from the
    front door (:func:`ancf2d.problem_from_scene`), for timing solves of fresh solvers."""
    problem = problem_from_scene(scene)
    return (problem.model, problem.elimination, problem.external_force,
            (problem.probe_names, problem.probe_points), problem.solver)


def tip_displacement(model, names, points, u):
    return model.displacements(u, points)[names.index("tip")]


def run_ancf2d(path, n, steps, repeat, matched_points=None):
    """Solve with ancf2d: the results of ``run_scene`` and the best time of the solve alone."""
    scene = ancf2d_scene(path, n, steps)
    results = run_scene(scene)  # the public path (also the warm-up)
    model, elimination, force, (names, points), a = built_static(scene)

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
        u_m, iterations = solve_split(split, elimination, force, a.load_steps, a.tolerance)
        out["matched"] = {"points": list(matched_points),
                          "tip": [float(v) for v in tip_displacement(model, names, points, u_m)],
                          "newton_iterations": iterations}
    return out


def solve_split(split, elimination, force, load_steps, tolerance, max_iterations=25):
    """Newton with equal load steps on the split-quadrature stand-in (its kernel is a sum of
    two, which the compiled solver does not take): the check that the codes then agree."""
    import scipy.sparse.linalg as spla

    z = np.zeros(elimination.T.shape[1])
    reduced_load = elimination.reduce_vector(force)
    scale = np.linalg.norm(reduced_load)
    iterations = 0
    for step in range(1, load_steps + 1):
        load_factor = step / load_steps
        step_norm = np.inf
        for _ in range(max_iterations):
            q, k = split.kernel.force_and_tangent(elimination.expand(z))
            residual = elimination.reduce_vector(q - load_factor * force)
            # the residual's tolerance, or an increment at the coordinates' round-off
            if (np.linalg.norm(residual) <= tolerance * scale
                    or step_norm <= 1e3 * np.finfo(float).eps * (np.linalg.norm(z) + 1.0)):
                break
            step = spla.spsolve(elimination.reduce_matrix(k.tocsc()), residual)
            step_norm = np.linalg.norm(step)
            z = z - step
            iterations += 1
        else:
            raise RuntimeError(f"split-quadrature Newton failed at load factor {load_factor}")
    return elimination.expand(z), iterations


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
            self.totals[self.name + " calls"] = self.totals.get(self.name + " calls", 0) + 1


def profile(path, n=16, steps=10, repeat=20):
    """Where the ancf2d static solve spends its time (n = 16, 10 load steps).

    The solve is split into the compiled Newton iterations (``newton.static_newton``, the
    Newton core, one call per load step) and the rest (load stepping, set-up) over ``repeat`` solves
    (the quickest of 5 passes); the compiled pieces are then timed one by one from Python at
    the solution (an upper bound: each call also pays numba's dispatch of its arguments). Then
    a cProfile of the same solves lists the top functions by own time."""
    from ancf2d.kernel import element_loop
    from ancf2d.solvers import newton as core

    scene = ancf2d_scene(path, n, steps)
    model, elimination, force, _, a = built_static(scene)
    kernel = model.kernel
    pattern = kernel.reduced_pattern(elimination)
    problems = []

    def solve():
        problem = StaticProblem(model, elimination, force, load_steps=a.load_steps,
                                tolerance=a.tolerance, max_iterations=a.max_iterations)
        u = problem.solve()
        problems.append(problem)
        return problem.stats, u

    solve()
    plain, (stats, u) = best_of(solve, repeat)
    totals = {}
    newton = core.static_newton
    core.static_newton = Timed(newton, "newton", totals)
    try:
        best = (np.inf, None, 0)
        for _ in range(5):  # the quietest of 5 passes (other processes share the cores)
            totals.clear()
            start = time.perf_counter()
            iterations = sum(solve()[0].newton_iterations for _ in range(repeat))
            elapsed = time.perf_counter() - start
            if elapsed < best[0]:
                best = (elapsed, dict(totals), iterations)
        wrapped, totals, iterations = best
    finally:
        core.static_newton = newton

    # the compiled pieces at the solution, called from Python
    arrays = problems[-1]._arrays
    kernel_arrays, reduction, _ = arrays
    d, w, elements, law, parameters, scatter, tangent = kernel_arrays[:7]
    z = elimination.restrict(u)
    residual = np.empty(len(z))
    none = np.zeros(1)

    equation = core.static_equation(force, 1.0)

    def residual_call():
        core.residual_and_floor(kernel_arrays, reduction, equation, z, residual, residual)

    def assemble():
        tangent[:] = 0.0
        element_loop(d, w, elements, u, law, parameters, True, np.zeros(model.n), none, scatter,
                     tangent)

    assemble()
    factors = pattern.factorize(pattern.reduce(tangent))
    micro = {"residual and its round-off floor (expand, element loop, Tᵀ)":
             (_min_time(residual_call, 2000), stats.newton_iterations + stats.load_steps),
             "tangent assembly (element loop with tangent)":
             (_min_time(assemble, 1000), stats.newton_iterations),
             f"reduction + {pattern.kind} factorisation":
             (_min_time(lambda: pattern.factorize(pattern.reduce(tangent)), 1000),
              stats.newton_iterations),
             f"{pattern.kind} solve": (_min_time(lambda: factors.solve(residual), 2000),
                                       stats.newton_iterations)}
    compiled = totals.get("newton", 0.0) / repeat
    per_solve = wrapped / repeat
    out = io.StringIO()
    out.write(f"\n\n**Profile of the ancf2d static solve**, n = {n}, {steps} load steps "
              f"({elimination.T.shape[1]} unknowns, {model.mesh.t.shape[1] * 5} quadrature "
              f"points): {1e3 * plain:.3f} ms per solve, {stats.newton_iterations} Newton "
              f"iterations, {1e6 * plain / stats.newton_iterations:.1f} µs per iteration\n\n")
    out.write("| part of a solve | ms | share |\n|---|---|---|\n")
    out.write(f"| compiled Newton iterations (newton.static_newton, one call per load step) | "
              f"{1e3 * compiled:.3f} | {compiled / per_solve:.0%} |\n")
    out.write(f"| Python: load stepping, set-up | {1e3 * (per_solve - compiled):.3f} | "
              f"{(per_solve - compiled) / per_solve:.0%} |\n")
    out.write("\nThe compiled pieces called one by one from Python (each call also pays "
              "numba's dispatch), times their counts in a solve:\n\n"
              "| piece | calls per solve | µs per call | ms per solve |\n|---|---|---|---|\n")
    for name, (seconds, count) in micro.items():
        out.write(f"| {name} | {count} | {1e6 * seconds:.2f} | {1e3 * seconds * count:.3f} |\n")

    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(repeat):
        solve()
    profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(8)
    body = [line for line in text.getvalue().splitlines()[6:] if line.strip()]
    out.write(f"\ncProfile, {repeat} solves, top functions by own time:\n\n```\n")
    out.write("\n".join(body) + "\n```\n")
    return out.getvalue()


# -- dynamics: the flexible pendulum -----------------------------------------------------------
P_LENGTH, P_HEIGHT, P_THICKNESS, P_YOUNG, P_POISSON, P_DENSITY = 0.5, 0.1, 0.01, 2.0e5, 0.3, 7800.0
P_GRAVITY = 9.81
P_EA = P_YOUNG * P_THICKNESS * P_HEIGHT
P_EI = P_YOUNG * P_THICKNESS * P_HEIGHT**3 / 12.0
P_MASS_PER_LENGTH = P_DENSITY * P_THICKNESS * P_HEIGHT
T_END = 1.0
DYNAMIC_CASES = ((16, 1e-3), (16, 5e-4), (16, 2e-3), (8, 1e-3), (32, 1e-3))  # (n, dt); first: main

PENDULUM = f"""\
title = "Flexible pendulum, 1222 beam, released horizontal from rest"
[mesh]
element = "1222"
line = {{ length = {P_LENGTH!r}, n = 16, height = {P_HEIGHT!r} }}
[material]
E = {P_YOUNG!r}
nu = {P_POISSON!r}
thickness = {P_THICKNESS!r}
density = {P_DENSITY!r}
[[support]]
at = [0.0, 0.0]
fix = "pin"
[[load]]
gravity = [0.0, {-P_GRAVITY!r}]
[analysis]
type = "dynamic"
integrator = "generalized-alpha"
t_end = {T_END!r}
dt = 1e-3
rho_inf = 0.9
tolerance = 1e-8
[probes]
tip = [{P_LENGTH!r}, 0.0]
"""


def pendulum_scene(path, n, dt, rho_inf, tolerance):
    return load_scene(path, [(["mesh", "line", "n"], n), (["analysis", "dt"], dt),
                             (["analysis", "rho_inf"], rho_inf),
                             (["analysis", "tolerance"], tolerance)])


def dynamic_problem(scene, output_dt=None):
    """A built DynamicProblem of a scene (from ancf2d.problem_from_scene); and the model,
    the probes."""
    if output_dt is not None:
        scene = scene.replace("analysis.output_dt", output_dt)
    problem = problem_from_scene(scene)
    return problem.solver, problem.model, (problem.probe_names, problem.probe_points)


def tip_position(model, probes, u):
    names, points = probes
    point = points[names.index("tip")]
    return [float(v) for v in point + model.displacements(u, [point])[0]]


class AncfPendulum:
    """The ancf2d side of one case: the public run_scene call, then timed solves of built
    problems (a fresh DynamicProblem per solve; its construction is not timed)."""

    def __init__(self, path, n, dt, rho_inf, tolerance):
        self.scene = pendulum_scene(path, n, dt, rho_inf, tolerance)
        start = time.perf_counter()
        results = run_scene(self.scene)  # the public path (also the warm-up)
        run_scene_s = time.perf_counter() - start
        tip = results["probes"]["tip"]
        assert abs(tip["t"][-1] - T_END) < 1e-12
        self.out = {"tip": tip["position"][-1], "run_scene_s": run_scene_s,
                    "results_wall_time_s": results["stats"]["wall_time_s"],
                    "newton_iterations": results["stats"]["newton_iterations"],
                    "jacobians": results["stats"]["jacobian_evaluations"],
                    "force_evaluations": results["stats"]["force_evaluations"],
                    "steps": results["stats"]["steps"], "dofs": results["dofs"],
                    "constraint_residual": results["stats"]["constraint_residual"],
                    "solve_s": np.inf, "cpu_s": np.inf}

    def solve(self):
        problem, model, probes = dynamic_problem(self.scene)
        start, cpu = time.perf_counter(), time.process_time()
        trajectory = problem.solve()
        seconds = time.perf_counter() - start
        self.out["solve_s"] = min(self.out["solve_s"], seconds)
        self.out["cpu_s"] = min(self.out["cpu_s"], time.process_time() - cpu)
        self.out["free_dofs"] = int(problem.mass.shape[0])
        self.out["tip_rerun"] = tip_position(model, probes, trajectory.displacement[-1])
        return seconds


def build_exudyn_pendulum(exu, n, dt, rho_inf, tolerance, linear_solver):
    """The pendulum as n ANCFCable2D elements: pinned by CoordinateConstraints on x and y of the
    first node (slope free), gravity by a LoadMassProportional on a MarkerBodyMass of every
    element; generalized-α settings at Exudyn's defaults except the step, the spectral radius
    and the Newton tolerance."""
    import exudyn.itemInterface as eii

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = [mbs.AddNode(eii.NodePoint2DSlope1(referenceCoordinates=[P_LENGTH * i / n, 0.0,
                                                                      1.0, 0.0]))
             for i in range(n + 1)]
    for i in range(n):
        cable = mbs.AddObject(_cable(eii, nodeNumbers=[nodes[i], nodes[i + 1]],
                                     length=P_LENGTH / n, massPerLength=P_MASS_PER_LENGTH,
                                     bendingStiffness=P_EI, axialStiffness=P_EA))
        marker = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=cable))
        mbs.AddLoad(eii.LoadMassProportional(markerNumber=marker,
                                             loadVector=[0.0, -P_GRAVITY, 0.0]))
    ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    ground_marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for coordinate in (0, 1):  # x, y of node 0: a pin
        marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[0],
                                                        coordinate=coordinate))
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[ground_marker, marker]))
    mbs.Assemble()

    settings = exu.SimulationSettings()
    _set(settings, ["solution.file.write", "solutionSettings.writeSolutionToFile"], False)
    _set(settings, ["show.computationTime", "displayComputationTime"], False)
    ti = settings.timeIntegration
    ti.endTime = T_END
    ti.numberOfSteps = int(round(T_END / dt))
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.newton.relativeTolerance = tolerance
    _set(settings, ["linearSolver.solverType", "linearSolverType"],
         getattr(exu.LinearSolverType, linear_solver))
    return sc, mbs, nodes, settings


def exudyn_settings_used(exu):
    """The generalized-α and Newton settings of Exudyn's defaults that the comparison relies on."""
    s = exu.SimulationSettings().timeIntegration
    g, newton = s.generalizedAlpha, s.newton
    return {"useIndex2Constraints": bool(g.useIndex2Constraints), "useNewmark": bool(g.useNewmark),
            "computeInitialAccelerations": bool(g.computeInitialAccelerations),
            "useModifiedNewton": bool(newton.useModifiedNewton),
            "modifiedNewtonContractivity": newton.modifiedNewtonContractivity,
            "absoluteTolerance": newton.absoluteTolerance,
            "adaptInitialResidual": bool(newton.adaptInitialResidual),
            "maxIterations": newton.maxIterations, "adaptiveStep": bool(s.adaptiveStep),
            "reuseConstantMassMatrix": bool(s.reuseConstantMassMatrix)}


class ExudynPendulum:
    """The Exudyn side of one case for one linear solver; ``solve`` times exu.SolveDynamic of the
    assembled system (every call starts again from the initial state)."""

    def __init__(self, exu, n, dt, rho_inf, tolerance, linear_solver):
        self.exu = exu
        self.sc, self.mbs, self.nodes, self.settings = build_exudyn_pendulum(
            exu, n, dt, rho_inf, tolerance, linear_solver)
        self.out = {"linear_solver": linear_solver, "ode2_coordinates": 4 * (n + 1),
                    "constraints": 2, "solve_s": np.inf, "cpu_s": np.inf}
        self.solve()  # warm-up
        self.out["solve_s"] = self.out["cpu_s"] = np.inf

    def solve(self):
        exu = self.exu
        start, cpu = time.perf_counter(), time.process_time()
        ok = exu.SolveDynamic(self.mbs, self.settings,
                              solverType=exu.DynamicSolverType.GeneralizedAlpha)
        seconds = time.perf_counter() - start
        cpu = time.process_time() - cpu
        if not ok:
            raise RuntimeError("Exudyn SolveDynamic returned False")
        it = self.mbs.sys["dynamicSolver"].it
        tip = self.mbs.GetNodeOutput(self.nodes[-1], exu.OutputVariableType.Position)
        self.out.update({"tip": [float(tip[0]), float(tip[1])],
                         "newton_iterations": int(it.newtonStepsCount),
                         "jacobians": int(it.newtonJacobiCount),
                         "steps": int(it.currentStepIndex) - 1,
                         "rejected_modified_newton_steps": int(it.rejectedModifiedNewtonSteps),
                         "time": float(it.currentTime),
                         "solve_s": min(self.out["solve_s"], seconds),
                         "cpu_s": min(self.out["cpu_s"], cpu)})
        return seconds


def run_pendulum(exu, path, n, dt, rho_inf, tolerance, repeat):
    """One case in both codes; the timed solves are interleaved (ancf2d, Exudyn dense, Exudyn
    sparse, again ...) so that load from other processes hits both alike."""
    ancf = AncfPendulum(path, n, dt, rho_inf, tolerance)
    sides = [ancf]
    if exu is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            sides += [ExudynPendulum(exu, n, dt, rho_inf, tolerance, name)
                      for name in LINEAR_SOLVERS]
    for _ in range(repeat):
        for side in sides:
            side.solve()
    row = {"n": n, "dt": dt, "ancf2d": ancf.out}
    if exu is not None:
        exu_out = {name: side.out for name, side in zip(LINEAR_SOLVERS, sides[1:], strict=True)}
        best = min(LINEAR_SOLVERS, key=lambda k: exu_out[k]["solve_s"])
        exu_out.update({k: exu_out["EXUdense"][k] for k in
                        ("tip", "newton_iterations", "jacobians", "steps",
                         "rejected_modified_newton_steps", "ode2_coordinates", "constraints")})
        exu_out["best_linear_solver"] = best
        exu_out["solve_s"] = exu_out[best]["solve_s"]
        exu_out["cpu_s"] = exu_out[best]["cpu_s"]
        row["exudyn"] = exu_out
        row["tip_difference"] = [a - e for a, e in zip(ancf.out["tip"], exu_out["tip"],
                                                       strict=True)]
        row["time_ratio"] = ancf.out["solve_s"] / exu_out["solve_s"]
        row["cpu_ratio"] = ancf.out["cpu_s"] / exu_out["cpu_s"]
    return row


def dynamic_markdown(rows, meta):
    have_exu = meta["exudyn"] is not None
    lines = [f"**Flexible pendulum** (1222 beam, L = {P_LENGTH:g} m, h = {P_HEIGHT:g} m, "
             f"b = {P_THICKNESS:g} m, E = {P_YOUNG:g} Pa, ρ = {P_DENSITY:g} kg/m³: "
             f"EA = {P_EA:g} N, EI = {P_EI:.6g} N m², ρbh = {P_MASS_PER_LENGTH:g} kg/m), "
             "pinned at x = 0, released "
             f"horizontal from rest under gravity 9.81 m/s²; generalized-α, ρ∞ = "
             f"{meta['rho_inf']:g}, Newton tolerance {meta['tolerance']:g} (relative) in both, "
             f"t = 0 … {T_END:g} s. Tip position at t = {T_END:g} s, m; Newton = iterations over "
             f"all steps, Jacobians = tangent factorisations; times: best of {meta['repeat']} "
             "solves of a built system, ms.", ""]
    if have_exu:
        lines += ["| n | dt | x ancf2d | x Exudyn | y ancf2d | y Exudyn | Δx | Δy | "
                  "Newton ancf2d | Newton Exudyn | Jacobians ancf2d | Jacobians Exudyn | "
                  "t ancf2d | t run_scene | t Exudyn dense | t Exudyn sparse | "
                  "t_ancf2d / t_Exudyn | CPU ratio |", "|---" * 18 + "|"]
    else:
        lines += ["| n | dt | x ancf2d | y ancf2d | Newton | Jacobians | t ancf2d | "
                  "t run_scene |", "|---" * 8 + "|"]
    for r in rows:
        a = r["ancf2d"]
        common = (f"{1e3 * a['solve_s']:.1f} | {1e3 * a['results_wall_time_s']:.1f}")
        if not have_exu:
            lines.append(f"| {r['n']} | {r['dt']:g} | {a['tip'][0]:.8f} | {a['tip'][1]:.8f} | "
                         f"{a['newton_iterations']} | {a['jacobians']} | {common} |")
            continue
        e = r["exudyn"]
        d = r["tip_difference"]
        lines.append(f"| {r['n']} | {r['dt']:g} | {a['tip'][0]:.8f} | {e['tip'][0]:.8f} | "
                     f"{a['tip'][1]:.8f} | {e['tip'][1]:.8f} | {d[0]:.2e} | {d[1]:.2e} | "
                     f"{a['newton_iterations']} | {e['newton_iterations']} | {a['jacobians']} | "
                     f"{e['jacobians']} | {common} | {1e3 * e['EXUdense']['solve_s']:.1f} | "
                     f"{1e3 * e['EigenSparse']['solve_s']:.1f} | {r['time_ratio']:.2f} | "
                     f"{r['cpu_ratio']:.2f} |")
    lines += ["", "t ancf2d: `DynamicProblem.solve()` of a built problem (as "
              "`problem_from_scene` builds it); t run_scene: `stats.wall_time_s` of the "
              "`run_scene` call (the same solve, run first: it includes any remaining "
              "warm-up)."]
    if have_exu:
        lines[-1] += (" t Exudyn: `exu.SolveDynamic` of the assembled system with its default "
                      "dense LU (EXUdense) and with EigenSparse; the ratio is against the faster. "
                      "Exudyn's unknowns: 4 (n + 1) nodal coordinates + 2 Lagrange multipliers "
                      "(index-3 pin); ancf2d's: 4 (n + 1) − 2 (pin eliminated). CPU ratio: the "
                      "same ratio of process CPU times (best of the same solves), less sensitive "
                      "to other processes on the machine.")
    return "\n".join(lines)


def _min_time(function, number, repeat=7):
    """Smallest mean time of ``number`` calls over ``repeat`` rounds, s."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def dynamic_profile(path, n, dt, rho_inf, tolerance, repeat=3):
    """Where the ancf2d generalized-α solve of the pendulum spends its time.

    1. The solve split into the compiled step loop (``generalized_alpha.advance``, one call per
       output interval) and the rest (samples with energies and det F, set-up), in the
       quickest of ``repeat`` solves.
    2. Microbenchmarks of the compiled pieces at the final state, called from Python: the
       step residual, the tangent assembly, its reduction and band factorisation, the band
       solve; times the counts of the run (an upper bound: each call from Python also pays
       numba's dispatch).
    3. A cProfile top list."""
    from ancf2d.compiled.abi import ReducedMass
    from ancf2d.kernel import affine_residual_loop
    from ancf2d.kernel import assemble as assemble_forces
    from ancf2d.solvers import dynamic

    scene = pendulum_scene(path, n, dt, rho_inf, tolerance)
    problem, model, probes = dynamic_problem(scene)
    problem.solve()  # warm-up

    # 1. compiled loop against the rest
    best = (np.inf, None)
    advance = dynamic.advance_alpha
    for _ in range(repeat):
        problem, model, probes = dynamic_problem(scene)
        totals = {}
        dynamic.advance_alpha = Timed(advance, "advance", totals)
        try:
            start = time.perf_counter()
            trajectory = problem.solve()
            elapsed = time.perf_counter() - start
        finally:
            dynamic.advance_alpha = advance
        if elapsed < best[0]:
            best = (elapsed, dict(totals), problem, trajectory)
    wrapped, totals, problem, trajectory = best
    stats = problem.stats

    # 2. the compiled pieces at the final state
    kernel, elim, pattern = model.kernel, problem.elimination, problem._pattern
    u = trajectory.displacement[-1]
    z = elim.restrict(u)
    reduction, arrays = kernel.reduction(elim), kernel.element_arrays(tangent=True)
    mass = ReducedMass(problem.mass.indptr, problem.mass.indices, problem.mass.data,
                       problem._mass_data)
    increment, constant, out = np.full(len(z), 1e-4), np.zeros(len(z)), np.empty(len(z))
    tangent, force = arrays.tangent, reduction.force
    mass_factor = 1.0 / (0.25 * dt * dt)

    def residual():
        affine_residual_loop(arrays, reduction, mass, z, increment, 0.5, mass_factor, constant,
                             out)

    def assemble():
        assemble_forces(arrays, u, force, True, False)

    def factorize():
        return pattern.factorize(mass_factor * problem._mass_data + pattern.reduce(tangent))

    assemble()
    factors = factorize()
    micro = {
        "step residual (expand, element loop, reduce, mass product, norm)": (
            _min_time(residual, 2000), stats.force_evaluations),
        "tangent assembly (element loop with tangent)": (
            _min_time(assemble, 1000), stats.jacobian_evaluations),
        f"reduction + {pattern.kind} factorisation": (
            _min_time(factorize, 1000), stats.jacobian_evaluations),
        f"{pattern.kind} solve": (
            _min_time(lambda: factors.solve(out), 2000), stats.newton_iterations),
    }
    compiled = totals.get("advance", 0.0)
    work = sum(seconds * count for seconds, count in micro.values())
    iterations = stats.newton_iterations
    text = io.StringIO()
    text.write(f"\n\n**Profile of the ancf2d dynamic solve**, n = {n}, dt = {dt:g}, "
               f"{stats.steps} steps, {problem.mass.shape[0]} unknowns: {iterations} Newton "
               f"iterations, {stats.force_evaluations} residuals and "
               f"{stats.jacobian_evaluations} tangents; {1e3 * wrapped:.1f} ms "
               f"({1e6 * wrapped / iterations:.1f} µs per Newton iteration, "
               f"{1e6 * wrapped / stats.steps:.1f} µs per step)\n\n")
    text.write("| part | calls | ms | µs per Newton iteration | share |\n|---|---|---|---|---|\n")
    for name, calls, seconds in (
            ("compiled step loop (generalized_alpha.advance)", totals.get("advance calls", 0),
             compiled),
            ("Python: samples (energies, det F), set-up", None, wrapped - compiled)):
        text.write(f"| {name} | {calls if calls is not None else '–'} | {1e3 * seconds:.1f} | "
                   f"{1e6 * seconds / iterations:.2f} | {seconds / wrapped:.0%} |\n")
    text.write("\nThe compiled pieces called one by one from Python at the final state (each "
               "call also pays numba's dispatch of its arguments, a few µs, which the compiled "
               "loop does not), times the counts of the run:\n\n"
               "| piece | calls in the run | µs per call | ms in the run |\n|---|---|---|---|\n")
    for name, (seconds, count) in micro.items():
        text.write(f"| {name} | {count} | {1e6 * seconds:.2f} | {1e3 * seconds * count:.1f} |\n")
    text.write(f"| sum | | | {1e3 * work:.1f} |\n")

    # 3. cProfile
    problem, _, _ = dynamic_problem(scene)
    profiler = cProfile.Profile()
    profiler.enable()
    problem.solve()
    profiler.disable()
    listing = io.StringIO()
    pstats.Stats(profiler, stream=listing).sort_stats("tottime").print_stats(8)
    body = [line for line in listing.getvalue().splitlines()[6:] if line.strip()]
    text.write("\ncProfile of one solve, top functions by own time:\n\n```\n")
    text.write("\n".join(body) + "\n```\n")
    return text.getvalue(), {"solve_s": wrapped, "compiled_s": compiled,
                             "micro_s": {name: seconds for name, (seconds, _) in micro.items()}}


# -- main --------------------------------------------------------------------------------------
def parse_case(text):
    """``N:DT`` → (n, dt)."""
    try:
        n, dt = text.split(":")
        return int(n), float(dt)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected N:DT, e.g. 16:1e-3") from None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", nargs="+", choices=["static", "dynamic"],
                        default=["static", "dynamic"], help="which comparisons (default both)")
    parser.add_argument("--n", type=int, nargs="+", default=[4, 8, 16, 32, 64],
                        help="static: numbers of elements")
    parser.add_argument("--steps", type=int, nargs="+", default=[10, 1],
                        help="static: numbers of load steps")
    parser.add_argument("--repeat", type=int, default=5, help="static: timed solves per case")
    parser.add_argument("--integration", type=int, choices=[0, 1], default=0,
                        help="Exudyn useReducedOrderIntegration (default 0, its default)")
    parser.add_argument("--cases", type=parse_case, nargs="+", metavar="N:DT",
                        default=list(DYNAMIC_CASES),
                        help="dynamic: elements and time step of each row (default "
                             + " ".join(f"{n}:{dt:g}" for n, dt in DYNAMIC_CASES) + ")")
    parser.add_argument("--dyn-repeat", type=int, default=3,
                        help="dynamic: timed solves per case and code (default 3)")
    parser.add_argument("--rho-inf", type=float, default=0.9,
                        help="dynamic: generalized-alpha spectral radius, both codes (0.9)")
    parser.add_argument("--dyn-tolerance", type=float, default=1e-8,
                        help="dynamic: Newton relative tolerance, both codes (1e-8)")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    parser.add_argument("--profile", action="store_true",
                        help="also profile the ancf2d solves: static n = 16, 10 load steps; "
                             "dynamic: the first case")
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

    rows, dynamic_rows, texts, profiles = [], [], [], {}
    meta = {"length": LENGTH, "height": HEIGHT, "thickness": THICKNESS, "E": YOUNG,
            "EA": EA, "EI": EI, "p": P_LOAD, "force": FORCE, "tolerance": TOLERANCE,
            "integration": args.integration, "repeat": args.repeat, "exudyn": version,
            "reference_tip": reference_tip()}
    dynamic_meta = {"length": P_LENGTH, "height": P_HEIGHT, "thickness": P_THICKNESS,
                    "E": P_YOUNG, "nu": P_POISSON, "density": P_DENSITY, "gravity": P_GRAVITY,
                    "EA": P_EA, "EI": P_EI, "mass_per_length": P_MASS_PER_LENGTH,
                    "t_end": T_END, "rho_inf": args.rho_inf, "tolerance": args.dyn_tolerance,
                    "repeat": args.dyn_repeat, "exudyn": version,
                    "exudyn_defaults_used": exudyn_settings_used(exu) if exu else None,
                    "scene": PENDULUM}
    with tempfile.TemporaryDirectory() as tmp:
        if "static" in args.part:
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
            texts.append(markdown(rows, meta))
            if args.profile:
                texts.append(profile(path))
        if "dynamic" in args.part:
            path = Path(tmp) / "pendulum.toml"
            path.write_text(PENDULUM)
            for n, dt in args.cases:
                dynamic_rows.append(run_pendulum(exu, path, n, dt, args.rho_inf,
                                                 args.dyn_tolerance, args.dyn_repeat))
            texts.append(dynamic_markdown(dynamic_rows, dynamic_meta))
            if args.profile:
                text, profiles["dynamic"] = dynamic_profile(path, *args.cases[0], args.rho_inf,
                                                            args.dyn_tolerance)
                texts.append(text)

    text = "\n\n".join(t.strip("\n") for t in texts)
    args.out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(args.out / "compare_exudyn.json",
                      {"meta": meta, "rows": rows,
                       "dynamic": {"meta": dynamic_meta, "rows": dynamic_rows},
                       "profile": profiles})
    (args.out / "compare_exudyn.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
