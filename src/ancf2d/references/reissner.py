r"""The extensible, shear-deformable cantilever elastica (Reissner's beam), exact.

Conventions as in :mod:`ancf2d.references`; the modulus and its solver are the inextensible
elastica's (:mod:`.elastica`).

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
:math:`\theta_0` with ``brentq``. The substitution of the inextensible elastica gives
:math:`ds = d\phi / (\sqrt{p}\,\Delta\sqrt{g})` with :math:`\Delta = \sqrt{1 - k^2\sin^2\phi}`,
which removes the :math:`1/\sqrt{\cdot}` endpoint singularity. Writing
:math:`1/\sqrt{g} = 1/\sqrt{g_0} + (1/\sqrt{g} - 1/\sqrt{g_0})`, with
:math:`g_0 = 1 + a\sin\theta_0`, splits every integral into the elliptic integrals of
:mod:`.elastica` (which carry the logarithmic singularity as :math:`k \to 1`) plus a bounded,
smooth correction that is integrated with adaptive quadrature. Because
:math:`x' = -\theta''/p`, the tip abscissa is exact:
:math:`x_\mathrm{tip}/L = \theta'(0)/p = \sqrt{(2\sin\theta_0 + a\sin^2\theta_0)/p}`.

References
----------
E. Reissner, "On one-dimensional finite-strain beam theory: the plane problem", ZAMP 23 (1972)
795-804.
"""

from __future__ import annotations

import math

from scipy import integrate

from .elastica import ElasticaTip, _load_parameter, _Modulus, _solve_modulus

_QUAD_OPTS = {"epsabs": 1.0e-15, "epsrel": 1.0e-13, "limit": 200}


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

