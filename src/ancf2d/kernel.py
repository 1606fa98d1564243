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
the tangent; a sparse operator, also built once, takes that data to the storage of the reduced
tangent Tᵀ K T of the supports (:class:`ReducedPattern`). Small problems are thereby not
dominated by the per-call overhead of many small array operations, and large ones do no
temporary work.
"""

import numpy as np
import scipy.sparse as sp
from numba import njit

from .laws import evaluate_point


@njit(cache=True)
def _element_loop(derivatives, weights, elements, displacement, law, parameters, with_tangent,
                  force, magnitude, scatter, target):
    """Energy; adds forces into ``force`` and, if asked, tangent entries into ``target``.

    ``scatter[e, k]`` is the index in ``target`` of entry k of element e's (2nb x 2nb) matrix
    (row-major over (a, c), (b, d)), or -1 for an entry that is not kept. If ``magnitude`` has
    the length of ``force`` it receives the sums of the absolute values of the point
    contributions to each force entry (the scale of its round-off).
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
            energy += w * evaluate_point(law, h, parameters, first, second)
            for a in range(nb):
                for c in range(2):
                    contribution = w * (d[0, a] * first[0, c] + d[1, a] * first[1, c])
                    local_f[a, c] += contribution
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
def _reduced_force_loop(derivatives, weights, elements, law, parameters, z, t_indptr, t_indices,
                        t_data, offset, displacement, force, no_magnitude, no_scatter, no_target,
                        out):
    """Tᵀ Q(T z + g) in one compiled call (T in CSR, n x m): expand, element loop, reduce."""
    n = displacement.shape[0]
    for i in range(n):
        s = offset[i]
        for p in range(t_indptr[i], t_indptr[i + 1]):
            s += t_data[p] * z[t_indices[p]]
        displacement[i] = s
    force[:] = 0.0
    _element_loop(derivatives, weights, elements, displacement, law, parameters, False, force,
                  no_magnitude, no_scatter, no_target)
    out[:] = 0.0
    for i in range(n):
        for p in range(t_indptr[i], t_indptr[i + 1]):
            out[t_indices[p]] += t_data[p] * force[i]


@njit(cache=True)
def _affine_residual_loop(derivatives, weights, elements, law, parameters, z0, increment, alpha,
                          t_indptr, t_indices, t_data, offset, m_indptr, m_indices, m_data,
                          mass_factor, constant, displacement, force, no_magnitude, no_scatter,
                          no_target, out):
    """out = mass_factor M Δ + constant + Tᵀ Q(T (z0 + α Δ) + g); returns ‖out‖."""
    z = z0 + alpha * increment
    _reduced_force_loop(derivatives, weights, elements, law, parameters, z, t_indptr, t_indices,
                        t_data, offset, displacement, force, no_magnitude, no_scatter, no_target,
                        out)
    norm = 0.0
    for i in range(len(m_indptr) - 1):
        s = 0.0
        for p in range(m_indptr[i], m_indptr[i + 1]):
            s += m_data[p] * increment[m_indices[p]]
        out[i] += mass_factor * s + constant[i]
        norm += out[i] * out[i]
    return np.sqrt(norm)


@njit(cache=True)
def csr_matvec(indptr, indices, data, x):
    """y = A x for a CSR matrix given by its arrays (no per-call overhead of scipy)."""
    y = np.zeros(len(indptr) - 1)
    for i in range(len(indptr) - 1):
        s = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            s += data[p] * x[indices[p]]
        y[i] = s
    return y


@njit(cache=True)
def _banded_ldlt_factor(band_matrix):
    """LDLᵀ without pivoting of a symmetric matrix in lower band storage, in place.

    ``band_matrix[k, j] = A[j + k, j]`` (k = 0 … b) becomes L below and D on row 0. Returns
    False when a pivot vanishes (the matrix is singular to working precision).
    """
    b = band_matrix.shape[0] - 1
    n = band_matrix.shape[1]
    scale = 0.0
    for j in range(n):
        scale = max(scale, abs(band_matrix[0, j]))
    for j in range(n):
        d = band_matrix[0, j]
        for k in range(max(0, j - b), j):
            ljk = band_matrix[j - k, k]
            d -= ljk * ljk * band_matrix[0, k]
        if abs(d) <= 1e-14 * scale:
            return False
        band_matrix[0, j] = d
        for i in range(j + 1, min(n, j + b + 1)):
            s = band_matrix[i - j, j]
            for k in range(max(0, i - b), j):
                s -= band_matrix[i - k, k] * band_matrix[j - k, k] * band_matrix[0, k]
            band_matrix[i - j, j] = s / d
    return True


@njit(cache=True)
def _banded_ldlt_substitute(factors, rhs):
    """Solve L D Lᵀ x = rhs with the factors of :func:`_banded_ldlt_factor`."""
    b = factors.shape[0] - 1
    n = factors.shape[1]
    x = rhs.copy()
    for i in range(n):
        for k in range(max(0, i - b), i):
            x[i] -= factors[i - k, k] * x[k]
    for i in range(n):
        x[i] /= factors[0, i]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, min(n, i + b + 1)):
            x[i] -= factors[k - i, i] * x[k]
    return x


