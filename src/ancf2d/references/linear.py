r"""Linear references for the end-loaded cantilever: Timoshenko's beam and the exact
plane-stress solution of Timoshenko & Goodier.

Timoshenko beam theory gives :math:`\delta = PL^3/(3EI) + PL/(kGA)`. The exact plane-stress
solution of Timoshenko & Goodier (*Theory of Elasticity*, sec. 21) for the end-loaded
cantilever depends on how the clamp is idealised; see :func:`plane_stress_tip_deflection`.

References
----------
S. P. Timoshenko and J. N. Goodier, *Theory of Elasticity*, 3rd ed., McGraw-Hill, 1970.

G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33 (1966)
335-340.
"""

from __future__ import annotations

import numpy as np

from .section import _section


def timoshenko_tip_deflection(
    P: float,
    L: float,
    E: float,
    nu: float,
    thickness: float,
    height: float,
    shear_factor: float = 5.0 / 6.0,
) -> float:
    """Linear Timoshenko-beam tip deflection of an end-loaded cantilever.

    Parameters
    ----------
    P : float
        Tip force in N (deflection is reported along the force).
    L : float
        Length in m.
    E : float
        Young's modulus in Pa.
    nu : float
        Poisson's ratio; enters through ``G = E / (2 (1 + nu))``.
    thickness : float
        Out-of-plane thickness ``b`` in m.
    height : float
        Section height ``h`` in m.
    shear_factor : float, optional
        Shear correction factor ``k`` (default 5/6).

    Returns
    -------
    float
        ``P L^3 / (3 E I) + P L / (k G A)`` in m, with ``I = b h^3 / 12`` and ``A = b h``.
    """
    inertia, area, shear_modulus = _section(E, nu, thickness, height)
    return P * L**3 / (3.0 * E * inertia) + P * L / (shear_factor * shear_modulus * area)


_VARIANTS = ("A", "B", "C", "D", "E")


def _check_variant(variant: str) -> str:
    key = str(variant).upper()
    if key not in _VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(_VARIANTS)}, got {variant!r}")
    return key


def plane_stress_tip_deflection(
    P: float,
    L: float,
    E: float,
    nu: float,
    thickness: float,
    height: float,
    variant: str = "D",
) -> float:
    r"""Tip deflection of the exact plane-stress cantilever (Timoshenko & Goodier).

    The end-loaded cantilever has a parabolic shear traction resultant ``P`` at the free end
    ``x = L`` (along ``-y``) and is held at ``x = 0``. The elasticity solution is exact for any
    clamp that is compatible with it; the clamp idealisations below differ by a rigid-body
    rotation (and, for E, a translation) and so give different tip deflections. With
    ``I = b h^3 / 12``, ``A = b h``, ``G = E / (2 (1 + nu))``, ``y`` from the centroid:

    ``"A"``
        ``u = v = 0`` and ``dv/dx = 0`` at the centroid of the clamped section (axis
        horizontal): ``P L^3 / (3 E I)``.
    ``"B"``
        ``u = v = 0`` and ``du/dy = 0`` at the centroid (section element vertical):
        ``P L^3 / (3 E I) + 3 P L / (2 G A)``.
    ``"C"``
        ``u = v = 0`` at the centroid and ``u = 0`` at the top and bottom corners of the
        clamped section: ``P L^3 / (3 E I) + (4 + 5 nu) P h^2 L / (24 E I)``.
    ``"D"`` (default)
        ``u = v = 0`` at the centroid and zero least-squares rotation of the clamped section,
        ``int u(0, y) y dy = 0``: ``P L^3 / (3 E I) + (8 + 9 nu) P h^2 L / (40 E I)``.
    ``"E"``
        Zero mean deflection ``int v(0, y) dy = 0`` and zero least-squares rotation (Cowper
        1966): ``P L^3 / (3 E I) + (12 + 11 nu) P h^2 L / (60 E I)``.

    Parameters
    ----------
    P : float
        Tip force in N.
    L : float
        Length in m.
    E : float
        Young's modulus in Pa.
    nu : float
        Poisson's ratio.
    thickness : float
        Out-of-plane thickness ``b`` in m.
    height : float
        Section height ``h`` in m.
    variant : {"A", "B", "C", "D", "E"}, optional
        Clamp idealisation (default ``"D"``).

    Returns
    -------
    float
        Deflection of the centroid of the tip section along the load, in m (positive).
    """
    key = _check_variant(variant)
    inertia, area, shear_modulus = _section(E, nu, thickness, height)
    ei = E * inertia
    bending = P * L**3 / (3.0 * ei)
    h2 = height * height
    if key == "A":
        return bending
    if key == "B":
        return bending + 3.0 * P * L / (2.0 * shear_modulus * area)
    if key == "C":
        return bending + (4.0 + 5.0 * nu) * P * h2 * L / (24.0 * ei)
    if key == "D":
        return bending + (8.0 + 9.0 * nu) * P * h2 * L / (40.0 * ei)
    return bending + (12.0 + 11.0 * nu) * P * h2 * L / (60.0 * ei)


