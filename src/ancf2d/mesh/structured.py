"""Built-in structured meshes: the strip ``[0, length] x [0, height]`` and the straight line.

One concept: the meshes the scene's ``mesh.rectangle`` and ``mesh.line`` describe, numbered
row by row, with the boundaries ``"left"``, ``"right"`` (and ``"bottom"``, ``"top"``), and the
checks of the arguments shared with :func:`~ancf2d.mesh.generate.generate_strip`.
"""

from __future__ import annotations

import numbers

import numpy as np
import skfem

from ancf2d.errors import ArgumentError

from .cells import _RTOL, _assert_ccw

# ----------------------------------------------------------------------------------------
# validation helpers


def _positive_float(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentError(name, repr(value), "must be a positive number")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ArgumentError(name, repr(value), "must be a positive number")
    return value


def _positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ArgumentError(name, repr(value), "must be an integer >= 1")
    return int(value)


def _check_cells(cells) -> str:
    if cells not in ("quad", "tri"):
        raise ArgumentError("cells", repr(cells), "must be 'quad' or 'tri'")
    return cells


def _facets_on_line(mesh, axis: int, value: float, tol: float) -> np.ndarray:
    """Boundary facets whose two vertices both have coordinate ``axis`` equal to ``value``."""
    facets = mesh.boundary_facets()
    coords = mesh.p[axis][mesh.facets[:, facets]]
    on = np.all(np.abs(coords - value) <= tol, axis=0)
    return np.sort(facets[on])


def _rectangle_boundaries(mesh, length: float, height: float) -> dict[str, np.ndarray]:
    tol = _RTOL * max(length, height)
    return {
        "left": _facets_on_line(mesh, 0, 0.0, tol),
        "right": _facets_on_line(mesh, 0, length, tol),
        "bottom": _facets_on_line(mesh, 1, 0.0, tol),
        "top": _facets_on_line(mesh, 1, height, tol),
    }


# ----------------------------------------------------------------------------------------
# structured meshes


def create_rectangle(length, height, nx, ny, cells="quad"):
    """Create a structured mesh of the strip ``[0, length] x [0, height]``.

    Points are numbered row by row: point ``j * (nx + 1) + i`` lies at ``(x_i, y_j)`` with
    ``x_i = i * length / nx`` and ``y_j = j * height / ny``.

    Parameters
    ----------
    length, height : float
        Size of the strip, both > 0.
    nx, ny : int
        Number of cells along x and along y, both >= 1.
    cells : {"quad", "tri"}
        ``"quad"``: ``nx * ny`` bilinear quads with vertices ``(x0, y0), (x1, y0), (x1, y1),
        (x0, y1)``. ``"tri"``: every quad is split along its diagonal from the lower-left to
        the upper-right corner into the triangles ``(x0, y0), (x1, y0), (x1, y1)`` and
        ``(x0, y0), (x1, y1), (x0, y1)`` (cell ``2 k`` and ``2 k + 1`` for quad ``k``).

    Returns
    -------
    skfem.MeshQuad1 or skfem.MeshTri1
        Counter-clockwise cells, with the boundaries ``"left"`` (x = 0), ``"right"``
        (x = length), ``"bottom"`` (y = 0) and ``"top"`` (y = height).

    Raises
    ------
    ArgumentError
        If a size is not positive, a cell count is not an integer >= 1, or ``cells`` is
        unknown (a ``ValueError`` naming the argument: ``nx = 0: must be an integer >= 1``).
    """
    length = _positive_float(length, "length")
    height = _positive_float(height, "height")
    nx = _positive_int(nx, "nx")
    ny = _positive_int(ny, "ny")
    cells = _check_cells(cells)

    x = np.linspace(0.0, length, nx + 1)
    y = np.linspace(0.0, height, ny + 1)
    xx, yy = np.meshgrid(x, y)  # shape (ny + 1, nx + 1): row j, column i
    p = np.vstack((xx.ravel(), yy.ravel()))

    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny))
    n00 = (jj * (nx + 1) + ii).ravel()  # cells ordered row by row, like the points
    n10 = n00 + 1
    n01 = n00 + nx + 1
    n11 = n01 + 1

    if cells == "quad":
        t = np.vstack((n00, n10, n11, n01))
        mesh = skfem.MeshQuad1(p, t)
    else:
        lower = np.vstack((n00, n10, n11))
        upper = np.vstack((n00, n11, n01))
        t = np.empty((3, 2 * n00.size), dtype=np.int64)
        t[:, 0::2] = lower
        t[:, 1::2] = upper
        mesh = skfem.MeshTri1(p, t, sort_t=False)
    _assert_ccw(mesh)
    return mesh.with_boundaries(_rectangle_boundaries(mesh, length, height))


def create_line(length, n):
    """Create a mesh of ``n`` equal line elements from x = 0 to x = ``length``.

    Parameters
    ----------
    length : float
        Length of the line, > 0.
    n : int
        Number of elements, >= 1.

    Returns
    -------
    skfem.MeshLine1
        Points ``i * length / n`` for ``i = 0..n``; element ``k`` runs from point ``k`` to
        point ``k + 1``. Boundaries ``"left"`` (x = 0) and ``"right"`` (x = length); in a
        line mesh the facets are the points.

    Raises
    ------
    ArgumentError
        If ``length`` is not positive or ``n`` is not an integer >= 1 (a ``ValueError``
        naming the argument).
    """
    length = _positive_float(length, "length")
    n = _positive_int(n, "n")
    p = np.linspace(0.0, length, n + 1)[None, :]
    t = np.vstack((np.arange(n), np.arange(1, n + 1)))
    # every point is a vertex of a cell, so the facets (scikit-fem's sorted unique vertices)
    # are the points in order: facet i is point i, without building them for a mesh that
    # with_boundaries replaces
    return skfem.MeshLine1(p, t).with_boundaries({"left": np.array([0]), "right": np.array([n])})
