"""The element families, by dncm code.

The dncm code (Dmitrochenko and Mikkola) reads: dimension d, nodes n, coordinates per node c
(the field and its derivatives), and the number m of position components interpolated by the
same functions. Every element here is the vectorisation (m = 2) of a scalar scikit-fem element;
the scalar element is what the kernel integrates, the global DOF vector interleaves the two
components of each scalar DOF: ``e[2 a + c]`` is component c of scalar DOF a.

Quadrature (scikit-fem ``intorder`` = the polynomial degree integrated exactly):

========  ==================  ========================================================
code      scalar element      quadrature
========  ==================  ========================================================
2432      Adini / ACM quad    4 x 4 Gauss (intorder 7): mass exact, small-strain stiffness
                              exact on parallelograms (rational in ξ, η otherwise)
2332      Specht triangle     12-point rule of degree 6: mass and small-strain stiffness exact
2412      bilinear quad       2 x 2 Gauss (intorder 3): mass and small-strain stiffness exact
2312      linear triangle     3-point rule of degree 2: mass exact, strain is constant
1222      cubic Hermite line  5-point Gauss (intorder 9) along the axis
========  ==================  ========================================================

The nonlinear (Green-Lagrange) terms are of higher degree and are integrated by the same rules.
"""

from collections.abc import Callable
from dataclasses import dataclass

from skfem.element import Element, ElementQuad1, ElementTriP1

from ..errors import InputError
from .acm_quad import ElementQuadACM
from .hermite_beam import ElementLineHermiteExact
from .specht_tri import ElementTriSpecht


@dataclass(frozen=True)
class ElementFamily:
    """Description of one element family.

    Attributes
    ----------
    code : str
        The dncm code.
    cell : str
        The mesh cell it lives on: ``"quad"``, ``"tri"`` or ``"line"``.
    make_scalar : callable
        Returns a fresh scalar scikit-fem element.
    intorder : int
        Quadrature degree.
    has_slopes : bool
        Whether nodes carry slopes (ANCF gradient coordinates) besides positions.
    kind : str
        ``"plane"`` (plane-stress continuum) or ``"beam"`` (thin beam, axial + bending).
    description : str
        One line for people.
    """

    code: str
    cell: str
    make_scalar: Callable[[], Element]
    intorder: int
    has_slopes: bool
    kind: str
    description: str

    @property
    def nodal_coordinates(self) -> int:
        """Position coordinates per node (the product c m of the dncm code)."""
        return 2 * self.make_scalar().nodal_dofs


ELEMENTS = {
    family.code: family
    for family in (
        ElementFamily("2432", "quad", ElementQuadACM, 7, True, "plane",
                      "4-node quadrilateral, position and slopes (24 DOF)"),
        ElementFamily("2332", "tri", ElementTriSpecht, 6, True, "plane",
                      "3-node Specht triangle, position and slopes (18 DOF)"),
        ElementFamily("2412", "quad", ElementQuad1, 3, False, "plane",
                      "4-node bilinear quadrilateral, positions only (8 DOF)"),
        ElementFamily("2312", "tri", ElementTriP1, 2, False, "plane",
                      "3-node linear triangle, positions only (6 DOF)"),
        ElementFamily("1222", "line", ElementLineHermiteExact, 9, True, "beam",
                      "2-node planar ANCF thin beam, position and axial slope (8 DOF)"),
    )
}


def get_element(code) -> ElementFamily:
    """Return the element family for a dncm code (string or integer)."""
    key = str(code)
    if key not in ELEMENTS:
        raise InputError(f"mesh.element = {code!r}: unknown element code "
                         f"(choose one of {', '.join(ELEMENTS)})")
    return ELEMENTS[key]
