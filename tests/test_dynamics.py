"""Transient dynamics: energy balance, agreement of integrators, rigid limit, constraints,
explicit stability."""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ancf2d.constraints import Constraints, point_rows
from ancf2d.constraints import eliminate as eliminate_constraints
from ancf2d.elements import get_element
from ancf2d.errors import SolverError
from ancf2d.mesh import create_rectangle
from ancf2d.model import Material, Model
from ancf2d.solvers.dynamic import DynamicProblem

L, H, G = 0.5, 0.1, 9.81


def pendulum(code="2432", nx=2, ny=1, young=2e5, **settings):
    """The flying lasagna: pinned at the left end's centroid, released from rest, horizontal."""
    family = get_element(code)
    mesh = create_rectangle(L, H, nx, ny, cells="quad" if family.cell == "quad" else "tri")
    model = Model(mesh, family, Material(young, 0.3, 0.01, 7800))
    constraints = Constraints(model.n)
    constraints.add(point_rows(model, [0.0, H / 2], "pin"), "pin")
    elimination = eliminate_constraints(constraints.matrix, np.zeros(len(constraints)), model.n)
    problem = DynamicProblem(model, elimination, model.gravity_force([0.0, -G]),
                             np.zeros(model.n), **settings)
    trajectory = problem.solve()
    point_a = np.array([model.displacements(u, [[L, H / 2]])[0]
                        for u in trajectory.displacement])
    return problem, trajectory, point_a, constraints.matrix


def test_undamped_energy_is_conserved_by_generalized_alpha():
    problem, trajectory, _, _ = pendulum(integrator="generalized-alpha", rho_inf=1.0, dt=1e-3,
                                         t_end=1.0, output_dt=0.01)
    total = np.array(trajectory.total)
    scale = problem.model.total_mass * G * L / 2
    # the pendulum swings through: kinetic energy reaches a sizeable part of m g L/2
    assert max(trajectory.kinetic) > 0.3 * scale
    assert np.abs(total - total[0]).max() < 1e-4 * scale


@pytest.mark.parametrize("code", ["2432", "2312"])
def test_generalized_alpha_measures_its_samples_as_the_kernel_does(code):
    """The step loop measures the samples (strain energy, smallest det F) itself: the same
    bits as the kernel's own calls at every sample; off-step samples (output_dt no multiple of
    dt) and damping included."""
    problem, trajectory, _, _ = pendulum(code, integrator="generalized-alpha", dt=1e-3,
                                         t_end=0.05, output_dt=0.0037, damping=0.5)
    model = problem.model
    strain = [model.kernel.energy(u) for u in trajectory.displacement]
    assert trajectory.strain == strain and max(strain) > 0.0
    smallest = min(model.min_jacobian(u) for u in trajectory.displacement)
    assert problem.stats.min_jacobian == min(1.0, smallest)


def test_damped_energy_decreases_and_balance_holds():
    problem, trajectory, _, _ = pendulum(integrator="generalized-alpha", rho_inf=1.0, dt=1e-3,
                                         t_end=0.6, output_dt=0.01, damping=0.5)
    total = np.array(trajectory.total)
    dissipated = np.array(trajectory.dissipated)
    scale = problem.model.total_mass * G * L / 2
    assert np.all(np.diff(total) < 1e-9 * scale)
    assert dissipated[-1] > 1e-3 * scale
    assert np.abs(total + dissipated - total[0]).max() < 1e-4 * scale


