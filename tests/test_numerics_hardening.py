"""Numerical hardening (issue 15): scenes with nothing free, tiny loads, scale and translation
invariance, bodies in pieces, micro-scale slope elements, sparse elimination."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from conftest import quad_strip, tri_strip

from ancf2d.cli import main
from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.errors import ArgumentError, InputError, SolverError
from ancf2d.model import Material, Model
from ancf2d.restraint import check_restrained
from ancf2d.run import run_scene
from ancf2d.scene import validate_scene
from ancf2d.solvers.static import StaticProblem

L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3


def cantilever_scene(scale=1.0, force=-0.0125, analysis="static", element="2432", nx=8, ny=1,
                     **extra):
    """The small cantilever (studies/scenes/small_cantilever.toml), every length times
    ``scale`` and the forces times scale² (so that the stresses, and the displacements over
    ``scale``, are unchanged)."""
    s = scale
    settings = {"type": analysis, **({"load_steps": 1} if analysis == "static" else {}), **extra}
    return validate_scene({
        "mesh": {"element": element, "rectangle": {"length": L * s, "height": H * s, "nx": nx,
                                                   "ny": ny}},
        "material": {"E": E, "nu": NU, "thickness": B * s, "density": 1000.0},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L * s, 0.0], "force": [0.0, force * s * s]},
                 {"at": [L * s, H * s], "force": [0.0, force * s * s]}],
        "analysis": settings,
        "probes": {"tip": [L * s, H / 2 * s]},
    })


def tip(results):
    return np.array(results["probes"]["tip"]["displacement"])


# -- nothing free ------------------------------------------------------------------------------
def pinned_everywhere(analysis, **extra):
    return validate_scene({
        "mesh": {"element": "2412", "rectangle": {"length": 1.0, "height": 0.1, "nx": 1,
                                                  "ny": 1}},
        "material": {"E": E, "nu": NU, "thickness": B, "density": 1000.0},
        "support": [{"on": "left", "fix": "clamp"}, {"on": "right", "fix": "clamp"}],
        "load": [{"at": [0.5, 0.05], "force": [0.0, -1.0]}, {"gravity": [0.0, -9.81]}],
        "analysis": {"type": analysis, **extra},
        "probes": {"middle": [0.5, 0.05]},
    })


@pytest.mark.parametrize(("analysis", "extra"), [
    ("static", {}), ("relaxation", {}),
    ("dynamic", {"t_end": 0.02, "dt": 1e-2, "integrator": "generalized-alpha"}),
    ("dynamic", {"t_end": 0.02, "dt": 1e-2, "integrator": "rk45"}),
    ("dynamic", {"t_end": 0.02, "dt": 1e-2, "integrator": "central-difference"}),
])
def test_a_body_with_nothing_free_has_the_trivial_answer(analysis, extra):
    """Every node held: no unknowns left. Was a ValueError on an empty reduction."""
    results = run_scene(pinned_everywhere(analysis, **extra))
    middle = results["probes"]["middle"]
    displacement = middle["displacement"]
    if analysis == "dynamic":
        assert len(displacement) == 3
        displacement = displacement[-1]
    assert displacement == [0.0, 0.0]


def test_an_over_held_one_element_beam_is_trivial():
    scene = validate_scene({
        "mesh": {"element": "1222", "line": {"length": 1.0, "n": 1, "height": 0.01}},
        "material": {"E": 2e9, "nu": 0.3, "thickness": 0.01},
        "support": [{"on": "left", "fix": "clamp"}, {"on": "right", "fix": "clamp"},
                    {"at": [0.5, 0.0], "fix": "clamp"}, {"at": [0.25, 0.0], "fix": "clamp"}],
        "load": [{"at": [0.5, 0.0], "force": [0.0, -1.0]}],
        "analysis": {"type": "static"},
        "probes": {"middle": [0.5, 0.0]},
    })
    assert run_scene(scene)["probes"]["middle"]["displacement"] == [0.0, 0.0]


# -- tiny loads --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def compliance():
    """Tip displacement per unit corner force in the linear range (a load of 1e-9 N)."""
    return tip(run_scene(cantilever_scene(force=-1e-9))) / 1e-9


@pytest.mark.parametrize("analysis", ["static", "relaxation"])
@pytest.mark.parametrize("force", [1e-170, 1e-300])
def test_tiny_loads_give_the_linear_answer(analysis, force, compliance):
    """Was a ZeroDivisionError (the load's norm underflowed to zero)."""
    displacement = tip(run_scene(cantilever_scene(force=-force, analysis=analysis)))
    # the axial displacement of a 1e-9 N load is mostly its quadratic shortening
    np.testing.assert_allclose(displacement, force * compliance, rtol=1e-8,
                               atol=1e-8 * force * abs(compliance[1]))


@pytest.mark.parametrize("force", [1e-320, 5e-324])
def test_subnormal_loads_give_the_linear_answer_to_their_digits(force, compliance):
    """A subnormal load (a few bits) still gives its linear answer, to the bits it has."""
    scene = cantilever_scene(force=-force)
    displacement = tip(run_scene(scene))
    expected = force * compliance
    assert np.all(np.isfinite(displacement))
    assert abs(displacement[1] - expected[1]) <= 1e-2 * abs(expected[1]) + 5e-323


def test_a_tiny_traction_gives_the_linear_answer():
    def scene(traction):
        return validate_scene({
            "mesh": {"element": "2432", "rectangle": {"length": L, "height": H, "nx": 4,
                                                      "ny": 1}},
            "material": {"E": E, "nu": NU, "thickness": B},
            "support": [{"on": "left", "fix": "clamp"}],
            "load": [{"on": "right", "traction": [0.0, -traction]}],
            "analysis": {"type": "static"},
            "probes": {"tip": [L, H / 2]},
        })

    reference = tip(run_scene(scene(1e-6))) / 1e-6
    np.testing.assert_allclose(tip(run_scene(scene(1e-170))), 1e-170 * reference, rtol=1e-8,
                               atol=1e-178 * abs(reference[1]))


# -- scale invariance --------------------------------------------------------------------------
@pytest.mark.parametrize("element", ["2432", "2332", "2412"])
@pytest.mark.parametrize("scale", [1e-5, 1e-6, 1e-9])
def test_the_scene_scaled_in_length_gives_the_scaled_answer(element, scale):
    """Lengths times s, forces times s²: displacements times s. Was exit 3 for s <= 1e-5 with
    the slope elements (the band factorisation's pivot test was relative to the largest
    diagonal, and slopes are stiffer than positions by 1/h²)."""
    reference = tip(run_scene(cantilever_scene(element=element)))
    scaled = tip(run_scene(cantilever_scene(scale, element=element))) / scale
    np.testing.assert_allclose(scaled, reference, rtol=1e-7)


def test_a_silicon_micro_beam_on_slope_elements_solves():
    """100 µm x 2 µm, 20 x 4 cells of 2432, E = 169 GPa: was exit 3 (singular pivot). The tip
    deflection under a small load is the Euler-Bernoulli one to the discretisation error."""
    length, height, thickness, young = 100e-6, 2e-6, 10e-6, 169e9
    force = 1e-7  # N, total at the tip: deflection ~ 0.6 % of the length
    scene = validate_scene({
        "mesh": {"element": "2432", "rectangle": {"length": length, "height": height,
                                                  "nx": 20, "ny": 4}},
        "material": {"E": young, "nu": 0.0, "thickness": thickness, "density": 2330.0},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"on": "right", "traction": [0.0, -force / (height * thickness)]}],
        "analysis": {"type": "static", "load_steps": 1},
        "probes": {"tip": [length, height / 2]},
    })
    deflection = -tip(run_scene(scene))[1]
    inertia = thickness * height**3 / 12
    np.testing.assert_allclose(deflection, force * length**3 / (3 * young * inertia), rtol=2e-3)


