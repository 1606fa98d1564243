"""Total-Lagrangian elastic energy, force and tangent, compiled over elements and points.

At every quadrature point q of every element e the position r = Σ_a e_a N_a (a over the scalar
DOF of the element, e_a ∈ R²) has m = 2 derivative vectors

    g_i = Σ_a e_a D_ia,      D_ia = derivative i of N_a at the undeformed point,

(r_x, r_y for a plane body; r', r'' for a beam). ``D`` and the quadrature weights are computed
once, on the undeformed mesh. The kernel works on the displacement u = e - e_ref: the law gets
h = Σ_a u_a D_ia and adds the exact undeformed gradients itself, so that small strains are not
lost to round-off in the absolute coordinates. A law gives W(g), ∂W/∂g and ∂²W/∂g∂g, and

    Q_a = Σ_q w_q Σ_i D_ia ∂W/∂g_i,      K_ab = Σ_q w_q Σ_ij D_ia ∂²W/∂g_i∂g_j D_jb   (2 x 2 blocks)

are Eq. (18) and its consistent tangent. One compiled loop (numba) runs over the elements and
their points and scatters each element's entries through a map built once into the CSR data of
the tangent (:func:`ancf2d.patterns.element_pattern`, NumPy and scipy.sparse); a sparse
operator, also built once, takes that data to the storage of the reduced
tangent Tᵀ K T of the supports (:class:`ancf2d.linalg.ReducedPattern`); where T is a selection,
the map composed with the entries' places there scatters straight into that storage. Small
problems are thereby not dominated by the per-call overhead of many small array operations,
and large ones do no temporary work.
"""

import numpy as np
import scipy.sparse as sp

from ._jit import EntryCache, load_compiled, njit, prepare
from .compiled.abi import ElementArrays, Reduction
from .compiled.sparse import csr_row, expand, reduce
from .kinematics import beam_axis_point, deformation_jacobian_point
from .laws import THIN_BEAM, evaluate_point
from .linalg import ReducedPattern
from .patterns import element_pattern


@njit(cache=True, separate=True)
def element_loop(derivatives, weights, elements, displacement, law, parameters, with_tangent,
                  force, magnitude, scatter, target):
    """Energy; adds forces into ``force`` and, if asked, tangent entries into ``target``.

    ``scatter[e, k]`` is the index in ``target`` of entry k of element e's (2nb x 2nb) matrix
    (row-major over (a, c), (b, d)), or -1 for an entry that is not kept. If ``magnitude`` has
    the length of ``force`` it receives the sums of the absolute values of the point
    contributions to each force entry (the scale of its round-off). Called by
    :func:`assemble` only, with ``with_tangent`` a literal: two copies are compiled, and the
    force-only one, which Newton's residuals and the time steps run, has no tangent code.
    Compiled ``separate``: :func:`assemble` calls the two copies rather than compiling them
    again into its own code on a first run (~1.5 s of LLVM; one call per assembly).
    """
    nel, nq, m, nb = derivatives.shape
    h = np.empty((2, 2))
    first = np.empty((2, 2))
    second = np.empty((2, 2, 2, 2))
    local_u = np.empty((nb, 2))
    local_f = np.empty((nb, 2))
    local_m = np.empty((nb, 2))
    local_k = np.empty((nb, 2, nb, 2))
    a_jb = np.empty((2, 2, 2, nb))  # Σ_j H[i, c, j, d] D[j, b]
    with_magnitude = magnitude.shape[0] == force.shape[0]
    energy = 0.0
    for e in range(nel):
        for a in range(nb):
            dof = elements[e, a]
            local_u[a, 0] = displacement[2 * dof]
            local_u[a, 1] = displacement[2 * dof + 1]
        local_f[:] = 0.0
        local_m[:] = 0.0
        if with_tangent:
            local_k[:] = 0.0
        for q in range(nq):
            d = derivatives[e, q]
            for i in range(2):
                for c in range(2):
                    s = 0.0
                    for a in range(nb):
                        s += d[i, a] * local_u[a, c]
                    h[i, c] = s
            w = weights[e, q]
            energy += w * evaluate_point(law, h, parameters, first, second, with_tangent)
            for a in range(nb):
                for c in range(2):
                    contribution = w * (d[0, a] * first[0, c] + d[1, a] * first[1, c])
                    local_f[a, c] += contribution
                    if with_magnitude:
                        local_m[a, c] += abs(contribution)
            if with_tangent:
                for i in range(2):
                    for c in range(2):
                        for dd in range(2):
                            for b in range(nb):
                                a_jb[i, c, dd, b] = w * (second[i, c, 0, dd] * d[0, b]
                                                         + second[i, c, 1, dd] * d[1, b])
                for a in range(nb):
                    for c in range(2):
                        for b in range(nb):
                            for dd in range(2):
                                local_k[a, c, b, dd] += (d[0, a] * a_jb[0, c, dd, b]
                                                         + d[1, a] * a_jb[1, c, dd, b])
        for a in range(nb):
            dof = elements[e, a]
            force[2 * dof] += local_f[a, 0]
            force[2 * dof + 1] += local_f[a, 1]
            if with_magnitude:
                magnitude[2 * dof] += local_m[a, 0]
                magnitude[2 * dof + 1] += local_m[a, 1]
        if with_tangent:
            flat = local_k.reshape(4 * nb * nb)
            for k in range(4 * nb * nb):
                index = scatter[e, k]
                if index >= 0:
                    target[index] += flat[k]
    return energy


