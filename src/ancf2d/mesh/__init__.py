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

Modules
-------
One concept each:

* :mod:`~ancf2d.mesh.cells`: cell geometry and validity (orientation, degenerate, non-convex
  and inverted cells; :func:`check_cells`, :func:`cell_defects`) and :func:`cell_kind`;
* :mod:`~ancf2d.mesh.structured`: the built-in strips and lines (:func:`create_rectangle`,
  :func:`create_line`) and the checks of their arguments;
* :mod:`~ancf2d.mesh.files`: mesh files read with meshio (:func:`load_mesh`), their checks
  and their physical groups;
* :mod:`~ancf2d.mesh.generate`: Gmsh strips written to ``.msh`` files
  (:func:`generate_strip`).
"""

from __future__ import annotations

from .cells import cell_defects, cell_kind, check_cells
from .files import MeshFileWarning as MeshFileWarning
from .files import load_mesh
from .generate import generate_strip
from .structured import create_line, create_rectangle

__all__ = [
    "cell_defects",
    "cell_kind",
    "check_cells",
    "create_line",
    "create_rectangle",
    "generate_strip",
    "load_mesh",
]