def test_relaxation_of_the_scaled_scene_gives_the_scaled_answer():
    reference = tip(run_scene(cantilever_scene(analysis="relaxation")))
    scaled = tip(run_scene(cantilever_scene(1e-6, analysis="relaxation"))) / 1e-6
    np.testing.assert_allclose(scaled, reference, rtol=1e-7)


# -- translation invariance: point location ----------------------------------------------------
@pytest.mark.parametrize(("mesh_of", "codes"), [(quad_strip, ("2412", "2432")),
                                                (tri_strip, ("2312", "2332"))])
@pytest.mark.parametrize("offset", [1e4, 1e7])
def test_points_are_located_far_from_the_origin(mesh_of, codes, offset):
    """0.5 m cells 1e4 m from the origin: scikit-fem's inverse map (absolute tolerance 1e-12)
    failed and a point was 'outside the body'. Located in coordinates relative to the body
    and scaled by its size, the cells and local coordinates are those at the origin."""
    base = mesh_of(8.0, 1.0, 16, 2)
    points = np.vstack([np.random.default_rng(0).uniform((0.0, 0.0), (8.0, 1.0), (30, 2)),
                        base.p.T])
    for code in codes:
        at_origin = Model(base, get_element(code), Material(E, NU, B))
        far = Model(replace(base, doflocs=base.p + offset), get_element(code),
                    Material(E, NU, B))
        cells, local = far.locate(points + offset)
        cells0, local0 = at_origin.locate(points)
        np.testing.assert_array_equal(cells, cells0)
        np.testing.assert_allclose(local, local0, atol=1e-8)
        with pytest.raises(ArgumentError, match="outside"):
            far.locate([[8.0 + offset + 1e-3, 0.5 + offset]])