@njit(cache=True)
def min_jacobian_loop(derivatives, elements, displacement, beam):
    """Smallest det F (plane) or stretch |r'| (``beam``) over every element and quadrature
    point at the coordinate displacement u (the kernel's derivative vectors)."""
    nel, nq, m, nb = derivatives.shape
    smallest = np.inf
    for e in range(nel):
        for q in range(nq):
            d = derivatives[e, q]
            h00 = h01 = h10 = h11 = 0.0
            for a in range(nb):
                dof = elements[e, a]
                ux, uy = displacement[2 * dof], displacement[2 * dof + 1]
                h00 += d[0, a] * ux
                h01 += d[0, a] * uy
                h10 += d[1, a] * ux
                h11 += d[1, a] * uy
            if beam:
                value = beam_axis_point(h00, h01, h10, h11)[1]
            else:
                value = deformation_jacobian_point(h00, h01, h10, h11)
            smallest = min(smallest, value)
    return smallest


@njit(cache=True, separate=True)
def assemble(kernel, displacement, force, with_tangent, with_magnitude):
    """Q(u) into ``force``; with ``with_tangent`` the tangent's CSR data into
    ``kernel.tangent``, with ``with_magnitude`` the force's round-off magnitudes into
    ``kernel.magnitude`` (``kernel``: an :class:`~ancf2d.compiled.abi.ElementArrays`).
    Returns the elastic energy, J. The one entry of the element loop, for Python and compiled
    callers alike; compiled callers pass the flags as ``bool(...)`` so that all share this
    function's one compiled copy (a bare literal would compile another)."""
    force[:] = 0.0
    magnitude = kernel.magnitude if with_magnitude else kernel.placeholder
    if with_magnitude:
        magnitude[:] = 0.0
    if with_tangent:
        kernel.tangent[:] = 0.0
        return element_loop(kernel.derivatives, kernel.weights, kernel.elements, displacement,
                            kernel.law, kernel.parameters, True, force, magnitude,
                            kernel.scatter, kernel.tangent)
    return element_loop(kernel.derivatives, kernel.weights, kernel.elements, displacement,
                        kernel.law, kernel.parameters, False, force, magnitude,
                        kernel.scatter, kernel.placeholder)


@njit(cache=True)
def reduced_force_loop(kernel, reduction, z, out):
    """Tᵀ Q(T z + g) into ``out`` in one compiled call: expand, element loop, reduce
    (``kernel``: ElementArrays, ``reduction``: Reduction of :mod:`ancf2d.compiled.abi`)."""
    r = reduction
    expand(r.t_indptr, r.t_indices, r.t_data, r.offset, z, r.displacement)
    assemble(kernel, r.displacement, r.force, bool(False), bool(False))  # noqa: UP018
    reduce(r.t_indptr, r.t_indices, r.t_data, r.force, out)


@njit(cache=True)
def affine_residual_loop(kernel, reduction, mass, z0, increment, alpha, mass_factor, constant,
                          out):
    """out = mass_factor M Δ + constant + Tᵀ Q(T (z0 + α Δ) + g); returns ‖out‖ (``mass``:
    the reduced mass M, any record with CSR ``indptr``, ``indices``, ``data``)."""
    z = z0 + alpha * increment
    reduced_force_loop(kernel, reduction, z, out)
    norm = 0.0
    for i in range(len(mass.indptr) - 1):
        out[i] += (mass_factor * csr_row(mass.indptr, mass.indices, mass.data, increment, i)
                   + constant[i])
        norm += out[i] * out[i]
    return np.sqrt(norm)


