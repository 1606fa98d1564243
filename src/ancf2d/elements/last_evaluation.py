"""The last evaluation of an element's functions, kept for the next calls.

scikit-fem asks an element for its basis functions one at a time (``gbasis(mapping, X, i,
tind)`` for i = 0, 1, ...) at the same points. Elements whose functions are evaluated all at
once (ACM, Specht) keep the last evaluation, so that the other functions cost nothing.
"""

import numpy as np


def gbasis_arguments(mapping, X, tind):
    """(mesh, X, tind) of a ``gbasis(mapping, X, i, tind)`` call as arrays, ``tind`` every
    element of the mapping's mesh when ``None``."""
    mesh = mapping.mesh
    tind = np.arange(mesh.t.shape[1]) if tind is None else np.asarray(tind)
    return mesh, np.asarray(X, float), tind


class LastEvaluation:
    """The result of the last ``evaluate()`` at (mesh, X, tind), returned again for the same
    arguments (the same mesh object, equal points and elements)."""

    def __init__(self):
        self._last = None

    def get(self, mesh, X, tind, evaluate):
        last = self._last
        if (last is not None and last[0] is mesh and last[1].shape == X.shape
                and last[2].shape == tind.shape and np.array_equal(last[1], X)
                and np.array_equal(last[2], tind)):
            return last[3]
        result = evaluate()
        self._last = (mesh, X.copy(), tind.copy(), result)
        return result