@pytest.mark.parametrize("code", ["2412", "2432"])
def test_a_strip_translated_by_1e7_m_gives_the_same_answer(code):
    """The cantilever 1e7 m from the origin: its answer is the one at the origin to the
    digits that the mesh coordinates keep (ε · 1e7 m against 0.05 m cells: ~1e-7)."""
    def solve(offset):
        base = quad_strip(L, H, 8, 1)
        mesh = skfem.MeshQuad1(base.p + offset, base.t).with_boundaries(
            {"left": lambda x: x[0] <= offset + 1e-9})
        model = Model(mesh, get_element(code), Material(E, NU, B))
        constraints = Constraints(model.n)
        constraints.add(boundary_rows(model, "left", "clamp"), "left")
        check_restrained(model, constraints.matrix)
        elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
        force = sum(model.point_force(np.array([L, y]) + offset, (0.0, -0.0125))
                    for y in (0.0, H))
        u = StaticProblem(model, elimination, force, load_steps=1).solve()
        return model.displacements(u, np.array([[L, H / 2]]) + offset)[0]

    np.testing.assert_allclose(solve(1e7), solve(0.0), rtol=1e-6)


# -- bodies in pieces --------------------------------------------------------------------------
MATERIAL = Material(E, NU, B)


def held(model, *blocks):
    constraints = Constraints(model.n)
    for rows in blocks:
        constraints.add(rows, "test")
    check_restrained(model, constraints.matrix)


def two_squares(second):
    """A unit square [0, 1]² and a second one given by its vertices (indices into a point
    list): duplicated nodes (a loose piece), or a single shared node (a hinge)."""
    if second == "loose":  # the same place as a glued neighbour, but its own nodes
        p = np.array([[0, 1, 1, 0, 1, 2, 2, 1], [0, 0, 1, 1, 0, 0, 1, 1]], float)
        t = np.array([[0, 1, 2, 3], [4, 5, 6, 7]]).T
    elif second == "hinge":  # touching the first at its corner (1, 1)
        p = np.array([[0, 1, 1, 0, 2, 2, 1], [0, 0, 1, 1, 1, 2, 2]], float)
        t = np.array([[0, 1, 2, 3], [2, 4, 5, 6]]).T
    else:  # glued along the edge x = 1
        p = np.array([[0, 1, 1, 0, 2, 2], [0, 0, 1, 1, 0, 1]], float)
        t = np.array([[0, 1, 2, 3], [1, 4, 5, 2]]).T
    return skfem.MeshQuad1(p, t).with_boundaries({"left": lambda x: np.isclose(x[0], 0.0)})


