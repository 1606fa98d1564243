"""Gmsh strips: the strip ``[0, length] x [0, height]`` meshed by Gmsh into a ``.msh`` file.

One concept: :func:`generate_strip`, structured or unstructured, quads or triangles, with the
physical groups that :func:`~ancf2d.mesh.files.load_mesh` turns into boundary names.

Gmsh is imported lazily, only inside :func:`generate_strip`, so importing this module does
not load the Gmsh library. Gmsh keeps global state and is not thread-safe.
"""

from __future__ import annotations

import numbers
import secrets
from pathlib import Path

from ancf2d.errors import ArgumentError, quote

from .files import _first_line
from .structured import _check_cells, _positive_float, _positive_int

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
    ArgumentError
        For an invalid argument (a ``ValueError`` naming it: ``path = strip.vtk: a Gmsh mesh
        file name must end in .msh``).
    ValueError
        When Gmsh cannot mesh the strip with these settings (naming ``path``).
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
        raise ArgumentError("msh_version", repr(msh_version), "must be 2.2 or 4.1")
    msh_version = 2.2 if abs(float(msh_version) - 2.2) < 1e-9 else 4.1
    if isinstance(refinements, bool) or not isinstance(refinements, numbers.Integral) \
            or not 0 <= refinements <= 8:
        raise ArgumentError("refinements", repr(refinements), "must be an integer from 0 to 8")
    if path.suffix.lower() != ".msh":
        raise ArgumentError("path", quote(path), "a Gmsh mesh file name must end in .msh")
    if not path.parent.is_dir():
        raise ArgumentError("path", quote(path), f"folder {quote(path.parent)} does not exist")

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
            raise ValueError(
                f"{quote(path)}: Gmsh cannot mesh the strip ({cells}, structured={structured}, "
                f"mesh_size={mesh_size:g}): {quote(_first_line(exc))}"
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
