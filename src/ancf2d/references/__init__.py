r"""Exact reference solutions for a planar cantilever under a dead tip load, and for the
clamped-free column under an axial one.

Nothing here depends on the rest of the package. One module per family of exact solutions:

* :mod:`.elastica`: the inextensible cantilever elastica (Bisshopp & Drucker), its tip and
  its shape, by elliptic integrals.
* :mod:`.reissner`: the extensible, shear-deformable elastica (Reissner).
* :mod:`.section`: the rectangular section's stiffnesses and flexibilities (``beta_a``,
  ``beta_s``).
* :mod:`.linear`: Timoshenko's beam and the plane-stress solution of Timoshenko & Goodier.
* :mod:`.column`: Euler's, Engesser's and Haringx's buckling loads, and Euler's column
  elastica past them.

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

Inside this package the deflection is written :math:`v` and counted positive along the load,
and the arclength fraction :math:`s \in [0, 1]` is measured from the clamp along the reference
(undeformed) axis. Unless stated otherwise, lengths are returned divided by :math:`L`.
"""

from .column import (
    ColumnElastica,
    column_elastica,
    column_elastica_load,
    engesser_critical_load,
    euler_critical_load,
    haringx_critical_load,
)
from .elastica import P_MAX as P_MAX  # the elastica solvers' largest load parameter
from .elastica import ElasticaTip, elastica_inextensible, elastica_inextensible_shape
from .linear import plane_stress_tip_deflection, timoshenko_goodier_field, timoshenko_tip_deflection
from .reissner import elastica_reissner
from .section import beam_parameters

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