@pytest.mark.parametrize("code", ["2412", "2432"])
def test_a_loose_piece_is_not_held(code):
    """Duplicated nodes at x = 1: the right square is free whatever holds the left one. The
    old check (three rigid motions of the whole body) passed it, and Newton failed (exit 3)."""
    model = Model(two_squares("loose"), get_element(code), MATERIAL)
    with pytest.raises(ArgumentError, match=r"2 pieces.*piece 2 \(1 cells around \[1.5, 0.5\]\)"
                                         r" is free"):
        held(model, boundary_rows(model, "left", "clamp"))
    held(model, boundary_rows(model, "left", "clamp"), point_rows(model, (1.5, 0.5), "clamp"))
    glued = Model(two_squares("glued"), get_element(code), MATERIAL)
    held(glued, boundary_rows(glued, "left", "clamp"))


def test_a_one_node_hinge_is_a_mechanism_of_the_position_elements():
    """Two 2412 squares sharing one corner turn about it; with the slope elements the shared
    gradient joins them rigidly."""
    model = Model(two_squares("hinge"), get_element("2412"), MATERIAL)
    with pytest.raises(ArgumentError, match=r"piece 2 .* rotation about \[1, 1\]"):
        held(model, boundary_rows(model, "left", "clamp"))
    held(model, boundary_rows(model, "left", "clamp"), point_rows(model, (2.0, 2.0), "x"))
    with pytest.raises(ArgumentError, match=r"piece 1 .* piece 2 .* against each other about "
                                         r"the node at \[1, 1\]"):
        held(model, point_rows(model, (0.0, 0.0), "pin"), point_rows(model, (2.0, 2.0), "pin"))
    slopes = Model(two_squares("hinge"), get_element("2432"), MATERIAL)
    held(slopes, boundary_rows(slopes, "left", "clamp"))


@pytest.mark.parametrize(("scale", "offset"), [(1e-12, 0.0), (1.0, 0.0), (1e6, 0.0), (1.0, 1e7),
                                               (1e-3, 1e4)])
def test_the_hold_check_is_scale_and_offset_invariant(scale, offset):
    """Was 'a translation along y is free' for a clamped 2432 strip at scale 1e-12: the rotation
    mode's slope entries were 1/size against translations of 1."""
    base = quad_strip(L, H, 8, 1)
    mesh = skfem.MeshQuad1(base.p * scale + offset, base.t).with_boundaries(
        {"left": lambda x: x[0] <= offset + 1e-9 * scale})
    for code in ("2412", "2432"):
        model = Model(mesh, get_element(code), MATERIAL)
        held(model, boundary_rows(model, "left", "clamp"))
        with pytest.raises(ArgumentError, match="translation along y"):
            held(model, boundary_rows(model, "left", "x"))
        with pytest.raises(ArgumentError, match="rotation about"):
            held(model, point_rows(model, (offset, offset), "pin"))


# -- sparse elimination ------------------------------------------------------------------------
def test_block_elimination_matches_the_dense_one_on_a_clamped_strip():
    """Clamped on three sides (selection rows, tangent rows, corners held twice) and a point
    clamp (rows coupling a cell's coordinates): the same constrained space as a dense QR of
    all rows, with the redundant corner rows dropped."""
    model = Model(quad_strip(2.0, 0.2, 20, 2), get_element("2432"), MATERIAL)
    constraints = Constraints(model.n)
    for side in ("left", "bottom", "top"):
        constraints.add(boundary_rows(model, side, "clamp"), side)
    constraints.add(point_rows(model, (1.23, 0.07), "clamp"), "point")
    C = constraints.matrix
    d = np.random.default_rng(0).standard_normal(C.shape[0])
    d = C @ np.linalg.lstsq(C.toarray(), d, rcond=None)[0]  # a consistent right-hand side
    elimination = eliminate(C, d, model.n)
    assert elimination.rank == np.linalg.matrix_rank(C.toarray())
    T = elimination.T.toarray()
    np.testing.assert_allclose(C @ T, 0.0, atol=1e-12)
    np.testing.assert_allclose(C @ elimination.g, d, atol=1e-12)
    assert np.linalg.matrix_rank(T) == model.n - elimination.rank
    with pytest.raises(ArgumentError, match="contradict"):
        eliminate(sp.vstack([C, C[:1]]), np.append(d, d[0] + 1.0), model.n)


