r"""Columns under an axial tip load: buckling loads and Euler's elastica past them.

The clamped-free column of length :math:`L` under a dead axial compressive tip force
:math:`P` buckles at Euler's :math:`P_{cr} = \pi^2 E I / (4 L^2)`. With shear
deformation (shear stiffness :math:`\kappa G A`), Engesser's formula (Timoshenko & Gere,
Sec. 2.17) is :math:`P_{cr} = P_E / (1 + P_E / \kappa G A)`, Haringx's (shear along the
deformed normal) is :math:`P_{cr} = \kappa G A (\sqrt{1 + 4 P_E / \kappa G A} - 1) / 2`;
they differ by :math:`O((P_E / \kappa G A)^2)`. Past :math:`P_{cr}` the inextensible column
follows Euler's elastica: with the tip rotation :math:`\alpha` and
:math:`k = \sin(\alpha / 2)`,

.. math:: \frac{P}{P_{cr}} = \left(\frac{2 K(k)}{\pi}\right)^2, \qquad
          \frac{\delta}{L} = \frac{2 k}{K(k)}, \qquad
          \frac{x_\mathrm{tip}}{L} = \frac{2 E(k)}{K(k)} - 1,

(:math:`\delta` the lateral tip deflection, :math:`L - x_\mathrm{tip}` the axial shortening;
Timoshenko & Gere, Sec. 2.7).

References
----------
S. P. Timoshenko and J. M. Gere, *Theory of Elastic Stability*, 2nd ed., McGraw-Hill, 1961
(Sec. 2.1, 2.7: Euler's column and its elastica; Sec. 2.17: the effect of shear, Engesser's
formula).

J. A. Haringx, "On highly compressible helical springs and rubber rods, and their application
for vibration-free mountings", Philips Research Reports 3 (1948) 401-449.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy import optimize, special


def euler_critical_load(E: float, second_moment: float, length: float) -> float:
    """Euler's critical load of a clamped-free column, π² E I / (4 L²), N."""
    return math.pi**2 * E * second_moment / (4.0 * length**2)


def engesser_critical_load(euler_load: float, shear_stiffness: float) -> float:
    """Engesser's shear-corrected critical load P_E / (1 + P_E / κGA), N (Timoshenko & Gere,
    *Theory of Elastic Stability*, 1961, Sec. 2.17)."""
    return euler_load / (1.0 + euler_load / shear_stiffness)


def haringx_critical_load(euler_load: float, shear_stiffness: float) -> float:
    """Haringx's shear-corrected critical load κGA (√(1 + 4 P_E / κGA) - 1) / 2, N."""
    return 0.5 * shear_stiffness * (math.sqrt(1.0 + 4.0 * euler_load / shear_stiffness) - 1.0)


@dataclass(frozen=True)
class ColumnElastica:
    """The buckled clamped-free inextensible column (Euler's elastica) at one load.

    Attributes
    ----------
    load_ratio : float
        P / P_cr (>= 1).
    tip_rotation : float
        α, rad.
    deflection_over_L : float
        Lateral tip deflection δ / L.
    shortening_over_L : float
        Axial tip displacement (L - x_tip) / L.
    elliptic_k : float
        k = sin(α / 2).
    """

    load_ratio: float
    tip_rotation: float
    deflection_over_L: float
    shortening_over_L: float
    elliptic_k: float


def column_elastica(tip_rotation: float) -> ColumnElastica:
    """Euler's elastica of the clamped-free column with tip rotation α (0 < α < π), exact
    through the complete elliptic integrals K(k), E(k), k = sin(α/2)."""
    alpha = float(tip_rotation)
    if not 0.0 < alpha < math.pi:
        raise ValueError(f"tip rotation must satisfy 0 < alpha < pi, got {alpha!r}")
    k = math.sin(0.5 * alpha)
    m = k * k
    big_k, big_e = float(special.ellipk(m)), float(special.ellipe(m))
    return ColumnElastica(load_ratio=(2.0 * big_k / math.pi) ** 2, tip_rotation=alpha,
                          deflection_over_L=2.0 * k / big_k,
                          shortening_over_L=2.0 - 2.0 * big_e / big_k, elliptic_k=k)


def column_elastica_load(load_ratio: float) -> ColumnElastica:
    """Euler's elastica at P / P_cr = ``load_ratio`` > 1 (the tip rotation solved from
    (2 K(k) / π)² = P / P_cr by Brent's method)."""
    ratio = float(load_ratio)
    if not ratio > 1.0:
        raise ValueError(f"the column buckles only above P_cr: load ratio {ratio!r} <= 1")
    alpha = optimize.brentq(lambda a: column_elastica(a).load_ratio - ratio, 1e-12,
                            math.pi * (1.0 - 1e-15), xtol=1e-15, rtol=8.9e-16, maxiter=200)
    return column_elastica(alpha)
