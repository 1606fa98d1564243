"""Statics past load control's limits: inertia of the factorised tangent, arc-length
continuation through limit points, the equilibrium path and its stability, linear buckling
against Euler and Engesser, the post-buckling elastica of the column."""

import json
import math

import numpy as np
import pytest
import scipy.sparse as sp
from _studies import load_study
from scipy import integrate, optimize

from ancf2d.errors import SolverError
from ancf2d.linalg import ReducedPattern
from ancf2d.problem import problem_from_scene
from ancf2d.references import (
    column_elastica,
    column_elastica_load,
    engesser_critical_load,
    euler_critical_load,
    haringx_critical_load,
)
from ancf2d.scene import validate_scene
from ancf2d.solvers.buckling import linear_buckling

STUDY = load_study("stability_statics")
L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E * B * H**3 / 12


def cantilever_p100(nx, ny, **analysis):
    """The issue's p = 100 cantilever (Table 2 beam; two corner forces of 41.67 N), as the
    study builds it, with 5 load steps unless the analysis says otherwise."""
    if analysis.get("type") != "relaxation":
        analysis = {"load_steps": 5, **analysis}
    return STUDY.cantilever(nx, ny, analysis)


# column: L = 1 m, b = 0.01 m, E = 1e7 Pa, clamped at x = 0, axial tip load at x = L
CL, CE = 1.0, 1.0e7


def column(element, n, h, axial, lateral=0.0, ny=1, **analysis):
    if element == "1222":
        mesh = {"element": element, "line": {"length": CL, "n": n, "height": h}}
        loads = [{"at": [CL, 0.0], "force": [-axial, lateral]}]
        probe = [CL, 0.0]
    else:
        mesh = {"element": element, "rectangle": {"length": CL, "height": h, "nx": n, "ny": ny}}
        loads = [{"on": "right", "traction": [-axial / (h * B), lateral / (h * B)]}]
        probe = [CL, h / 2]
    return validate_scene({"mesh": mesh, "material": {"E": CE, "nu": NU, "thickness": B},
                           "support": [{"on": "left", "fix": "clamp"}], "load": loads,
                           "analysis": analysis, "probes": {"tip": probe}})


def euler_load(h):
    return euler_critical_load(CE, B * h**3 / 12, CL)


# -- inertia of the factorisations -----------------------------------------------------------
@pytest.mark.parametrize("band_flops", [1e12, 0.0], ids=["banded", "csr"])
def test_negative_pivots_count_the_negative_eigenvalues(band_flops):
    problem = problem_from_scene(cantilever_p100(4, 2))
    kernel, elimination = problem.model.kernel, problem.elimination
    _, data = kernel.tangent_data(np.zeros(problem.model.n))
    pattern = ReducedPattern(kernel._indptr, kernel._indices, elimination.T, band_flops)
    assert pattern.kind == ("banded" if band_flops else "csr")
    T = sp.csr_matrix(elimination.T)
    reduced = (T.T @ kernel.tangent(np.zeros(problem.model.n)) @ T).toarray()
    eigenvalues = np.linalg.eigvalsh(reduced)
    for shift_index in (0, 3, 17):  # a shift between two eigenvalues: that many negative
        shift = 0.5 * (eigenvalues[shift_index] + eigenvalues[shift_index + 1])
        diagonal = np.zeros_like(data)
        rows = np.repeat(np.arange(problem.model.n), np.diff(kernel._indptr))
        diagonal[rows == kernel._indices] = 1.0
        shifted = pattern.reduce(data) - shift * pattern.reduce(diagonal)
        # Tᵀ (K - σ I) T = reduced - σ TᵀT; TᵀT = I for the clamp's unit rows
        assert np.allclose((T.T @ T).toarray(), np.eye(T.shape[1]))
        factors = pattern.factorize(shifted)
        assert factors.negative_pivots() == shift_index + 1


# -- the p = 100 cantilever where load control fails ------------------------------------------
def relaxed_tip(nx, ny):
    scene = cantilever_p100(nx, ny, type="relaxation")
    return problem_from_scene(scene).solve().probes["tip"].displacement


def test_p100_16x2_load_control_fails_at_a_limit_point_and_says_what_it_saw():
    with pytest.raises(SolverError) as failure:
        problem_from_scene(cantilever_p100(16, 2)).solve()
    message = str(failure.value)
    assert "last converged load factor 0.32" in message
    assert "smallest det F is 0.4" in message  # the clamp corner, compressed, not inverted
    assert "arc-length" in message and "relaxation" in message


