"""A planar ANCF body: mesh + element family + material, and its constant operators.

:class:`Model` owns the scalar DOF numbering (scikit-fem's ``Dofs``; the scikit-fem basis at the
quadrature points only where a form needs it), the undeformed coordinates ``reference``, the
elastic kernel (force and tangent), the constant mass matrix (Eq. 21), and the maps from
coordinates to material points: evaluation ``r(X) = S(X) e`` and the generalised force of a dead
point load ``S(X)ᵀ F``. Global coordinate vectors interleave the two components of each scalar
DOF (``e[2 a + c]``), as :class:`skfem.ElementVector` numbers them.

Units are SI throughout: m, N, Pa, kg/m³.
"""

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from skfem import BilinearForm, CellBasis, FacetBasis, LinearForm
from skfem.assembly import Dofs

from .elements.quadrature import get_quadrature
from .elements.registry import ElementFamily
from .errors import ArgumentError
from .kernel import ElasticKernel
from .kinematics import director_offset
from .laws import PlaneStressStVenantKirchhoff, ThinBeam
from .mesh import check_cells

_J = np.array([[0.0, -1.0], [1.0, 0.0]])
#: Elements evaluated at once while the kernel is built (the basis' temporaries, some tens of
#: arrays of _BLOCK x points, stay at a few tens of MB whatever the mesh).
_BLOCK = 2048


def _format_point(point):
    """A point as the scene file writes it, e.g. [0.5, 0.025]."""
    return "[" + ", ".join(repr(float(v)) for v in point) + "]"


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material and section data.

    Attributes
    ----------
    young : float
        Young's modulus E, Pa.
    poisson : float
        Poisson's ratio ν.
    thickness : float
        Out-of-plane thickness b, m.
    density : float or None
        Mass density ρ, kg/m³ (``None`` when only statics without gravity is needed).
    """

    young: float
    poisson: float
    thickness: float
    density: float | None = None


def _interleaved(scalar):
    """``sp.kron(scalar, sp.eye(2), format="csr")`` of a canonical CSR matrix, without the
    COO round trip: row 2a holds the entries of scalar row a at columns 2b, row 2a + 1 at
    2b + 1, in the row's order; the same values, indices, index types and explicit zeros."""
    counts = np.diff(scalar.indptr)
    first = np.repeat(2 * scalar.indptr[:-1], counts)  # where row a's pair of rows starts
    within = np.arange(scalar.nnz) - np.repeat(scalar.indptr[:-1], counts)
    even = first + within
    odd = even + np.repeat(counts, counts)
    indices = np.empty(2 * scalar.nnz, scalar.indices.dtype)
    indices[even], indices[odd] = 2 * scalar.indices, 2 * scalar.indices + 1
    data = np.empty(2 * scalar.nnz)
    data[even] = data[odd] = scalar.data
    indptr = np.zeros(2 * len(counts) + 1, scalar.indptr.dtype)
    np.cumsum(np.repeat(counts, 2), out=indptr[1:])
    rows, cols = scalar.shape
    return sp.csr_matrix((data, indices, indptr), shape=(2 * rows, 2 * cols))


