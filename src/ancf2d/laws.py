"""Strain-energy densities in terms of the position gradients at a quadrature point.

Each law sees, at every quadrature point, m derivative vectors g_1 ... g_m of the position r
(each a 2-vector) and returns the energy density W, its first derivatives ∂W/∂g_i and its second
derivatives ∂²W/∂g_i∂g_j. The kernel turns these into forces and tangents for any element.
Arrays carry the quadrature points in their leading axes ``...``.

The laws are called with the *displacement* part h = g - g_ref of the gradients, g_ref being
the exact undeformed value (the identity for a plane body, (e_x, 0) for a straight beam), and
form the strains from h without cancellation: E = (h + hᵀ + h hᵀ)/2 rather than (g gᵀ - I)/2.
With positions of order 1 m and strains of 1e-6 the difference is many digits of the force.

* :class:`PlaneStressStVenantKirchhoff`, g = (r_x, r_y): the paper's Eqs. (15)-(17).
* :class:`ThinBeam`, g = (r', r''): the 1222 element's axial and bending energy.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlaneStressStVenantKirchhoff:
    """Plane-stress St. Venant-Kirchhoff energy per undeformed volume (Eqs. 15-17).

    With F = [r_x r_y] the Green-Lagrange strain is E = (FᵀF - I)/2 and

        W = E_mod/(2(1-ν²)) (E11² + E22² + 2ν E11 E22) + 2G E12²,   G = E_mod/(2(1+ν)),

    which is Eq. (15)'s εᵀ𝐄ε/2 with the tensor shear ε_3 = r_x·r_y/2 and the entry 2(1-ν) of
    Eq. (17). Units: J/m³ (multiply by the thickness for J/m²).

    Parameters
    ----------
    young : float
        Young's modulus E, Pa.
    poisson : float
        Poisson's ratio ν, -1 < ν < 1/2.
    """

    young: float
    poisson: float

    reference = np.eye(2)

    def stress(self, h):
        """Second Piola-Kirchhoff stress S (…, 2, 2) and Green-Lagrange strain E (…, 2, 2)."""
        c = self.young / (1.0 - self.poisson**2)
        strain = 0.5 * (h + np.swapaxes(h, -1, -2) + np.einsum("...ic,...jc->...ij", h, h))
        e11, e22, e12 = strain[..., 0, 0], strain[..., 1, 1], strain[..., 0, 1]
        s = np.empty_like(strain)
        s[..., 0, 0] = c * (e11 + self.poisson * e22)
        s[..., 1, 1] = c * (e22 + self.poisson * e11)
        s[..., 0, 1] = s[..., 1, 0] = c * (1.0 - self.poisson) * e12
        return s, strain

    def energy(self, h):
        """Energy density W, J/m³."""
        s, strain = self.stress(h)
        return 0.5 * np.einsum("...ij,...ij->...", s, strain)

    def first(self, h):
        """∂W/∂g_i = Σ_j S_ij g_j (the columns of the first Piola-Kirchhoff stress F S)."""
        s, _ = self.stress(h)
        return np.einsum("...ij,...jc->...ic", s, h + self.reference)

    def second(self, h):
        """W, ∂W/∂g (…, 2, 2) and ∂²W/∂g_i^c∂g_j^d (…, 2, 2, 2, 2) ordered (i, c, j, d).

        ∂²W/∂g_i^c ∂g_j^d = S_ij δ_cd + M_ij[c, d] with the material part
        M_11 = c g1 g1ᵀ + G g2 g2ᵀ, M_22 = c g2 g2ᵀ + G g1 g1ᵀ, M_12 = cν g1 g2ᵀ + G g2 g1ᵀ.
        """
        c = self.young / (1.0 - self.poisson**2)
        shear = 0.5 * c * (1.0 - self.poisson)
        s, strain = self.stress(h)
        g = h + self.reference
        energy = 0.5 * np.einsum("...ij,...ij->...", s, strain)
        first = np.einsum("...ij,...jc->...ic", s, g)
        g1, g2 = g[..., 0, :], g[..., 1, :]
        o11 = g1[..., :, None] * g1[..., None, :]
        o22 = g2[..., :, None] * g2[..., None, :]
        o12 = g1[..., :, None] * g2[..., None, :]
        second = np.empty(h.shape[:-2] + (2, 2, 2, 2))
        eye = np.eye(2)
        second[..., 0, :, 0, :] = c * o11 + shear * o22 + s[..., 0, 0, None, None] * eye
        second[..., 1, :, 1, :] = c * o22 + shear * o11 + s[..., 1, 1, None, None] * eye
        m12 = c * self.poisson * o12 + shear * np.swapaxes(o12, -1, -2)
        second[..., 0, :, 1, :] = m12 + s[..., 0, 1, None, None] * eye
        second[..., 1, :, 0, :] = np.swapaxes(m12, -1, -2) + s[..., 0, 1, None, None] * eye
        return energy, first, second


_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90 degrees


@dataclass(frozen=True)
class ThinBeam:
    """Axial and bending energy per undeformed length of the planar ANCF thin beam (1222).

        W = ½ EA ε² + ½ EI κ²,   ε = |r'| - 1,   κ = (r' × r'') / |r'|²,

    with ' = d/dx along the undeformed axis. ε is the stretch strain and κ = dθ/dx the rate of
    the tangent angle θ per *undeformed* length: with these two measures the element converges
    to the extensible elastica (Reissner's beam without shear). Units: J/m.

    Parameters
    ----------
    axial_stiffness : float
        EA, N.
    bending_stiffness : float
        EI, N m².
    """

    axial_stiffness: float
    bending_stiffness: float
    reference = np.array([[1.0, 0.0], [0.0, 0.0]])

    @staticmethod
    def measures(h):
        """Axial strain ε and curvature κ (1/m) from the displacement part h of (r', r'')."""
        a = h[..., 0, :] + (1.0, 0.0)
        b = h[..., 1, :]
        norm = np.sqrt(np.einsum("...c,...c->...", a, a))
        hx, hy = h[..., 0, 0], h[..., 0, 1]
        eps = (2.0 * hx + hx**2 + hy**2) / (norm + 1.0)  # |r'| - 1 without cancellation
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        return eps, cross / norm**2, norm, a, b

    def energy(self, h):
        """Energy density W, J/m."""
        eps, kappa = self.measures(h)[:2]
        return 0.5 * (self.axial_stiffness * eps**2 + self.bending_stiffness * kappa**2)

    def first(self, h):
        """∂W/∂r' and ∂W/∂r'' stacked as (…, 2, 2)."""
        return self.second(h)[1]

    def second(self, h):
        """W, ∂W/∂g (…, 2, 2) and ∂²W/∂g_i^c ∂g_j^d (…, 2, 2, 2, 2)."""
        ea, ei = self.axial_stiffness, self.bending_stiffness
        eps, kappa, norm, a, b = self.measures(h)
        gg = norm**2
        t = a / norm[..., None]
        cross = kappa * gg
        jb = b @ _J.T  # J b
        ja = a @ _J.T  # J a
        # derivatives of ε and κ with respect to a = r' and b = r''
        kappa_a = -jb / gg[..., None] - 2.0 * cross[..., None] * a / gg[..., None] ** 2
        kappa_b = ja / gg[..., None]
        outer = np.einsum
        eye = np.eye(2)
        eps_aa = (eye - outer("...c,...d->...cd", t, t)) / norm[..., None, None]
        kappa_aa = (2.0 * (outer("...c,...d->...cd", jb, a) + outer("...c,...d->...cd", a, jb))
                    / gg[..., None, None] ** 2
                    - 2.0 * cross[..., None, None] * eye / gg[..., None, None] ** 2
                    + 8.0 * cross[..., None, None] * outer("...c,...d->...cd", a, a)
                    / gg[..., None, None] ** 3)
        kappa_ab = -_J / gg[..., None, None] - 2.0 * outer("...c,...d->...cd", a, ja) / gg[
            ..., None, None] ** 2

        energy = 0.5 * (ea * eps**2 + ei * kappa**2)
        first = np.empty(h.shape)
        first[..., 0, :] = ea * eps[..., None] * t + ei * kappa[..., None] * kappa_a
        first[..., 1, :] = ei * kappa[..., None] * kappa_b
        second = np.empty(h.shape[:-2] + (2, 2, 2, 2))
        second[..., 0, :, 0, :] = (ea * (outer("...c,...d->...cd", t, t)
                                         + eps[..., None, None] * eps_aa)
                                   + ei * (outer("...c,...d->...cd", kappa_a, kappa_a)
                                           + kappa[..., None, None] * kappa_aa))
        ab = ei * (outer("...c,...d->...cd", kappa_a, kappa_b) + kappa[..., None, None] * kappa_ab)
        second[..., 0, :, 1, :] = ab
        second[..., 1, :, 0, :] = np.swapaxes(ab, -1, -2)
        second[..., 1, :, 1, :] = ei * outer("...c,...d->...cd", kappa_b, kappa_b)
        return energy, first, second
