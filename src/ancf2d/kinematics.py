"""Planar kinematics and the plane-stress St. Venant-Kirchhoff stresses: the one home of the
formulas that the laws, the output, the dynamics and the studies evaluate.

Conventions (those of :mod:`ancf2d.laws` and the kernel): at a point the *displacement
gradient* is given by its rows, ``h[i, c] = ∂u_c/∂X_i`` (row i is the derivative along X_i of
the displacement u, so h = Hᵀ for the usual H = ∂u/∂X), and the deformation gradient is
F = I + hᵀ, ``F[c, i] = δ_ci + h[i, c]``. Strains are formed from h without cancellation:
E = (h + hᵀ + h hᵀ)/2 (not (FᵀF - I)/2), which keeps every digit of strains of 1e-6 on bodies of
size 1 m. Shear components are tensor (not engineering) components.

For the thin beam (1222) the rows are h = (r' - e_x, r''), ' = d/dx along the undeformed axis;
the cross-section director is n = J r'/|r'| (J the rotation by +90°), the point at height y of
the section sits at r + y n, and the fibre at height y stretches by λ = |r'| - y κ with
κ = r' × r''/|r'|² (Euler-Bernoulli kinematics, curvature per undeformed length).

Every function takes and returns plain components (floats or numpy arrays of one shape), so
the same formulas serve arrays of points (the output, the studies) and, compiled, one point of
the kernel's element loop: the ``*_point`` names are the numba-compiled versions, for
``@njit`` callers (:mod:`ancf2d.laws`).
"""

import numpy as np

from ._jit import njit

__all__ = [
    "beam_axis",
    "beam_fibre_stress",
    "cauchy_stress",
    "deformation_jacobian",
    "director",
    "director_offset",
    "fibre_stretch",
    "green_lagrange",
    "plane_stress_moduli",
    "second_piola_kirchhoff",
    "von_mises",
]


def green_lagrange(h00, h01, h10, h11):
    """Green-Lagrange strain E = (h + hᵀ + h hᵀ)/2 of the displacement-gradient rows.

    Returns (E11, E22, E12), dimensionless; E12 is the tensor shear.
    """
    e11 = h00 + 0.5 * (h00 * h00 + h01 * h01)
    e22 = h11 + 0.5 * (h10 * h10 + h11 * h11)
    e12 = 0.5 * (h01 + h10 + h00 * h10 + h01 * h11)
    return e11, e22, e12


def deformation_jacobian(h00, h01, h10, h11):
    """det F, F = I + hᵀ: the area ratio, <= 0 where the body turned inside out."""
    return (1.0 + h00) * (1.0 + h11) - h01 * h10


def plane_stress_moduli(young, nu):
    """(c, G) of plane stress: c = E/(1 - ν²), G = E/(2 (1 + ν)) = c (1 - ν)/2, Pa."""
    c = young / (1.0 - nu * nu)
    return c, 0.5 * c * (1.0 - nu)


def second_piola_kirchhoff(e11, e22, e12, c, nu, shear):
    """Plane-stress St. Venant-Kirchhoff S = C : E (Eqs. 15-17 of the paper).

    ``c``, ``shear`` from :func:`plane_stress_moduli`. Returns (S11, S22, S12), Pa.
    """
    s11 = c * (e11 + nu * e22)
    s22 = c * (e22 + nu * e11)
    s12 = 2.0 * shear * e12
    return s11, s22, s12


def cauchy_stress(h00, h01, h10, h11, s11, s22, s12):
    """Cauchy stress σ = F S Fᵀ / det F of the 2nd Piola-Kirchhoff stress S, the thickness
    taken as unchanged. Returns (σxx, σyy, σxy), Pa."""
    f00, f01, f10, f11 = 1.0 + h00, h10, h01, 1.0 + h11
    det = f00 * f11 - f01 * f10
    a00 = f00 * s11 + f01 * s12
    a01 = f00 * s12 + f01 * s22
    a10 = f10 * s11 + f11 * s12
    a11 = f10 * s12 + f11 * s22
    return ((a00 * f00 + a01 * f01) / det, (a10 * f10 + a11 * f11) / det,
            (a00 * f10 + a01 * f11) / det)


def von_mises(sxx, syy, sxy):
    """von Mises stress of a plane stress state (σzz = 0), Pa."""
    return np.sqrt(np.maximum(sxx**2 - sxx * syy + syy**2 + 3.0 * sxy**2, 0.0))


def beam_axis(h00, h01, h10, h11):
    """The beam axis at a point from the rows h = (r' - e_x, r'').

    Returns (|r'|², |r'|, ε = |r'| - 1, r' × r'', κ = r' × r''/|r'|²): the stretch, its strain
    (cancellation-free) and the curvature per undeformed length, 1/m.
    """
    a0, a1 = 1.0 + h00, h01
    gg = a0 * a0 + a1 * a1
    norm = np.sqrt(gg)
    eps = (2.0 * h00 + h00 * h00 + h01 * h01) / (norm + 1.0)
    cross = a0 * h11 - a1 * h10
    return gg, norm, eps, cross, cross / gg


def director(a0, a1):
    """The section's unit director n = J r'/|r'| of the axis tangent r' = (a0, a1)."""
    norm = np.sqrt(a0 * a0 + a1 * a1)
    return -a1 / norm, a0 / norm


def director_offset(a0, a1, y):
    """Displacement of the point at height y of a section relative to its axis point's,
    y (n - e_y), m: the point's displacement is u(x) + y (n - e_y)."""
    n0, n1 = director(a0, a1)
    return y * n0, y * (n1 - 1.0)


def fibre_stretch(norm, kappa, y):
    """Stretch λ = |r'| - y κ of the fibre at height y."""
    return norm - y * kappa


def beam_fibre_stress(stretch, young):
    """Strain and stresses of a fibre of the beam's energy ½ E (λ - 1)² per volume.

    Returns (Exx = (λ² - 1)/2, Sxx = E (λ - 1)/λ, σxx = E (λ - 1)); Pa for the stresses.
    """
    return 0.5 * (stretch**2 - 1.0), young * (stretch - 1.0) / stretch, young * (stretch - 1.0)


green_lagrange_point = njit(cache=True, inline="always")(green_lagrange)
plane_stress_moduli_point = njit(cache=True, inline="always")(plane_stress_moduli)
second_piola_kirchhoff_point = njit(cache=True, inline="always")(second_piola_kirchhoff)
beam_axis_point = njit(cache=True, inline="always")(beam_axis)
deformation_jacobian_point = njit(cache=True, inline="always")(deformation_jacobian)