def timoshenko_goodier_field(
    x,
    y,
    P: float,
    L: float,
    E: float,
    nu: float,
    thickness: float,
    height: float,
    variant: str = "C",
) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact plane-stress displacement field of the end-loaded cantilever.

    Parameters
    ----------
    x : array_like
        Axial coordinate in m, ``0`` at the clamp and ``L`` at the loaded end.
    y : array_like
        Transverse coordinate in m measured from the centroid, ``-h/2 <= y <= h/2``.
        Broadcast against ``x``.
    P : float
        Tip force in N, acting along ``-y``.
    L, E, nu, thickness, height : float
        Length (m), Young's modulus (Pa), Poisson's ratio, thickness ``b`` (m) and height
        ``h`` (m); ``I = b h^3 / 12``.
    variant : {"A", "B", "C", "D", "E"}, optional
        Clamp idealisation, as in :func:`plane_stress_tip_deflection` (default ``"C"``).

    Returns
    -------
    u, v : numpy.ndarray
        Displacements along ``x`` and ``y`` in m, in the global axes (so ``v < 0`` under a
        positive ``P``). ``-v(L, 0)`` equals ``plane_stress_tip_deflection`` of the same
        variant.

    Notes
    -----
    Variant C is

    .. math::

        u = \frac{P y}{6EI}\Bigl[(6L - 3x)x + (2 + \nu)\bigl(y^2 - \tfrac{h^2}{4}\bigr)\Bigr],
        \qquad
        v = -\frac{P}{6EI}\Bigl[3\nu y^2 (L - x) + \tfrac{(4 + 5\nu) h^2 x}{4}
        + (3L - x)x^2\Bigr].

    The other variants add the rigid motion ``u -= omega y``, ``v += omega x + c``: A has
    ``omega = (4 + 5 nu) P h^2 / (24 E I)``, B ``omega = -(2 + nu) P h^2 / (24 E I)``,
    D and E ``omega = -(2 + nu) P h^2 / (60 E I)``, and E also ``c = nu P L h^2 / (24 E I)``.
    """
    key = _check_variant(variant)
    x_arr, y_arr = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    inertia, _, _ = _section(E, nu, thickness, height)
    ei = E * inertia
    h2 = height * height
    c0 = P / (6.0 * ei)
    u = c0 * y_arr * ((6.0 * L - 3.0 * x_arr) * x_arr + (2.0 + nu) * (y_arr**2 - h2 / 4.0))
    v = -c0 * (
        3.0 * nu * y_arr**2 * (L - x_arr)
        + (4.0 + 5.0 * nu) * h2 * x_arr / 4.0
        + (3.0 * L - x_arr) * x_arr**2
    )
    omega = {
        "A": (4.0 + 5.0 * nu) * P * h2 / (24.0 * ei),
        "B": -(2.0 + nu) * P * h2 / (24.0 * ei),
        "C": 0.0,
        "D": -(2.0 + nu) * P * h2 / (60.0 * ei),
        "E": -(2.0 + nu) * P * h2 / (60.0 * ei),
    }[key]
    shift = nu * P * L * h2 / (24.0 * ei) if key == "E" else 0.0
    return u - omega * y_arr, v + omega * x_arr + shift