@njit(cache=True)
def _banded_solve_permuted(factors, order, rhs):
    """x with x[order] = (L D Lᵀ)⁻¹ rhs[order]: the band solve in the original numbering."""
    x = _banded_ldlt_substitute(factors, rhs[order])
    out = np.empty_like(x)
    out[order] = x
    return out


class _BandFactorization:
    """A factorised banded reduced matrix; ``solve(rhs)`` in the reduced numbering."""

    def __init__(self, factors, order):
        self._factors, self._order = factors, np.ascontiguousarray(order, dtype=np.int64)

    def solve(self, rhs):
        return _banded_solve_permuted(self._factors, self._order,
                                      np.ascontiguousarray(rhs, dtype=float))


@njit(cache=True)
def _reduction_triplets(k_indptr, k_indices, t_indptr, t_indices, t_data):
    """Entries of Tᵀ K T: for every stored K entry p = (a, b) and every pair of T entries
    T[a, i], T[b, j], the triplet (i, j, p, T[a, i] T[b, j])."""
    count = 0
    for a in range(len(k_indptr) - 1):
        na = t_indptr[a + 1] - t_indptr[a]
        for p in range(k_indptr[a], k_indptr[a + 1]):
            b = k_indices[p]
            count += na * (t_indptr[b + 1] - t_indptr[b])
    rows = np.empty(count, np.int64)
    cols = np.empty(count, np.int64)
    source = np.empty(count, np.int64)
    weight = np.empty(count)
    k = 0
    for a in range(len(k_indptr) - 1):
        for p in range(k_indptr[a], k_indptr[a + 1]):
            b = k_indices[p]
            for qa in range(t_indptr[a], t_indptr[a + 1]):
                for qb in range(t_indptr[b], t_indptr[b + 1]):
                    rows[k] = t_indices[qa]
                    cols[k] = t_indices[qb]
                    source[k] = p
                    weight[k] = t_data[qa] * t_data[qb]
                    k += 1
    return rows, cols, source, weight


