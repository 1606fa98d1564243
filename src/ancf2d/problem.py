"""From a validated scene to a problem that owns its solver: the one place scene keys meet
the mechanics.

:func:`problem_from_scene` builds the model (mesh, element, material), the supports and their
exact elimination, the loads, the probes and the solver of ``analysis.type``, and returns a
:class:`Problem`. Every path that solves a scene (the command line, :func:`ancf2d.solve`,
``advise``, sweeps, the studies and the benchmarks) comes through here, so errors that need the
mesh (an element that does not fit its cells, an unknown boundary name, a point outside the
body, a structure that is not held) are raised here, naming the scene key. Below this layer the
model, the constraints and the solvers take plain arguments and name them in their errors
(:class:`~ancf2d.errors.ArgumentError`); each call here says the same about its scene key.

A new analysis type adds its keys to :mod:`ancf2d.scene.schema`, one builder to
:data:`_SOLVERS` here and one solver module.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from contextlib import contextmanager

import numpy as np

from .constraints import Constraints, boundary_rows, eliminate, point_rows
from .elements import get_element
from .errors import ArgumentError, FileError, InputError, SolverError
from .mesh import cell_kind, create_line, create_rectangle, load_mesh
from .model import Material, Model
from .restraint import check_restrained

_CELL_NAMES = {"quad": "quadrilateral", "tri": "triangle", "line": "line"}
#: The scene keys of the arguments of the built-in meshes, the model and the solvers.
_RECTANGLE_KEYS = {"length": "mesh.rectangle.length", "height": "mesh.rectangle.height",
                   "nx": "mesh.rectangle.nx", "ny": "mesh.rectangle.ny", "cells": "mesh.element"}
_LINE_KEYS = {"length": "mesh.line.length", "n": "mesh.line.n"}
_MODEL_KEYS = {"mesh": "mesh", "section_height": "mesh.line.height"}
_SOLVER_KEYS = {"integrator": "analysis.integrator", "material.density": "material.density"}


@contextmanager
def _scene_key(key):
    """What a call below says about its argument (an ArgumentError), said about the scene key
    ``key`` instead (an InputError): ``support.0.at = [0.7, 0.0]: the point lies outside the
    body``. ``key`` is one key, or a mapping from the call's arguments to their keys (an
    argument that it does not map keeps its Python name)."""
    try:
        yield
    except ArgumentError as error:
        name = key.get(error.argument, error.argument) if isinstance(key, Mapping) else key
        raise InputError(error.keyed(name)) from None


# -- the model and what acts on it -----------------------------------------------------------
def build_mesh(scene):
    """The undeformed mesh of a scene (structured strip, line, or file)."""
    mesh_section = scene.mesh
    with _scene_key("mesh.element"):
        family = get_element(mesh_section.element)
    if mesh_section.rectangle is not None:
        r = mesh_section.rectangle
        with _scene_key(_RECTANGLE_KEYS):
            return create_rectangle(r.length, r.height, r.nx, r.ny,
                                    cells="quad" if family.cell == "quad" else "tri")
    if mesh_section.line is not None:
        with _scene_key(_LINE_KEYS):
            return create_line(mesh_section.line.length, mesh_section.line.n)
    try:
        return load_mesh(mesh_section.file)
    except FileError as error:  # the message names the file
        raise InputError(str(error)) from None


def build_model(scene) -> Model:
    """The :class:`~ancf2d.model.Model` of a scene."""
    with _scene_key("mesh.element"):
        family = get_element(scene.mesh.element)
    mesh = build_mesh(scene)
    kind = cell_kind(mesh)
    if kind != family.cell:
        where = f"the mesh file {scene.mesh.file}" if scene.mesh.file else "the mesh"
        raise InputError(f"mesh.element = {family.code!r}: needs {_CELL_NAMES[family.cell]} "
                         f"cells, but {where} has {_CELL_NAMES[kind]} cells")
    if scene.mesh.file is not None:
        _check_file_mesh_size(scene, family, mesh)
    m = scene.material
    material = Material(m.E, m.nu, m.thickness, m.density)
    height = None
    if family.kind == "beam":
        if scene.mesh.line is None:
            raise InputError("mesh.line.height: a 1222 beam read from a file needs its section "
                             "height; use mesh.line")
        height = scene.mesh.line.height
    with _scene_key(_MODEL_KEYS):
        return Model(mesh, family, material, section_height=height)


def _check_file_mesh_size(scene, family, mesh):
    """The bounds that scene validation checks for built-in meshes, for a mesh read from a
    file: at most ``limits.MAX_CELLS`` cells and a model that fits in memory."""
    from . import limits

    cells, nodes = mesh.t.shape[1], mesh.p.shape[1]
    where = f"mesh.file = {str(scene.mesh.file)!r}"
    if cells > limits.MAX_CELLS:
        raise InputError(f"{where}: {cells:,} cells, more than the {limits.MAX_CELLS:,} "
                         f"allowed")
    samples = 1
    if scene.analysis.type == "dynamic":
        samples = int(scene.analysis.t_end / scene.analysis.output_dt) + 2
    per_node = family.nodal_coordinates
    need = limits.model_bytes(cells, mesh.t.shape[0] * per_node, nodes * per_node, samples)
    limits.require_memory(need, f"{where}: element {family.code} on {cells:,} cells",
                          "use a coarser mesh")


def build_constraints(model, scene) -> Constraints:
    """The supports of a scene as constraint rows C (holding the undeformed state)."""
    constraints = Constraints(model.n)
    for index, support in enumerate(scene.supports):
        key = f"support.{index}"
        if support.on is not None:
            with _scene_key(f"{key}.on"):
                rows = boundary_rows(model, support.on, support.fix)
            constraints.add(rows, f"{key}: {support.fix} on {support.on}")
        else:
            with _scene_key(f"{key}.at"):
                rows = point_rows(model, support.at, support.fix)
            constraints.add(rows, f"{key}: {support.fix} at {list(support.at)}")
    return constraints


def _eliminate(model, constraints):
    """The exact elimination of the supports; its errors (contradictory supports, a block of
    coupled rows whose dense QR would not fit) said about the key ``support``."""
    with _scene_key("support"):
        return eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)


def build_loads(model, scene):
    """The dead loads of a scene, N: (all of them, gravity alone, all but gravity).

    The first is summed in the scene's order (what statics solve for); dynamics keep gravity
    apart for its potential energy.
    """
    total, gravity, other = np.zeros(model.n), np.zeros(model.n), np.zeros(model.n)
    for index, load in enumerate(scene.loads):
        key = f"load.{index}"
        if load.kind == "force":
            with _scene_key(f"{key}.at"):
                force = model.point_force(load.at, load.force)
        elif load.kind == "traction":
            with _scene_key(f"{key}.on"):
                force = model.traction_force(load.on, load.traction)
        else:
            with _scene_key("material.density"):
                force = model.gravity_force(load.gravity)
        total += force
        if load.kind == "gravity":
            gravity += force
        else:
            other += force
    return total, gravity, other


def build_probes(model, scene):
    """Probe names and material points (npoints, 2); checks that every probe lies in the body."""
    names = list(scene.probes)
    points = np.array([scene.probes[name] for name in names], float).reshape(-1, 2)
    for name, point in zip(names, points, strict=True):
        with _scene_key(f"probes.{name}"):
            model.locate([point])
    return names, points


# -- the solvers, one builder per analysis type ----------------------------------------------
def _static(model, elimination, loads, analysis, progress):
    from .solvers.static import StaticProblem

    return StaticProblem(model, elimination, loads[0], load_steps=analysis.load_steps,
                         tolerance=analysis.tolerance, max_iterations=analysis.max_iterations,
                         control=analysis.control, line_search=analysis.line_search,
                         max_arc_steps=analysis.max_arc_steps, progress=progress,
                         allow_inverted=analysis.allow_inverted)


def _buckling(model, elimination, loads, analysis, progress):
    from .solvers.buckling import BucklingProblem

    return BucklingProblem(model, elimination, loads[0], modes=analysis.modes)


def _relaxation(model, elimination, loads, analysis, progress):
    from .solvers.relaxation import RelaxationProblem

    return RelaxationProblem(model, elimination, loads[0], tolerance=analysis.tolerance,
                             period=analysis.period, period_method=analysis.period_method,
                             max_steps=analysis.max_steps,
                             steps_per_period=analysis.steps_per_period, progress=progress,
                             allow_inverted=analysis.allow_inverted)


def _dynamic(model, elimination, loads, analysis, progress):
    from .solvers.dynamic import DynamicProblem

    return DynamicProblem(model, elimination, loads[1], loads[2],
                          integrator=analysis.integrator, t_end=analysis.t_end, dt=analysis.dt,
                          rho_inf=analysis.rho_inf, rtol=analysis.rtol, atol=analysis.atol,
                          damping=analysis.damping, output_dt=analysis.output_dt,
                          max_newton=analysis.max_iterations,
                          newton_tolerance=analysis.tolerance, progress=progress)


#: ``analysis.type`` -> (builder of its solver, whether the supports must hold every rigid
#: motion). Dynamics allow mechanisms (the ellipsograph has one rigid degree of freedom).
_SOLVERS = {"static": (_static, True), "relaxation": (_relaxation, True),
            "dynamic": (_dynamic, False), "buckling": (_buckling, True)}


class Problem:
    """A scene's problem: its model, supports, loads and probes, and the solver that owns them.

    Built by :func:`problem_from_scene`. The same protocol for every analysis type:
    :meth:`solve` returns a :class:`~ancf2d.result.Result`, :attr:`stats` holds the solver's
    counters, :attr:`trajectory` the samples of a transient run so far.

    Attributes
    ----------
    scene : ancf2d.scene.Scene
        The validated scene.
    model : ancf2d.model.Model
        Mesh, element, material: mass, loads, point evaluation.
    constraints : ancf2d.constraints.Constraints
        The support rows C (C u = 0 holds the undeformed state).
    elimination : ancf2d.constraints.Elimination
        Their exact elimination, u = T z + g.
    external_force, gravity_force, other_force : ndarray
        Dead loads on the coordinates, N: all, gravity, all but gravity.
    probe_names : list of str
    probe_points : ndarray, shape (nprobes, 2)
        Material points of the probes, m.
    solver : StaticProblem, RelaxationProblem, DynamicProblem or BucklingProblem
        The solver object of ``analysis.type`` (:mod:`ancf2d.solvers`), for those who want to
        drive it themselves.
    setup_s : float
        Wall time of building all this, s.
    """

    def __init__(self, scene, model, constraints, elimination, loads, probes, solver, setup_s):
        self.scene = scene
        self.model = model
        self.constraints = constraints
        self.elimination = elimination
        self.external_force, self.gravity_force, self.other_force = loads
        self.probe_names, self.probe_points = probes
        self.solver = solver
        self.setup_s = setup_s

    @property
    def analysis(self) -> str:
        """``"static"``, ``"relaxation"``, ``"dynamic"`` or ``"buckling"``."""
        return self.scene.analysis.type

    @property
    def is_transient(self) -> bool:
        return self.analysis == "dynamic"

    @property
    def stats(self):
        """The solver's counters (a dataclass with ``as_dict()``)."""
        return self.solver.stats

    @property
    def trajectory(self):
        """The samples of a transient run so far (:class:`~ancf2d.solvers.dynamic.Trajectory`),
        ``None`` for statics."""
        return getattr(self.solver, "trajectory", None) if self.is_transient else None

    def solve(self):
        """Solve and return the :class:`~ancf2d.result.Result`.

        Raises
        ------
        SolverError
            The solver failed after its recovery attempts. ``error.result`` is the result of
            the last converged state (statics: at ``error.load_factor``; dynamics: the
            trajectory up to ``error.time``), with the counters so far.
        """
        from .result import Result

        try:
            state = self.solver.solve()
        except SolverError as error:
            if self.is_transient:
                state = self.trajectory
            else:
                state = error.displacement
                if state is None:
                    state = np.zeros(self.model.n)
            error.result = Result.from_problem(self, state, error=error)
            raise
        return Result.from_problem(self, state)

    def __repr__(self):
        return (f"Problem({self.analysis}, element {self.model.family.code}, "
                f"{self.model.n} coordinates, {self.elimination.T.shape[1]} free)")


