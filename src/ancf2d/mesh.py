"""Meshes for planar bodies and beams: structured strips, Gmsh strips and mesh files.

Every mesh returned here is a first-order scikit-fem mesh (:class:`skfem.MeshQuad1`,
:class:`skfem.MeshTri1` or :class:`skfem.MeshLine1`) with these guarantees:

* every cell is counter-clockwise (positive signed area); line cells run from smaller to
  larger x;
* no unused points; cells are numbered 0..ncells-1 and points 0..npoints-1;
* named boundaries (``mesh.boundaries``) are sorted arrays of facet indices into
  ``mesh.facets``.

Orientation and scikit-fem
--------------------------
:class:`skfem.MeshTri1` sorts the vertex indices of every triangle by default
(``sort_t=True``), which reverses about half of the triangles of a mesh. All triangle meshes
are therefore built here with ``sort_t=False``, and the resulting ``mesh.t`` is checked to
be counter-clockwise. (scikit-fem's global elements such as Morley or Argyris rely on sorted
``t`` for their facet normals; they are not meant to be used with these meshes.)

Gmsh
----
Gmsh is imported lazily, only inside :func:`generate_strip`, so importing this module does
not load the Gmsh library. Gmsh keeps global state and is not thread-safe.

Physical groups
---------------
:func:`load_mesh` turns physical groups (``"gmsh:physical"`` cell data with names from
``field_data``, or meshio ``cell_sets``) into scikit-fem names: groups of cells one dimension
below the mesh (line cells of a planar mesh, vertex cells of a line mesh) become boundaries,
groups of cells of the mesh's own dimension become subdomains (``mesh.subdomains``).
scikit-fem's own ``skfem.io.meshio.from_meshio`` ignores physical point groups, and other
mesh readers/converters commonly drop them; meshio 5.3 itself delivers Gmsh physical point
groups as ``vertex`` cells. Point groups are used for line meshes only; for a planar mesh
they cannot be facets and are ignored. A line mesh without point groups gets the boundaries
``"left"`` (the point of smallest x) and ``"right"`` (the point of largest x).
"""

from __future__ import annotations

import contextlib
import io
import numbers
import re
import secrets
import warnings
from pathlib import Path

import numpy as np
import skfem

from ancf2d import limits
from ancf2d.errors import InputError, quote
from ancf2d.io.inputs import check_input_file

__all__ = [
    "cell_defects",
    "cell_kind",
    "check_cells",
    "create_line",
    "create_rectangle",
    "generate_strip",
    "load_mesh",
]

# Relative tolerance (times the mesh extent) for "lies on a line" and "is zero" tests.
_RTOL = 1e-10

_CELL_DIM = {"vertex": 0, "line": 1, "triangle": 2, "quad": 2}
_HIGHER_ORDER = re.compile(r"^(line|triangle|quad)\d+$")
_SOLID_TYPES = ("tetra", "hexahedron", "wedge", "pyramid")


# ----------------------------------------------------------------------------------------
# validation helpers


