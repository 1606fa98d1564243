"""What a solved scene gives back: :class:`Result`, with numpy arrays, and its results JSON.

``Result.to_json()`` is the results JSON of ``ancf2d run`` (the public contract)::

    {"version": 1, "title": str, "element": "2432", "dofs": N, "analysis": "static",
     "mesh": {"cells": int, "nodes": int},
     "probes": {name: {"reference": [x, y], "position": [x, y], "displacement": [ux, uy]}},
     "stats": {"newton_iterations": k, "load_steps": m, "cutbacks": c, "wall_time_s": t,
               "relative_residual": r, "setup_s": s, "arc_length_steps": a,
               "control": "load" | "arc-length" | "load+arc-length",
               "negative_eigenvalues": n, "stable": bool},
     "path": {"load_factor": [...], "negative_eigenvalues": [...], "stable": [...],
              "probes": {name: [[ux, uy], ...]},
              "changes": [{"load_factor": l, "from": n0, "to": n1}, ...]},
     "ancf2d_version": "0.1.0", "scene": {...}}

``path`` has one entry per converged step (load or arc-length); ``negative_eigenvalues``
counts the negative eigenvalues of the reduced tangent there (0: stable), ``changes`` where
the count changed (a limit point or bifurcation passed); ``stats.stable`` is false when the
answer itself is unstable. Buckling results (``"analysis": "buckling"``) have
``"buckling": {"load_factors": [...], "probes": {name: [[ux, uy] per mode]}}`` (the modes
scaled to a largest nodal displacement component of +1 m), stats ``{"modes", "wall_time_s",
"setup_s"}``, and probes displaced by the lowest mode scaled to a tenth of the body's size.

Relaxation results (``"analysis": "relaxation"``) have the same layout; their stats are
``{"pseudo_time_steps", "period_s", "newton_iterations", "wall_time_s", "relative_residual",
"factorizations", "load_steps": 1, "cutbacks"}`` (T in s of pseudo-time; ``cutbacks`` counts
halved pseudo-time steps).

Dynamic results (``"analysis": "dynamic"``, ``"integrator"``) give every probe the series
``"t"``, ``"position"`` and ``"displacement"`` (lists of [x, y] per sample), an ``"energy"``
table ``{"t", "kinetic", "strain", "gravity", "external", "dissipated", "total"}`` in J (total =
kinetic + strain + gravity potential + potential of the other dead loads; with damping
total + dissipated is conserved), and stats ``{"steps", "rejected_steps",
"newton_iterations", "jacobian_evaluations", "force_evaluations", "min_jacobian",
"constraint_residual", "wall_time_s"}``.

``ancf2d_version`` is the version that ran and ``scene`` the validated scene that ran (after
``--set``; defaults filled in, ``mesh.file`` absolute). Lengths in m; ``wall_time_s`` is the
solver's time (assembly and linear solves), without start-up; ``setup_s`` the time of building
the problem (mesh, model, supports, loads, sparsity patterns). New keys may be added; existing
ones keep their meaning.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

RESULTS_VERSION = 1


def _field_class():
    """``Field``: a field sampled at material points, the :class:`typing.NamedTuple`
    (``reference`` (npoints, 2), ``position`` and ``displacement`` ((npoints, 2), or
    (nsamples, npoints, 2) for a trajectory), m), made at its first use: a named tuple's class
    costs a fresh process about 0.2 ms, and only :meth:`Result.field` makes one."""
    field = globals().get("Field")
    if field is None:
        class Field(NamedTuple):
            """A field sampled at material points: ``reference`` (npoints, 2), ``position``
            and ``displacement`` ((npoints, 2), or (nsamples, npoints, 2) for a trajectory),
            m."""

            reference: np.ndarray
            position: np.ndarray
            displacement: np.ndarray

        Field.__qualname__ = "Field"  # ancf2d.result.Field, as pickle finds it
        globals()["Field"] = field = Field
    return field


def __getattr__(name):
    """``Field`` (:func:`_field_class`), made where first asked for."""
    if name == "Field":
        return _field_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class ProbeResult:
    """One probe: its material point and where it went (read-only).

    Attributes
    ----------
    reference : ndarray, shape (2,)
        The material point X, m.
    displacement, position : ndarray
        u and X + u, m: shape (2,) for statics, (nsamples, 2) for dynamics.
    t : ndarray or None
        Sample times of a transient run, s.
    """

    def __init__(self, reference, displacement, position, t=None):
        fields = self.__dict__  # read-only after this: __setattr__ refuses
        fields["reference"], fields["displacement"] = reference, displacement
        fields["position"], fields["t"] = position, t

    def __setattr__(self, name, value):
        raise AttributeError(f"ProbeResult is read-only: cannot assign {name!r}")

    def __delattr__(self, name):
        raise AttributeError(f"ProbeResult is read-only: cannot delete {name!r}")

    def __repr__(self):
        return (f"ProbeResult(reference={self.reference!r}, displacement={self.displacement!r},"
                f" position={self.position!r}, t={self.t!r})")


def _number(value) -> float:
    """A float for JSON, with -0.0 written as 0.0."""
    return float(value) + 0.0


def _numbers(array) -> Any:
    return (np.asarray(array, float) + 0.0).tolist()


class Result:
    """The solution of a scene, as arrays.

    Attributes
    ----------
    scene : ancf2d.scene.Scene
        The validated scene that ran.
    model : ancf2d.model.Model
    analysis : str
        ``"static"``, ``"relaxation"`` or ``"dynamic"``.
    displacement : ndarray
        Statics: u of all coordinates, shape (n,). Dynamics: one row per sample, (nsamples, n).
    t : ndarray or None
        Sample times of a transient run, s.
    probes : dict of str to ProbeResult
    energy : dict of str to ndarray, or None
        Dynamics: ``t``, ``kinetic``, ``strain``, ``gravity``, ``external``, ``dissipated``,
        ``total``, J.
    stats : dict
        The solver's counters (as in the results JSON) and ``setup_s``.
    trajectory : ancf2d.solvers.dynamic.Trajectory or None
        The transient samples as the solver recorded them.
    load_factor : float
        Statics: the load factor reached (1 unless this is the partial result of a failure).
    completed : bool
        False for the partial result kept by a :class:`~ancf2d.errors.SolverError`.
    message : str
        The failure's message for a partial result, else ``""``.
    path : dict or None
        Statics: the equilibrium path, one entry per converged step: ``load_factor`` (n,),
        ``negative_eigenvalues`` (n,) of the reduced tangent, ``stable`` (n,) bool,
        ``probes`` {name: (n, 2) displacements, m}, ``changes`` [(load factor, count before,
        count after)] where the count changed (a limit point or a bifurcation passed).
    buckling : dict or None
        Buckling: ``load_factors`` (k,) and ``modes`` (k, n): the mode shapes u, scaled to a
        largest nodal displacement component of +1 m, and ``probes`` {name: (k, 2)}, the
        probes' displacements in each mode. ``displacement`` is then the lowest mode scaled
        to a largest nodal displacement of a tenth of the body's size (what --vtk/--png draw).
    """

    def __init__(self, scene, model, analysis, displacement, probes, stats, t=None,
                 energy=None, trajectory=None, load_factor=1.0, completed=True, message="",
                 path=None, buckling=None):
        self.scene = scene
        self.model = model
        self.analysis = analysis
        self.displacement = displacement
        self.probes = probes
        self.stats = stats
        self.t = t
        self.energy = energy
        self.trajectory = trajectory
        self.load_factor = load_factor
        self.completed = completed
        self.message = message
        self.path = path
        self.buckling = buckling

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_problem(cls, problem, state, error=None) -> Result:
        """The result of a :class:`~ancf2d.problem.Problem` in ``state`` (u, or a trajectory).

        ``error``: the :class:`~ancf2d.errors.SolverError` of a failed run, whose last
        converged state this is.
        """
        model, names, points = problem.model, problem.probe_names, problem.probe_points
        stats = problem.stats.as_dict()
        if problem.is_transient:
            trajectory = state
            times = np.asarray(trajectory.t, float)
            displacement = np.asarray(trajectory.displacement, float).reshape(len(times),
                                                                               model.n)
            matrix = problem.constraints.matrix
            # every sample in one sparse product (each entry summed as for one sample)
            stats["constraint_residual"] = float(np.abs(matrix @ displacement.T).max(
                initial=0.0))
            moved = (model.displacements(displacement, points) if names
                     else np.zeros((len(times), 0, 2)))
            probes = {name: ProbeResult(points[i].copy(), moved[:, i], points[i] + moved[:, i],
                                        times)
                      for i, name in enumerate(names)}
            energy = {"t": times}
            for key in ("kinetic", "strain", "gravity", "external", "dissipated", "total"):
                energy[key] = np.asarray(getattr(trajectory, key), float)
            result = cls(problem.scene, model, problem.analysis, displacement, probes, stats,
                         t=times, energy=energy, trajectory=trajectory)
        else:
            displacement = np.asarray(state, float)
            moved = model.displacements(displacement, points) if names else np.zeros((0, 2))
            buckling = getattr(problem.solver, "buckling", None)
            if buckling is not None:
                size = float(np.ptp(model.mesh.p)) if model.mesh.p.size else 1.0
                displacement = 0.1 * size * buckling.modes[0]
                moved = model.displacements(displacement, points) if names else np.zeros((0, 2))
            probes = {name: ProbeResult(points[i].copy(), moved[i], points[i] + moved[i])
                      for i, name in enumerate(names)}
            result = cls(problem.scene, model, problem.analysis, displacement, probes, stats)
            result.path = _path(problem)
            if buckling is not None:
                small = 1e-6  # the probes' displacements linearised (beams: the director)
                result.buckling = {
                    "load_factors": np.asarray(buckling.load_factors, float),
                    "modes": np.asarray(buckling.modes, float),
                    "probes": {name: np.array([model.displacements(small * mode, points)[i]
                                               / small for mode in buckling.modes])
                               for i, name in enumerate(names)}}
        result.stats["setup_s"] = problem.setup_s
        if error is not None:
            result.completed = False
            result.message = str(error)
            if error.load_factor is not None:
                result.load_factor = float(error.load_factor)
        return result

    # -- what it says -------------------------------------------------------------------------
    @property
    def element(self) -> str:
        return self.model.family.code

    @property
    def dofs(self) -> int:
        return int(self.model.n)

    @property
    def title(self) -> str:
        return self.scene.title

    @property
    def is_transient(self) -> bool:
        return self.analysis == "dynamic"

    def field(self, points, sample=None):
        """Displacements and positions of any material points.

        Parameters
        ----------
        points : array_like, shape (npoints, 2) or (2,)
            Material points X in the undeformed body, m (a beam's may lie off the axis within
            the section).
        sample : int, optional
            Dynamics: the index of one sample (default: all samples).

        Returns
        -------
        Field
            The named tuple (``reference``, ``position``, ``displacement``) of
            :func:`_field_class`, m.

        Raises
        ------
        InputError
            ``points[i] = [x, y]: the point lies outside the body`` for the first such point
            (for a beam also one outside its section); an ``InputError`` is a ``ValueError``.
        """
        from .errors import ArgumentError, InputError

        points = np.atleast_2d(np.asarray(points, float))
        states = self.displacement
        if self.is_transient and sample is not None:
            states = states[sample]
        try:
            moved = self.model.displacements(states, points)
        except ArgumentError as error:
            raise InputError(str(error.renamed("points", error.index))) from None
        return _field_class()(points, points + moved, moved)

    def to_json(self) -> dict:
        """The results JSON (see the module docstring) as a dict of plain lists and numbers."""
        model = self.model
        out = {"version": RESULTS_VERSION, "title": self.scene.title, "element": self.element,
               "dofs": self.dofs, "analysis": self.analysis}
        if self.is_transient:
            out["integrator"] = self.scene.analysis.integrator
        out["mesh"] = {"cells": int(model.mesh.t.shape[1]), "nodes": int(model.mesh.p.shape[1])}
        probes = {}
        for name, probe in self.probes.items():
            entry = {"reference": _numbers(probe.reference)}
            if self.is_transient:
                entry["t"] = _numbers(probe.t)
            entry["position"] = _numbers(probe.position)
            entry["displacement"] = _numbers(probe.displacement)
            probes[name] = entry
        out["probes"] = probes
        if self.is_transient:
            out["energy"] = {key: _numbers(values) for key, values in self.energy.items()}
        if self.path is not None:
            path = self.path
            out["path"] = {
                "load_factor": _numbers(path["load_factor"]),
                "negative_eigenvalues": [int(v) for v in path["negative_eigenvalues"]],
                "stable": [bool(v) for v in path["stable"]],
                "probes": {name: _numbers(values) for name, values in path["probes"].items()},
                "changes": [{"load_factor": _number(at), "from": int(before), "to": int(after)}
                            for at, before, after in path["changes"]]}
        if self.buckling is not None:
            out["buckling"] = {
                "load_factors": _numbers(self.buckling["load_factors"]),
                "probes": {name: _numbers(values)
                           for name, values in self.buckling["probes"].items()}}
        stats = {key: (_number(value) if isinstance(value, float) else value)
                 for key, value in self.stats.items()}
        out["stats"] = stats
        from . import __version__

        out["ancf2d_version"] = __version__
        out["scene"] = self.scene.raw
        return out

    def mode_frames(self):
        """Buckling: the mode shapes as frames for ``--vtk`` (``t`` the mode number 1 … k,
        ``displacement`` each mode scaled like ``displacement``, to a largest nodal
        displacement of a tenth of the body's size); None for other analyses."""
        if self.buckling is None:
            return None
        from types import SimpleNamespace

        mesh = self.model.mesh
        size = float(np.ptp(mesh.p)) if mesh.p.size else 1.0
        modes = self.buckling["modes"]
        return SimpleNamespace(t=list(range(1, len(modes) + 1)),
                               displacement=[0.1 * size * mode for mode in modes])

    def to_pyvista(self, subdivide=4, sample=-1):
        """The subdivided curved mesh that ``--vtk`` writes, as a ``pyvista.UnstructuredGrid``.

        Each element is drawn as ``subdivide`` x ``subdivide`` straight sub-cells (beams: a strip
        of the section height); points are the deformed positions; point data as in the VTK
        files (displacement, strain, stresses). Dynamics: the state of ``sample``.
        """
        import pyvista

        from .output.vtk import Subdivision

        state = self.displacement[sample] if self.is_transient else self.displacement
        return pyvista.from_meshio(Subdivision(self.model, subdivide).meshio_mesh(state))

    def __repr__(self):
        status = "" if self.completed else f", failed at load factor {self.load_factor:g}"
        return (f"Result({self.analysis}, element {self.element}, {self.dofs} DOF, probes "
                f"{list(self.probes)}{status})")


def _path(problem):
    """The equilibrium path of a static solver (``path`` of a Result), or None."""
    points = getattr(problem.solver, "path", None)
    if not points:
        return None
    model, names, probes = problem.model, problem.probe_names, problem.probe_points
    states = np.array([problem.elimination.expand(point.z) for point in points])
    moved = model.displacements(states, probes) if names else None
    counts = np.array([point.negative_eigenvalues for point in points], int)
    return {"load_factor": np.array([point.load_factor for point in points]),
            "negative_eigenvalues": counts, "stable": counts == 0,
            "probes": {name: moved[:, i] for i, name in enumerate(names)},
            "changes": list(problem.stats.stability_changes)}


def solve(scene, progress=None) -> Result:
    """Solve a validated scene: build its :class:`~ancf2d.problem.Problem` and solve it.

    Parameters
    ----------
    scene : ancf2d.scene.Scene
    progress : callable, optional
        Transient runs call ``progress(t)`` with the simulated time, s.

    Raises
    ------
    InputError
        The scene does not fit its mesh (see :func:`~ancf2d.problem.problem_from_scene`).
    SolverError
        The solver failed; ``error.result`` holds the last converged state.
    """
    from .problem import problem_from_scene

    return problem_from_scene(scene, progress=progress).solve()
