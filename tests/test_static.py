"""Newton with adaptive load stepping: large loads from few steps, cut-backs, failure report."""

import pytest

from ancf2d.errors import SolverError
from ancf2d.references import elastica_reissner
from ancf2d.run import run_scene
from ancf2d.scene import validate_scene

L, H, B, E, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
EI = E * B * H**3 / 12


def cantilever(element, p, load_steps, **mesh):
    force = p * EI / L**2
    if element == "1222":
        geometry = {"line": {"length": L, "n": mesh.get("n", 16), "height": H}}
        loads = [{"at": [L, 0.0], "force": [0.0, -force]}]
        probe = [L, 0.0]
    else:
        geometry = {"rectangle": {"length": L, "height": H, "nx": mesh.get("nx", 8),
                                  "ny": mesh.get("ny", 1)}}
        loads = [{"at": [L, 0.0], "force": [0.0, -force / 2]},
                 {"at": [L, H], "force": [0.0, -force / 2]}]
        probe = [L, H / 2]
    return validate_scene({
        "mesh": {"element": element, **geometry},
        "material": {"E": E, "nu": NU, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": loads,
        "analysis": {"type": "static", "load_steps": load_steps},
        "probes": {"tip": probe},
    })


def test_beam_p100_from_five_steps_is_the_extensible_elastica():
    results = run_scene(cantilever("1222", 100.0, 5, n=32))  # n = 16: 3.4e-5 (h^4)
    ux, uy = results["probes"]["tip"]["displacement"]
    exact = elastica_reissner(100.0, beta_a=H**2 / (12 * L**2), beta_s=0.0)
    assert -uy / L == pytest.approx(exact.delta_V_over_L, abs=1e-5)
    assert -ux / L == pytest.approx(exact.delta_H_over_L, abs=1e-5)
    assert results["stats"]["load_steps"] >= 5


def test_plane_p100_from_five_steps_converges_with_cutbacks_reported():
    # at p = 100 the root's lower fibre of this h/L = 0.1 strip is compressed past det F = 0
    # (bending strain κ h/2 = p h/(2L) = 5): an inverted answer, accepted here explicitly
    scene = cantilever("2432", 100.0, 5, nx=8, ny=2).replace("analysis.allow_inverted", True)
    with pytest.raises(SolverError, match="inside out"):
        run_scene(scene.replace("analysis.allow_inverted", False))
    results = run_scene(scene)
    stats = results["stats"]
    assert stats["min_jacobian"] < 0.0
    assert stats["load_steps"] >= 5 and stats["cutbacks"] >= 0
    assert stats["load_steps"] == 5 + stats["cutbacks"] or stats["cutbacks"] > 0
    ux, uy = results["probes"]["tip"]["displacement"]
    # the 2D strip at p = 100 is close to the elastica (0.94 L down, 0.86 L back); St. Venant-
    # Kirchhoff at large strains and the shear flexibility keep it within a few percent
    assert 0.9 < -uy / L < 1.1 and 0.8 < -ux / L < 0.95


def test_failure_reports_the_last_converged_load_factor():
    scene = validate_scene({**cantilever("2432", 100.0, 1).raw,
                            "analysis": {"type": "static", "load_steps": 1,
                                         "max_iterations": 2}})
    with pytest.raises(SolverError, match="last converged load factor"):
        run_scene(scene)
