"""Strain-energy densities in terms of the position gradients at a quadrature point.

Each law sees, at one quadrature point, m = 2 derivative vectors g_1, g_2 of the position r
(each a 2-vector, stored as the rows of a 2 x 2 array) and returns the energy density W, its
first derivatives ∂W/∂g_i and its second derivatives ∂²W/∂g_i∂g_j. The kernel turns these into
forces and tangents for any element.

* :class:`PlaneStressStVenantKirchhoff`, g = (r_x, r_y): the paper's Eqs. (15)-(17).
* :class:`ThinBeam`, g = (r', r''): the 1222 element's axial and bending energy.

The laws are called with the *displacement* part h = g - g_ref of the gradients, g_ref being
the exact undeformed value (the identity for a plane body, (e_x, 0) for a straight beam), and
form the strains from h without cancellation: E = (h + hᵀ + h hᵀ)/2 rather than (g gᵀ - I)/2.
With positions of order 1 m and strains of 1e-6 the difference is many digits of the force.

The strains, the plane-stress 2nd Piola-Kirchhoff stress and the beam's axis measures come
from :mod:`ancf2d.kinematics` (its compiled ``*_point`` functions); a law adds its energy and
derivatives. Each law is one compiled point function (numba),
``point(h, parameters, first, second) -> W``, used by the kernel's element loop; the classes
wrap it for arrays of points.
"""

from dataclasses import dataclass

import numpy as np

from ._jit import njit
from .kinematics import (
    beam_axis_point,
    green_lagrange_point,
    plane_stress_moduli_point,
    second_piola_kirchhoff_point,
)

PLANE_STRESS, THIN_BEAM = 0, 1


@njit(cache=True)
def plane_stress_point(h, parameters, first, second, with_second):
    """Plane-stress St. Venant-Kirchhoff at one point; fills ∂W/∂g (and ∂²W/∂g∂g if
    ``with_second``), returns W."""
    nu = parameters[1]
    c, shear = plane_stress_moduli_point(parameters[0], nu)
    e11, e22, e12 = green_lagrange_point(h[0, 0], h[0, 1], h[1, 0], h[1, 1])
    s11, s22, s12 = second_piola_kirchhoff_point(e11, e22, e12, c, nu, shear)
    g10, g11 = 1.0 + h[0, 0], h[0, 1]  # g_1 = r_x
    g20, g21 = h[1, 0], 1.0 + h[1, 1]  # g_2 = r_y
    first[0, 0] = s11 * g10 + s12 * g20
    first[0, 1] = s11 * g11 + s12 * g21
    first[1, 0] = s12 * g10 + s22 * g20
    first[1, 1] = s12 * g11 + s22 * g21
    energy = 0.5 * (s11 * e11 + s22 * e22 + 2.0 * s12 * e12)
    if not with_second:
        return energy
    g1 = (g10, g11)
    g2 = (g20, g21)
    for a in range(2):
        for b in range(2):
            o11 = g1[a] * g1[b]
            o22 = g2[a] * g2[b]
            eye = 1.0 if a == b else 0.0
            second[0, a, 0, b] = c * o11 + shear * o22 + s11 * eye
            second[1, a, 1, b] = c * o22 + shear * o11 + s22 * eye
            m12 = c * nu * g1[a] * g2[b] + shear * g2[a] * g1[b]
            second[0, a, 1, b] = m12 + s12 * eye
            second[1, b, 0, a] = m12 + s12 * eye
    return energy


@njit(cache=True)
def thin_beam_point(h, parameters, first, second, with_second):
    """Thin-beam axial + bending energy at one point; fills ∂W/∂g (and ∂²W/∂g∂g if
    ``with_second``), returns W."""
    ea, ei = parameters[0], parameters[1]
    a0, a1 = 1.0 + h[0, 0], h[0, 1]  # r'
    b0, b1 = h[1, 0], h[1, 1]  # r''
    gg, norm, eps, _, kappa = beam_axis_point(h[0, 0], h[0, 1], b0, b1)
    inv_gg = 1.0 / gg  # one division: the hot force path multiplies by reciprocals
    inv_norm = norm * inv_gg
    t = (a0 * inv_norm, a1 * inv_norm)
    a = (a0, a1)
    jb = (-b1, b0)  # J b, J the rotation by +90°
    ja = (-a1, a0)
    jm = ((0.0, -1.0), (1.0, 0.0))
    # ∂κ/∂r' = -J b/|r'|² - 2 κ r'/|r'|²,  ∂κ/∂r'' = J r'/|r'|²
    kappa_a = ((-jb[0] - 2.0 * kappa * a0) * inv_gg, (-jb[1] - 2.0 * kappa * a1) * inv_gg)
    kappa_b = (ja[0] * inv_gg, ja[1] * inv_gg)
    for c in range(2):
        first[0, c] = ea * eps * t[c] + ei * kappa * kappa_a[c]
        first[1, c] = ei * kappa * kappa_b[c]
    energy = 0.5 * (ea * eps * eps + ei * kappa * kappa)
    if not with_second:
        return energy
    for c in range(2):
        for d in range(2):
            eye = 1.0 if c == d else 0.0
            eps_aa = (eye - t[c] * t[d]) * inv_norm
            kappa_aa = 2.0 * inv_gg * ((jb[c] * a[d] + a[c] * jb[d]
                                        + 4.0 * kappa * a[c] * a[d]) * inv_gg - kappa * eye)
            kappa_ab = (-jm[c][d] - 2.0 * a[c] * ja[d] * inv_gg) * inv_gg
            second[0, c, 0, d] = (ea * (t[c] * t[d] + eps * eps_aa)
                                  + ei * (kappa_a[c] * kappa_a[d] + kappa * kappa_aa))
            mixed = ei * (kappa_a[c] * kappa_b[d] + kappa * kappa_ab)
            second[0, c, 1, d] = mixed
            second[1, d, 0, c] = mixed
            second[1, c, 1, d] = ei * kappa_b[c] * kappa_b[d]
    return energy


