"""Deformed states on subdivided cells, with strain and stress, as ``.vtu`` / ``.pvd`` files.

ANCF elements are curved once deformed (cubic in the 2432/2332/1222 families), so every element
is drawn as a lattice of k x k straight sub-cells (:class:`Subdivision`):

* quadrilaterals: (k+1)² points and k² sub-quads per element;
* triangles: (k+1)(k+2)/2 points and k² sub-triangles per element;
* the 1222 beam: a strip of the section height, 2 (k+1) points and k sub-quads per element,
  the points at y = ±h/2 carried by the section's director, r(x) ± (h/2) n(x).

Points are not shared between elements, so fields that jump across element edges (strains,
stresses) show their jumps. The point count of a mesh of ``n`` cells is ``n`` times the number
above (see :meth:`Subdivision.points_per_cell`).

Point data (all in SI units, strains dimensionless, stresses in Pa):

``displacement``
    (ux, uy, 0), m; the points themselves are the deformed positions X + u.
``reference_coordinates``
    (X, Y, 0), the undeformed position, m.
``green_lagrange_strain``
    (Exx, Eyy, Exy), E = (h + hᵀ + h hᵀ)/2 with h[i, c] = ∂u_c/∂X_i; Exy is the tensor
    (not the engineering) shear.
``second_piola_kirchhoff``
    (Sxx, Syy, Sxy), plane-stress St. Venant-Kirchhoff: S = C : E.
``cauchy_stress``
    (σxx, σyy, σxy) = F S Fᵀ / det F, F = I + ∂u/∂X, the thickness taken as unchanged.
``von_mises``
    von Mises stress of the **Cauchy** stress in plane stress (σzz = 0),
    √(σxx² − σxx σyy + σyy² + 3 σxy²), Pa.

For the 1222 beam the fields are those of the fibre at height y: stretch λ = |r'| − y κ
(κ = r' × r'' / |r'|², the curvature per undeformed length), Exx = (λ² − 1)/2,
Sxx = E (λ − 1)/λ (the 2nd Piola-Kirchhoff stress of the beam's energy ½ E (λ − 1)² per
volume), σxx = E (λ − 1), the other components zero, von Mises = |σxx|.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from skfem import CellBasis

from ..errors import InputError
from ..kinematics import (
    beam_axis,
    beam_fibre_stress,
    cauchy_stress,
    director_offset,
    fibre_stretch,
    green_lagrange,
    plane_stress_moduli,
    second_piola_kirchhoff,
    von_mises,
)

#: Point-data arrays written to every file, with their units.
FIELDS = {
    "displacement": "m",
    "reference_coordinates": "m",
    "green_lagrange_strain": "1",
    "second_piola_kirchhoff": "Pa",
    "cauchy_stress": "Pa",
    "von_mises": "Pa",
}

def _quad_lattice(k):
    s = np.linspace(0.0, 1.0, k + 1)
    x, y = np.meshgrid(s, s)  # point (i, j) at index j (k+1) + i
    local = np.vstack([x.ravel(), y.ravel()])
    i, j = np.meshgrid(np.arange(k), np.arange(k))
    p00 = (j * (k + 1) + i).ravel()
    cells = np.column_stack([p00, p00 + 1, p00 + k + 2, p00 + k + 1])
    return local, cells


def _tri_lattice(k):
    index, local = {}, []
    for j in range(k + 1):
        for i in range(k + 1 - j):
            index[i, j] = len(local)
            local.append((i / k, j / k))
    cells = []
    for j in range(k):
        for i in range(k - j):
            cells.append((index[i, j], index[i + 1, j], index[i, j + 1]))
            if i + j <= k - 2:
                cells.append((index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]))
    return np.array(local).T, np.array(cells)


def _beam_lattice(k):
    local = np.linspace(0.0, 1.0, k + 1)[None, :]
    # points 0..k on the lower face (y = -h/2), k+1..2k+1 on the upper face
    i = np.arange(k)
    cells = np.column_stack([i, i + 1, i + k + 2, i + k + 1])
    return local, cells


class Subdivision:
    """The k x k sub-cell lattice of a model's elements; evaluates deformed states on it.

    Parameters
    ----------
    model : ancf2d.model.Model
    k : int
        Sub-cells per element edge, >= 1.

    Attributes
    ----------
    cell_type : str
        ``"quad"`` or ``"triangle"`` (meshio's names).
    cells : ndarray of int, shape (ncells, 4 or 3)
        Connectivity of the sub-cells into the points.
    reference : ndarray, shape (npoints, 2)
        Undeformed positions of the points, m.
    """

    def __init__(self, model, k=4):
        k = int(k)
        if k < 1:
            raise InputError(f"subdivide = {k}: must be at least 1")
        self.model, self.k = model, k
        cell = model.family.cell
        lattice = {"quad": _quad_lattice, "tri": _tri_lattice, "line": _beam_lattice}[cell]
        local, cells = lattice(k)
        self.cell_type = "triangle" if cell == "tri" else "quad"
        self._basis = CellBasis(model.mesh, model.family.make_scalar(),
                                quadrature=(local, np.ones(local.shape[1])))
        nel = model.mesh.t.shape[1]
        axis = self._basis.mapping.F(local)  # (dim, nel, nlocal)
        if model.is_beam:
            half = 0.5 * model.section_height
            x = np.concatenate([axis[0], axis[0]], axis=1)  # (nel, 2 (k+1))
            self._y = np.concatenate([np.full_like(axis[0], -half), np.full_like(axis[0], half)],
                                     axis=1)
            reference = np.stack([x, self._y])
        else:
            reference = axis
        self.points_per_cell = reference.shape[2]
        self.reference = reference.reshape(2, -1).T
        offsets = (np.arange(nel) * self.points_per_cell)[:, None, None]
        self.cells = (cells[None, :, :] + offsets).reshape(-1, cells.shape[1])

    @property
    def n_points(self):
        return len(self.reference)

    def _interpolate(self, displacement):
        u = np.asarray(displacement, float).reshape(-1, 2)
        return [self._basis.interpolate(u[:, c]) for c in range(2)]

    def fields(self, displacement):
        """Point data (see the module docstring) for the coordinate displacement u.

        Returns a dict of arrays of shape (npoints, 3) (``von_mises``: (npoints,)).
        """
        material = self.model.material
        if self.model.is_beam:
            disp, strain, pk2, cauchy = self._beam_fields(displacement, material.young)
        else:
            disp, strain, pk2, cauchy = self._plane_fields(displacement, material.young,
                                                           material.poisson)
        von_mises_stress = von_mises(*cauchy)

        def columns(parts):
            return np.column_stack([np.ravel(p) for p in parts])

        zero = np.zeros(self.n_points)
        return {
            "displacement": columns([*disp, zero]),
            "reference_coordinates": np.column_stack([self.reference, zero]),
            "green_lagrange_strain": columns(strain),
            "second_piola_kirchhoff": columns(pk2),
            "cauchy_stress": columns(cauchy),
            "von_mises": von_mises_stress.ravel(),
        }

    def _plane_fields(self, displacement, young, nu):
        ux, uy = self._interpolate(displacement)
        # h[i, c] = ∂u_c/∂X_i
        h00, h10 = ux.grad[0], ux.grad[1]
        h01, h11 = uy.grad[0], uy.grad[1]
        exx, eyy, exy = green_lagrange(h00, h01, h10, h11)
        c, shear = plane_stress_moduli(young, nu)
        sxx, syy, sxy = second_piola_kirchhoff(exx, eyy, exy, c, nu, shear)
        cxx, cyy, cxy = cauchy_stress(h00, h01, h10, h11, sxx, syy, sxy)
        disp = (np.asarray(ux), np.asarray(uy))
        return disp, (exx, eyy, exy), (sxx, syy, sxy), (cxx, cyy, cxy)

    def _beam_fields(self, displacement, young):
        ux, uy = self._interpolate(displacement)
        # h = (r' - e_x, r''), (nel, k+1) each
        h00, h01, h10, h11 = ux.grad[0], uy.grad[0], ux.hess[0, 0], uy.hess[0, 0]
        _, length, _, _, kappa = beam_axis(h00, h01, h10, h11)

        def faces(a):  # (…, nel, k+1) -> (…, nel, 2 (k+1)): the lower and the upper face
            return np.concatenate([a, a], axis=-1)

        y = self._y
        # r(x) + y n(x) - (x, y): u(x) + y (n - e_y)
        dx, dy = director_offset(faces(1.0 + h00), faces(h01), y)
        disp = (faces(np.asarray(ux)) + dx, faces(np.asarray(uy)) + dy)
        exx, sxx, cxx = beam_fibre_stress(fibre_stretch(faces(length), faces(kappa), y), young)
        zero = np.zeros_like(exx)
        return disp, (exx, zero, zero), (sxx, zero, zero), (cxx, zero, zero)

    def state(self, displacement):
        """Deformed points (npoints, 3) and the point data of the displacement u."""
        data = self.fields(displacement)
        points = data["reference_coordinates"] + data["displacement"]
        return points, data

    def meshio_mesh(self, displacement):
        """A :class:`meshio.Mesh` of the deformed state with its point data."""
        import meshio

        points, data = self.state(displacement)
        return meshio.Mesh(points, [(self.cell_type, self.cells)], point_data=data)


# -- files ------------------------------------------------------------------------------------
def check_output_dir(directory, key="--vtk"):
    """Raise :class:`InputError` unless ``directory`` can be created or written to."""
    from ..io.atomic import check_folder_target

    check_folder_target(directory, key)


def write_vtu(path, model, displacement, subdivide=4, subdivision=None):
    """Write one deformed state as a ``.vtu`` file (not atomic: see :func:`write_vtk`)."""
    import meshio

    sub = subdivision or Subdivision(model, subdivide)
    meshio.write(str(path), sub.meshio_mesh(displacement), file_format="vtu")
    return Path(path)


def pvd_xml(entries):
    """The text of a ParaView collection file for (time, file name) entries."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, name in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(time)), group="", part="0",
                      file=str(name))
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_vtk(directory, model, state, name="state", subdivide=4):
    """Write a deformed state, or a trajectory, into ``directory`` for ParaView, atomically.

    Parameters
    ----------
    directory : path
        Output folder (created; existing files of the same names are replaced).
    model : ancf2d.model.Model
    state : ndarray or Trajectory
        A coordinate displacement u (static, relaxation) -> ``NAME.vtu``; or anything with
        ``t`` and ``displacement`` lists (:class:`ancf2d.solvers.dynamic.Trajectory`) ->
        ``NAME.pvd`` listing ``NAME_0000.vtu``, ``NAME_0001.vtu``, ... (one per sample).
    name : str
        File stem.
    subdivide : int
        Sub-cells per element edge.

    Returns
    -------
    pathlib.Path
        The ``.vtu`` or ``.pvd`` file written.
    """
    from ..io.atomic import atomic_folder

    directory = Path(directory)
    check_output_dir(directory, key="vtk")
    sub = Subdivision(model, subdivide)
    with atomic_folder(directory) as temporary:
        if hasattr(state, "displacement"):
            width = max(4, len(str(len(state.displacement) - 1)))
            entries = []
            for index, u in enumerate(state.displacement):
                frame = f"{name}_{index:0{width}d}.vtu"
                write_vtu(temporary / frame, model, u, subdivision=sub)
                entries.append((state.t[index], frame))
            (temporary / f"{name}.pvd").write_text(pvd_xml(entries))
            main = f"{name}.pvd"
        else:
            write_vtu(temporary / f"{name}.vtu", model, state, subdivision=sub)
            main = f"{name}.vtu"
    return directory / main
