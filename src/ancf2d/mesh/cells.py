"""Cells of planar meshes: their geometry, orientation and validity, and their kind.

One concept: what makes a cell usable. Signed areas and corner cross products in each cell's
own scaled coordinates (so that valid meshes far from the origin stay valid),
:func:`cell_defects` / :func:`check_cells` (degenerate, non-convex and inverted cells), the
counter-clockwise guarantee of every mesh built here, and :func:`cell_kind`.
"""

from __future__ import annotations

import numpy as np
import skfem

from ancf2d.errors import ArgumentError

# Relative tolerance (times the mesh extent) for "lies on a line" and "is zero" tests.
_RTOL = 1e-10


# ----------------------------------------------------------------------------------------
# geometry helpers


def _signed_areas(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Signed areas of polygons ``t`` (nverts, ncells) over points ``p`` (2, npoints)."""
    x = p[0][t]
    y = p[1][t]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0)


def _corner_crosses(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cross products (next - this) x (prev - this) at each corner; > 0 at a convex CCW corner."""
    x = p[0][t]
    y = p[1][t]
    ax, ay = np.roll(x, -1, axis=0) - x, np.roll(y, -1, axis=0) - y
    bx, by = np.roll(x, 1, axis=0) - x, np.roll(y, 1, axis=0) - y
    return ax * by - ay * bx


def _relative_cells(p: np.ndarray, t: np.ndarray):
    """Each cell's corners relative to its first corner, scaled by the cell's size.

    Returns the scaled corners (2, nverts, ncells) and the tolerance (ncells,) below which a
    scaled area or corner cross product is zero: ``_RTOL`` plus the round-off that the
    absolute coordinates carry relative to the cell's size (a cell far from the origin knows
    its shape only to eps |x| / size). Cells whose corners all coincide get an infinite
    tolerance. Working relative to the cell keeps valid meshes far from the origin valid.
    """
    corners = p[:, t]
    offsets = corners - corners[:, :1]
    size = np.max(np.abs(offsets), axis=(0, 1))
    scale = np.where(size > 0.0, size, 1.0)
    noise = np.finfo(float).eps * np.max(np.abs(corners), axis=(0, 1)) / scale
    tol = np.where(size > 0.0, _RTOL + 16.0 * noise, np.inf)
    return offsets / scale, tol


def _scaled_areas(scaled: np.ndarray) -> np.ndarray:
    """Signed areas of the cells given by their (scaled) corners (2, nverts, ncells)."""
    index = np.arange(scaled[0].size).reshape(scaled[0].shape)
    return _signed_areas(scaled.reshape(2, -1), index)


def cell_defects(mesh) -> tuple[int, str] | None:
    """The first unusable cell of a planar mesh and why, or ``None``.

    * **degenerate**: zero area (or all corners in one point);
    * **not convex** (quads): the Jacobian determinant of the cell's bilinear map changes sign
      or vanishes on the cell. For a bilinear map it is extreme at the corners, where it is a
      quarter of the cross product (edge to the next corner) x (edge to the previous one), so
      the four corner values must all have one strict sign: this rejects non-convex,
      self-intersecting ("bow-tie") cells and cells with three corners on a line;
    * **inverted**: the cell is folded over a neighbour, i.e. the two cells of an interior
      edge lie on the same side of it (their centroids do), so the map runs backwards there
      relative to the rest of the mesh.

    The numbering direction itself is free (scikit-fem's ``MeshQuad1.init_tensor`` numbers
    its cells clockwise; :func:`load_mesh` makes them counter-clockwise): a cell whose corners
    run clockwise is a mirror numbering of a valid cell, not an inverted one. All tests are
    made in each cell's own scaled coordinates (:func:`_relative_cells`), so valid meshes far
    from the origin stay valid.

    Parameters
    ----------
    mesh : skfem.MeshTri1 or skfem.MeshQuad1
        A planar mesh, m.

    Returns
    -------
    (int, str) or None
        The cell index and a reason with ``{}`` where the index goes.
    """
    p, t = mesh.p, mesh.t
    scaled, tol = _relative_cells(p, t)
    areas = _scaled_areas(scaled)
    kind = "triangle" if t.shape[0] == 3 else "quad"
    zero = np.abs(areas) <= tol
    if np.any(zero):
        return int(np.flatnonzero(zero)[0]), f"{kind} cell {{}} is degenerate (zero area)"
    if kind == "quad":
        crosses = _corner_crosses(scaled.reshape(2, -1), np.arange(t.size).reshape(t.shape))
        crosses = crosses * np.sign(areas)  # as if numbered counter-clockwise
        bad = np.any(crosses <= tol, axis=0)
        if np.any(bad):
            cell = int(np.flatnonzero(bad)[0])
            corner = int(np.argmin(crosses[:, cell]))
            return cell, (f"quad cell {{}} is not convex (or is degenerate or self-intersecting):"
                          f" the Jacobian determinant of its bilinear map is "
                          f"{0.25 * crosses[corner, cell]:.3g} of its size² at corner {corner}")
    # folded cells: both cells of an interior facet on the same side of it
    interior = np.flatnonzero(mesh.f2t[1] >= 0)
    if interior.size:
        a, b = mesh.f2t[:, interior]
        start = p[:, mesh.facets[0, interior]]
        edge = p[:, mesh.facets[1, interior]] - start
        length2 = np.sum(edge**2, axis=0)

        def side(cells):  # > 0: the cell's centroid is left of the facet's direction
            rel = (p[:, t[:, cells]] - start[:, None]).mean(axis=1)
            return (edge[0] * rel[1] - edge[1] * rel[0]) / length2

        folded = side(a) * side(b) >= 0.0
        if np.any(folded):
            f = int(np.flatnonzero(folded)[0])
            first, second = sorted((int(a[f]), int(b[f])))
            return second, (f"{kind} cell {{}} is inverted: it is folded over cell {first} "
                            "(both lie on the same side of their shared edge)")
    return None


def check_cells(mesh) -> None:
    """Raise :class:`~ancf2d.errors.ArgumentError` naming the first unusable cell of a planar
    mesh: ``mesh: quad cell 3 is inverted: ...``.

    See :func:`cell_defects`; line meshes are not checked here.
    """
    if mesh.p.shape[0] != 2:
        return
    defect = cell_defects(mesh)
    if defect is not None:
        cell, reason = defect
        raise ArgumentError("mesh", None, reason.format(cell))


def _assert_ccw(mesh) -> None:
    areas = _scaled_areas(_relative_cells(mesh.p, mesh.t)[0])
    assert np.all(areas > 0.0), "internal error: a cell is not counter-clockwise"



def _point_facets(mesh, points: np.ndarray) -> np.ndarray:
    """Facet indices of the given points of a line mesh (whose facets are its points)."""
    inverse = np.full(mesh.p.shape[1], -1, dtype=np.int64)
    inverse[mesh.facets[0]] = np.arange(mesh.facets.shape[1])
    return np.unique(inverse[points])


def cell_kind(mesh) -> str:
    """Return the kind of cells of a mesh: ``"quad"``, ``"tri"`` or ``"line"``.

    Parameters
    ----------
    mesh : skfem.Mesh
        A quadrilateral, triangle or line mesh.

    Returns
    -------
    str
        ``"quad"`` for :class:`skfem.MeshQuad1`, ``"tri"`` for :class:`skfem.MeshTri1`,
        ``"line"`` for :class:`skfem.MeshLine1` (subclasses included).

    Raises
    ------
    TypeError
        For any other mesh type.
    """
    if isinstance(mesh, skfem.MeshQuad1):
        return "quad"
    if isinstance(mesh, skfem.MeshTri1):
        return "tri"
    if isinstance(mesh, skfem.MeshLine1):
        return "line"
    raise TypeError(f"unsupported mesh type {type(mesh).__name__}")