def problem_from_scene(scene, progress=None) -> Problem:
    """Build the :class:`Problem` of a validated scene.

    Parameters
    ----------
    scene : ancf2d.scene.Scene
        From :func:`ancf2d.load_scene` or :meth:`ancf2d.Scene.from_dict`.
    progress : callable, optional
        Transient runs call ``progress(t)`` with the simulated time (s) as they go; statics
        ``progress(load_factor, note, force=True)`` at each load step, relaxation
        ``progress(fraction, note, force=True)`` with the fraction of the residual's decades
        from its start to the tolerance (:class:`ancf2d.progress.ProgressBar` takes both);
        within a long Newton solve (a load step, a pseudo-time step) both add notes with the
        iteration and its residual (``force=False``), unless ``progress.enabled`` is False
        (no line is drawn).

    Raises
    ------
    InputError
        What needs the mesh to be checked: element and cells, boundary names, points outside
        the body, supports that leave a rigid motion free (statics), with the scene key; a
        mesh file that cannot be used, with the file's name.
    """
    start = time.perf_counter()
    build, must_hold = _SOLVERS[scene.analysis.type]
    model = build_model(scene)
    constraints = build_constraints(model, scene)
    if must_hold:
        with _scene_key("support"):
            check_restrained(model, constraints.matrix)
    elimination = _eliminate(model, constraints)
    loads = build_loads(model, scene)
    probes = build_probes(model, scene)
    with _scene_key(_SOLVER_KEYS):
        solver = build(model, elimination, loads, scene.analysis, progress)
        prepare = getattr(solver, "prepare", None)
        if prepare is not None:
            prepare()  # loads (or, on a first run, compiles) the solver's code: set-up time
    return Problem(scene, model, constraints, elimination, loads, probes, solver,
                   time.perf_counter() - start)
