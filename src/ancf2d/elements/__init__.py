"""Element families by dncm code and the scalar scikit-fem elements behind them.

The registry (:mod:`ancf2d.elements.registry`) loads without scikit-fem; the element classes
load on first use (``from ancf2d.elements import ElementQuadACM`` or a family's
``make_scalar()``).
"""

from .registry import ELEMENTS, ElementFamily, families, get_element

__all__ = ["ELEMENTS", "ElementFamily", "ElementLineHermiteExact", "ElementQuadACM",
           "ElementTriSpecht", "families", "get_element"]

_CLASSES = {"ElementQuadACM": ".acm_quad", "ElementLineHermiteExact": ".hermite_beam",
            "ElementTriSpecht": ".specht_tri"}


def __getattr__(name):
    module = _CLASSES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
