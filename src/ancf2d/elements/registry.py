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

The registry itself imports no scikit-fem: a family's scalar element class is imported when
it is first made (:class:`ScalarElement`), so that checking a scene (its element code, cells
and coordinates per node) costs no scikit-fem and scipy import; ``ancf2d sweep``'s client
only checks scenes.
"""

import importlib
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import ArgumentError


class ScalarElement:
    """``make_scalar`` of a family: a fresh instance of the scikit-fem element class
    ``name`` of ``module``, imported on the first call."""

    def __init__(self, module: str, name: str):
        self.module, self.name = module, name
        self._class = None

    def element_class(self) -> type:
        """The scikit-fem element class (imported on the first call)."""
        if self._class is None:
            self._class = getattr(importlib.import_module(self.module, __package__), self.name)
        return self._class

    def __call__(self):
        return self.element_class()()

    def __repr__(self) -> str:
        return f"{self.name} (from {self.module})"

    def __eq__(self, other) -> bool:
        return isinstance(other, ScalarElement) and \
            (self.module, self.name) == (other.module, other.name)

    def __hash__(self) -> int:
        return hash((self.module, self.name))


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
        Returns a fresh scalar scikit-fem element (a :class:`ScalarElement`).
    intorder : int
        Quadrature degree.
    has_slopes : bool
        Whether nodes carry slopes (ANCF gradient coordinates) besides positions.
    kind : str
        ``"plane"`` (plane-stress continuum) or ``"beam"`` (thin beam, axial + bending).
    description : str
        One line for people.
    order_band : (float, float)
        The band of observed convergence orders of a probe displacement under mesh halving
        that ``ancf2d advise`` trusts (the upper end: the order of a smooth field; the lower
        end 1 admits a clamp's corner singularity, not a locking element's slow start).
    base_aspect : float or None
        Largest cell aspect ratio of the coarsest strip mesh that ``ancf2d advise`` starts a
        refinement from: long cells for families with slopes (they bend without locking),
        near-square ones for the position-only families; ``None`` for the beam.
    marker, color : str
        Chart style (matplotlib marker and colour) of the family in every figure.
    """

    code: str
    cell: str
    make_scalar: Callable[[], object]
    intorder: int
    has_slopes: bool
    kind: str
    description: str
    order_band: tuple[float, float] = (1.0, 4.5)
    base_aspect: float | None = None
    marker: str = "x"
    color: str = "k"

    @property
    def nodal_coordinates(self) -> int:
        """Position coordinates per node (the product c m of the dncm code)."""
        return int(self.code[2]) * int(self.code[3])


_ACM = ScalarElement(".acm_quad", "ElementQuadACM")
_SPECHT = ScalarElement(".specht_tri", "ElementTriSpecht")
_Q1 = ScalarElement("skfem.element", "ElementQuad1")
_P1 = ScalarElement("skfem.element", "ElementTriP1")
_HERMITE = ScalarElement(".hermite_beam", "ElementLineHermiteExact")

ELEMENTS = {
    family.code: family
    for family in (
        ElementFamily("2432", "quad", _ACM, 7, True, "plane",
                      "4-node quadrilateral, position and slopes (24 DOF)"),
        ElementFamily("2332", "tri", _SPECHT, 6, True, "plane",
                      "3-node Specht triangle, position and slopes (18 DOF)"),
        ElementFamily("2412", "quad", _Q1, 3, False, "plane",
                      "4-node bilinear quadrilateral, positions only (8 DOF)"),
        ElementFamily("2312", "tri", _P1, 2, False, "plane",
                      "3-node linear triangle, positions only (6 DOF)"),
        ElementFamily("1222", "line", _HERMITE, 9, True, "beam",
                      "2-node planar ANCF thin beam, position and axial slope (8 DOF)"),
    )
}


#: The facts that studies and ``ancf2d advise`` use, by code (see :class:`ElementFamily`).
_STUDY_FACTS = {
    "2432": {"order_band": (1.0, 4.5), "base_aspect": 8.0, "marker": "o", "color": "C0"},
    "2332": {"order_band": (1.0, 4.5), "base_aspect": 8.0, "marker": "^", "color": "C1"},
    "2412": {"order_band": (1.0, 2.5), "base_aspect": 2.0, "marker": "s", "color": "C2"},
    "2312": {"order_band": (1.0, 2.5), "base_aspect": 2.0, "marker": "v", "color": "C3"},
    "1222": {"order_band": (1.0, 4.5), "base_aspect": None, "marker": "D", "color": "C4"},
}
ELEMENTS = {code: replace(family, **_STUDY_FACTS.get(code, {}))
            for code, family in ELEMENTS.items()}


def families(kind=None) -> tuple[str, ...]:
    """The element codes, in the registry's order; only those of ``kind`` (``"plane"`` or
    ``"beam"``) if given."""
    return tuple(code for code, family in ELEMENTS.items() if kind is None or family.kind == kind)


def get_element(code) -> ElementFamily:
    """Return the element family for a dncm code (string or integer).

    Raises :class:`~ancf2d.errors.ArgumentError` (``code = ...``, a ``ValueError``) for an
    unknown code.
    """
    key = str(code)
    if key not in ELEMENTS:
        raise ArgumentError("code", repr(code), "unknown element code "
                            f"(choose one of {', '.join(ELEMENTS)})")
    return ELEMENTS[key]
