"""Tests for the exact cantilever reference solutions in ``ancf2d.references``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from ancf2d.references import (
    ElasticaTip,
    beam_parameters,
    elastica_inextensible,
    elastica_inextensible_shape,
    elastica_reissner,
    plane_stress_tip_deflection,
    timoshenko_goodier_field,
    timoshenko_tip_deflection,
)

# Beam used for the linear and Reissner references: L = 0.5, h = 0.05, b = 0.01, E = 2e6, nu = 0.3
L_BEAM, H_BEAM, B_BEAM, E_MOD, NU = 0.5, 0.05, 0.01, 2.0e6, 0.3
P_LIN = 0.025
BETA_A = 1.0 / 1200.0
BETA_S = 0.0026

# p: (delta_V / L, delta_H / L, theta_tip)
INEXTENSIBLE = {
    0.25: (0.082745915354, 0.004117818410, 0.124292442114),
    1.0: (0.3017207738, 0.0564332363, 0.4613519497),
    5.0: (0.7137915236, 0.3876283607, 1.2153681176),
    10.0: (0.8106090249, 0.5549955978, 1.4302855388),
    100.0: (0.941421350862, 0.858578644563, 1.570645884660),
}
EXTENSIBLE = {
    1.0: (0.3018849674, 0.0562288323, 0.4614751085),
    10.0: (0.8172737089, 0.5540263823, 1.4319439715),
}
EXTENSIBLE_SHEAR = {
    1.0: (0.3039730572, 0.0568663157, 0.4610910010),
    5.0: (0.7205452614, 0.3892272280, 1.2124607391),
    10.0: (0.8225115859, 0.5570591127, 1.4266876578),
    100.0: (1.0368887385, 0.8649691435, 1.5704277522),
}


def _tip_tuple(tip: ElasticaTip) -> tuple[float, float, float]:
    return tip.delta_V_over_L, tip.delta_H_over_L, tip.theta_tip


def _shoot_reissner(p: float, beta_a: float, beta_s: float) -> tuple[float, float, float]:
    """Independent shooting solution of the Reissner cantilever (DOP853 + brentq)."""
    a = p * (beta_a - beta_s)

    def rhs(_s, y):
        theta, kappa = y[0], y[1]
        c, s = math.cos(theta), math.sin(theta)
        eps = p * beta_a * s
        gam = p * beta_s * c
        return [
            kappa,
            -p * c * (1.0 + a * s),
            (1.0 + eps) * c - gam * s,
            (1.0 + eps) * s + gam * c,
        ]

    def curvature_vanishes(_s, y):
        return y[1]

    curvature_vanishes.terminal = True
    curvature_vanishes.direction = -1.0

    def integrate_to_tip(kappa0: float, stop_at_zero_curvature: bool = False):
        events = curvature_vanishes if stop_at_zero_curvature else None
        return integrate.solve_ivp(
            rhs,
            (0.0, 1.0),
            [0.0, kappa0, 0.0, 0.0],
            method="DOP853",
            rtol=1e-13,
            atol=1e-14,
            events=events,
        )

    def residual(kappa0: float) -> float:
        # theta'(1) while theta rises monotonically over [0, 1]; once theta' vanishes at
        # s_e < 1 (the beam would swing back), -(1 - s_e) instead. Continuous, one sign change.
        sol = integrate_to_tip(kappa0, stop_at_zero_curvature=True)
        if sol.status == 1:
            return -(1.0 - float(sol.t_events[0][0]))
        return float(sol.y[1, -1])

    # theta'(0) for a tip angle of pi/2; slightly above it theta overshoots pi/2 and theta'(1) > 0
    kappa_max = 1.01 * math.sqrt(2.0 * p * (1.0 + 0.5 * a))
    kappa0 = optimize.brentq(residual, 1e-6 * kappa_max, kappa_max, xtol=1e-14, rtol=1e-15)
    theta, _, x, v = integrate_to_tip(kappa0).y[:, -1]
    return v, 1.0 - x, theta


# ----------------------------------------------------------------------------------------------
# Inextensible elastica


@pytest.mark.parametrize("p", sorted(INEXTENSIBLE))
def test_inextensible_reference_values(p):
    tip = elastica_inextensible(p)
    assert isinstance(tip, ElasticaTip)
    assert np.allclose(_tip_tuple(tip), INEXTENSIBLE[p], rtol=0.0, atol=1e-9)
    assert tip.max_axial_strain == 0.0
    assert tip.elliptic_k == pytest.approx(math.sqrt((1.0 + math.sin(tip.theta_tip)) / 2.0))


def test_inextensible_large_load_modulus_near_one():
    tip = elastica_inextensible(100.0)
    m1 = 1.0 - tip.elliptic_k**2
    assert 5.0e-9 < m1 < 6.5e-9
    # Asymptotics for k -> 1: delta_V -> 1 - (2 - sqrt 2)/sqrt p, delta_H -> 1 - sqrt(2/p).
    assert tip.delta_V_over_L == pytest.approx(1.0 - (2.0 - math.sqrt(2.0)) / 10.0, abs=1e-7)
    assert tip.delta_H_over_L == pytest.approx(1.0 - math.sqrt(2.0) / 10.0, abs=1e-7)


def test_inextensible_zero_load():
    tip = elastica_inextensible(0.0)
    assert _tip_tuple(tip) == (0.0, 0.0, 0.0)


def test_inextensible_accepts_numpy_scalar():
    assert elastica_inextensible(np.float64(1.0)) == elastica_inextensible(1)
    assert elastica_inextensible(np.array(1.0)) == elastica_inextensible(1.0)


@pytest.mark.parametrize("p", [-1.0, math.nan, math.inf, 1.0e6])
def test_inextensible_rejects_bad_load(p):
    with pytest.raises(ValueError):
        elastica_inextensible(p)


def test_inextensible_rejects_array_load():
    with pytest.raises(ValueError):
        elastica_inextensible(np.array([1.0, 2.0]))


def test_small_load_series():
    p = 0.01
    series = p / 3.0 - 4.0 * p**3 / 105.0 + 47.0 * p**5 / 5775.0
    assert elastica_inextensible(p).delta_V_over_L == pytest.approx(series, rel=1e-9, abs=0.0)


def test_inextensible_monotone_in_load():
    loads = [0.1, 0.5, 1.0, 2.0, 5.0, 20.0, 200.0, 2000.0]
    tips = [elastica_inextensible(p) for p in loads]
    for first, second in zip(tips[:-1], tips[1:], strict=True):
        assert second.delta_V_over_L > first.delta_V_over_L
        assert second.delta_H_over_L > first.delta_H_over_L
        assert second.theta_tip > first.theta_tip
    assert tips[-1].theta_tip <= math.pi / 2.0


# ----------------------------------------------------------------------------------------------
# Inextensible shape


@pytest.mark.parametrize("p", [0.25, 1.0, 10.0, 100.0])
def test_shape_endpoints(p):
    x, v, theta = elastica_inextensible_shape(p, np.array([0.0, 1.0]))
    tip = elastica_inextensible(p)
    assert np.allclose([x[0], v[0], theta[0]], 0.0, atol=1e-12)
    assert 1.0 - x[1] == pytest.approx(tip.delta_H_over_L, abs=1e-10)
    assert v[1] == pytest.approx(tip.delta_V_over_L, abs=1e-10)
    assert theta[1] == pytest.approx(tip.theta_tip, abs=1e-7)  # theta is flat at the tip


@pytest.mark.parametrize("p", [1.0, 5.0, 10.0])
def test_shape_matches_integrated_kinematics(p):
    """x' = cos(theta), v' = sin(theta) integrated with Gauss-Legendre over [0, s_i]."""
    s_pts = np.linspace(0.0, 1.0, 9)[1:]
    x, v, theta = elastica_inextensible_shape(p, s_pts)
    nodes, weights = np.polynomial.legendre.leggauss(40)
    for si, xi, vi in zip(s_pts, x, v, strict=True):
        sq = 0.5 * si * (nodes + 1.0)
        th = elastica_inextensible_shape(p, sq)[2]
        assert 0.5 * si * np.dot(weights, np.cos(th)) == pytest.approx(xi, abs=1e-11)
        assert 0.5 * si * np.dot(weights, np.sin(th)) == pytest.approx(vi, abs=1e-11)
    assert np.all(np.diff(theta) > 0.0)


def test_shape_satisfies_first_integral():
    p = 5.0
    s_pts = np.linspace(0.05, 0.95, 7)
    theta = elastica_inextensible_shape(p, s_pts)[2]
    theta0 = elastica_inextensible(p).theta_tip
    step = 1e-5
    theta_p = elastica_inextensible_shape(p, s_pts + step)[2]
    theta_m = elastica_inextensible_shape(p, s_pts - step)[2]
    slope = (theta_p - theta_m) / (2.0 * step)
    expected = np.sqrt(2.0 * p * (math.sin(theta0) - np.sin(theta)))
    assert np.allclose(slope, expected, rtol=1e-8, atol=0.0)


def test_shape_shapes_and_zero_load():
    x, v, theta = elastica_inextensible_shape(2.0, 0.5)
    assert x.shape == v.shape == theta.shape == ()
    s = np.linspace(0.0, 1.0, 6).reshape(2, 3)
    x, v, theta = elastica_inextensible_shape(0.0, s)
    assert np.array_equal(x, s)
    assert not v.any() and not theta.any()
    with pytest.raises(ValueError):
        elastica_inextensible_shape(1.0, [0.0, 1.5])


# ----------------------------------------------------------------------------------------------
# Reissner elastica


def test_beam_parameters():
    prm = beam_parameters(L_BEAM, H_BEAM, B_BEAM, E_MOD, NU)
    assert prm["I"] == pytest.approx(B_BEAM * H_BEAM**3 / 12.0)
    assert prm["A"] == pytest.approx(B_BEAM * H_BEAM)
    assert prm["EI"] == pytest.approx(E_MOD * prm["I"])
    assert prm["EA"] == pytest.approx(E_MOD * prm["A"])
    assert prm["G"] == pytest.approx(E_MOD / 2.6)
    assert prm["kGA"] == pytest.approx(5.0 / 6.0 * prm["G"] * prm["A"])
    assert prm["beta_a"] == pytest.approx(BETA_A, rel=1e-14)
    assert prm["beta_s"] == pytest.approx(BETA_S, rel=1e-14)


@pytest.mark.parametrize("p", sorted(EXTENSIBLE))
def test_reissner_extensible_reference_values(p):
    tip = elastica_reissner(p, BETA_A)
    assert np.allclose(_tip_tuple(tip), EXTENSIBLE[p], rtol=0.0, atol=1e-8)
    assert tip.max_axial_strain == pytest.approx(p * BETA_A * math.sin(tip.theta_tip))


@pytest.mark.parametrize("p", sorted(EXTENSIBLE_SHEAR))
def test_reissner_extensible_shear_reference_values(p):
    tip = elastica_reissner(p, BETA_A, BETA_S)
    assert np.allclose(_tip_tuple(tip), EXTENSIBLE_SHEAR[p], rtol=0.0, atol=1e-8)


@pytest.mark.parametrize(
    ("p", "beta_a", "beta_s"),
    [
        (1.0, BETA_A, BETA_S),
        (10.0, BETA_A, BETA_S),
        (5.0, BETA_A, 0.0),
        (4.0, 0.02, 0.05),
        (30.0, 0.01, 0.0),
        (100.0, BETA_A, BETA_S),
    ],
)
def test_reissner_matches_shooting(p, beta_a, beta_s):
    tip = elastica_reissner(p, beta_a, beta_s)
    assert np.allclose(_tip_tuple(tip), _shoot_reissner(p, beta_a, beta_s), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("p", [0.25, 1.0, 10.0, 100.0])
def test_reissner_reduces_to_inextensible(p):
    assert elastica_reissner(p, 0.0, 0.0) == elastica_inextensible(p)


def test_reissner_zero_load_and_bad_input():
    assert _tip_tuple(elastica_reissner(0.0, BETA_A, BETA_S)) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        elastica_reissner(1.0, -1e-3)
    with pytest.raises(ValueError):
        elastica_reissner(1.0, 0.0, -1e-3)
    with pytest.raises(ValueError):
        elastica_reissner(100.0, 0.0, 0.02)  # 1 + p (beta_a - beta_s) < 0


# ----------------------------------------------------------------------------------------------
# Linear references


def test_timoshenko_tip_deflection():
    delta = timoshenko_tip_deflection(P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM)
    bending = timoshenko_tip_deflection(P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM, math.inf)
    assert bending == pytest.approx(0.005, rel=1e-12)
    assert delta == pytest.approx(0.005 + 0.025 * 0.5 / (5.0 / 6.0 * 2e6 / 2.6 * 5e-4), rel=1e-12)
    assert delta == pytest.approx(0.005039, abs=5e-7)


PLANE_STRESS = {"A": 0.005, "B": 0.00504875, "C": 0.005034375, "D": 0.005040125, "E": 0.00503825}


@pytest.mark.parametrize("variant", sorted(PLANE_STRESS))
def test_plane_stress_tip_deflection(variant):
    delta = plane_stress_tip_deflection(P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM, variant)
    assert delta == pytest.approx(PLANE_STRESS[variant], rel=1e-12)


def test_plane_stress_default_and_bad_variant():
    args = (P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM)
    assert plane_stress_tip_deflection(*args) == plane_stress_tip_deflection(*args, "D")
    with pytest.raises(ValueError):
        plane_stress_tip_deflection(*args, "F")
    with pytest.raises(ValueError):
        timoshenko_goodier_field(0.0, 0.0, *args, variant="Z")


@pytest.mark.parametrize("variant", sorted(PLANE_STRESS))
def test_goodier_field_tip_matches_variant(variant):
    args = (P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM)
    u, v = timoshenko_goodier_field(L_BEAM, 0.0, *args, variant=variant)
    assert u == pytest.approx(0.0, abs=1e-18)
    assert -v == pytest.approx(plane_stress_tip_deflection(*args, variant), rel=1e-12)


def test_goodier_field_clamp_conditions():
    args = (P_LIN, L_BEAM, E_MOD, NU, B_BEAM, H_BEAM)
    h = H_BEAM
    y = np.linspace(-h / 2.0, h / 2.0, 201)
    d = 1e-7
    nodes, weights = np.polynomial.legendre.leggauss(8)
    yg, wg = 0.5 * h * nodes, 0.5 * h * weights

    def field(x, yy, variant):
        return timoshenko_goodier_field(x, yy, *args, variant=variant)

    scale = plane_stress_tip_deflection(*args, "A")
    # C is the default; u = v = 0 at the centroid and u = 0 at the corners.
    u, v = field(0.0, np.array([0.0, -h / 2.0, h / 2.0]), "C")
    assert np.allclose(u, 0.0, atol=1e-18 * scale) and v[0] == 0.0
    assert np.array_equal(
        np.asarray(field(0.3, y, "C")), np.asarray(timoshenko_goodier_field(0.3, y, *args))
    )
    # A: dv/dx = 0 at the centroid.
    dvdx = (field(d, 0.0, "A")[1] - field(-d, 0.0, "A")[1]) / (2.0 * d)
    assert abs(dvdx) < 1e-9 * scale / L_BEAM
    # B: du/dy = 0 at the centroid.
    dudy = (field(0.0, d, "B")[0] - field(0.0, -d, "B")[0]) / (2.0 * d)
    assert abs(dudy) < 1e-9 * scale / L_BEAM
    # D and E: zero least-squares rotation of the clamped section (exact with Gauss-Legendre).
    for variant in ("D", "E"):
        u0 = field(0.0, yg, variant)[0]
        assert abs(np.dot(wg, u0 * yg)) < 1e-14 * scale * h**2
    # D: v = 0 at the centroid; E: zero mean deflection of the clamped section.
    assert field(0.0, 0.0, "D")[1] == pytest.approx(0.0, abs=1e-20)
    assert abs(np.dot(wg, field(0.0, yg, "E")[1])) < 1e-14 * scale * h