def test_p100_16x2_line_search_does_not_pass_the_limit_point():
    # measured (docs/statics.md): no Newton update reaches the far branch from the limit point
    with pytest.raises(SolverError, match="last converged load factor 0.32"):
        problem_from_scene(cantilever_p100(16, 2, line_search=True)).solve()


@pytest.fixture(scope="module")
def relaxed_16x2():
    return relaxed_tip(16, 2)


def test_p100_16x2_arc_length_traces_the_limit_points_to_the_relaxed_answer(relaxed_16x2):
    result = problem_from_scene(cantilever_p100(16, 2, control="arc-length")).solve()
    assert np.abs(result.probes["tip"].displacement - relaxed_16x2).max() < 1e-6
    path = result.path
    loads = path["load_factor"]
    assert loads[0] == 0.0 and loads[-1] == 1.0
    assert np.any(np.diff(loads) < 0.0)  # the load goes down past a limit point ...
    peak = int(np.argmax(loads[:np.argmax(np.diff(loads) < 0) + 1]))
    assert loads[peak] > 0.29 and np.min(loads[peak:]) < 0.1  # ... and up again to 1
    # the falling branches are unstable; the count changes at each limit point
    falling = np.diff(loads) < 0
    assert np.all(path["negative_eigenvalues"][1:][falling] >= 1)
    assert len(path["changes"]) >= 2 and result.stats["stable"]
    assert result.stats["control"] == "arc-length"


def test_p100_16x2_auto_switches_at_the_failure_and_agrees_with_relaxation(relaxed_16x2):
    result = problem_from_scene(cantilever_p100(16, 2, control="auto")).solve()
    assert np.abs(result.probes["tip"].displacement - relaxed_16x2).max() < 1e-6
    assert result.stats["control"] == "load+arc-length"
    assert result.stats["load_steps"] > 0 and result.stats["arc_length_steps"] > 0


@pytest.mark.parametrize("p", [0.1, 10.0])
def test_arc_length_whose_first_load_step_is_the_whole_load_stops_there(p):
    """With load_steps = 1 the first step (which sets the first arc length) is Newton at
    λ = 1: where it converges to a stable state, that is the answer. The continuation used to
    go on past λ = 1 and failed at λ ~ 1e32."""
    scene = validate_scene({
        "mesh": {"element": "2432", "rectangle": {"length": L, "height": H, "nx": 8, "ny": 1}},
        "material": {"E": E, "nu": NU, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, H / 2], "force": [0.0, -p * EI / L**2]}],
        "analysis": {"type": "static", "load_steps": 1}, "probes": {"tip": [L, H / 2]}})
    expected = problem_from_scene(scene).solve()
    arc = problem_from_scene(scene.replace("analysis.control", "arc-length")).solve()
    assert arc.stats["control"] == "arc-length" and arc.stats["stable"]
    assert np.array_equal(arc.displacement, expected.displacement)
    assert list(arc.path["load_factor"]) == [0.0, 1.0]


def test_auto_is_load_control_where_load_control_works():
    plain = problem_from_scene(cantilever_p100(8, 1)).solve()
    auto = problem_from_scene(cantilever_p100(8, 1, control="auto")).solve()
    assert auto.stats["control"] == "load" and auto.stats["arc_length_steps"] == 0
    assert np.array_equal(auto.displacement, plain.displacement)


# -- stability of the straight column -------------------------------------------------------
def test_perfect_column_above_the_critical_load_is_reported_unstable():
    h = 0.01
    result = problem_from_scene(column("1222", 16, h, 1.5 * euler_load(h), load_steps=3)).solve()
    ux, uy = result.probes["tip"].displacement
    assert uy == 0.0 and ux < 0.0  # the straight branch
    assert result.stats["stable"] is False and result.stats["negative_eigenvalues"] >= 1
    assert result.path["stable"][0] and not result.path["stable"][-1]
    (at, before, after), = result.path["changes"]
    assert (before, after) == (0, 1) and 2 / 3 < at <= 1.0  # passed P_cr = 2/3 of the load
    assert result.to_json()["stats"]["stable"] is False


