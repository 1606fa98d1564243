"""The Gauss rules of the element families, tabulated.

scikit-fem's rules on a line and on a quadrilateral are Gauss-Legendre rules that it computes
at every call from NumPy's ``leggauss`` (an eigenvalue problem and a Newton step: about 0.8 ms
at a process's first call, 0.2 ms after). The families use three of them; their points and
weights are written here as the exact doubles that ``skfem.quadrature.get_quadrature`` gives
(the tests compare every bit), so that a fresh process builds its model without computing
them. Other reference domains (the triangles' tabulated rules) and other orders are
scikit-fem's own.
"""

import numpy as np
from skfem.quadrature import get_quadrature as _skfem_rule
from skfem.refdom import RefLine, RefQuad

#: Gauss-Legendre rules on [0, 1] by number of points: (points, weights), the values of
#: ``skfem.quadrature.get_quadrature_line`` (0.5 x + 0.5 and w / 2 of NumPy's ``leggauss``).
_LINE = {
    2: (("0x1.b0cb174df99c8p-3", "0x1.93cd3a2c8198ep-1"),
        ("0x1.0000000000000p-1", "0x1.0000000000000p-1")),
    4: (("0x1.1c6490c2719ecp-4", "0x1.51ee013116102p-2", "0x1.5708ff6774f7fp-1",
         "0x1.dc736de7b1cc2p-1"),
        ("0x1.64340f7e7b666p-3", "0x1.4de5f840c24cdp-2", "0x1.4de5f840c24cdp-2",
         "0x1.64340f7e7b666p-3")),
    5: (("0x1.80498fd662cb8p-5", "0x1.d89b804cc91f6p-3", "0x1.0000000000000p-1",
         "0x1.89d91feccdb82p-1", "0x1.e7fb670299d34p-1"),
        ("0x1.e539ec36e0393p-4", "0x1.ea1da25ae4158p-3", "0x1.23456789abcddp-2",
         "0x1.ea1da25ae4158p-3", "0x1.e539ec36e0393p-4")),
}


def _line_rule(intorder):
    """The tabulated line rule of degree ``intorder`` ((1, k) points, (k,) weights), or None
    where it is not tabulated (scikit-fem's count: ceil((max(intorder, 2) + 1) / 2) points)."""
    count = (max(int(intorder), 2) + 2) // 2
    rule = _LINE.get(count)
    if rule is None:
        return None
    points, weights = rule
    return (np.array([[float.fromhex(x) for x in points]]),
            np.array([float.fromhex(w) for w in weights]))


def get_quadrature(refdom, intorder):
    """Points (dim, k) and weights (k,) of the rule of degree ``intorder`` on the reference
    domain ``refdom`` (a scikit-fem ``Refdom`` class): the same arrays, bit for bit, as
    ``skfem.quadrature.get_quadrature(refdom, intorder)``, fresh at every call.

    Parameters
    ----------
    refdom : type
        ``skfem.refdom.RefLine``, ``RefQuad``, ``RefTri``, ...
    intorder : int
        The polynomial degree integrated exactly.

    Returns
    -------
    X : ndarray, shape (dim, k)
        Points in the reference domain.
    W : ndarray, shape (k,)
        Their weights (summing to the reference domain's measure).
    """
    line = _line_rule(intorder) if refdom in (RefLine, RefQuad) else None
    if line is None:
        return _skfem_rule(refdom, intorder)
    X, W = line
    if refdom is RefLine:
        return X, W
    # scikit-fem's tensor product: meshgrid(X, X) flattened in Fortran order
    k = X.shape[1]
    return (np.vstack((np.repeat(X[0], k), np.tile(X[0], k))),
            (W[:, None] * W[None, :]).ravel())