class ElasticKernel:
    """Elastic energy, force and tangent of one mesh for one law.

    Parameters
    ----------
    derivatives : ndarray, shape (nel, nq, 2, nb)
        D[e, q, i, a]: derivative i of local scalar basis function a at quadrature point q.
    weights : ndarray, shape (nel, nq)
        Quadrature weight times Jacobian times any section factor (thickness), so that
        Σ_q w W is the element's energy in J.
    element_dofs : ndarray, shape (nel, nb)
        Global scalar DOF of each local basis function.
    n_scalar : int
        Number of global scalar DOF; the coordinate vector has 2 n_scalar entries, component c
        of scalar DOF a at index 2 a + c.
    law : laws._Law
        The energy density (its compiled point function is used through ``law.law_id``).
    """

    def __init__(self, derivatives, weights, element_dofs, n_scalar, law):
        nel, nq, m, nb = derivatives.shape
        if m != 2:
            raise ValueError("the kernel expects two derivative vectors per point")
        self.law = law
        self.n = 2 * n_scalar
        self._shape = (nel, nq, m, nb)
        self._elem = np.ascontiguousarray(element_dofs, dtype=np.int64)
        self._d = np.ascontiguousarray(derivatives, dtype=float)
        self._w = np.ascontiguousarray(weights, dtype=float)
        self._law_id, self._parameters = law.law_id, law.parameters
        self._n_scalar = n_scalar
        self._pattern = None  # (indptr, indices, scatter), built where first needed
        self._patterns = {}
        self._entries = EntryCache()  # compiled_entry

    def _kernel_pattern(self):
        """The tangent's pattern and scatter map (:func:`.patterns.element_pattern`, built
        where first needed)."""
        if self._pattern is None:
            self._pattern = element_pattern(self._elem, self._n_scalar)
        return self._pattern

    @property
    def _indptr(self):
        return self._kernel_pattern()[0]

    @property
    def _indices(self):
        return self._kernel_pattern()[1]

    @property
    def _scatter(self):
        return self._kernel_pattern()[2]

    def _run(self, displacement, with_tangent=False, with_magnitude=False):
        """(energy, force, tangent CSR data, force magnitudes) through :func:`assemble`, the
        one entry of the compiled element loop (unasked outputs are one-entry placeholders)."""
        records = self.element_arrays(tangent=with_tangent, magnitude=with_magnitude)
        force = np.empty(self.n)
        u = np.ascontiguousarray(displacement, dtype=float)
        energy = assemble(records, u, force, with_tangent, with_magnitude)
        return energy, force, records.tangent, records.magnitude

    def prepare(self):
        """Load the compiled element loop for this kernel's arrays (from the cache; compiled
        on a first run), so that the first force or tangent call does not pay for it."""
        prepare(assemble, self.element_arrays(), np.zeros(self.n), np.zeros(self.n),
                      True, True)

    def prepare_min_jacobian(self):
        """Load the compiled pass of :meth:`min_jacobian` (see :meth:`prepare`)."""
        prepare(min_jacobian_loop, self._d, self._elem, np.zeros(self.n),
                      self.law.law_id == THIN_BEAM)

    def min_jacobian(self, displacement):
        """Smallest det F (plane) or stretch |r'| (beam) over the quadrature points at the
        coordinate displacement u, in one compiled pass."""
        return float(min_jacobian_loop(self._d, self._elem,
                                       np.ascontiguousarray(displacement, dtype=float),
                                       self.law.law_id == THIN_BEAM))

    def gradients(self, displacement):
        """Displacement part h (nel, nq, 2, 2) of the derivative vectors at every point."""
        local = np.asarray(displacement).reshape(-1, 2)[self._elem]  # (nel, nb, 2)
        return np.einsum("eqib,ebc->eqic", self._d, local)

    def energy(self, displacement):
        """Elastic strain energy, J."""
        return float(self._run(displacement)[0])

    def force(self, displacement):
        """Generalised elastic force Q = ∂U/∂e, N (length 2 n_scalar)."""
        return self._run(displacement)[1]

    def force_and_magnitude(self, displacement):
        """Elastic force and, per entry, the sum of the absolute point contributions.

        ε_machine times the magnitude is the scale of the force's round-off: a residual cannot
        be driven much below it.
        """
        _, force, _, magnitude = self._run(displacement, with_magnitude=True)
        return force, magnitude

    def force_and_tangent(self, displacement):
        """Elastic force and its consistent tangent K = ∂Q/∂e (CSR, symmetric)."""
        _, force, data, _ = self._run(displacement, with_tangent=True)
        tangent = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))
        return force, tangent

    def tangent(self, displacement):
        """Consistent tangent K = ∂Q/∂e (CSR)."""
        return self.force_and_tangent(displacement)[1]

    def tangent_data(self, displacement):
        """Elastic force and the CSR data of the tangent in the kernel's fixed pattern."""
        _, force, data, _ = self._run(displacement, with_tangent=True)
        return force, data

    def pattern_data(self, matrix):
        """The entries of a sparse matrix at the kernel's pattern positions (e.g. the mass
        matrix, whose pattern is the same element coupling)."""
        rows = np.repeat(np.arange(self.n), np.diff(self._indptr))
        return np.asarray(sp.csr_matrix(matrix)[rows, self._indices]).ravel()

    def reduced_pattern(self, elimination):
        """The :class:`ReducedPattern` of Tᵀ K T for an elimination (built once, cached)."""
        key = id(elimination)
        if key not in self._patterns:
            self._patterns[key] = (elimination, ReducedPattern(self._indptr, self._indices,
                                                               elimination.T))
        return self._patterns[key][1]

    @property
    def nnz(self):
        """Number of stored entries of the tangent's CSR pattern."""
        return len(self._indices)

    def element_arrays(self, tangent=True, magnitude=False, into=None):
        """The element loop's arrays as an :class:`~ancf2d.compiled.abi.ElementArrays`, with
        a tangent buffer of ``nnz`` entries and a magnitude buffer of ``n`` where asked (a
        one-entry placeholder otherwise).

        ``into``: a :class:`~ancf2d.linalg.Factorization` of a reduced pattern of this kernel
        that the tangent is for. Where its T is a selection
        (:attr:`~ancf2d.linalg.ReducedPattern.scatters_directly`) the element loop then adds
        the entries straight into its storage (the tangent buffer *is* the storage) and the
        compiled loops skip the reduction operator (:func:`ancf2d.compiled.sparse.
        reduce_tangent`); otherwise this is a tangent buffer as above.
        """
        scatter, buffer = self._scatter, None
        if into is not None and into.pattern.scatters_directly:
            scatter, buffer = into.pattern.element_scatter(self._scatter), into.storage
        elif tangent or into is not None:
            buffer = np.zeros(self.nnz)
        return ElementArrays(self._d, self._w, self._elem, self._law_id, self._parameters,
                             scatter, np.zeros(1) if buffer is None else buffer,
                             np.zeros(self.n if magnitude else 1), np.zeros(1))

    def compiled_entry(self, dispatcher, elimination, *arguments):
        """``dispatcher``'s compiled code for calls on this kernel's records and the reduction
        of ``elimination``, typed by ``arguments`` (loaded or compiled on the first call,
        :func:`ancf2d._jit.load_compiled`) and kept for the next solver on them.

        The entry converts its arguments by those types without checking them, and saves
        numba's per-call type dispatch (about 6 µs for the records of the Newton core, a
        tenth of a small static solve): only for calls whose arguments have the types of
        ``arguments`` by construction (records built by this kernel, its reduction and
        reduced pattern for ``elimination``; contiguous float64 vectors; settings and work
        records of fixed field types).
        """
        key = (dispatcher, id(elimination))
        if key not in self._entries:
            self._entries[key] = (elimination, load_compiled(dispatcher, *arguments))
        return self._entries[key][1]

    def reduction(self, elimination):
        """The elimination u = T z + g of ``elimination`` with the full vectors' buffers, as
        a :class:`~ancf2d.compiled.abi.Reduction` (built once per elimination)."""
        (t_indptr, t_indices, t_data, offset), displacement, force = \
            self.reduction_arrays(elimination)
        return Reduction(t_indptr, t_indices, t_data, offset, displacement, force)

    def reduction_arrays(self, elimination):
        """((T indptr, T indices, T data, g), displacement buffer, force buffer) of an
        elimination u = T z + g, for compiled callers (built once, cached)."""
        key = ("force", id(elimination))
        if key not in self._patterns:
            T = sp.csr_matrix(elimination.T)
            arrays = (T.indptr.astype(np.int64), T.indices.astype(np.int64),
                      T.data.astype(float), np.ascontiguousarray(elimination.g, dtype=float))
            self._patterns[key] = (elimination, arrays, np.empty(self.n), np.empty(self.n))
        return self._patterns[key][1:]

    def reduced_force(self, z, elimination):
        """Tᵀ Q(T z + g): the reduced elastic force of the independent coordinates z, in one
        compiled call (for time integration, where per-call overhead dominates)."""
        key = ("records", id(elimination))
        if key not in self._patterns:
            self.reduction_arrays(elimination)  # keeps the elimination alive with its arrays
            self._patterns[key] = (self.element_arrays(tangent=False),
                                   self.reduction(elimination))
        kernel, reduction = self._patterns[key]
        out = np.empty(elimination.T.shape[1])
        reduced_force_loop(kernel, reduction, np.ascontiguousarray(z, dtype=float), out)
        return out