# -- inverted static equilibria ----------------------------------------------------------------
def strongly_loaded(element, nx, ny, **analysis):
    """The cantilever at p = F L²/(EI) = 1000 (Table 2's elastica pushed far beyond p = 10):
    Newton finds an equilibrium with elements turned inside out."""
    force = 1000 * E * B * H**3 / 12 / L**2
    return validate_scene({
        "mesh": {"element": element, "rectangle": {"length": L, "height": H, "nx": nx,
                                                   "ny": ny}},
        "material": {"E": E, "nu": NU, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, 0.0], "force": [0.0, -force / 2]},
                 {"at": [L, H], "force": [0.0, -force / 2]}],
        "analysis": {"load_steps": 10, **analysis},
        "probes": {"tip": [L, H / 2]},
    })


@pytest.mark.parametrize(("element", "nx"), [("2432", 16), ("2332", 8)])
def test_an_inverted_static_equilibrium_is_a_solver_failure(element, nx):
    """Was exit 0 with det F = -1.0 somewhere. Now exit 3 unless analysis.allow_inverted."""
    with pytest.raises(SolverError, match=r"inside out \(smallest det F = -[\d.]+ <= 0\).*"
                                          r"analysis\.allow_inverted") as failure:
        run_scene(strongly_loaded(element, nx, 2))
    assert failure.value.displacement is not None
    results = run_scene(strongly_loaded(element, nx, 2, allow_inverted=True))
    assert results["stats"]["min_jacobian"] < -0.5


def test_static_results_carry_min_jacobian():
    results = run_scene(cantilever_scene())
    assert 0.9 < results["stats"]["min_jacobian"] < 1.0  # a bent strip: compressed fibres
    relaxed = run_scene(cantilever_scene(analysis="relaxation"))
    assert relaxed["stats"]["min_jacobian"] == pytest.approx(results["stats"]["min_jacobian"],
                                                             rel=1e-8)


def test_allow_inverted_must_be_a_boolean():
    with pytest.raises(InputError, match=r"analysis\.allow_inverted.*true or false"):
        cantilever_scene(allow_inverted=1)


# -- dynamics: stability and the energy balance -------------------------------------------------
def lasagna(**analysis):
    """studies/scenes/pendulum.toml (model I, 2 x 2432), with analysis keys overridden."""
    settings = {"type": "dynamic", "integrator": "generalized-alpha", "t_end": 1.0, "dt": 1e-3,
                "rho_inf": 0.9, "damping": 0.5, "output_dt": 0.01}
    gravity = analysis.pop("gravity", -9.81)
    return validate_scene({
        "mesh": {"element": "2432", "rectangle": {"length": 0.5, "height": 0.1, "nx": 2,
                                                  "ny": 1}},
        "material": {"E": 2.0e5, "nu": 0.3, "thickness": 0.01, "density": 7800.0},
        "support": [{"at": [0.0, 0.05], "fix": "pin"}],
        "load": [{"gravity": [0.0, gravity]}],
        "analysis": {**settings, **analysis},
        "probes": {"A": [0.5, 0.05]},
    })


def test_an_implicit_run_whose_energy_balance_fails_is_a_solver_failure():
    """One generalized-α step of 1 s: Newton converges, the plate stretches to twice its length
    and energy appears from nowhere (was exit 0). The balance error is reported in the stats
    and, past the energy scale (|Q_e| times the size, ~20 J here), fails the run."""
    with pytest.raises(SolverError, match=r"energy balance is off by .* J .* energy scale "
                                          r"19\.8 J"):
        run_scene(lasagna(dt=1.0))
    stats = run_scene(lasagna(t_end=0.2))["stats"]
    # m g L = 3.9 kg · 9.81 m/s² · 0.5 m, and the slope coordinates' share of the load
    assert 1.0 < stats["energy_scale"] / (3.9 * 9.81 * 0.5) < 1.1
    assert 0.0 < stats["energy_error"] < 1e-4 * stats["energy_scale"]


