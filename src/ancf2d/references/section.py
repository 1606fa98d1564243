"""The rectangular section of a cantilever: stiffnesses and dimensionless flexibilities."""

from __future__ import annotations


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