def _positive_float(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a positive number, got {value!r}")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise InputError(f"{name} must be a positive number, got {value!r}")
    return value


def _positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise InputError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _check_cells(cells) -> str:
    if cells not in ("quad", "tri"):
        raise InputError(f"cells must be 'quad' or 'tri', got {cells!r}")
    return cells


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


def check_cells(mesh, where: str = "mesh") -> None:
    """Raise :class:`InputError` naming the first unusable cell of a planar mesh.

    See :func:`cell_defects`; line meshes are not checked here.
    """
    if mesh.p.shape[0] != 2:
        return
    defect = cell_defects(mesh)
    if defect is not None:
        cell, reason = defect
        raise InputError(f"{where}: {reason.format(cell)}")


def _assert_ccw(mesh) -> None:
    areas = _scaled_areas(_relative_cells(mesh.p, mesh.t)[0])
    assert np.all(areas > 0.0), "internal error: a cell is not counter-clockwise"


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
    InputError
        If a size is not positive, a cell count is not an integer >= 1, or ``cells`` is
        unknown.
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
    InputError
        If ``length`` is not positive or ``n`` is not an integer >= 1.
    """
    length = _positive_float(length, "length")
    n = _positive_int(n, "n")
    p = np.linspace(0.0, length, n + 1)[None, :]
    t = np.vstack((np.arange(n), np.arange(1, n + 1)))
    mesh = skfem.MeshLine1(p, t)
    return mesh.with_boundaries(
        {
            "left": _point_facets(mesh, np.array([0])),
            "right": _point_facets(mesh, np.array([n])),
        }
    )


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


# ----------------------------------------------------------------------------------------
# reading mesh files


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    line = text.splitlines()[0].strip() if text else ""
    return line or type(exc).__name__


def _read_meshio(path: Path):
    """Read ``path`` with meshio, without meshio's printing or ``sys.exit`` on failure."""
    import meshio

    formats = []
    ext = ""
    for suffix in reversed(path.suffixes):
        ext = (suffix + ext).lower()
        formats += meshio.extension_to_filetypes.get(ext, [])
    if "gmsh" in formats:  # ".msh" is also claimed by ansys; try Gmsh first
        formats.remove("gmsh")
        formats.insert(0, "gmsh")
    if not formats:
        raise InputError(f"{path}: unknown mesh file format (extension {path.suffix!r})")

    try:  # meshio.read prints errors and calls sys.exit(1) when a reader fails
        from meshio._helpers import reader_map
    except ImportError:  # pragma: no cover - other meshio versions
        reader_map = None

    failures = []
    for fmt in formats:
        printed = io.StringIO()
        try:  # meshio prints its warnings (through rich) on stderr: keep them
            with contextlib.redirect_stderr(printed), contextlib.redirect_stdout(printed):
                if reader_map is not None and fmt in reader_map:
                    mio = reader_map[fmt](str(path))
                else:  # pragma: no cover
                    mio = meshio.read(path, file_format=fmt)
        except (Exception, SystemExit) as exc:  # any reader failure
            failures.append(f"as {fmt}: {_first_line(exc)}")
            continue
        _meshio_warnings(path, printed.getvalue())
        return mio
    raise InputError(f"{quote(path)}: cannot read mesh file ({quote('; '.join(failures))})")


def _meshio_warnings(path: Path, text: str) -> None:
    """Turn what meshio printed while reading into an error (a truncated file) or warnings."""
    lines = [" ".join(line.split()) for line in text.splitlines() if line.strip()]
    for line in lines:
        if "not closed" in line:  # "$Elements not closed by $EndElements": cut short
            raise InputError(f"{quote(path)}: mesh file is truncated or damaged (meshio: "
                             f"{quote(line.removeprefix('Warning: '))})")
    for line in lines:
        warnings.warn(f"{quote(path)}: {quote(line.removeprefix('Warning: '))}",
                      MeshFileWarning, stacklevel=3)


class MeshFileWarning(UserWarning):
    """Something in a mesh file that meshio read past (reported, not an error)."""


def _physical_groups(mio) -> dict[str, list[list[np.ndarray]]]:
    """Named cell groups: name -> per meshio cell block, a list of cell index arrays."""
    nblocks = len(mio.cells)
    groups: dict[str, list[list[np.ndarray]]] = {}

    def add(name, k, idx):
        groups.setdefault(name, [[] for _ in range(nblocks)])[k].append(idx)

    physical = mio.cell_data.get("gmsh:physical")
    if physical is not None and len(physical) == nblocks:
        names = {}
        for name, value in mio.field_data.items():
            value = np.asarray(value).ravel()
            if value.size >= 2:
                names[(int(value[0]), int(value[1]))] = name
        for k, block in enumerate(mio.cells):
            tags = np.asarray(physical[k]).ravel()
            if tags.size != len(block.data):
                continue
            dim = _CELL_DIM.get(block.type, -1)
            for tag in np.unique(tags):
                if tag <= 0:  # 0: not in a physical group (Gmsh numbers groups from 1)
                    continue
                name = names.get((int(tag), dim), str(int(tag)))
                add(name, k, np.flatnonzero(tags == tag))

    for name, sets in (mio.cell_sets or {}).items():
        if name.startswith("gmsh:") or len(sets) != nblocks:
            continue
        for k, idx in enumerate(sets):
            if idx is None or len(idx) == 0:
                continue
            add(name, k, np.asarray(idx, dtype=np.int64).ravel())
    return groups


def _check_cell_types(path: Path, mio) -> set[str]:
    types = {block.type for block in mio.cells if len(block.data) > 0}
    for tpe in sorted(types):
        if tpe in _CELL_DIM:
            continue
        if _HIGHER_ORDER.match(tpe):
            raise InputError(
                f"{path}: higher-order cells ({tpe}) are not supported; "
                "use first-order line, triangle or quad cells"
            )
        if tpe.startswith(_SOLID_TYPES):
            raise InputError(f"{path}: 3D cells ({tpe}) are not supported; the mesh must be 2D")
        raise InputError(f"{path}: unsupported cell type {tpe!r}")
    if "triangle" in types and "quad" in types:
        raise InputError(f"{path}: mixed triangle and quad cells are not supported")
    if not types & {"triangle", "quad", "line"}:
        raise InputError(f"{path}: no supported 2D cells (triangle, quad) or line cells")
    return types


def _unique_cells(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop repeated cells (same vertex set); return kept cells and old -> new indices."""
    _, first, inverse = np.unique(
        np.sort(cells, axis=1), axis=0, return_index=True, return_inverse=True
    )
    inverse = inverse.ravel()
    order = np.argsort(first)  # keep the file's order of first occurrence
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return cells[first[order]], rank[inverse]


def _check_coordinates(path: Path, points: np.ndarray) -> None:
    """Every coordinate finite and at most :data:`limits.MAX_COORDINATE` in magnitude."""
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(points) <= limits.MAX_COORDINATE)  # NaN compares False
    if bad.any():
        index = int(np.flatnonzero(bad.any(axis=1))[0])
        value = points[index][bad[index]][0]
        reason = "is not finite" if not np.isfinite(value) else \
            f"exceeds {limits.MAX_COORDINATE:g} m in magnitude"
        raise InputError(f"{quote(path)}: point {index} has a coordinate {float(value)!r} that "
                         f"{reason}")


def load_mesh(path):
    """Read a mesh file into a scikit-fem mesh.

    Any format meshio reads is accepted; Gmsh ``.msh`` 2.2 and 4.1 (ASCII or binary) are
    tested. Only first-order cells are supported:

    * triangles -> :class:`skfem.MeshTri1`, quads -> :class:`skfem.MeshQuad1` (planar: z
      must be zero and is dropped). Line cells in physical groups become named boundaries;
      vertex cells are ignored.
    * only line cells (and vertex cells) -> :class:`skfem.MeshLine1` along x; all y (and z)
      must be zero. Vertex cells in physical groups become named boundaries; without any,
      the ends get the names ``"left"`` (smallest x) and ``"right"`` (largest x).

    Physical groups of cells of the mesh's own dimension become subdomains. A group without a
    name is named after its tag number. Cells are oriented counter-clockwise (line cells in
    the direction of increasing x) by reversing those of negative signed area; repeated
    cells are dropped; points not used by any cell (such as Gmsh geometry points) are
    removed and the cells renumbered, keeping the file's order otherwise.

    Parameters
    ----------
    path : str or os.PathLike
        The mesh file.

    Returns
    -------
    skfem.MeshQuad1, skfem.MeshTri1 or skfem.MeshLine1
        The mesh, with ``mesh.boundaries`` and ``mesh.subdomains`` from the physical groups.

    Raises
    ------
    InputError
        With a one-line message naming the file: the file is missing or cannot be read,
        it has no supported cells, mixes triangles and quads, has higher-order or 3D
        cells, is not planar, has degenerate or non-convex cells, or a boundary group holds
        a line cell that is not an edge of the mesh.
    """
    path = check_input_file(path, limits.MAX_MESH_BYTES, "mesh file")
    mio = _read_meshio(path)
    types = _check_cell_types(path, mio)
    dim = 2 if types & {"triangle", "quad"} else 1
    if dim == 2:
        main_type = "triangle" if "triangle" in types else "quad"
    else:
        main_type = "line"

    points = np.asarray(mio.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] < dim:
        raise InputError(f"{path}: points have shape {points.shape}, expected (n, 2) or (n, 3)")
    _check_coordinates(path, points)

    # gather the main cells over all blocks
    blocks = [(k, b.data) for k, b in enumerate(mio.cells) if b.type == main_type]
    offsets = np.cumsum([0] + [len(data) for _, data in blocks])
    block_offset = {k: offsets[i] for i, (k, _) in enumerate(blocks)}
    cells = np.concatenate([np.asarray(data, dtype=np.int64) for _, data in blocks], axis=0)
    if cells.size == 0:
        raise InputError(f"{path}: no supported 2D cells (triangle, quad) or line cells")
    if cells.min() < 0 or cells.max() >= len(points):
        raise InputError(f"{path}: a cell refers to a point that does not exist")
    cells, cell_map = _unique_cells(cells)

    # drop unused points, renumber
    used = np.unique(cells)
    new_index = np.full(len(points), -1, dtype=np.int64)
    new_index[used] = np.arange(used.size)
    p = points[used]
    t = new_index[cells].T.copy()  # (nverts, ncells)

    extent = float(np.max(np.ptp(p, axis=0))) if len(p) > 1 else 0.0
    tol = _RTOL * max(extent, 1.0e-300)
    if extent == 0.0:
        raise InputError(f"{path}: all points of the mesh coincide")

    if dim == 2:
        if p.shape[1] > 2:
            zmax = float(np.max(np.abs(p[:, 2:])))
            if zmax > tol:
                raise InputError(
                    f"{path}: non-planar mesh: z coordinates are not all zero (max |z| = "
                    f"{zmax:.3g})"
                )
        p = p[:, :2].T.copy()
        scaled, cell_tol = _relative_cells(p, t)
        areas = _scaled_areas(scaled)
        if np.any(np.abs(areas) <= cell_tol):
            bad = int(np.flatnonzero(np.abs(areas) <= cell_tol)[0])
            raise InputError(f"{path}: {main_type} cell {bad} has zero area")
        cw = areas < 0.0
        t[:, cw] = t[::-1, cw]  # reverse the vertex cycle of clockwise cells
        if main_type == "quad":
            mesh = skfem.MeshQuad1(p, t)
        else:
            mesh = skfem.MeshTri1(p, t, sort_t=False)
        check_cells(mesh, where=str(path))
        _assert_ccw(mesh)
    else:
        others = np.max(np.abs(p[:, 1:])) if p.shape[1] > 1 else 0.0
        if others > tol:
            raise InputError(
                f"{path}: a line-only mesh must lie on the x axis (y = z = 0); max |y|, |z| = "
                f"{others:.3g}"
            )
        p = p[:, :1].T.copy()
        dx = p[0, t[1]] - p[0, t[0]]
        if np.any(np.abs(dx) <= tol):
            bad = int(np.flatnonzero(np.abs(dx) <= tol)[0])
            raise InputError(f"{path}: line cell {bad} has zero length")
        back = dx < 0.0
        t[:, back] = t[::-1, back]
        mesh = skfem.MeshLine1(p, t)

    boundaries, subdomains = _named_sets(
        path, mio, mesh, dim, main_type, block_offset, cell_map, new_index
    )
    if dim == 1 and not boundaries:
        boundaries = {
            "left": _point_facets(mesh, np.array([int(np.argmin(mesh.p[0]))])),
            "right": _point_facets(mesh, np.array([int(np.argmax(mesh.p[0]))])),
        }
    if boundaries:
        mesh = mesh.with_boundaries(boundaries)
    if subdomains:
        mesh = mesh.with_subdomains(subdomains)
    return mesh


def _named_sets(path, mio, mesh, dim, main_type, block_offset, cell_map, new_index):
    """Boundaries (facet indices) and subdomains (cell indices) from the physical groups."""
    facet_type = "line" if dim == 2 else "vertex"
    boundaries: dict[str, np.ndarray] = {}
    subdomains: dict[str, np.ndarray] = {}
    if dim == 2:
        facets = np.sort(mesh.facets, axis=0)
        npts = mesh.p.shape[1]
        keys = facets[0].astype(np.int64) * npts + facets[1]
        order = np.argsort(keys)
        sorted_keys = keys[order]

    for name, per_block in _physical_groups(mio).items():
        facet_ids = []
        cell_ids = []
        for k, index_arrays in enumerate(per_block):
            if not index_arrays:
                continue
            block = mio.cells[k]
            idx = np.unique(np.concatenate(index_arrays))
            if block.type == main_type:
                cell_ids.append(cell_map[block_offset[k] + idx])
            elif block.type == facet_type:
                verts = new_index[np.asarray(block.data, dtype=np.int64)[idx]]
                if np.any(verts < 0):
                    raise InputError(
                        f"{path}: boundary {name!r} has a {facet_type} cell off the mesh"
                    )
                if dim == 1:
                    facet_ids.append(_point_facets(mesh, verts.ravel()))
                    continue
                pair = np.sort(verts, axis=1)
                query = pair[:, 0] * npts + pair[:, 1]
                pos = np.searchsorted(sorted_keys, query)
                pos = np.minimum(pos, sorted_keys.size - 1)
                found = sorted_keys[pos] == query
                if not np.all(found):
                    raise InputError(
                        f"{path}: boundary {name!r} has a line cell that is not an edge of the mesh"
                    )
                facet_ids.append(order[pos])
        if facet_ids:
            boundaries[name] = np.unique(np.concatenate(facet_ids))
        if cell_ids:
            subdomains[name] = np.unique(np.concatenate(cell_ids))
    return boundaries, subdomains


# ----------------------------------------------------------------------------------------
# Gmsh


def generate_strip(
    path,
    length,
    height,
    nx,
    ny,
    cells="quad",
    structured=True,
    mesh_size=None,
    msh_version=4.1,
    refinements=0,
):
    """Mesh the strip ``[0, length] x [0, height]`` with Gmsh and write a ``.msh`` file.

    The geometry is a rectangle with the physical curves ``"bottom"`` (y = 0), ``"right"``
    (x = length), ``"top"`` (y = height), ``"left"`` (x = 0) and the physical surface
    ``"body"``; only elements of physical groups are saved (first-order, ASCII).

    * ``structured=True``: transfinite curves with ``nx`` (bottom, top) and ``ny`` (left,
      right) divisions and a transfinite surface. ``cells="quad"`` recombines it into
      ``nx * ny`` quads; ``cells="tri"`` gives ``2 * nx * ny`` triangles split along the
      lower-left to upper-right diagonal (Gmsh arrangement ``"Right"``), like
      :func:`create_rectangle`.
    * ``structured=False``: ``nx`` and ``ny`` only set the default ``mesh_size``
      (``height / ny``). ``cells="tri"``: Frontal-Delaunay triangles
      (``Mesh.Algorithm = 6``). ``cells="quad"``: Frontal-Delaunay triangles recombined with
      the blossom full-quad algorithm (``Mesh.RecombineAll = 1``,
      ``Mesh.RecombinationAlgorithm = 3``), which yields only quads without a separate
      subdivision pass. (Gmsh's quad algorithm 8 is not used: on a rectangle it produces a
      regular grid.) The full-quad algorithm fails when a side of the strip would get a
      single element (``mesh_size`` larger than about the height).
    * ``refinements=k``: the mesh is then refined k times by splitting every cell into four
      (Gmsh's uniform refinement: edge midpoints and cell centres), a nested sequence whose
      cells tend to parallelograms (quads) under refinement.

    Gmsh is started (without reading its configuration files) and finalized here; if the
    caller already initialized Gmsh, a temporary model is used and removed instead, but the
    options set here stay set. The file is written to a temporary file in the same folder
    and renamed, so a failure leaves no partial file at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; must end in ``.msh``; its folder must exist.
    length, height : float
        Size of the strip, both > 0.
    nx, ny : int
        Divisions along x and y, both >= 1.
    cells : {"quad", "tri"}
        Cell type.
    structured : bool
        Structured (transfinite) or unstructured mesh.
    mesh_size : float, optional
        Target element size for ``structured=False``; default ``height / ny``. Ignored for
        structured meshes.
    msh_version : {4.1, 2.2}
        MSH file format version.
    refinements : int, optional
        Number of uniform refinements after meshing (default 0).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        For invalid arguments, or when Gmsh cannot mesh the strip with these settings.
    RuntimeError
        If Gmsh produces cells other than the requested ones.
    """
    path = Path(path)
    length = _positive_float(length, "length")
    height = _positive_float(height, "height")
    nx = _positive_int(nx, "nx")
    ny = _positive_int(ny, "ny")
    cells = _check_cells(cells)
    structured = bool(structured)
    if mesh_size is None:
        mesh_size = height / ny
    mesh_size = _positive_float(mesh_size, "mesh_size")
    if (
        isinstance(msh_version, bool)
        or not isinstance(msh_version, numbers.Real)
        or not any(abs(float(msh_version) - v) < 1e-9 for v in (2.2, 4.1))
    ):
        raise InputError(f"msh_version must be 2.2 or 4.1, got {msh_version!r}")
    msh_version = 2.2 if abs(float(msh_version) - 2.2) < 1e-9 else 4.1
    if isinstance(refinements, bool) or not isinstance(refinements, numbers.Integral) \
            or not 0 <= refinements <= 8:
        raise InputError(f"refinements must be an integer from 0 to 8, got {refinements!r}")
    if path.suffix.lower() != ".msh":
        raise InputError(f"{path}: a Gmsh mesh file name must end in .msh")
    if not path.parent.is_dir():
        raise InputError(f"{path}: folder {path.parent} does not exist")

    import gmsh

    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize([], readConfigFiles=False, interruptible=False)
    from ancf2d.io.atomic import Outputs

    outputs = Outputs()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(f"ancf2d-strip-{secrets.token_hex(4)}")
        _build_strip(gmsh, length, height, nx, ny, cells, structured, mesh_size)
        try:
            gmsh.model.mesh.generate(2)
        except Exception as exc:  # gmsh raises a plain Exception
            raise InputError(
                f"{path}: Gmsh cannot mesh the strip ({cells}, structured={structured}, "
                f"mesh_size={mesh_size:g}): {_first_line(exc)}"
            ) from None
        for _ in range(int(refinements)):
            gmsh.model.mesh.refine()
        _check_generated(gmsh, cells, path)
        gmsh.option.setNumber("Mesh.MshFileVersion", msh_version)
        gmsh.write(str(outputs.file(path, suffix=".msh")))  # gmsh picks the format by suffix
        outputs.commit()
    finally:
        outputs.discard()
        if owner:
            gmsh.finalize()
        else:
            gmsh.model.remove()
    return path


def _build_strip(gmsh, length, height, nx, ny, cells, structured, mesh_size):
    """Geometry, physical groups and meshing options of the strip in the current model."""
    opt = gmsh.option.setNumber
    opt("General.NumThreads", 1)  # reproducible files
    opt("Mesh.ElementOrder", 1)
    opt("Mesh.Binary", 0)
    opt("Mesh.SaveAll", 0)  # only elements in physical groups
    opt("Mesh.SaveParametric", 0)
    opt("Mesh.MeshSizeFromCurvature", 0)
    opt("Mesh.RecombineAll", 0)
    opt("Mesh.SubdivisionAlgorithm", 0)

    geo = gmsh.model.geo
    corners = [
        geo.addPoint(0.0, 0.0, 0.0, mesh_size),
        geo.addPoint(length, 0.0, 0.0, mesh_size),
        geo.addPoint(length, height, 0.0, mesh_size),
        geo.addPoint(0.0, height, 0.0, mesh_size),
    ]
    bottom = geo.addLine(corners[0], corners[1])
    right = geo.addLine(corners[1], corners[2])
    top = geo.addLine(corners[2], corners[3])
    left = geo.addLine(corners[3], corners[0])
    loop = geo.addCurveLoop([bottom, right, top, left])
    surface = geo.addPlaneSurface([loop])
    geo.synchronize()

    if structured:
        for curve in (bottom, top):
            gmsh.model.mesh.setTransfiniteCurve(curve, nx + 1)
        for curve in (left, right):
            gmsh.model.mesh.setTransfiniteCurve(curve, ny + 1)
        gmsh.model.mesh.setTransfiniteSurface(surface, "Right", corners)
        if cells == "quad":
            gmsh.model.mesh.setRecombine(2, surface)
    else:
        opt("Mesh.Algorithm", 6)  # Frontal-Delaunay
        opt("Mesh.MeshSizeMax", mesh_size)
        if cells == "quad":
            opt("Mesh.RecombineAll", 1)
            opt("Mesh.RecombinationAlgorithm", 3)  # blossom full-quad

    for name, curve in (("bottom", bottom), ("right", right), ("top", top), ("left", left)):
        gmsh.model.addPhysicalGroup(1, [curve], name=name)
    gmsh.model.addPhysicalGroup(2, [surface], name="body")


def _check_generated(gmsh, cells, path):
    """Make sure Gmsh produced only first-order cells of the requested kind."""
    wanted = 3 if cells == "quad" else 2  # Gmsh element types: 2 = triangle, 3 = quad
    types, _, _ = gmsh.model.mesh.getElements(2)
    got = sorted(int(tpe) for tpe in types)
    if got != [wanted]:
        names = {2: "triangle", 3: "quad"}
        found = ", ".join(names.get(tpe, f"type {tpe}") for tpe in got) or "no cells"
        raise RuntimeError(f"{path}: Gmsh produced {found} instead of only {cells} cells")