def test_central_difference_refuses_a_step_that_does_not_resolve_the_damping():
    """α dt >= 2: the damping's half steps turn the velocity's sign every step (answers off by
    several times the step's accuracy, exit 0 before)."""
    with pytest.raises(SolverError, match=r"alpha dt = 2 >= 2.*dt < 2/alpha = 0\.0002 s"):
        run_scene(lasagna(integrator="central-difference", dt=2e-4, damping=1e4, t_end=0.01))
    run_scene(lasagna(integrator="central-difference", dt=2e-4, damping=5e3, t_end=0.01))
    # the limit counts the step, not the damping alone
    run_scene(lasagna(integrator="central-difference", dt=1e-4, damping=1e4, t_end=0.01))


def test_central_difference_blow_up_under_a_tiny_load_is_caught():
    """Gravity 1e-12 and a step 3.5 times the stable one: the state grew x27 per sample and the
    run exited 0, because the blow-up test had an absolute floor of 1 µJ. Judged against the
    run's own energy scale it is caught; the stable step runs."""
    from ancf2d.problem import problem_from_scene

    critical = problem_from_scene(lasagna(integrator="central-difference", damping=0.0,
                                          gravity=-1e-12)).solver.critical_step()
    with pytest.raises(SolverError, match="central-difference is unstable"):
        run_scene(lasagna(integrator="central-difference", damping=0.0, gravity=-1e-12,
                          dt=3.5 * critical, t_end=0.1))
    run_scene(lasagna(integrator="central-difference", damping=0.0, gravity=-1e-12,
                      dt=0.9 * critical, t_end=0.1))


# -- end to end ---------------------------------------------------------------------------------
SMALL = Path(__file__).resolve().parents[1] / "studies" / "scenes" / "small_cantilever.toml"


def test_cli_tiny_and_huge_loads_exit_cleanly(capfd):
    """A subnormal load runs (exit 0, strict JSON, finite numbers); p = 1000 on a 2432 16 x 2
    strip is one line and exit 3; allowed, it runs and reports its negative min_jacobian."""
    status = main(["run", str(SMALL), "--json", "--set", "load.0.force=[0.0, -5e-324]",
                   "--set", "load.1.force=[0.0, -5e-324]"])
    out, err = capfd.readouterr()
    assert status == 0 and err == ""
    results = json.loads(out, parse_constant=lambda name: pytest.fail(f"non-strict {name}"))
    assert all(np.isfinite(results["probes"]["tip"]["displacement"]))
    huge = ["--set", "mesh.rectangle={length = 0.5, height = 0.05, nx = 16, ny = 2}",
            "--set", "load.0.force=[0.0, -416.6666666666667]",
            "--set", "load.1.force=[0.0, -416.6666666666667]", "--set", "analysis.load_steps=10"]
    status = main(["run", str(SMALL), "--json", *huge])
    out, err = capfd.readouterr()
    assert status == 3 and out == "" and err.count("\n") == 1 and "inside out" in err
    status = main(["run", str(SMALL), "--json", *huge, "--set", "analysis.allow_inverted=true"])
    out, err = capfd.readouterr()
    assert status == 0 and json.loads(out)["stats"]["min_jacobian"] < 0.0


def test_the_beam_axis_test_is_relative_to_the_beam():
    """A point 1e-13 m off the axis of a 1 µm beam is 1e-7 of its length off: not on the axis
    (the test was absolute, 1e-12 m)."""
    from conftest import line

    base = line(1.0, 4)
    micro = Model(replace(base, doflocs=base.p * 1e-6), get_element("1222"), MATERIAL,
                  section_height=1e-8)
    with pytest.raises(ArgumentError, match="axis"):
        micro.point_force(np.array([0.5e-6, 1e-13]), (0.0, 1.0))
    micro.point_force(np.array([0.5e-6, 1e-19]), (0.0, 1.0))
