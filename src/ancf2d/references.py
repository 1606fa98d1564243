r"""Exact reference solutions for a planar cantilever under a dead tip load.

One concept, exact solutions (over 600 lines because each needs its derivation: the elastica
by elliptic integrals, Reissner's beam, Timoshenko, the column elastica and its buckling
loads); nothing here depends on the rest of the package.

Problem and conventions
-----------------------
A straight cantilever of length :math:`L` lies along the :math:`x` axis and is clamped at
:math:`x = 0`. Its free end carries a dead (non-follower) force of magnitude :math:`P` along
:math:`-y`, i.e. perpendicular to the *undeformed* axis. The load parameter is

.. math:: p = \frac{P L^2}{E I}.

All results are reported in the sense of the deflection, so that they are positive for
:math:`P > 0`:

* :math:`\delta_V` -- tip displacement along the load (downward, positive),
* :math:`\delta_H = L - x_\mathrm{tip}` -- shortening of the horizontal projection (positive),
* :math:`\theta` -- rotation of the tip cross-section in radians (positive in the sense of the
  deflection, i.e. clockwise for a load along :math:`-y`).

Inside this module the deflection is written :math:`v` and counted positive along the load, and
the arclength fraction :math:`s \in [0, 1]` is measured from the clamp along the reference
(undeformed) axis. Unless stated otherwise, lengths are returned divided by :math:`L`.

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

Extensible, shear-deformable elastica (Reissner 1972)
-----------------------------------------------------
For a Reissner (geometrically exact) beam with axial and shear flexibility

.. math:: \beta_a = \frac{EI}{EA\,L^2}, \qquad \beta_s = \frac{EI}{kGA\,L^2},

:math:`\theta` is the rotation of the cross-section, the axial strain and shear strain are
:math:`\varepsilon = p\beta_a\sin\theta` and :math:`\gamma = p\beta_s\cos\theta`, and

.. math::

    x' = (1 + \varepsilon)\cos\theta - \gamma\sin\theta = \cos\theta\,(1 + a\sin\theta), \qquad
    v' = (1 + \varepsilon)\sin\theta + \gamma\cos\theta,

.. math:: \theta'' = -p\cos\theta\,\bigl[1 + a\sin\theta\bigr], \qquad a = p(\beta_a - \beta_s),

with :math:`\theta(0) = 0`, :math:`\theta'(1) = 0`. The first integral is

.. math::

    \theta'^2 = 2p\Bigl[(\sin\theta_0 - \sin\theta)
    + \frac{a}{2}(\sin^2\theta_0 - \sin^2\theta)\Bigr]
    = 2p(\sin\theta_0 - \sin\theta)\,g, \qquad g = 1 + \frac{a}{2}(\sin\theta_0 + \sin\theta).

The length condition :math:`\int_0^{\theta_0} d\theta/\theta' = 1` is solved for
:math:`\theta_0` with ``brentq``. The same substitution as above gives
:math:`ds = d\phi / (\sqrt{p}\,\Delta\sqrt{g})` with :math:`\Delta = \sqrt{1 - k^2\sin^2\phi}`,
which removes the :math:`1/\sqrt{\cdot}` endpoint singularity. Writing
:math:`1/\sqrt{g} = 1/\sqrt{g_0} + (1/\sqrt{g} - 1/\sqrt{g_0})`, with
:math:`g_0 = 1 + a\sin\theta_0`, splits every integral into the elliptic integrals above (which
carry the logarithmic singularity as :math:`k \to 1`) plus a bounded, smooth correction that is
integrated with adaptive quadrature. Because :math:`x' = -\theta''/p`, the tip abscissa is exact:
:math:`x_\mathrm{tip}/L = \theta'(0)/p = \sqrt{(2\sin\theta_0 + a\sin^2\theta_0)/p}`.

Linear references
-----------------
Timoshenko beam theory gives :math:`\delta = PL^3/(3EI) + PL/(kGA)`. The exact plane-stress
solution of Timoshenko & Goodier (*Theory of Elasticity*, sec. 21) for the end-loaded
cantilever depends on how the clamp is idealised; see :func:`plane_stress_tip_deflection`.

References
----------
K. E. Bisshopp and D. C. Drucker, "Large deflection of cantilever beams", Quarterly of Applied
Mathematics 3 (1945) 272-275.

E. Reissner, "On one-dimensional finite-strain beam theory: the plane problem", ZAMP 23 (1972)
795-804.

S. P. Timoshenko and J. N. Goodier, *Theory of Elasticity*, 3rd ed., McGraw-Hill, 1970.

G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33 (1966)
335-340.

S. P. Timoshenko and J. M. Gere, *Theory of Elastic Stability*, 2nd ed., McGraw-Hill, 1961
(Sec. 2.1, 2.7: Euler's column and its elastica; Sec. 2.17: the effect of shear, Engesser's
formula).

J. A. Haringx, "On highly compressible helical springs and rubber rods, and their application
for vibration-free mountings", Philips Research Reports 3 (1948) 401-449.

Columns under an axial tip load
-------------------------------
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate, optimize, special

__all__ = [
    "ColumnElastica",
    "ElasticaTip",
    "beam_parameters",
    "column_elastica",
    "column_elastica_load",
    "engesser_critical_load",
    "euler_critical_load",
    "haringx_critical_load",
    "elastica_inextensible",
    "elastica_inextensible_shape",
    "elastica_reissner",
    "plane_stress_tip_deflection",
    "timoshenko_goodier_field",
    "timoshenko_tip_deflection",
]

#: Largest load parameter accepted by the elastica solvers. Beyond it the complementary
#: parameter ``m1`` (about ``16 exp(-2 sqrt(p))``) underflows double precision.
P_MAX = 1.0e5

_QUAD_OPTS = {"epsabs": 1.0e-15, "epsrel": 1.0e-13, "limit": 200}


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


class _ReissnerIntegrals:
    """Integrals over ``psi = pi/2 - phi`` in ``[0, psi1]`` for the Reissner elastica."""

    def __init__(self, mod: _Modulus, a: float) -> None:
        self.mod = mod
        self.a = a
        self.g0 = 1.0 + a * mod.w0
        self.sqrt_g0 = math.sqrt(self.g0)

    def _terms(self, psi: float) -> tuple[float, float, float]:
        """Return ``(Delta, w, 1/sqrt(g) - 1/sqrt(g0))`` at ``psi``."""
        mod = self.mod
        s2 = math.sin(psi) ** 2
        delta = math.sqrt(mod.m1 + mod.m * s2)
        w = mod.w0 - 2.0 * mod.m * s2  # sin(theta)
        g = self.g0 - self.a * mod.m * s2
        sqrt_g = math.sqrt(g)
        d = self.a * mod.m * s2 / (sqrt_g * self.sqrt_g0 * (sqrt_g + self.sqrt_g0))
        return delta, w, d

    def _quad(self, func) -> float:
        if self.mod.psi1 == 0.0:
            return 0.0
        value, _ = integrate.quad(func, 0.0, self.mod.psi1, **_QUAD_OPTS)
        return float(value)

    def length(self) -> float:
        r"""``sqrt(p) * length = int dpsi / (Delta sqrt(g))``."""
        main = self.mod.k_minus_f() / self.sqrt_g0
        if self.a == 0.0:
            return main

        def corr(psi: float) -> float:
            delta, _, d = self._terms(psi)
            return d / delta

        return main + self._quad(corr)

    def delta_over_sqrt_g(self) -> float:
        r"""``int Delta / sqrt(g) dpsi``."""
        main = self.mod.e_minus_e() / self.sqrt_g0
        if self.a == 0.0:
            return main

        def corr(psi: float) -> float:
            delta, _, d = self._terms(psi)
            return delta * d

        return main + self._quad(corr)

    def w_delta_over_sqrt_g(self) -> float:
        r"""``int w Delta / sqrt(g) dpsi`` with ``w = sin(theta)``."""
        mod = self.mod
        main = mod.w0 * mod.e_minus_e() / self.sqrt_g0

        def corr(psi: float) -> float:
            delta, w, d = self._terms(psi)
            s2 = math.sin(psi) ** 2
            return delta * (w * d - 2.0 * mod.m * s2 / self.sqrt_g0)

        return main + self._quad(corr)


def elastica_reissner(p: float, beta_a: float, beta_s: float = 0.0) -> ElasticaTip:
    r"""Tip response of the extensible, optionally shear-deformable (Reissner) elastica.

    Parameters
    ----------
    p : float
        Load parameter ``P L^2 / (E I)`` (dimensionless, ``0 <= p <= 1e5``). A scalar.
    beta_a : float
        Axial flexibility ``E I / (E A L^2)`` (dimensionless, ``>= 0``); for a rectangular
        section ``h^2 / (12 L^2)``.
    beta_s : float, optional
        Shear flexibility ``E I / (k G A L^2)`` (dimensionless, ``>= 0``); 0 (default) is a
        shear-rigid beam. For a rectangular section ``2 (1 + nu) h^2 / (12 k L^2)``.

    Returns
    -------
    ElasticaTip
        ``delta_V_over_L``, ``delta_H_over_L``, ``theta_tip`` (section rotation, rad),
        ``elliptic_k = sqrt((1 + sin(theta_tip)) / 2)`` and ``max_axial_strain =
        p beta_a sin(theta_tip)``. With ``beta_a = beta_s = 0`` this is
        :func:`elastica_inextensible`.

    Raises
    ------
    ValueError
        If ``p`` or the flexibilities are out of range, or if ``1 + p (beta_a - beta_s) <= 0``
        (then the bending moment no longer decreases monotonically towards the tip and the
        first-integral solution does not apply).

    Notes
    -----
    Strains ``eps = p beta_a sin(theta)``, ``gamma = p beta_s cos(theta)``; kinematics
    ``x' = (1 + eps) cos(theta) - gamma sin(theta)``, ``v' = (1 + eps) sin(theta) +
    gamma cos(theta)``; equilibrium ``theta'' = -p cos(theta) [1 + a sin(theta)]`` with
    ``a = p (beta_a - beta_s)``, ``theta(0) = 0``, ``theta'(1) = 0``. The tip angle is found
    with ``brentq`` from the arclength condition of the first integral, and ``x``, ``v`` are
    integrated over the angle (see the module docstring). Accurate to about 1e-12 absolute.
    """
    p = _load_parameter(p)
    beta_a = float(beta_a)
    beta_s = float(beta_s)
    for name, value in (("beta_a", beta_a), ("beta_s", beta_s)):
        if not math.isfinite(value) or value < 0.0:
            raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    if p == 0.0:
        return ElasticaTip(0.0, 0.0, 0.0, math.sqrt(0.5), 0.0)
    a = p * (beta_a - beta_s)
    if 1.0 + a <= 0.0:
        raise ValueError(
            f"1 + p (beta_a - beta_s) = {1.0 + a!r} must be positive for this solution"
        )
    sqrt_p = math.sqrt(p)

    def residual(r: float) -> float:
        return _ReissnerIntegrals(_Modulus(r), a).length() - sqrt_p

    mod = _solve_modulus(residual)
    ints = _ReissnerIntegrals(mod, a)
    int_w = 1.0 - 2.0 / sqrt_p * ints.delta_over_sqrt_g()  # int sin(theta) ds
    delta_v = p * beta_s + int_w
    if a != 0.0:
        int_w2 = int_w - 2.0 / sqrt_p * ints.w_delta_over_sqrt_g()  # int sin^2(theta) ds
        delta_v += a * int_w2
    x_tip = math.sqrt((2.0 * mod.w0 + a * mod.w0 * mod.w0) / p)
    return ElasticaTip(delta_v, 1.0 - x_tip, mod.theta0, mod.k, p * beta_a * mod.w0)


def _section(E: float, nu: float, thickness: float, height: float) -> tuple[float, float, float]:
    """Return ``(I, A, G)`` of a rectangular ``thickness x height`` section."""
    inertia = thickness * height**3 / 12.0
    area = thickness * height
    shear_modulus = E / (2.0 * (1.0 + nu))
    return inertia, area, shear_modulus


def beam_parameters(
    length: float,
    height: float,
    thickness: float,
    E: float,
    nu: float,
    shear_factor: float = 5.0 / 6.0,
) -> dict[str, float]:
    """Section stiffnesses and dimensionless flexibilities of a rectangular cantilever.

    Parameters
    ----------
    length : float
        Beam length ``L`` in m.
    height : float
        Section height ``h`` (in the plane of bending) in m.
    thickness : float
        Out-of-plane thickness ``b`` in m.
    E : float
        Young's modulus in Pa.
    nu : float
        Poisson's ratio (dimensionless).
    shear_factor : float, optional
        Shear correction factor ``k`` (default 5/6 for a rectangle).

    Returns
    -------
    dict
        ``I = b h^3 / 12`` (m^4), ``A = b h`` (m^2), ``EI`` (N m^2), ``EA`` (N),
        ``G = E / (2 (1 + nu))`` (Pa), ``kGA`` (N), ``beta_a = EI / (EA L^2)`` and
        ``beta_s = EI / (kGA L^2)`` (dimensionless), all floats.
    """
    inertia, area, shear_modulus = _section(E, nu, thickness, height)
    ei = E * inertia
    ea = E * area
    kga = shear_factor * shear_modulus * area
    return {
        "I": inertia,
        "A": area,
        "EI": ei,
        "EA": ea,
        "G": shear_modulus,
        "kGA": kga,
        "beta_a": ei / (ea * length**2),
        "beta_s": ei / (kga * length**2),
    }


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


# ------------------------------------------------------------------------------------------
# Columns under an axial tip load
# ------------------------------------------------------------------------------------------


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
