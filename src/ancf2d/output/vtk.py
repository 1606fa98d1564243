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

Point data of :meth:`Subdivision.fields` (all in SI units, strains dimensionless, stresses in
Pa; in the files strain and stress are 6-component symmetric tensors, see below):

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

In the ``.vtu`` files (:meth:`Subdivision.meshio_mesh`) ``green_lagrange_strain``,
``second_piola_kirchhoff`` and ``cauchy_stress`` are symmetric tensors of 6 components in VTK's
order XX, YY, ZZ, XY, YZ, XZ, which ParaView recognises (:func:`symmetric_tensors`); dynamic
frames add the point data ``velocity`` (vx, vy, 0), m/s; every sub-cell carries the cell data
``element_id`` (its mesh element, from 0) and ``element_code`` (e.g. 2432).
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from skfem import CellBasis

from ..errors import ArgumentError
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
            # named as every caller names it (write_vtk, render_png, Result.to_pyvista)
            raise ArgumentError("subdivide", repr(k), "must be at least 1")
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

    def rotation(self, displacement):
        """Rotation angle of the material at the points, (nel, points per cell), rad.

        Plane elements: the polar rotation of F = I + ∂u/∂X, atan2(F₁₀ − F₀₁, F₀₀ + F₁₁);
        the beam: the direction of its axis r' (the same for both faces).
        """
        ux, uy = self._interpolate(displacement)
        if self.model.is_beam:
            angle = np.arctan2(uy.grad[0], 1.0 + ux.grad[0])
            return np.concatenate([angle, angle], axis=1)
        # F[c, i] = δ_ci + ∂u_c/∂X_i
        return np.arctan2(uy.grad[0] - ux.grad[1], 2.0 + ux.grad[0] + uy.grad[1])

    def turning(self, displacement):
        """Per element: the range of the rotation over it, rad, and the deformed size, m.

        The range is taken relative to the element's first point, so that angles near ±π do
        not wrap; the size is the diagonal of the bounding box of its deformed points.
        """
        angle = self.rotation(displacement)
        relative = np.angle(np.exp(1j * (angle - angle[:, :1])))
        turn = relative.max(axis=1) - relative.min(axis=1)
        ux, uy = self._interpolate(displacement)  # the beam: its axis
        x = self._basis.mapping.F(self._basis.quadrature[0])
        y = x[1] if len(x) > 1 else np.zeros_like(x[0])
        cell = np.stack([x[0] + np.asarray(ux), y + np.asarray(uy)], axis=-1)
        size = np.linalg.norm(cell.max(axis=1) - cell.min(axis=1), axis=1)
        if self.model.is_beam:
            size = np.hypot(size, self.model.section_height)
        return turn, size

    def velocity(self, velocity, displacement):
        """Velocity of the points (npoints, 3), m/s, for coordinate velocity v at state u.

        Plane elements: the interpolated v. The beam's face points r + y n move with
        ṙ + y ṅ, ṅ = J (ṙ' − t (t·ṙ')) / |r'|, t = r'/|r'|.
        """
        vx, vy = self._interpolate(velocity)
        zero = np.zeros(self.n_points)
        if not self.model.is_beam:
            return np.column_stack([np.ravel(vx), np.ravel(vy), zero])
        ux, uy = self._interpolate(displacement)
        slope = np.stack([1.0 + ux.grad[0], uy.grad[0]])
        rate = np.stack([vx.grad[0], vy.grad[0]])
        length = np.linalg.norm(slope, axis=0)
        tangent = slope / length
        w = (rate - tangent * (tangent * rate).sum(axis=0)) / length
        normal_rate = (-w[1], w[0])  # J w, J the quarter turn (as kinematics.director)

        def faces(a):
            return np.concatenate([a, a], axis=-1)

        y = self._y
        return np.column_stack([np.ravel(faces(np.asarray(vx)) + y * faces(normal_rate[0])),
                                np.ravel(faces(np.asarray(vy)) + y * faces(normal_rate[1])),
                                zero])

    @property
    def parent(self):
        """Index of the mesh element of every sub-cell, (ncells,)."""
        nel = self.model.mesh.t.shape[1]
        return np.repeat(np.arange(nel), len(self.cells) // nel)

    def state(self, displacement):
        """Deformed points (npoints, 3) and the point data of the displacement u."""
        data = self.fields(displacement)
        points = data["reference_coordinates"] + data["displacement"]
        return points, data

    def meshio_mesh(self, displacement, velocity=None):
        """A :class:`meshio.Mesh` of the deformed state with its point and cell data.

        Strain and stress become symmetric tensors of 6 components in VTK's order (XX, YY, ZZ,
        XY, YZ, XZ), see :func:`symmetric_tensors`; ``velocity`` (coordinate velocity, m/s), if
        given, adds the point data ``velocity``.
        """
        import meshio

        points, data = self.state(displacement)
        data = symmetric_tensors(data, self.model)
        if velocity is not None:
            data["velocity"] = self.velocity(velocity, displacement)
        parent = self.parent
        code = np.full(len(parent), int(self.model.family.code), dtype=np.int32)
        cell_data = {"element_id": [parent.astype(np.int32)], "element_code": [code]}
        return meshio.Mesh(points, [(self.cell_type, self.cells)], point_data=data,
                           cell_data=cell_data)


#: Point-data arrays written as symmetric tensors (6 components, VTK's order).
TENSORS = ("green_lagrange_strain", "second_piola_kirchhoff", "cauchy_stress")


def symmetric_tensors(data, model):
    """The fields of :meth:`Subdivision.fields` with strain and stress as 6-component tensors.

    VTK's order XX, YY, ZZ, XY, YZ, XZ, which ParaView shows as a symmetric tensor (component
    names XX ... XZ, eigenvalues, tensor glyphs). Plane stress: Szz = σzz = 0, the shears out of
    the plane 0, and Ezz = −ν/(1 − ν) (Exx + Eyy), the through-thickness strain that makes Szz
    vanish in the St. Venant-Kirchhoff law. The beam's fibre has only XX.
    """
    out = dict(data)
    strain = data["green_lagrange_strain"]
    ezz = np.zeros(len(strain))
    if not model.is_beam:
        nu = model.material.poisson
        ezz = -nu / (1.0 - nu) * (strain[:, 0] + strain[:, 1])
    zero = np.zeros(len(strain))
    for name in TENSORS:
        xx, yy, xy = data[name].T
        zz = ezz if name == "green_lagrange_strain" else zero
        out[name] = np.column_stack([xx, yy, zz, xy, zero, zero])
    return out


def choose_subdivision(model, displacements, pixels_per_metre=None, scale=1.0, max_angle=0.07,
                       sagitta_px=0.25, cell_px=40.0, largest=32, max_cells=200_000):
    """Sub-cells per element edge that draw the deformed shapes smoothly.

    Every sub-cell edge turns by at most ``max_angle`` (rad; 0.07 = 4°) of the material
    rotation over an element. With ``pixels_per_metre`` (pictures) also: a sub-segment's chord
    departs from the arc by at most ``sagitta_px`` pixels (an arc of length L turning by Δθ,
    cut in k chords: sagitta ≈ (L/k)(Δθ/k)/8), and no sub-cell is larger than ``cell_px``
    pixels (the colours are interpolated linearly over it); without it at least 4, the former
    default. At most ``largest`` and ``max_cells`` sub-cells in all.

    Parameters
    ----------
    model : ancf2d.model.Model
    displacements : sequence of ndarray
        The coordinate displacements that will be drawn (u, or every sample of a trajectory).
    pixels_per_metre : float, optional
    scale : float
        The displacement magnification of the picture.

    Returns
    -------
    int
    """
    probe = Subdivision(model, 4)
    turn, size = np.zeros(model.mesh.t.shape[1]), np.zeros(model.mesh.t.shape[1])
    displacements = list(displacements)
    if len(displacements) > 60:  # a long trajectory: 60 samples spread over it
        displacements = [displacements[i] for i in
                         np.unique(np.linspace(0, len(displacements) - 1, 60).round().astype(int))]
    for u in displacements:
        t, s = probe.turning(scale * np.asarray(u, float))
        turn, size = np.maximum(turn, t), np.maximum(size, s)
    k = np.ceil(turn / max_angle)
    if pixels_per_metre is None:
        k = np.maximum(k, 4)
    else:
        length = size * pixels_per_metre
        k = np.maximum.reduce([k, np.ceil(np.sqrt(length * turn / (8.0 * sagitta_px))),
                               np.ceil(length / cell_px)])
    budget = int(np.sqrt(max_cells / max(model.mesh.t.shape[1], 1)))
    return int(np.clip(k.max(initial=1.0), 1, max(1, min(largest, budget))))


# -- files ------------------------------------------------------------------------------------
def check_output_dir(directory):
    """Raise :class:`~ancf2d.errors.ArgumentError` (``directory = out: exists and is not a
    folder``) unless ``directory`` can be created or written to."""
    from ..io.atomic import check_folder_target

    try:
        check_folder_target(directory)
    except ArgumentError as error:
        raise error.renamed("directory") from None


def write_vtu(path, model, displacement, subdivide=4, subdivision=None, velocity=None):
    """Write one deformed state as a ``.vtu`` file (not atomic: see :func:`write_vtk`)."""
    import meshio

    sub = subdivision or Subdivision(model, subdivide)
    meshio.write(str(path), sub.meshio_mesh(displacement, velocity), file_format="vtu")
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


def _series(temporary, model, sub, name, times, displacements, velocities=None):
    """``NAME_0000.vtu`` ... and ``NAME.pvd`` listing them with their times."""
    width = max(4, len(str(len(displacements) - 1)))
    entries = []
    for index, u in enumerate(displacements):
        frame = f"{name}_{index:0{width}d}.vtu"
        velocity = velocities[index] if velocities else None
        write_vtu(temporary / frame, model, u, subdivision=sub, velocity=velocity)
        entries.append((times[index], frame))
    (temporary / f"{name}.pvd").write_text(pvd_xml(entries))
    return f"{name}.pvd"


def write_vtk(directory, model, state, name="state", subdivide=4, path=None):
    """Write a deformed state, or a trajectory, into ``directory`` for ParaView, atomically.

    Parameters
    ----------
    directory : path
        Output folder (created; existing files of the same names are replaced).
    model : ancf2d.model.Model
    state : ndarray or Trajectory
        A coordinate displacement u (static, relaxation) -> ``NAME.vtu``; or anything with
        ``t`` and ``displacement`` lists (:class:`ancf2d.solvers.dynamic.Trajectory`) ->
        ``NAME.pvd`` listing ``NAME_0000.vtu``, ``NAME_0001.vtu``, ... (one per sample), with
        the point data ``velocity`` where the trajectory has ``velocity``.
    name : str
        File stem.
    subdivide : int or None
        Sub-cells per element edge; ``None``: from the curvature of the states written
        (:func:`choose_subdivision`).
    path : (sequence of float, sequence of ndarray), optional
        The equilibrium path of a static solve, (load factors, displacements u) of the
        converged load steps: also ``NAME_path.pvd`` listing ``NAME_path_0000.vtu`` ... with
        the load factor as the time (ParaView's time slider walks the path), or the step
        number where the load factor is not increasing (arc-length past a limit point).

    Returns
    -------
    pathlib.Path
        The ``.vtu`` or ``.pvd`` file written.
    """
    from ..io.atomic import atomic_folder

    directory = Path(directory)
    check_output_dir(directory)
    series = hasattr(state, "displacement")
    shown = list(state.displacement) if series else [state]
    if path is not None:
        shown += list(path[1])
    if subdivide is None:
        subdivide = choose_subdivision(model, shown)
    sub = Subdivision(model, subdivide)
    with atomic_folder(directory) as temporary:
        if series:
            velocities = list(getattr(state, "velocity", None) or []) or None
            main = _series(temporary, model, sub, name, state.t, state.displacement, velocities)
        else:
            write_vtu(temporary / f"{name}.vtu", model, state, subdivision=sub)
            main = f"{name}.vtu"
        if path is not None:
            loads = [float(v) for v in path[0]]
            # ParaView orders a series by time: the step number where the load factor turns
            # back (arc-length past a limit point)
            increasing = all(b > a for a, b in zip(loads, loads[1:], strict=False))
            times = loads if increasing else list(range(len(loads)))
            _series(temporary, model, sub, f"{name}_path", times, list(path[1]))
    return directory / main
