"""Earlier entry points, kept for scripts that use them: :func:`solve_scene`, :func:`run_scene`.

New code uses :func:`ancf2d.solve` (a :class:`~ancf2d.result.Result`) or
:func:`ancf2d.problem_from_scene` (the problem object).
"""

from .result import solve


def solve_scene(scene, progress=None):
    """Solve a validated scene: (results dictionary, model, state).

    The state is the displacement u of the coordinates for statics and the
    :class:`~ancf2d.solvers.dynamic.Trajectory` for dynamics. ``progress``, if given, is called
    with the simulated time during transient runs.
    """
    result = solve(scene, progress=progress)
    state = result.trajectory if result.is_transient else result.displacement
    return result.to_json(), result.model, state


def run_scene(scene, progress=None):
    """Solve a validated scene and return its results dictionary (the results JSON)."""
    return solve(scene, progress=progress).to_json()