def test_damped_explicit_runs_keep_the_energy_account():
    """total + dissipated stays at its start value, to second order in the central
    difference's step (7.7e-5 of m g L/2 at dt = 0.5 dt_crit) and to rk45's tolerance; the
    samples fall inside steps, so the dissipated work is interpolated to them too."""
    problem, _, _, _ = pendulum(integrator="central-difference", dt=1e-5, t_end=1e-5)
    critical = problem.critical_step()
    scale = problem.model.total_mass * G * L / 2
    for settings, bound in (({"integrator": "central-difference", "dt": 0.5 * critical}, 2e-4),
                            ({"integrator": "rk45", "rtol": 1e-6, "atol": 1e-9}, 1e-8)):
        _, trajectory, _, _ = pendulum(t_end=0.6, output_dt=0.01, damping=0.5, **settings)
        total = np.array(trajectory.total)
        dissipated = np.array(trajectory.dissipated)
        assert np.all(np.diff(dissipated) >= 0.0) and dissipated[-1] > 0.2 * scale
        assert np.abs(total + dissipated - total[0]).max() < bound * scale, settings


def test_rk45_and_generalized_alpha_agree_at_the_free_end():
    _, _, a_implicit, _ = pendulum(integrator="generalized-alpha", rho_inf=1.0, dt=2.5e-4,
                                   t_end=0.4, output_dt=0.05)
    problem, _, a_explicit, _ = pendulum(integrator="rk45", rtol=1e-9, atol=1e-11, dt=1e-4,
                                         t_end=0.4, output_dt=0.05)
    assert np.abs(a_implicit - a_explicit).max() < 1e-4
    assert problem.stats.steps > 0 and problem.stats.rejected_steps >= 0


def rigid_pendulum_point_a(times):
    """Point A of a rigid L x H plate pinned at (0, H/2), released horizontal (own ODE)."""
    inertia = L**2 / 3 + H**2 / 12  # per unit mass, about the pin

    def rhs(_, y):
        return [y[1], -G * (L / 2) * np.cos(y[0]) / inertia]

    solution = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-12, atol=1e-14,
                         method="DOP853")
    theta = solution.y[0]
    return np.column_stack([L * np.cos(theta) - L, L * np.sin(theta)])


def test_very_stiff_pendulum_is_the_rigid_pendulum():
    _, trajectory, point_a, _ = pendulum(young=2e10, integrator="generalized-alpha",
                                         rho_inf=0.8, dt=1e-3, t_end=0.5, output_dt=0.05)
    exact = rigid_pendulum_point_a(np.array(trajectory.t))
    assert np.abs(point_a - exact).max() < 2e-4 * L


def test_constraints_hold_along_the_run():
    for integrator in ("generalized-alpha", "rk45"):
        _, trajectory, _, constraint_matrix = pendulum(integrator=integrator, dt=1e-3,
                                                       t_end=0.2, output_dt=0.02)
        residual = max(np.abs(constraint_matrix @ u).max() for u in trajectory.displacement)
        assert residual < 1e-10


def test_explicit_central_difference_below_and_above_its_critical_step():
    problem, _, _, _ = pendulum(integrator="central-difference", dt=1e-5, t_end=1e-5)
    critical = problem.critical_step()
    stable, _, a_stable, _ = pendulum(integrator="central-difference", dt=0.8 * critical,
                                      t_end=0.05, output_dt=0.05)
    _, _, a_reference, _ = pendulum(integrator="generalized-alpha", rho_inf=1.0, dt=1e-4,
                                    t_end=0.05, output_dt=0.05)
    assert np.abs(a_stable - a_reference).max() < 1e-5
    with pytest.raises(SolverError, match="stable step"):
        pendulum(integrator="central-difference", dt=1.5 * critical, t_end=0.2)


# -- the scene contract -------------------------------------------------------------------
SCENES = __import__("pathlib").Path(__file__).resolve().parents[1] / "studies" / "scenes"