def test_imperfect_column_follows_the_buckled_branch():
    h, ratio = 0.01, 1.5
    pcr = euler_load(h)
    result = problem_from_scene(column("1222", 16, h, ratio * pcr, 1e-3 * pcr,
                                       load_steps=10, control="arc-length")).solve()
    ux, uy = result.probes["tip"].displacement
    exact = column_elastica_load(ratio)
    assert result.stats["stable"]
    assert uy / CL == pytest.approx(exact.deflection_over_L, abs=2e-4)
    assert -ux / CL == pytest.approx(exact.shortening_over_L, abs=2e-4)
    # load control stays near the straight state: past P_cr that is the unstable
    # complementary branch (bent slightly against the imperfection), and it is reported so
    loaded = problem_from_scene(column("1222", 16, h, ratio * pcr, 1e-3 * pcr,
                                       load_steps=10)).solve()
    assert loaded.probes["tip"].displacement[1] < 0.0
    assert loaded.stats["stable"] is False and loaded.stats["negative_eigenvalues"] == 1


def test_post_buckling_path_follows_the_elastica_past_twice_the_critical_load():
    h = 0.01
    pcr = euler_load(h)
    result = problem_from_scene(column("1222", 16, h, 2.0 * pcr, 1e-3 * pcr, load_steps=10,
                                       control="arc-length")).solve()
    ratios = 2.0 * result.path["load_factor"]
    tip = result.path["probes"]["tip"]
    far = ratios > 1.4  # the imperfection's effect fades away from P_cr (1.3: 1.3e-4)
    assert far.sum() >= 4
    for ratio, (ux, uy) in zip(ratios[far], tip[far], strict=True):
        exact = column_elastica_load(ratio)
        assert uy / CL == pytest.approx(exact.deflection_over_L, abs=1e-4)
        assert -ux / CL == pytest.approx(exact.shortening_over_L, abs=2e-4)


# -- linear buckling ----------------------------------------------------------------------------
def test_beam_buckling_is_euler_within_1e_5():
    h = 0.001  # slender: the axial shortening shifts P_cr by about 2 P_cr/EA = 2e-7 here
    problem = problem_from_scene(column("1222", 16, h, 1.0, type="buckling", modes=2))
    result = problem.solve()
    factors = result.buckling["load_factors"]
    assert factors[0] / euler_load(h) == pytest.approx(1.0, abs=1e-5)
    assert factors[1] / euler_load(h) == pytest.approx(9.0, abs=1e-3)  # (3π/2)² / (π/2)²
    mode = result.buckling["probes"]["tip"][0]
    assert abs(mode[1]) == pytest.approx(1.0) and abs(mode[0]) < 1e-6  # lateral tip sway


def shear_corrected(h):
    shear = 5.0 / 6.0 * CE / (2 * (1 + NU)) * B * h
    return engesser_critical_load(euler_load(h), shear), shear


@pytest.mark.parametrize("element", ["2432", "2332"])
def test_strip_buckling_converges_to_engesser(element):
    h = 0.05  # L/h = 20: shear lowers P_cr by 0.16 %
    engesser, shear = shear_corrected(h)
    errors = []
    for n, ny in ((32, 2), (64, 4)):
        problem = problem_from_scene(column(element, n, h, 1.0, ny=ny, type="buckling"))
        factor = linear_buckling(problem.model, problem.elimination, problem.external_force)
        errors.append(factor.load_factors[0] / engesser - 1.0)
    # refinement moves towards Engesser, within 5e-4 on 64 x 4 (the plane-stress strip's own
    # converged difference is measured in studies/stability_statics.py)
    assert abs(errors[1]) < abs(errors[0]) and abs(errors[1]) < 5e-4
    assert abs(errors[1]) < abs(euler_load(h) / engesser - 1.0) / 3
    # Engesser and Haringx differ by O((P_E/κGA)^2) = 3e-6 here: the choice does not matter
    haringx = haringx_critical_load(euler_load(h), shear)
    assert abs(haringx / engesser - 1.0) < 5e-6


def test_buckling_of_a_tension_load_is_an_error():
    problem = problem_from_scene(column("1222", 8, 0.01, -1.0, type="buckling"))
    with pytest.raises(SolverError, match="positive"):
        problem.solve()


