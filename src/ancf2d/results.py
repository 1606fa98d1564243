"""The results JSON: what a run reports, and writing it without leaving half files.

Static results (``version`` 1)::

    {"version": 1, "title": str, "element": "2432", "dofs": N, "analysis": "static",
     "mesh": {"cells": int, "nodes": int},
     "probes": {name: {"reference": [x, y], "position": [x, y], "displacement": [ux, uy]}},
     "stats": {"newton_iterations": k, "load_steps": m, "cutbacks": c, "wall_time_s": t}}

Relaxation results (``analysis`` ``"relaxation"``) have the same layout; their stats are
``{"pseudo_time_steps", "period_s", "newton_iterations", "wall_time_s", "relative_residual",
"factorizations", "load_steps": 1, "cutbacks"}`` (T in s of pseudo-time; ``cutbacks`` counts
halved pseudo-time steps).

Dynamic results (``"analysis": "dynamic"``) give every probe the series ``"t"``,
``"position"`` and ``"displacement"`` (lists of [x, y] per sample), an ``"energy"`` table
``{"t", "kinetic", "strain", "gravity", "external", "dissipated", "total"}`` in J (total =
kinetic + strain + gravity potential + potential of the other dead loads; with damping
total + dissipated is conserved), and stats ``{"steps", "rejected_steps",
"newton_iterations", "jacobian_evaluations", "force_evaluations", "constraint_residual",
"wall_time_s"}``.

Lengths in m; ``wall_time_s`` is the solver's time (assembly and linear solves), without
start-up and mesh loading. New keys may be added; existing ones keep their meaning.
"""

import json
import os
import tempfile
from pathlib import Path

RESULTS_VERSION = 1


def probe_results(model, names, points, displacement):
    """Reference point, position and displacement of every probe, as plain lists."""
    if not names:
        return {}
    moved = model.displacements(displacement, points)
    return {name: {"reference": [float(v) for v in point],
                   "position": [float(v) for v in point + du],
                   "displacement": [float(v) for v in du]}
            for name, point, du in zip(names, points, moved, strict=True)}


def static_results(scene, model, names, points, displacement, stats):
    """The results dictionary of a static run."""
    return {
        "version": RESULTS_VERSION,
        "title": scene.title,
        "element": model.family.code,
        "dofs": int(model.n),
        "analysis": "static",
        "mesh": {"cells": int(model.mesh.t.shape[1]), "nodes": int(model.mesh.p.shape[1])},
        "probes": probe_results(model, names, points, displacement),
        "stats": stats.as_dict(),
    }


def relaxation_results(scene, model, names, points, displacement, stats):
    """The results dictionary of a dynamic-relaxation run: the static layout, its own stats."""
    results = static_results(scene, model, names, points, displacement, stats)
    results["analysis"] = "relaxation"
    return results


def dynamic_results(scene, model, names, points, trajectory, stats, constraint_residual):
    """The results dictionary of a transient run."""
    probes = {}
    samples = [model.displacements(u, points) for u in trajectory.displacement] if names else []
    for index, (name, point) in enumerate(zip(names, points, strict=True)):
        moved = [sample[index] for sample in samples]
        probes[name] = {"reference": [float(v) for v in point],
                        "t": [float(t) for t in trajectory.t],
                        "position": [[float(v) for v in point + du] for du in moved],
                        "displacement": [[float(v) for v in du] for du in moved]}
    energy = {"t": [float(t) for t in trajectory.t]}
    for key in ("kinetic", "strain", "gravity", "external", "dissipated", "total"):
        energy[key] = [float(v) for v in getattr(trajectory, key)]
    return {
        "version": RESULTS_VERSION,
        "title": scene.title,
        "element": model.family.code,
        "dofs": int(model.n),
        "analysis": "dynamic",
        "integrator": scene.analysis.integrator,
        "mesh": {"cells": int(model.mesh.t.shape[1]), "nodes": int(model.mesh.p.shape[1])},
        "probes": probes,
        "energy": energy,
        "stats": {**stats.as_dict(), "constraint_residual": float(constraint_residual)},
    }


def write_json_atomic(path, data):
    """Write JSON to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            json.dump(data, stream, indent=2)
            stream.write("\n")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp makes the file private; use the umask
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
