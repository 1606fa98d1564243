"""``ancf2d warmup``: compile (or load) every compiled solver loop once, ahead of real work.

numba compiles the solver loops on the first run after installing and caches them (next to the
package, or see :mod:`ancf2d._jit`); later runs load them in a fraction of a second. Solving a
few tiny scenes, one per compiled path (statics, relaxation, generalized-α and central
difference dynamics), compiles everything that any scene uses, so that a first real run does
not wait for it.
"""

import time

_BEAM = {
    "mesh": {"element": "1222", "line": {"length": 1.0, "n": 2, "height": 0.1}},
    "material": {"E": 1.0e6, "nu": 0.3, "thickness": 0.1, "density": 1000.0},
    "support": [{"on": "left", "fix": "clamp"}],
    "load": [{"at": [1.0, 0.0], "force": [0.0, -1.0]}],
    "probes": {"tip": [1.0, 0.0]},
}

_ANALYSES = (
    {"type": "static", "load_steps": 1},
    {"type": "relaxation"},
    {"type": "dynamic", "integrator": "generalized-alpha", "t_end": 2e-3, "dt": 1e-3},
    {"type": "dynamic", "integrator": "central-difference", "t_end": 2e-6, "dt": 1e-6},
)


def scenes():
    """The warm-up scenes: a two-element beam under each compiled analysis."""
    from .scene import Scene

    return [Scene.from_dict({**_BEAM, "analysis": analysis}) for analysis in _ANALYSES]


def warmup():
    """Solve the warm-up scenes; returns [(analysis, integrator or "", seconds)]."""
    from .result import solve

    done = []
    for scene in scenes():
        start = time.perf_counter()
        solve(scene)
        done.append((scene.analysis.type, getattr(scene.analysis, "integrator", "") or "",
                     time.perf_counter() - start))
    return done