# -- the column elastica against a shooting solve --------------------------------------------
def shoot(ratio):
    """θ'' = -(P/EI) sin θ, θ(0) = 0, θ'(L) = 0 by shooting on θ'(0) (L = 1, P_cr = π²/4)."""
    load = ratio * math.pi**2 / 4

    def rhs(s, y):
        return [y[1], -load * math.sin(y[0]), math.cos(y[0]), math.sin(y[0])]

    def end_moment(slope):
        sol = integrate.solve_ivp(rhs, (0.0, 1.0), [0.0, slope, 0.0, 0.0], rtol=1e-12,
                                  atol=1e-13)
        return sol.y[1, -1], sol.y[:, -1]

    slope = optimize.brentq(lambda c: end_moment(c)[0], 1e-3, 2.0 * math.sqrt(load),
                            xtol=1e-14)
    _, (theta, _, x, y) = end_moment(slope)
    return theta, y, 1.0 - x


@pytest.mark.parametrize("ratio", [1.05, 1.5, 2.0, 3.0])
def test_column_elastica_matches_a_shooting_solve(ratio):
    exact = column_elastica_load(ratio)
    theta, deflection, shortening = shoot(ratio)
    assert exact.load_ratio == pytest.approx(ratio, rel=1e-13)
    assert exact.tip_rotation == pytest.approx(theta, abs=1e-8)
    assert exact.deflection_over_L == pytest.approx(deflection, abs=1e-8)
    assert exact.shortening_over_L == pytest.approx(shortening, abs=1e-8)


def test_column_elastica_tabulated_value():
    # Timoshenko & Gere (1961), Table 2-7: α = 60° gives P/P_cr = 1.152
    assert column_elastica(math.radians(60.0)).load_ratio == pytest.approx(1.1517, abs=1e-4)


# -- scene keys, results JSON, command line ----------------------------------------------------
def test_scene_keys_are_validated():
    from ancf2d.errors import InputError

    with pytest.raises(InputError, match="analysis.control"):
        cantilever_p100(4, 1, control="riks")
    with pytest.raises(InputError, match="analysis.line_search = 1: must be true or false"):
        cantilever_p100(4, 1, line_search=1)
    with pytest.raises(InputError, match="analysis.modes"):
        column("1222", 4, 0.01, 1.0, type="buckling", modes=0)


COLUMN_TOML = """
[mesh]
element = "1222"
line = { length = 1.0, n = 16, height = 0.001 }
[material]
E = 1.0e7
nu = 0.3
thickness = 0.01
[[support]]
on = "left"
fix = "clamp"
[[load]]
at = [1.0, 0.0]
force = [-1.0, 0.0]
[analysis]
type = "buckling"
modes = 2
[probes]
tip = [1.0, 0.0]
"""


def test_buckling_through_the_command_line(tmp_path, capfd):
    from ancf2d.cli import main

    path = tmp_path / "column.toml"
    path.write_text(COLUMN_TOML)
    assert main(["run", str(path), "--json"]) == 0
    out = json.loads(capfd.readouterr().out)
    assert out["analysis"] == "buckling" and len(out["buckling"]["load_factors"]) == 2
    assert out["buckling"]["load_factors"][0] == pytest.approx(euler_load(0.001), rel=1e-5)
    assert out["buckling"]["probes"]["tip"][0][1] == pytest.approx(1.0)
    assert main(["run", str(path), "--vtk", str(tmp_path / "vtk")]) == 0
    out = capfd.readouterr().out
    assert "mode 2: critical load factor" in out and "(2 modes)" in out
    assert sorted(p.name for p in (tmp_path / "vtk").iterdir()) == [
        "column.pvd", "column_0000.vtu", "column_0001.vtu"]


def test_path_in_the_results_json_of_an_auto_run(tmp_path, capfd):
    from ancf2d.cli import main

    path = tmp_path / "column.toml"
    path.write_text(COLUMN_TOML.replace('type = "buckling"\nmodes = 2',
                                        'type = "static"\nload_steps = 2\n'
                                        'control = "auto"').replace("-1.0, 0.0", "-5e-5, 0.0"))
    assert main(["run", str(path), "--json"]) == 0
    out = json.loads(capfd.readouterr().out)
    # 5e-5 N = 2.4 P_cr (< 9 P_cr, the second mode): load control stays straight
    assert out["stats"]["stable"] is False and out["stats"]["control"] == "load"
    assert out["path"]["load_factor"] == [0.5, 1.0]
    assert out["path"]["stable"] == [False, False]
    assert len(out["path"]["probes"]["tip"]) == 2
    assert main(["run", str(path)]) == 0
    assert "unstable: the tangent has 1 negative" in capfd.readouterr().out
