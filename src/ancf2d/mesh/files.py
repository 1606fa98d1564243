"""Mesh files: read with meshio into a checked scikit-fem mesh with named boundaries.

One concept: importing a mesh file (:func:`load_mesh`): the reader (meshio without its
printing or ``sys.exit``), the checks of cell types, coordinates and cells, the orientation
and renumbering, and the physical groups.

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
import re
import warnings
from pathlib import Path

import numpy as np
import skfem

from ancf2d import limits
from ancf2d.errors import ArgumentError, FileError, quote
from ancf2d.io.inputs import check_input_file

from .cells import _RTOL, _assert_ccw, _point_facets, _relative_cells, _scaled_areas, check_cells

_CELL_DIM = {"vertex": 0, "line": 1, "triangle": 2, "quad": 2}
_HIGHER_ORDER = re.compile(r"^(line|triangle|quad)\d+$")
_SOLID_TYPES = ("tetra", "hexahedron", "wedge", "pyramid")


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
        raise FileError(path, f"unknown mesh file format (extension {path.suffix!r})")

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
    raise FileError(path, f"cannot read mesh file ({quote('; '.join(failures))})")


def _meshio_warnings(path: Path, text: str) -> None:
    """Turn what meshio printed while reading into an error (a truncated file) or warnings."""
    lines = [" ".join(line.split()) for line in text.splitlines() if line.strip()]
    for line in lines:
        if "not closed" in line:  # "$Elements not closed by $EndElements": cut short
            raise FileError(path, f"mesh file is truncated or damaged (meshio: "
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
            raise FileError(path, f"higher-order cells ({tpe}) are not supported; "
                                  "use first-order line, triangle or quad cells")
        if tpe.startswith(_SOLID_TYPES):
            raise FileError(path, f"3D cells ({tpe}) are not supported; the mesh must be 2D")
        raise FileError(path, f"unsupported cell type {tpe!r}")
    if "triangle" in types and "quad" in types:
        raise FileError(path, "mixed triangle and quad cells are not supported")
    if not types & {"triangle", "quad", "line"}:
        raise FileError(path, "no supported 2D cells (triangle, quad) or line cells")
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
        raise FileError(path, f"point {index} has a coordinate {float(value)!r} that {reason}")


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
    FileError
        A ``ValueError`` with a one-line message that starts with the file's name
        (:mod:`ancf2d.problem` says the same as an ``InputError``): the file is missing or
        cannot be read,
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
        raise FileError(path, f"points have shape {points.shape}, expected (n, 2) or (n, 3)")
    _check_coordinates(path, points)

    # gather the main cells over all blocks
    blocks = [(k, b.data) for k, b in enumerate(mio.cells) if b.type == main_type]
    offsets = np.cumsum([0] + [len(data) for _, data in blocks])
    block_offset = {k: offsets[i] for i, (k, _) in enumerate(blocks)}
    cells = np.concatenate([np.asarray(data, dtype=np.int64) for _, data in blocks], axis=0)
    if cells.size == 0:
        raise FileError(path, "no supported 2D cells (triangle, quad) or line cells")
    if cells.min() < 0 or cells.max() >= len(points):
        raise FileError(path, "a cell refers to a point that does not exist")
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
        raise FileError(path, "all points of the mesh coincide")

    if dim == 2:
        if p.shape[1] > 2:
            zmax = float(np.max(np.abs(p[:, 2:])))
            if zmax > tol:
                raise FileError(path, f"non-planar mesh: z coordinates are not all zero "
                                      f"(max |z| = {zmax:.3g})")
        p = p[:, :2].T.copy()
        scaled, cell_tol = _relative_cells(p, t)
        areas = _scaled_areas(scaled)
        if np.any(np.abs(areas) <= cell_tol):
            bad = int(np.flatnonzero(np.abs(areas) <= cell_tol)[0])
            raise FileError(path, f"{main_type} cell {bad} has zero area")
        cw = areas < 0.0
        t[:, cw] = t[::-1, cw]  # reverse the vertex cycle of clockwise cells
        if main_type == "quad":
            mesh = skfem.MeshQuad1(p, t)
        else:
            mesh = skfem.MeshTri1(p, t, sort_t=False)
        try:
            check_cells(mesh)
        except ArgumentError as error:  # said about the mesh: said about its file
            raise FileError(path, error.reason) from None
        _assert_ccw(mesh)
    else:
        others = np.max(np.abs(p[:, 1:])) if p.shape[1] > 1 else 0.0
        if others > tol:
            raise FileError(path, f"a line-only mesh must lie on the x axis (y = z = 0); "
                                  f"max |y|, |z| = {others:.3g}")
        p = p[:, :1].T.copy()
        dx = p[0, t[1]] - p[0, t[0]]
        if np.any(np.abs(dx) <= tol):
            bad = int(np.flatnonzero(np.abs(dx) <= tol)[0])
            raise FileError(path, f"line cell {bad} has zero length")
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
                    raise FileError(path, f"boundary {name!r} has a {facet_type} cell off the "
                                          "mesh")
                if dim == 1:
                    facet_ids.append(_point_facets(mesh, verts.ravel()))
                    continue
                pair = np.sort(verts, axis=1)
                query = pair[:, 0] * npts + pair[:, 1]
                pos = np.searchsorted(sorted_keys, query)
                pos = np.minimum(pos, sorted_keys.size - 1)
                found = sorted_keys[pos] == query
                if not np.all(found):
                    raise FileError(path, f"boundary {name!r} has a line cell that is not an "
                                          "edge of the mesh")
                facet_ids.append(order[pos])
        if facet_ids:
            boundaries[name] = np.unique(np.concatenate(facet_ids))
        if cell_ids:
            subdomains[name] = np.unique(np.concatenate(cell_ids))
    return boundaries, subdomains
