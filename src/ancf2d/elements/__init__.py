"""Element families by dncm code and the scalar scikit-fem elements behind them."""

from .acm_quad import ElementQuadACM
from .hermite_beam import ElementLineHermiteExact
from .registry import ELEMENTS, ElementFamily, families, get_element
from .specht_tri import ElementTriSpecht

__all__ = ["ELEMENTS", "ElementFamily", "ElementLineHermiteExact", "ElementQuadACM",
           "ElementTriSpecht", "families", "get_element"]
