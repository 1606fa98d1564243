"""Run a scene: dispatch on ``analysis.type`` and return the results dictionary."""

from .build import build_static
from .results import relaxation_results, static_results
from .solvers.relaxation import RelaxationProblem
from .solvers.static import StaticProblem


def run_static(scene):
    """Solve a static scene by Newton with load stepping."""
    model, elimination, force, (names, points) = build_static(scene)
    a = scene.analysis
    problem = StaticProblem(model, elimination, force, load_steps=a.load_steps,
                            tolerance=a.tolerance, max_iterations=a.max_iterations)
    displacement = problem.solve()
    return static_results(scene, model, names, points, displacement, problem.stats)


def run_relaxation(scene):
    """Solve a static scene by damped dynamic relaxation (the full load from the start)."""
    model, elimination, force, (names, points) = build_static(scene)
    a = scene.analysis
    problem = RelaxationProblem(model, elimination, force, tolerance=a.tolerance,
                                period=a.period, period_method=a.period_method,
                                max_steps=a.max_steps, steps_per_period=a.steps_per_period)
    displacement = problem.solve()
    return relaxation_results(scene, model, names, points, displacement, problem.stats)


RUNNERS = {"static": run_static, "relaxation": run_relaxation}


def run_scene(scene):
    """Solve a validated scene and return its results dictionary (see :mod:`ancf2d.results`)."""
    return RUNNERS[scene.analysis.type](scene)