@njit(cache=True)
def evaluate_point(law, h, parameters, first, second, with_second):
    """Dispatch on the law's id (one compiled kernel serves every law)."""
    if law == PLANE_STRESS:
        return plane_stress_point(h, parameters, first, second, with_second)
    return thin_beam_point(h, parameters, first, second, with_second)


@njit(cache=True)
def _evaluate_many(law, hs, parameters, energy, first, second):
    for k in range(hs.shape[0]):
        energy[k] = evaluate_point(law, hs[k], parameters, first[k], second[k],
                                   bool(True))  # noqa: UP018 - the element loop's compiled copy


class _Law:
    """Array wrapper around a compiled point law."""

    law_id = -1

    @property
    def parameters(self):
        raise NotImplementedError

    def second(self, h):
        """W (…), ∂W/∂g (…, 2, 2) and ∂²W/∂g_i^c∂g_j^d (…, 2, 2, 2, 2) ordered (i, c, j, d)."""
        h = np.asarray(h, float)
        shape = h.shape[:-2]
        flat = np.ascontiguousarray(h.reshape(-1, 2, 2))
        energy = np.empty(len(flat))
        first = np.empty((len(flat), 2, 2))
        second = np.empty((len(flat), 2, 2, 2, 2))
        _evaluate_many(self.law_id, flat, self.parameters, energy, first, second)
        return (energy.reshape(shape), first.reshape(shape + (2, 2)),
                second.reshape(shape + (2, 2, 2, 2)))

    def energy(self, h):
        """Energy density W."""
        return self.second(h)[0]

    def first(self, h):
        """∂W/∂g_i (rows i)."""
        return self.second(h)[1]


@dataclass(frozen=True)
class PlaneStressStVenantKirchhoff(_Law):
    """Plane-stress St. Venant-Kirchhoff energy per undeformed volume (Eqs. 15-17).

    With F = [r_x r_y] the Green-Lagrange strain is E = (FᵀF - I)/2 and

        W = E_mod/(2(1-ν²)) (E11² + E22² + 2ν E11 E22) + 2G E12²,   G = E_mod/(2(1+ν)),

    which is Eq. (15)'s εᵀ𝐄ε/2 with the tensor shear ε_3 = r_x·r_y/2 and the entry 2(1-ν) of
    Eq. (17). ∂W/∂g_i = Σ_j S_ij g_j (the columns of the first Piola-Kirchhoff stress F S) and
    ∂²W/∂g_i^c ∂g_j^d = S_ij δ_cd + M_ij[c, d] with M_11 = c g1 g1ᵀ + G g2 g2ᵀ,
    M_22 = c g2 g2ᵀ + G g1 g1ᵀ, M_12 = cν g1 g2ᵀ + G g2 g1ᵀ, c = E_mod/(1-ν²).
    Units: J/m³ (the kernel multiplies by the thickness).

    Parameters
    ----------
    young : float
        Young's modulus E, Pa.
    poisson : float
        Poisson's ratio ν, -1 < ν < 1/2.
    """

    young: float
    poisson: float
    law_id = PLANE_STRESS
    reference = np.eye(2)

    @property
    def parameters(self):
        return np.array([self.young, self.poisson], float)


@dataclass(frozen=True)
class ThinBeam(_Law):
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
    law_id = THIN_BEAM
    reference = np.array([[1.0, 0.0], [0.0, 0.0]])

    @property
    def parameters(self):
        return np.array([self.axial_stiffness, self.bending_stiffness], float)
