"""Run a scene: dispatch on ``analysis.type`` and return the results dictionary.

:func:`solve_scene` also returns the model and the solved state (the displacement u of the
coordinates for statics, the :class:`~ancf2d.solvers.dynamic.Trajectory` for dynamics), for
output that needs the whole field (VTK files, pictures).
"""

import numpy as np

from .build import build_dynamic, build_static
from .results import dynamic_results, relaxation_results, static_results
from .solvers.dynamic import DynamicProblem
from .solvers.relaxation import RelaxationProblem
from .solvers.static import StaticProblem


def run_static(scene, progress=None):
    """Solve a static scene by Newton with load stepping."""
    model, elimination, force, (names, points) = build_static(scene)
    a = scene.analysis
    problem = StaticProblem(model, elimination, force, load_steps=a.load_steps,
                            tolerance=a.tolerance, max_iterations=a.max_iterations)
    displacement = problem.solve()
    return static_results(scene, model, names, points, displacement, problem.stats), model, \
        displacement


def run_relaxation(scene, progress=None):
    """Solve a static scene by damped dynamic relaxation (the full load from the start)."""
    model, elimination, force, (names, points) = build_static(scene)
    a = scene.analysis
    problem = RelaxationProblem(model, elimination, force, tolerance=a.tolerance,
                                period=a.period, period_method=a.period_method,
                                max_steps=a.max_steps, steps_per_period=a.steps_per_period)
    displacement = problem.solve()
    return relaxation_results(scene, model, names, points, displacement, problem.stats), \
        model, displacement


def run_dynamic(scene, progress=None):
    """Integrate a dynamic scene from rest; ``progress(t)`` is called after each step."""
    model, constraints, elimination, gravity, other, (names, points) = build_dynamic(scene)
    a = scene.analysis
    problem = DynamicProblem(model, elimination, gravity, other, integrator=a.integrator,
                             t_end=a.t_end, dt=a.dt, rho_inf=a.rho_inf, rtol=a.rtol,
                             atol=a.atol, damping=a.damping, output_dt=a.output_dt,
                             max_newton=a.max_iterations, newton_tolerance=a.tolerance,
                             progress=progress)
    trajectory = problem.solve()
    matrix = constraints.matrix
    residual = max((float(np.abs(matrix @ u).max(initial=0.0)) for u in trajectory.displacement),
                   default=0.0)
    results = dynamic_results(scene, model, names, points, trajectory, problem.stats, residual)
    return results, model, trajectory


RUNNERS = {"static": run_static, "relaxation": run_relaxation, "dynamic": run_dynamic}


def solve_scene(scene, progress=None):
    """Solve a validated scene: (results dictionary, model, state).

    ``progress``, if given, is called with the simulated time during transient runs.
    """
    return RUNNERS[scene.analysis.type](scene, progress=progress)


def run_scene(scene, progress=None):
    """Solve a validated scene and return its results dictionary (see :mod:`ancf2d.results`)."""
    return solve_scene(scene, progress)[0]
