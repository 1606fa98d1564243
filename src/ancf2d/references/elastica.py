r"""The inextensible, shear-rigid cantilever elastica: its tip and its shape, exact.

Conventions as in :mod:`ancf2d.references`.

Inextensible elastica (Bisshopp & Drucker 1945)
-----------------------------------------------
With :math:`\theta(s)` the slope angle, equilibrium of moments gives

.. math:: \theta'' = -p \cos\theta, \qquad \theta(0) = 0, \qquad \theta'(1) = 0,

with first integral :math:`\theta'^2 = 2p(\sin\theta_0 - \sin\theta)`, where :math:`\theta_0`
is the tip angle. The substitution :math:`1 + \sin\theta = 2k^2 \sin^2\phi` with

.. math:: k^2 = \frac{1 + \sin\theta_0}{2}, \qquad \sin\phi_1 = \frac{1}{k\sqrt{2}}

(:math:`\phi` runs from :math:`\phi_1` at the clamp to :math:`\pi/2` at the tip) turns the
length condition into

.. math:: \sqrt{p} = K(k) - F(\phi_1, k),

and the tip values into

.. math::

    \frac{\delta_H}{L} = 1 - \sqrt{\frac{2\sin\theta_0}{p}}, \qquad
    \frac{\delta_V}{L} = 1 - \frac{2}{\sqrt{p}}\bigl[E(k) - E(\phi_1, k)\bigr], \qquad
    \theta_0 = \arcsin(2k^2 - 1).

:math:`F, E` are the incomplete and :math:`K, E` the complete elliptic integrals of the first
and second kind with modulus :math:`k`; scipy uses the parameter :math:`m = k^2`. The length
condition is solved for the complementary parameter :math:`m_1 = 1 - k^2`, with
``scipy.special.ellipkm1`` for :math:`K`, so that the solution stays accurate as :math:`k \to 1`
(:math:`m_1 \approx 5.7\times 10^{-9}` at :math:`p = 100`). The shape follows from the Jacobi
elliptic functions of :math:`u = \sqrt{p}\,s + F(\phi_1, k)`:

.. math::

    \sin\theta = 1 - 2\,\mathrm{dn}^2 u, \quad \cos\theta = 2k\,\mathrm{sn}\,u\,\mathrm{dn}\,u,
    \quad \frac{x}{L} = \sqrt{\frac{2}{p}}\bigl[\sqrt{\sin\theta_0} - \sqrt{2}\,k\,
    \mathrm{cn}\,u\bigr], \quad
    \frac{v}{L} = s - \frac{2}{\sqrt{p}}\bigl[E(\mathrm{am}\,u, k) - E(\phi_1, k)\bigr].

References
----------
K. E. Bisshopp and D. C. Drucker, "Large deflection of cantilever beams", Quarterly of Applied
Mathematics 3 (1945) 272-275.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special

#: Largest load parameter accepted by the elastica solvers. Beyond it the complementary
#: parameter ``m1`` (about ``16 exp(-2 sqrt(p))``) underflows double precision.
P_MAX = 1.0e5


@dataclass(frozen=True)
class ElasticaTip:
    """Tip response of the cantilever elastica under a dead load perpendicular to its axis.

    Attributes
    ----------
    delta_V_over_L : float
        Tip displacement along the load divided by the length, ``delta_V / L`` (positive).
    delta_H_over_L : float
        Shortening of the horizontal projection divided by the length,
        ``(L - x_tip) / L`` (positive).
    theta_tip : float
        Rotation of the tip cross-section in rad, positive in the sense of the deflection.
    elliptic_k : float
        Modulus ``k = sqrt((1 + sin(theta_tip)) / 2)`` of the elliptic integrals (scipy's
        parameter is ``m = k**2``).
    max_axial_strain : float
        Largest axial strain along the beam, ``p * beta_a * sin(theta_tip)``; zero for the
        inextensible elastica.
    """

    delta_V_over_L: float
    delta_H_over_L: float
    theta_tip: float
    elliptic_k: float
    max_axial_strain: float = 0.0


def _load_parameter(p) -> float:
    """Validate a scalar load parameter ``p = P L^2 / (E I)`` and return it as a float."""
    arr = np.asarray(p, dtype=float)
    if arr.ndim != 0:
        raise ValueError(f"p must be a scalar, got an array of shape {arr.shape}")
    value = float(arr)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"p must be finite and non-negative, got {value!r}")
    if value > P_MAX:
        raise ValueError(f"p = {value!r} exceeds the supported range p <= {P_MAX:g}")
    return value


class _Modulus:
    """Elliptic-modulus quantities for a tip angle, parametrised by ``r = log(2 m1 / sin th0)``.

    With ``w0 = sin(theta0)`` and ``m1 = 1 - k^2 = (1 - w0) / 2`` one has ``w0 = expit(-r)``
    and ``m1 = expit(r) / 2``, so both small quantities keep full relative precision:
    ``r -> +inf`` is the small-load limit, ``r -> -inf`` the large-load limit.
    """

    def __init__(self, r: float) -> None:
        self.w0 = float(special.expit(-r))  # sin(theta0)
        self.m1 = 0.5 * float(special.expit(r))  # complementary parameter 1 - k^2
        self.m = 1.0 - self.m1  # parameter k^2 (>= 1/2, so this is accurate)
        self.k = math.sqrt(self.m)
        # cos(theta0) = sqrt((1 - w0)(1 + w0)) = 2 sqrt(m1 m)
        self.theta0 = math.atan2(self.w0, 2.0 * math.sqrt(self.m1 * self.m))
        # tan(phi1) = 1 / sqrt(w0); psi1 = pi/2 - phi1 is the width of the phi interval
        self.phi1 = math.atan2(1.0, math.sqrt(self.w0))
        self.psi1 = math.atan(math.sqrt(self.w0))

    def k_minus_f(self) -> float:
        """``K(k) - F(phi1, k)`` without cancellation at either end of the load range."""
        # Addition theorem: K - F(phi1) = F(chi) with tan(phi1) tan(chi) = 1 / k'.
        tan_chi = math.sqrt(self.w0 / self.m1)
        if tan_chi * tan_chi * self.w0 <= 1.0:  # chi <= phi1: small loads, m1 >= 1/4
            return float(special.ellipkinc(math.atan(tan_chi), self.m))
        return float(special.ellipkm1(self.m1) - special.ellipkinc(self.phi1, self.m))

    def e_minus_e(self) -> float:
        """``E(k) - E(phi1, k)``."""
        return float(special.ellipe(self.m) - special.ellipeinc(self.phi1, self.m))


def _solve_modulus(length_minus_target) -> _Modulus:
    """Find ``r`` with ``length_minus_target(r) = 0``; the function decreases with ``r``."""
    lo, hi = -1.0, 1.0
    while length_minus_target(lo) <= 0.0:
        lo *= 2.0
        if lo < -2048.0:
            raise ValueError("could not bracket the tip angle (load parameter too large)")
    while length_minus_target(hi) >= 0.0:
        hi *= 2.0
        if hi > 2048.0:
            raise ValueError("could not bracket the tip angle (load parameter too small)")
    r = optimize.brentq(length_minus_target, lo, hi, xtol=1.0e-15, rtol=8.9e-16, maxiter=200)
    return _Modulus(r)


def _solve_inextensible(p: float) -> _Modulus:
    sqrt_p = math.sqrt(p)
    return _solve_modulus(lambda r: _Modulus(r).k_minus_f() - sqrt_p)


def elastica_inextensible(p: float) -> ElasticaTip:
    r"""Tip response of the inextensible, shear-rigid (Euler) elastica.

    Bisshopp & Drucker's elliptic-integral solution for a cantilever clamped at ``x = 0`` with a
    dead tip force ``P`` along ``-y`` (perpendicular to the undeformed axis).

    Parameters
    ----------
    p : float
        Load parameter ``P L^2 / (E I)`` (dimensionless, ``0 <= p <= 1e5``). A scalar.

    Returns
    -------
    ElasticaTip
        ``delta_V_over_L`` (tip deflection along the load / L), ``delta_H_over_L``
        (``(L - x_tip) / L``), ``theta_tip`` (tip rotation, rad, positive in the sense of the
        deflection), ``elliptic_k`` (modulus ``k``) and ``max_axial_strain = 0``. For ``p = 0``
        all displacements are zero and ``k = 1/sqrt(2)``.

    Notes
    -----
    Solves :math:`\sqrt{p} = K(k) - F(\phi_1, k)` for the complementary parameter
    :math:`m_1 = 1 - k^2` with ``brentq`` (using ``scipy.special.ellipkm1``), then
    :math:`\delta_H/L = 1 - \sqrt{2\sin\theta_0/p}`,
    :math:`\delta_V/L = 1 - (2/\sqrt{p})[E(k) - E(\phi_1, k)]` and
    :math:`\theta_0 = \arcsin(2k^2 - 1)`. The result is accurate to about 1e-13 absolute.

    Examples
    --------
    >>> tip = elastica_inextensible(1.0)
    >>> round(tip.delta_V_over_L, 10), round(tip.theta_tip, 10)
    (0.3017207738, 0.4613519497)
    """
    p = _load_parameter(p)
    if p == 0.0:
        return ElasticaTip(0.0, 0.0, 0.0, math.sqrt(0.5), 0.0)
    mod = _solve_inextensible(p)
    sqrt_p = math.sqrt(p)
    delta_v = 1.0 - 2.0 / sqrt_p * mod.e_minus_e()
    delta_h = 1.0 - math.sqrt(2.0 * mod.w0 / p)
    return ElasticaTip(delta_v, delta_h, mod.theta0, mod.k, 0.0)


def elastica_inextensible_shape(p: float, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Deformed shape of the inextensible elastica at reference arclength fractions ``s``.

    Parameters
    ----------
    p : float
        Load parameter ``P L^2 / (E I)`` (dimensionless, ``0 <= p <= 1e5``). A scalar.
    s : array_like
        Arclength fractions ``s / L`` in ``[0, 1]`` measured from the clamp.

    Returns
    -------
    x_over_L : numpy.ndarray
        Abscissa of the deformed centreline divided by ``L`` (``x = 0`` at the clamp).
    v_over_L : numpy.ndarray
        Deflection along the load divided by ``L`` (positive along ``-y``).
    theta : numpy.ndarray
        Slope (section rotation) in rad, positive in the sense of the deflection.

    All three have the shape of ``np.asarray(s)``.

    Notes
    -----
    With :math:`u = \sqrt{p}\,s + F(\phi_1, k)` and ``sn, cn, dn, am = ellipj(u, k**2)``:
    :math:`\sin\theta = 1 - 2\,\mathrm{dn}^2`, :math:`\cos\theta = 2k\,\mathrm{sn}\,\mathrm{dn}`,
    :math:`x/L = \sqrt{2/p}\,[\sqrt{\sin\theta_0} - \sqrt{2}\,k\,\mathrm{cn}]` and
    :math:`v/L = s - (2/\sqrt{p})[E(\mathrm{am}, k) - E(\phi_1, k)]`. At ``s = 1`` the values
    coincide with :func:`elastica_inextensible`.
    """
    p = _load_parameter(p)
    s_arr = np.asarray(s, dtype=float)
    if np.any(~np.isfinite(s_arr)) or np.any(s_arr < 0.0) or np.any(s_arr > 1.0):
        raise ValueError("s must lie in [0, 1]")
    if p == 0.0:
        return s_arr.copy(), np.zeros_like(s_arr), np.zeros_like(s_arr)
    mod = _solve_inextensible(p)
    sqrt_p = math.sqrt(p)
    f1 = float(special.ellipkinc(mod.phi1, mod.m))
    u = sqrt_p * s_arr + f1
    sn, cn, dn, ph = special.ellipj(u, mod.m)
    theta = np.arctan2(1.0 - 2.0 * dn * dn, 2.0 * mod.k * sn * dn)
    x = math.sqrt(2.0 / p) * (math.sqrt(mod.w0) - math.sqrt(2.0) * mod.k * cn)
    e1 = float(special.ellipeinc(mod.phi1, mod.m))
    v = s_arr - 2.0 / sqrt_p * (special.ellipeinc(ph, mod.m) - e1)
    return np.asarray(x, dtype=float), np.asarray(v, dtype=float), np.asarray(theta, dtype=float)