class Model:
    """A body meshed with one element family.

    Parameters
    ----------
    mesh : skfem.Mesh
        ``MeshQuad1``/``MeshTri1`` for plane elements, ``MeshLine1`` along x for the beam, in the
        undeformed configuration, m. Named boundaries in ``mesh.boundaries``.
    family : ElementFamily
        The element family (see :mod:`ancf2d.elements.registry`).
    material : Material
        Material and thickness.
    section_height : float, optional
        In-plane section height h of a beam (1222 only), m. EA = E b h, EI = E b h³/12.

    Raises
    ------
    ArgumentError
        A beam without ``section_height`` (a ``ValueError``), or an inverted, non-convex or
        degenerate cell of a plane mesh (``mesh: quad cell 3 is inverted: ...``,
        :func:`~ancf2d.mesh.check_cells`).
    """

    def __init__(self, mesh, family: ElementFamily, material: Material, section_height=None):
        self.mesh = mesh
        self.family = family
        self.material = material
        self.is_beam = family.kind == "beam"
        if self.is_beam and not section_height:
            raise ArgumentError("section_height", repr(section_height),
                                "the 1222 beam needs its section height")
        self.section_height = section_height
        if not self.is_beam:
            check_cells(mesh)  # inverted, non-convex or degenerate cells: an input error
        self.element = family.make_scalar()  # a fresh instance per basis
        self.mapping = mesh._mapping()
        self.dofs = Dofs(mesh, self.element)  # the scalar DOF numbering (scikit-fem's)
        self.n_scalar = self.dofs.N
        self.n = 2 * self.n_scalar
        self.reference = self._reference_coordinates()
        self.kernel = self._make_kernel()

    # -- set-up ------------------------------------------------------------------------------
    @cached_property
    def basis(self):
        """The scalar scikit-fem basis at the quadrature points (the mass matrix, gravity),
        built where first asked for: statics with point loads and tractions never need it,
        and its values at every point are the largest arrays of the set-up."""
        return CellBasis(self.mesh, self.element, mapping=self.mapping,
                         quadrature=get_quadrature(self.mesh.refdom, self.family.intorder),
                         dofs=self.dofs)

    @cached_property
    def extent(self):
        """Largest span of the mesh's nodal coordinates, m (1 for an empty mesh): the length
        scale of the solvers' round-off tests."""
        p = self.mesh.p
        return float(np.ptp(p)) if p.size else 1.0

    @property
    def section_area(self):
        """Cross-section area b h of a beam, or the thickness b of a plane body (m² or m)."""
        if self.is_beam:
            return self.material.thickness * self.section_height
        return self.material.thickness

    def _reference_coordinates(self):
        e0 = np.zeros((self.n_scalar, 2))
        points = self.mesh.p.T
        if points.shape[1] == 1:
            points = np.column_stack([points[:, 0], np.zeros(len(points))])
        for j, name in enumerate(self.element.dofnames):
            dofs = self.dofs.nodal_dofs[j]
            if name == "u":
                e0[dofs] = points
            elif name == "u_x":
                e0[dofs] = (1.0, 0.0)
            elif name == "u_y":
                e0[dofs] = (0.0, 1.0)
        return e0.ravel()

    def _make_kernel(self):
        """The elastic kernel: the derivatives of the scalar functions at the quadrature points
        (gradient, or slope and curvature along a beam) and the weights (CellBasis's ``dx``),
        evaluated by a throwaway element instance in blocks of elements, so that nothing of it
        outlives the set-up and its temporaries stay small."""
        X, W = get_quadrature(self.mesh.refdom, self.family.intorder)
        nel = self.mesh.t.shape[1]
        dx = np.abs(self.mapping.detDF(X)) * np.broadcast_to(W, (nel, W.shape[-1]))
        element = self.family.make_scalar()
        nb = self.dofs.element_dofs.shape[0]
        d = np.empty((nel, W.shape[-1], 2, nb))
        for start in range(0, nel, _BLOCK):  # in blocks: bounded temporaries
            block = slice(start, min(start + _BLOCK, nel))
            cells = np.arange(block.start, block.stop)
            for j in range(nb):
                field = element.gbasis(self.mapping, X, j, tind=cells)[0]
                d[block, :, 0, j] = field.grad[0]
                d[block, :, 1, j] = field.hess[0, 0] if self.is_beam else field.grad[1]
                del field
        del element
        if self.is_beam:
            ei = self.material.young * self.material.thickness * self.section_height**3 / 12
            law = ThinBeam(self.material.young * self.section_area, ei)
            weights = dx
        else:
            law = PlaneStressStVenantKirchhoff(self.material.young, self.material.poisson)
            weights = dx * self.material.thickness
        return ElasticKernel(d, weights, self.dofs.element_dofs.T, self.n_scalar, law)

    # -- constant operators -----------------------------------------------------------------
    def _density(self, purpose):
        if self.material.density is None:
            raise ArgumentError("material.density", "None", f"needed for {purpose}")
        return self.material.density

    @cached_property
    def scalar_mass(self):
        """∫ N_a N_b dA (plane, m²) or dx (beam, m), without density and section."""
        return BilinearForm(lambda u, v, w: u * v).assemble(self.basis).tocsr()

    @cached_property
    def mass_matrix(self):
        """Constant mass matrix M = ρ b ∫ Sᵀ S dA (Eq. 21), kg; beam: ρ b h ∫ Sᵀ S dx."""
        return self.mass_for(self._density("the mass matrix"))

    def mass_for(self, density):
        """The mass matrix (kg, CSR) of the density ρ (kg/m³): ρ b times the scalar mass on
        each of the two components, the Kronecker product with I₂ (``sp.kron(...,
        sp.eye(2), format="csr")``: the same arrays), built directly."""
        return _interleaved(self.scalar_mass * (density * self.section_area))

    @property
    def total_mass(self):
        """ρ b A (plane) or ρ b h L (beam), kg."""
        integral_of_one = LinearForm(lambda v, w: v).assemble(self.basis)
        return float(self._density("the mass") * self.section_area
                     * integral_of_one[self.dofs.nodal_dofs[0]].sum())

    def gravity_force(self, acceleration):
        """Generalised gravity force ρ b ∫ Sᵀ g dA, N, for a constant acceleration g, m/s²."""
        rho = self._density("gravity")
        integral = LinearForm(lambda v, w: v).assemble(self.basis) * (rho * self.section_area)
        return np.outer(integral, np.asarray(acceleration, float)).ravel()

    def traction_force(self, boundary, traction):
        """Generalised force of a dead traction on a named boundary, N.

        ``traction`` (tx, ty) is in N/m² of undeformed boundary area; it is multiplied by the
        thickness (plane) or by the section area b h (at a beam end). An unknown boundary is an
        :class:`~ancf2d.errors.ArgumentError` (``boundary = ...``).
        """
        traction = np.asarray(traction, float)
        try:
            facets = self.boundary_facets(boundary)
        except ArgumentError as error:
            raise error.renamed("boundary") from None
        if self.is_beam:
            nodes = self.mesh.facets[0, facets]
            force = np.zeros((self.n_scalar, 2))
            force[self.dofs.nodal_dofs[0, nodes]] += traction * self.section_area
            return force.ravel()
        fbasis = FacetBasis(self.mesh, self.element, facets=facets,
                            quadrature=get_quadrature(self.mesh.brefdom, self.family.intorder))
        integral = LinearForm(lambda v, w: v).assemble(fbasis) * self.material.thickness
        return np.outer(integral, traction).ravel()

    def point_force(self, point, force):
        """Generalised force S(X)ᵀ F of a dead force F (N) at the material point X (m).

        Raises :class:`~ancf2d.errors.ArgumentError` (``point = ...``) for a point outside
        the body or, for a beam, off its axis.
        """
        self._require_on_axis(point)
        values = self.point_shape_matrix(point)  # (1, n_scalar)
        return np.outer(values.toarray()[0], np.asarray(force, float)).ravel()

    # -- material points ---------------------------------------------------------------------
    def boundary_facets(self, name):
        """Facet indices of a named boundary.

        Raises :class:`~ancf2d.errors.ArgumentError` (``name = ...``) if the mesh has no
        boundary of that name.
        """
        boundaries = self.mesh.boundaries or {}
        if name not in boundaries:
            known = ", ".join(sorted(boundaries)) or "none"
            raise ArgumentError("name", repr(name), "the mesh has no boundary of that name "
                                f"(it has: {known})")
        return np.asarray(boundaries[name])

    def boundary_nodes(self, name):
        """Vertex indices on a named boundary (errors as :meth:`boundary_facets`)."""
        return np.unique(self.mesh.facets[:, self.boundary_facets(name)])

    def _require_on_axis(self, point):
        """An ArgumentError about ``point`` unless it lies on a beam's axis (plane: none)."""
        size = self._unit_mapping[2]  # relative to the beam's length: the same at every scale
        if self.is_beam and abs(point[1]) > 1e-12 * max(size, abs(point[0])):
            raise ArgumentError("point", _format_point(point), "points of a beam for loads "
                                "and supports must lie on its axis y = 0")

    def locate(self, points):
        """Element index and local coordinates of material points.

        Parameters
        ----------
        points : array_like, shape (npoints, 2)
            Undeformed coordinates, m. For a beam only x is used.

        Returns
        -------
        cells : ndarray of int, shape (npoints,)
        local : ndarray, shape (dim, npoints)

        Raises
        ------
        ArgumentError
            ``points[i] = [x, y]: ...`` for the first point that lies outside the body (a
            ``ValueError``; ``index`` is i).
        """
        points = np.atleast_2d(np.asarray(points, float))
        mesh = self.mesh
        mapping, origin, size = self._unit_mapping
        dim = mesh.p.shape[0]
        vertices = (mesh.p[:, mesh.t] - origin[:, :, None]) / size
        lo, hi = vertices.min(axis=1), vertices.max(axis=1)
        tol = 1e-9
        cells, local = [], []
        for index, point in enumerate(points):
            x = (point[:dim] - origin[:, 0]) / size
            if self.is_beam and abs(point[1]) > 0.5 * self.section_height * (1 + 1e-12):
                raise ArgumentError("points", _format_point(point), "outside the beam's section "
                                    f"|y| <= h/2 = {0.5 * self.section_height:g}", index)
            candidates = np.flatnonzero(np.all((lo - tol <= x[:, None]) & (x[:, None] <= hi + tol),
                                               axis=0))
            found = None
            for cell in candidates:  # one at a time: the inverse map may fail for a far cell
                try:
                    X = mapping.invF(x[:, None, None], tind=np.array([cell]))
                except Exception:  # noqa: BLE001 - Newton of the inverse map failed: not inside
                    continue
                back = mapping.F(X, tind=np.array([cell]))[:, 0, 0]
                if (self._inside_reference(X[:, :, 0], tol)[0]
                        and np.linalg.norm(back - x) <= tol):
                    found = (cell, X[:, 0, 0])
                    break
            if found is None:
                raise ArgumentError("points", _format_point(point),
                                    "the point lies outside the body", index)
            cells.append(found[0])
            local.append(found[1])
        return np.array(cells), np.array(local).T

    @cached_property
    def _unit_mapping(self):
        """The reference map of the mesh moved to the origin and scaled to unit size, with
        that origin (dim, 1) and size (m): points are located there, so that the inverse map's
        absolute tolerance (1e-12 in scikit-fem) means the same at every scale and offset. The
        local coordinates are those of the mesh itself (the map commutes with the scaling)."""
        p = self.mesh.p
        origin = p.min(axis=1, keepdims=True)
        size = max(float(np.ptp(p)), np.finfo(float).tiny)
        unit = replace(self.mesh, doflocs=(p - origin) / size)  # the same cells, in order
        return unit._mapping(), origin, size

    def _inside_reference(self, X, tol):
        cell = self.family.cell
        if cell == "tri":
            return (X[0] >= -tol) & (X[1] >= -tol) & (X[0] + X[1] <= 1 + tol)
        return np.all((X >= -tol) & (X <= 1 + tol), axis=0)

    def _local_fields(self, points, cache):
        """(cells, the scalar functions' fields at the points), kept in ``cache`` (that of
        :meth:`shape_matrix`): the values and the derivatives of one set of points come from
        one evaluation."""
        key = points.tobytes()
        if key not in cache:
            cells, local = self.locate(points)
            cache[key] = cells, [self.element.gbasis(self.mapping, local[:, :, None], a,
                                                     tind=cells)[0]
                                 for a in range(self.dofs.element_dofs.shape[0])]
        return cache[key]

    def shape_matrix(self, points, derivative=None):
        """Sparse matrix (npoints, n_scalar) of the scalar functions at material points.

        ``derivative=None`` gives S(X); ``0`` or ``1`` gives ∂S/∂x or ∂S/∂y at X.
        Position at the points: ``(S @ e.reshape(-1, 2))``. Matrices are cached by the points,
        so that sampling a series of states evaluates the basis once. Errors as
        :meth:`locate`.
        """
        points = np.atleast_2d(np.asarray(points, float))
        cache_key = (points.tobytes(), derivative)
        cache = self.__dict__.setdefault("_shape_matrices", {})
        if cache_key not in cache:
            cache[cache_key] = self._shape_matrix(points, derivative, cache)
        return cache[cache_key]

    def point_shape_matrix(self, point, derivative=None):
        """:meth:`shape_matrix` (1, n_scalar) of one material point ``point`` (m); an
        :class:`~ancf2d.errors.ArgumentError` names ``point``."""
        try:
            return self.shape_matrix([point], derivative)
        except ArgumentError as error:
            raise error.renamed("point") from None

    def _shape_matrix(self, points, derivative, cache):
        cells, fields = self._local_fields(points, cache)
        npoints = len(cells)
        values = np.array([(f if derivative is None else f.grad[derivative]).reshape(npoints)
                           for f in fields])  # (nb, npoints)
        # one row per point: its cell's dofs in increasing order (a cell's dofs are
        # distinct), what the triplet constructor's sorting and summing would leave
        cols = self.dofs.element_dofs[:, cells].T
        order = np.argsort(cols, axis=1, kind="stable")
        indptr = np.arange(npoints + 1) * cols.shape[1]
        return sp.csr_matrix((np.take_along_axis(values.T, order, axis=1).ravel(),
                              np.take_along_axis(cols, order, axis=1).ravel(), indptr),
                             shape=(npoints, self.n_scalar))

    def displacements(self, displacement, points):
        """Displacements of material points (npoints, 2), m, for the coordinate displacement u.

        ``displacement`` may also be a series of states (nsamples, n): the result is then
        (nsamples, npoints, 2), with the shape functions evaluated once.

        The current position is X + displacement. For a beam a point (x, y) off the axis is
        carried by the cross-section director: r(x) + y n(x), n = J r'/|r'| (the Euler-Bernoulli
        kinematics of the thin beam), so its displacement is u(x) + y (n - e_y). Errors about
        ``points`` as :meth:`locate`.
        """
        points = np.atleast_2d(np.asarray(points, float))
        states = np.asarray(displacement, float)
        series = states.ndim == 2
        states = states.reshape(-1, self.n)
        # every state's (n_scalar, 2) block side by side: one sparse product for all of
        # them, each entry summed as a product with one state sums it
        count = len(states)
        u = states.reshape(count, self.n_scalar, 2).transpose(1, 0, 2).reshape(self.n_scalar,
                                                                               2 * count)
        out = (self.shape_matrix(points) @ u).reshape(len(points), count, 2)
        if self.is_beam:
            slope = (self.shape_matrix(points, derivative=0) @ u).reshape(len(points), count,
                                                                          2) + (1.0, 0.0)
            offset = director_offset(slope[:, :, 0], slope[:, :, 1], points[:, 1, None])
            out = out + np.stack(offset, axis=-1)
        out = np.ascontiguousarray(out.transpose(1, 0, 2))
        return out if series else out[0]

    # -- rigid-body motions --------------------------------------------------------------------
    def rigid_modes(self):
        """Coordinate vectors of the plane rigid motions: x- and y-translation, rotation.

        Returns an array (n, 3). The rotation is the infinitesimal one about the centroid of the
        nodes, r -> J (r - c), applied to every nodal coordinate (positions and slopes alike),
        and scaled by 1/extent so that the three columns are of comparable size.
        """
        modes = np.zeros((self.n_scalar, 2, 3))
        position_dofs = self.dofs.nodal_dofs[0]
        modes[position_dofs, 0, 0] = 1.0
        modes[position_dofs, 1, 1] = 1.0
        about = self.reference.reshape(-1, 2).copy()
        centre = about[position_dofs].mean(axis=0)
        about[position_dofs] -= centre
        extent = max(float(np.ptp(about[position_dofs], axis=0).max()), 1e-300)
        modes[:, :, 2] = about @ _J.T / extent
        return modes.reshape(self.n, 3)

    def min_jacobian(self, displacement):
        """Smallest det F (plane) or stretch |r'| (beam) over the quadrature points at the
        coordinate displacement u: <= 0 means an element turned inside out (or a beam folded
        onto itself), which the St. Venant-Kirchhoff law does not prevent under strong
        compression; such a state has lost its physical meaning."""
        return self.kernel.min_jacobian(displacement)

    def strain_energy(self, displacement):
        """Elastic strain energy, J, at the coordinate displacement u."""
        return self.kernel.energy(displacement)
