"""ancf2d: planar finite elements in the absolute nodal coordinate formulation (ANCF).

Built on scikit-fem. The elements carry their dncm codes as public names: 2312, 2412, 2332,
2432 (plane bodies) and 1222 (the planar ANCF thin beam). The Python API has the nouns of the
command line::

    from ancf2d import load_scene, solve

    scene = load_scene("studies/scenes/small_cantilever.toml")
    for nx in (2, 4, 8):
        result = solve(scene.replace("mesh.rectangle.nx", nx))
        print(nx, result.probes["tip"].displacement, result.stats["wall_time_s"])

* :func:`load_scene`, :class:`Scene` (``Scene.from_dict``, ``scene.replace``): validated scenes;
* :func:`solve` -> :class:`Result` (arrays, ``to_json()``, ``field(points)``,
  ``to_pyvista()``);
* :func:`problem_from_scene` -> :class:`Problem` (``solve()``, ``stats``, ``trajectory``,
  ``solver``) for those who drive the solver themselves;
* :func:`sweep` -> (table, results): many variants of a scene on dask.distributed;
* :class:`InputError` (bad input, exit 2 on the command line), :class:`SolverError` (a failed
  solve, exit 3; ``error.result`` keeps the last converged state).

The names load on first use, so ``import ancf2d`` stays cheap.
"""

__version__ = "0.1.0"

__all__ = [
    "InputError",
    "Problem",
    "Result",
    "Scene",
    "SolverError",
    "__version__",
    "load_scene",
    "problem_from_scene",
    "solve",
    "sweep",
]

_HOMES = {
    "InputError": "errors",
    "SolverError": "errors",
    "Scene": "scene",
    "load_scene": "scene",
    "Problem": "problem",
    "problem_from_scene": "problem",
    "Result": "result",
    "solve": "result",
    "sweep": "sweeps",
}


def __getattr__(name):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'ancf2d' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{home}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