def run_cli(argv, capsys):
    from ancf2d.cli import main

    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_dynamic_scene_end_to_end(capsys):
    status, out, err = run_cli(["run", str(SCENES / "pendulum.toml"), "--json",
                                "--set", "analysis.t_end=0.1"], capsys)
    assert status == 0, err
    assert err == ""  # no progress bar with --json
    results = json.loads(out)
    assert results["analysis"] == "dynamic" and results["integrator"] == "generalized-alpha"
    probe = results["probes"]["A"]
    assert len(probe["t"]) == len(probe["position"]) == len(probe["displacement"]) == 11
    assert probe["t"][-1] == pytest.approx(0.1)
    assert set(results["energy"]) >= {"t", "kinetic", "strain", "gravity", "dissipated",
                                      "total"}
    assert results["stats"]["constraint_residual"] < 1e-10
    for key in ("steps", "rejected_steps", "newton_iterations", "jacobian_evaluations",
                "wall_time_s"):
        assert key in results["stats"]


@pytest.mark.parametrize("override, text", [
    ("analysis.dt=0", "analysis.dt"),
    ("analysis.dt=-1e-3", "analysis.dt"),
    ("analysis.t_end=0", "analysis.t_end"),
    ('analysis.integrator="euler"', "analysis.integrator"),
])
def test_dynamic_bad_input(override, text, capsys):
    status, out, err = run_cli(["run", str(SCENES / "pendulum.toml"), "--json", "--set",
                                override], capsys)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: ") and text in err


def test_dynamics_needs_density(tmp_path, capsys):
    text = (SCENES / "pendulum.toml").read_text().replace("density = 7800\n", "")
    text = text.replace('[[load]]\ngravity = [0.0, -9.81]\n', "")
    scene = tmp_path / "no_density.toml"
    scene.write_text(text)
    status, out, err = run_cli(["run", str(scene)], capsys)
    assert status == 2 and "material.density" in err and err.count("\n") == 1


def test_explicit_instability_exits_3(capsys):
    status, out, err = run_cli(["run", str(SCENES / "pendulum.toml"), "--set",
                                'analysis.integrator="central-difference"', "--set",
                                "analysis.dt=5e-3", "--set", "analysis.t_end=0.5"], capsys)
    assert status == 3 and "stable step" in err and err.count("\n") == 1


def test_min_jacobian_flags_inverted_elements():
    problem, trajectory, _, _ = pendulum(integrator="generalized-alpha", dt=1e-3, t_end=0.3,
                                         output_dt=0.05)
    assert 0.0 < problem.stats.min_jacobian < 1.0  # the soft plate is compressed, not inverted
    model = problem.model
    mirrored = model.reference.reshape(-1, 2) * (-1.0, 1.0)  # r = (-x, y): det F = -1
    u = (mirrored - model.reference.reshape(-1, 2)).ravel()
    assert model.min_jacobian(u) == pytest.approx(-1.0)


def test_newton_accepts_the_coordinates_roundoff_on_fine_meshes(capsys):
    """The ellipsograph on 16 x 8 cells: near t = 0.29 s the step residual stalls at ~1e-8 of
    the load (coordinate round-off over cells of 2.5 mm, amplified by the stiffness) while the
    Newton correction is at the coordinates' round-off; such a step is converged."""
    status, out, err = run_cli(["run", str(SCENES / "ellipsograph.toml"), "--json", "--set",
                                "mesh.rectangle.nx=16", "--set", "mesh.rectangle.ny=8", "--set",
                                "analysis.dt=2e-3", "--set", "analysis.t_end=0.32"], capsys)
    assert status == 0, err
    result = json.loads(out)
    assert result["stats"]["steps"] == 160
    assert result["stats"]["constraint_residual"] < 1e-10
    # the 2 mm step is not the issue: the same run on 8 x 4 cells agrees to the mesh error
    status, out, _ = run_cli(["run", str(SCENES / "ellipsograph.toml"), "--json", "--set",
                              "mesh.rectangle.nx=8", "--set", "mesh.rectangle.ny=4", "--set",
                              "analysis.dt=2e-3", "--set", "analysis.t_end=0.32"], capsys)
    coarse = json.loads(out)["probes"]["midpoint"]["displacement"][-1]
    fine = result["probes"]["midpoint"]["displacement"][-1]
    assert np.allclose(fine, coarse, atol=1e-3)
