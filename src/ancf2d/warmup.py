"""``ancf2d warmup``: compile (or load) every compiled solver loop once, ahead of real work.

numba compiles the solver loops on the first run after installing and caches them (next to the
package, or see :mod:`ancf2d._jit`); later runs load them in a fraction of a second. Solving a
few tiny scenes, one per compiled path (statics, relaxation, generalized-α and central
difference dynamics, arc-length continuation, and a plate whose reduced tangent is stored as
CSR for SuperLU, and CHOLMOD where installed, rather than banded, as on large meshes),
compiles everything that any scene uses, so that a first real run does not wait for it. (The
element's law is chosen at run time inside the compiled element loop: a beam compiles the
plane bodies' law too.)
"""

import contextlib
import os
import time

_BEAM = {
    "mesh": {"element": "1222", "line": {"length": 1.0, "n": 2, "height": 0.1}},
    "material": {"E": 1.0e6, "nu": 0.3, "thickness": 0.1, "density": 1000.0},
    "support": [{"on": "left", "fix": "clamp"}],
    "load": [{"at": [1.0, 0.0], "force": [0.0, -1.0]}],
    "probes": {"tip": [1.0, 0.0]},
}

# a plate with enough unknowns (726) for its reduced tangent to be stored as CSR (SuperLU)
_PLATE = {
    **_BEAM,
    "mesh": {"element": "2432", "rectangle": {"length": 1.0, "height": 1.0, "nx": 10, "ny": 10}},
    "probes": {"tip": [1.0, 0.0]},
}

#: (what the scene warms up, its base, its analysis)
_SCENES = (
    ("", _BEAM, {"type": "static", "load_steps": 1}),
    ("", _BEAM, {"type": "relaxation"}),
    ("generalized-alpha", _BEAM,
     {"type": "dynamic", "integrator": "generalized-alpha", "t_end": 2e-3, "dt": 1e-3}),
    ("central-difference", _BEAM,
     {"type": "dynamic", "integrator": "central-difference", "t_end": 2e-6, "dt": 1e-6}),
    ("arc-length", _BEAM, {"type": "static", "control": "arc-length", "load_steps": 2}),
    ("sparse storage", _PLATE, {"type": "static", "load_steps": 1}),
)


def _scenes():
    from .scene import Scene

    return [(label, Scene.from_dict({**base, "analysis": analysis}))
            for label, base, analysis in _SCENES]


def scenes():
    """The warm-up scenes: a two-element beam under each compiled analysis (statics,
    relaxation, the two integrators, arc-length continuation), then statics of a plate stored
    as CSR."""
    return [scene for _, scene in _scenes()]


def warmup():
    """Solve the warm-up scenes; returns [(analysis, variant or "", seconds)], the variant
    being the integrator, "arc-length" or "sparse storage"."""
    from .result import solve

    done = []
    for label, scene in _scenes():
        start = time.perf_counter()
        if label == "sparse storage":
            with _cholmod_at_every_size():
                solve(scene)
        else:
            solve(scene)
        done.append((scene.analysis.type, label, time.perf_counter() - start))
    return done


@contextlib.contextmanager
def _cholmod_at_every_size():
    """CHOLMOD (where installed and not switched off) for the small plate too: large meshes
    use it, and its plan's compiled helper is warmed with it."""
    from . import sparse_backends

    key = "ANCF2D_SPARSE_SOLVER"
    saved = os.environ.get(key)
    if sparse_backends.provider() is not None:
        os.environ[key] = "cholmod"
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = saved
