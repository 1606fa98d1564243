"""What runs on the workers of a sweep: the warm-up, one case, and the quick exit.

Kept apart from the client's modules so that ``ancf2d --help`` does not import distributed.
"""

import atexit
import hashlib
import json
import os
import sys
import time

from distributed.diagnostics.plugin import WorkerPlugin

from ..errors import InputError, SolverError
from .cases import STATUS_INPUT, STATUS_OK, STATUS_SOLVER


def signature(raw: dict) -> tuple:
    """What selects the compiled code a scene runs: element, analysis type and integrator."""
    analysis = raw["analysis"]
    return raw["mesh"]["element"], analysis.get("type", "static"), analysis.get("integrator")


def samples(scenes) -> list:
    """One ``(raw, path)`` per :func:`signature` of the validated ``scenes``, in order."""
    found = {}
    for scene in scenes:
        path = None if scene.path is None else str(scene.path)
        found.setdefault(signature(scene.raw), (scene.raw, path))
    return list(found.values())


def _tiny(raw: dict) -> dict:
    """A copy of a case's scene shrunk to one or two cells and a few steps (for warm-up)."""
    import copy

    raw = copy.deepcopy(raw)
    mesh = raw["mesh"]
    if "rectangle" in mesh:
        mesh["rectangle"].update(nx=1, ny=1)
    elif "line" in mesh:
        mesh["line"]["n"] = 1
    a = raw["analysis"]
    if a.get("type") == "dynamic":
        a["t_end"] = min(a["t_end"], 3 * a.get("dt", a["t_end"]))
        if "output_dt" in a:
            a["output_dt"] = min(a["output_dt"], a["t_end"])
    elif "load_steps" in a:
        a["load_steps"] = 1
    return raw


def warm_up(scenes) -> int:
    """Solve a tiny copy of each ``(raw scene, path)`` once: imports and compiled kernels.

    A solve, not only a build: building loads the solver's compiled loops from numba's cache,
    but the first solve still loads the rest (the stability count, the inversion check); the
    tiny solve itself takes milliseconds.
    Best effort: a tiny copy that is invalid or fails is skipped. Returns how many ran.
    """
    from ..result import solve
    from ..scene import Scene

    ran = 0
    for raw, path in scenes:
        try:
            solve(Scene.from_dict(_tiny(raw), path))
            ran += 1
        except (InputError, SolverError):
            pass
    return ran


class WarmUp(WorkerPlugin):
    """Worker plugin: import ancf2d and run :func:`warm_up` once on every (new) worker.

    Parameters
    ----------
    scenes : list of (dict, str or None)
        One ``(Scene.raw, path)`` per element family and analysis of the sweep
        (:func:`samples`).
    """

    def __init__(self, scenes):
        self.scenes = scenes
        self.name = "ancf2d-warm-up-" + hashlib.sha256(
            json.dumps(scenes, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def setup(self, worker):
        warm_up(self.scenes)


def _exit_at_once():
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass
    os._exit(0)


class QuickExit(WorkerPlugin):
    """Worker plugin of the sweep's own LocalCluster: a worker told to close skips the
    interpreter's tear-down when its process ends.

    Closing a worker (at the end of the sweep) runs its plugins' ``teardown``; this one
    registers an exit handler that flushes stdout/stderr and ends the process at once
    (``os._exit(0)``), so that the process does not spend 0.2-1 s freeing the modules of numba,
    scipy and distributed one by one while its nanny (and so the sweep) waits for it. Only a
    worker that was closed cleanly exits this way; it is never registered on a cluster that
    the sweep did not start.
    """

    name = "ancf2d-quick-exit"

    def teardown(self, worker):
        atexit.register(_exit_at_once)


def run_case(raw: dict, path: str | None, version: str, keep_result: bool = False) -> dict:
    """Solve one case on a worker: ``{"status", "message", "wall_time_s", "results"}``.

    ``results`` is the results dictionary (``None`` unless the status is ``ok``); with
    ``keep_result`` the outcome also holds the :class:`~ancf2d.result.Result` itself
    (``"result"``, pickled back to the client);
    ``wall_time_s`` the case's whole time on the worker (validation, build, solve), s.
    An :class:`InputError` (found while building) or a :class:`SolverError` is a status, not
    an exception; ``version`` must be the worker's ancf2d version (the hash depends on it).
    """
    from .. import __version__
    from ..result import solve
    from ..scene import Scene

    start = time.perf_counter()
    result, results, status, message = None, None, STATUS_OK, ""
    try:
        if version != __version__:
            raise InputError(f"the worker runs ancf2d {__version__}, the client {version}")
        result = solve(Scene.from_dict(raw, path))
        results = result.to_json()
    except InputError as error:
        status, message = STATUS_INPUT, str(error)
    except SolverError as error:
        status, message = STATUS_SOLVER, str(error)
    outcome = {"status": status, "message": message, "results": results,
               "wall_time_s": time.perf_counter() - start}
    if keep_result:
        outcome["result"] = result if status == STATUS_OK else None
    return outcome
