"""ancf2d.kinematics against the textbook forms: F, E, S, σ, von Mises, the beam's director,
curvature and fibre stretch; the compiled point forms against the array forms."""

import numpy as np
import pytest

from ancf2d import kinematics as kin


@pytest.fixture(scope="module")
def gradients():
    """Displacement-gradient rows h[k, i, c] = ∂u_c/∂X_i of moderate deformations."""
    return np.random.default_rng(3).normal(0.0, 0.2, (50, 2, 2))


def rows(h):
    return h[:, 0, 0], h[:, 0, 1], h[:, 1, 0], h[:, 1, 1]


def deformation_gradient(h):
    return np.eye(2) + np.swapaxes(h, 1, 2)  # F[c, i] = δ_ci + h[i, c]


def test_green_lagrange_is_half_of_ftf_minus_identity(gradients):
    f = deformation_gradient(gradients)
    expected = 0.5 * (np.einsum("kci,kcj->kij", f, f) - np.eye(2))
    e11, e22, e12 = kin.green_lagrange(*rows(gradients))
    np.testing.assert_allclose(e11, expected[:, 0, 0], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(e22, expected[:, 1, 1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(e12, expected[:, 0, 1], rtol=1e-12, atol=1e-15)  # tensor shear


def test_green_lagrange_keeps_the_digits_of_small_strains():
    # u = 1e-9 x: E11 = 1e-9 + 5e-19; (FᵀF - I)/2 in floating point keeps only ~7 digits
    e11, _, _ = kin.green_lagrange(1e-9, 0.0, 0.0, 0.0)
    assert e11 == pytest.approx(1e-9 + 5e-19, rel=1e-15)


def test_det_f_and_cauchy_stress_against_matrix_products(gradients):
    f = deformation_gradient(gradients)
    np.testing.assert_allclose(kin.deformation_jacobian(*rows(gradients)), np.linalg.det(f),
                               rtol=1e-12)
    young, nu = 2.0e11, 0.3
    c, shear = kin.plane_stress_moduli(young, nu)
    s = kin.second_piola_kirchhoff(*kin.green_lagrange(*rows(gradients)), c, nu, shear)
    pk2 = np.stack([np.stack([s[0], s[2]], -1), np.stack([s[2], s[1]], -1)], -2)
    expected = np.einsum("kab,kbc,kdc->kad", f, pk2, f) / np.linalg.det(f)[:, None, None]
    sxx, syy, sxy = kin.cauchy_stress(*rows(gradients), *s)
    np.testing.assert_allclose(np.stack([sxx, syy, sxy], -1),
                               expected[:, [0, 1, 0], [0, 1, 1]], rtol=1e-10)


def test_second_piola_kirchhoff_is_plane_stress_hooke():
    young, nu = 210e9, 0.3
    c, shear = kin.plane_stress_moduli(young, nu)
    assert shear == pytest.approx(young / (2 * (1 + nu)), rel=1e-15)
    e = np.array([1e-3, -2e-4, 3e-4])  # E11, E22, E12 (tensor shear)
    hooke = young / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    expected = hooke @ (e * [1, 1, 2])  # Voigt form: engineering shear 2 E12
    np.testing.assert_allclose(kin.second_piola_kirchhoff(*e, c, nu, shear), expected,
                               rtol=1e-14)


def test_von_mises_of_uniaxial_and_shear_states():
    assert kin.von_mises(-5.0, 0.0, 0.0) == pytest.approx(5.0)
    assert kin.von_mises(0.0, 0.0, 2.0) == pytest.approx(2.0 * np.sqrt(3.0))
    assert kin.von_mises(1.0, 1.0, 0.0) == pytest.approx(1.0)  # equibiaxial


def test_beam_axis_of_a_stretched_circular_arc():
    radius, stretch, x = 0.7, 1.2, np.linspace(0.0, 2.0, 9)
    angle = stretch * x / radius  # r(x) = R (sin, 1 - cos)(λ x / R): |r'| = λ, κ = λ / R
    a0, a1 = stretch * np.cos(angle), stretch * np.sin(angle)
    b0, b1 = -stretch**2 / radius * np.sin(angle), stretch**2 / radius * np.cos(angle)
    gg, norm, eps, _, kappa = kin.beam_axis(a0 - 1.0, a1, b0, b1)
    np.testing.assert_allclose(gg, stretch**2, rtol=1e-14)
    np.testing.assert_allclose(norm, stretch, rtol=1e-14)
    np.testing.assert_allclose(eps, stretch - 1.0, rtol=1e-13)
    np.testing.assert_allclose(kappa, stretch / radius, rtol=1e-13)  # dθ/dx, undeformed x
    n0, n1 = kin.director(a0, a1)
    np.testing.assert_allclose(n0 * a0 + n1 * a1, 0.0, atol=1e-15)  # normal to the axis
    np.testing.assert_allclose(n0**2 + n1**2, 1.0, rtol=1e-15)
    np.testing.assert_allclose(a0 * n1 - a1 * n0, stretch, rtol=1e-14)  # J r': to the left


def test_beam_axial_strain_without_cancellation():
    _, _, eps, _, _ = kin.beam_axis(1e-12, 0.0, 0.0, 0.0)
    assert eps == pytest.approx(1e-12, rel=1e-14)  # sqrt(...) - 1 would keep ~4 digits


def test_director_offset_and_fibre_stress():
    # straight and unstretched: a fibre at height y stays above its axis point
    assert kin.director_offset(1.0, 0.0, 0.3) == pytest.approx((0.0, 0.0))
    # turned by 90°: the point at height y moves by (-y, -y)
    assert kin.director_offset(0.0, 1.0, 0.3) == pytest.approx((-0.3, -0.3))
    stretch = kin.fibre_stretch(1.0, 2.0, 0.05)  # |r'| = 1, κ = 2 1/m, y = 5 cm: λ = 0.9
    assert stretch == pytest.approx(0.9)
    exx, sxx, sigma = kin.beam_fibre_stress(stretch, 1e6)
    assert (exx, sxx, sigma) == pytest.approx((0.5 * (0.81 - 1), -1e5 / 0.9, -1e5))


def test_compiled_point_forms_equal_the_array_forms(gradients):
    for h in gradients[:5]:
        h00, h01, h10, h11 = h[0, 0], h[0, 1], h[1, 0], h[1, 1]
        assert kin.green_lagrange_point(h00, h01, h10, h11) == kin.green_lagrange(h00, h01, h10,
                                                                                  h11)
        assert kin.beam_axis_point(h00, h01, h10, h11) == pytest.approx(
            kin.beam_axis(h00, h01, h10, h11), rel=1e-15)
    assert kin.plane_stress_moduli_point(2e11, 0.3) == kin.plane_stress_moduli(2e11, 0.3)
    assert (kin.second_piola_kirchhoff_point(1e-3, 2e-3, 3e-3, 5.0, 0.3, 2.0)
            == kin.second_piola_kirchhoff(1e-3, 2e-3, 3e-3, 5.0, 0.3, 2.0))