class ReducedPattern:
    """The reduced tangent Tᵀ K T of an elimination, with its storage chosen once.

    A sparse operator built once maps the kernel's CSR data of K straight to the storage of
    Tᵀ K T. The storage is either CSR (``kind == "csr"``, factorised by SuperLU) or the lower
    band of the symmetric matrix with its rows and columns permuted by reverse Cuthill-McKee
    (``kind == "banded"``, a compiled band LDLᵀ), chosen by the cost of the factorisation
    (n b² <= 2e7 flops): strips and beams are banded.

    Parameters
    ----------
    indptr, indices : ndarray
        CSR pattern of K (n x n).
    T : scipy.sparse matrix, shape (n, m)
        The elimination's map from independent to all coordinates.
    """

    def __init__(self, indptr, indices, T):
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        T = sp.csr_matrix(T)
        m = T.shape[1]
        self.size = m
        rows, cols, source, weight = _reduction_triplets(
            indptr.astype(np.int64), indices.astype(np.int64), T.indptr.astype(np.int64),
            T.indices.astype(np.int64), T.data.astype(float))
        graph = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m))
        order = reverse_cuthill_mckee(graph, symmetric_mode=True)
        position = np.empty(m, np.int64)
        position[order] = np.arange(m)
        band = int(np.max(np.abs(position[rows] - position[cols]), initial=0))
        self.kind = "banded" if m * band * band <= 2e7 else "csr"
        if self.kind == "banded":
            self.order, self.band = order, band
            self.shape = (band + 1, m)  # lower band: [i - j, j] for i >= j
            pr, pc = position[rows], position[cols]
            lower = pr >= pc
            targets = ((pr - pc) * m + pc)[lower]
            source, weight = source[lower], weight[lower]
        else:
            key, targets = np.unique(rows * m + cols, return_inverse=True)
            csr_rows, csr_cols = np.divmod(key, m)
            self.indptr = np.searchsorted(csr_rows, np.arange(m + 1))
            self.indices = csr_cols.astype(np.int32)
            self.shape = (len(key),)
        self._operator = sp.csr_matrix((weight, (targets, source)),
                                       shape=(int(np.prod(self.shape)), len(indices)))

    def reduce(self, data):
        """Storage of Tᵀ K T from the CSR data of K (in the kernel's pattern)."""
        return self._operator @ data

    def factorize(self, data):
        """Factorise reduced storage ``data`` (consumed); returns an object with ``solve(b)``.

        Raises
        ------
        numpy.linalg.LinAlgError, RuntimeError
            When the matrix is singular.
        """
        if self.kind == "banded":
            factors = data.reshape(self.shape)
            if not _banded_ldlt_factor(factors):
                raise np.linalg.LinAlgError("singular matrix (zero pivot)")
            return _BandFactorization(factors, self.order)
        import scipy.sparse.linalg as spla

        return spla.splu(self.as_sparse(data).tocsc())

    def as_sparse(self, data):
        """The reduced matrix as a scipy sparse matrix (CSR storage only; for diagnostics)."""
        if self.kind == "banded":
            raise ValueError("banded storage: no sparse view")
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.size, self.size))

    def solve(self, data, rhs):
        """Solve (Tᵀ K T) x = rhs for reduced storage ``data`` (consumed)."""
        return self.factorize(data).solve(rhs)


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
        vector_dofs = (2 * self._elem[:, :, None] + np.arange(2)).reshape(nel, 2 * nb)
        self._rows = np.repeat(vector_dofs, 2 * nb, axis=1).ravel()
        self._cols = np.tile(vector_dofs, (1, 2 * nb)).ravel()
        key, inverse = np.unique(self._rows * self.n + self._cols, return_inverse=True)
        rows, cols = np.divmod(key, self.n)
        self._indptr = np.searchsorted(rows, np.arange(self.n + 1))
        self._indices = cols.astype(np.int32)
        self._nnz = len(key)
        self._scatter = inverse.reshape(nel, 4 * nb * nb).astype(np.int64)
        self._no_scatter = np.zeros((1, 1), np.int64)
        self._none = np.zeros(1)
        self._patterns = {}

    def _run(self, displacement, with_tangent, scatter, target, magnitude=None):
        force = np.zeros(self.n)
        u = np.ascontiguousarray(displacement, dtype=float)
        energy = _element_loop(self._d, self._w, self._elem, u, self._law_id, self._parameters,
                               with_tangent, force, self._none if magnitude is None else magnitude,
                               scatter, target)
        return energy, force

    def gradients(self, displacement):
        """Displacement part h (nel, nq, 2, 2) of the derivative vectors at every point."""
        local = np.asarray(displacement).reshape(-1, 2)[self._elem]  # (nel, nb, 2)
        return np.einsum("eqib,ebc->eqic", self._d, local)

    def energy(self, displacement):
        """Elastic strain energy, J."""
        return float(self._run(displacement, False, self._no_scatter, self._none)[0])

    def force(self, displacement):
        """Generalised elastic force Q = ∂U/∂e, N (length 2 n_scalar)."""
        return self._run(displacement, False, self._no_scatter, self._none)[1]

    def force_and_magnitude(self, displacement):
        """Elastic force and, per entry, the sum of the absolute point contributions.

        ε_machine times the magnitude is the scale of the force's round-off: a residual cannot
        be driven much below it.
        """
        magnitude = np.zeros(self.n)
        _, force = self._run(displacement, False, self._no_scatter, self._none, magnitude)
        return force, magnitude

    def force_and_tangent(self, displacement):
        """Elastic force and its consistent tangent K = ∂Q/∂e (CSR, symmetric)."""
        data = np.zeros(self._nnz)
        _, force = self._run(displacement, True, self._scatter, data)
        tangent = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))
        return force, tangent

    def tangent(self, displacement):
        """Consistent tangent K = ∂Q/∂e (CSR)."""
        return self.force_and_tangent(displacement)[1]

    def tangent_data(self, displacement):
        """Elastic force and the CSR data of the tangent in the kernel's fixed pattern."""
        data = np.zeros(self._nnz)
        _, force = self._run(displacement, True, self._scatter, data)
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

    def _reduction_arrays(self, elimination):
        key = ("force", id(elimination))
        if key not in self._patterns:
            T = sp.csr_matrix(elimination.T)
            arrays = (T.indptr.astype(np.int64), T.indices.astype(np.int64),
                      T.data.astype(float), np.ascontiguousarray(elimination.g, dtype=float))
            self._patterns[key] = (elimination, arrays, np.empty(self.n), np.empty(self.n))
        return self._patterns[key][1:]

    def affine_residual(self, z0, increment, alpha, elimination, mass, mass_factor, constant):
        """R = c M Δ + b + Tᵀ Q(T (z0 + α Δ) + g) and ‖R‖ in one compiled call.

        The residual of an implicit step (generalized-α: α = 1 - α_f, c the effective mass
        factor, b the step's constant part); ``mass`` is the reduced mass matrix (CSR).
        """
        (indptr, indices, data, offset), displacement, force = self._reduction_arrays(
            elimination)
        out = np.empty(elimination.T.shape[1])
        norm = _affine_residual_loop(self._d, self._w, self._elem, self._law_id,
                                     self._parameters, z0, increment, alpha, indptr, indices,
                                     data, offset, mass.indptr, mass.indices, mass.data,
                                     mass_factor, constant, displacement, force, self._none,
                                     self._no_scatter, self._none, out)
        return out, norm

    def reduced_force(self, z, elimination):
        """Tᵀ Q(T z + g): the reduced elastic force of the independent coordinates z, in one
        compiled call (for time integration, where per-call overhead dominates)."""
        (indptr, indices, data, offset), displacement, force = self._reduction_arrays(
            elimination)
        out = np.empty(elimination.T.shape[1])
        _reduced_force_loop(self._d, self._w, self._elem, self._law_id, self._parameters,
                            np.ascontiguousarray(z, dtype=float), indptr, indices, data, offset,
                            displacement, force, self._none, self._no_scatter, self._none, out)
        return out
