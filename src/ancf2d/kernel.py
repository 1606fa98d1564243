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
their points and scatters each element's entries through a map built once: into the CSR data
of the full tangent, or straight into a reduced matrix (:meth:`ElasticKernel.reduced_pattern`)
when the supports only remove coordinates. Small problems are thereby not dominated by the
per-call overhead of many small array operations, and large ones do no temporary work.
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
def _banded_ldlt_solve(band_matrix, rhs):
    """Solve A x = rhs for symmetric A in lower band storage, by LDLᵀ without pivoting.

    ``band_matrix[k, j] = A[j + k, j]`` (k = 0 … b); it is overwritten by the factors. Returns
    x, or an empty array when a pivot vanishes (the caller then reports a singular tangent).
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
            return np.empty(0)
        band_matrix[0, j] = d
        for i in range(j + 1, min(n, j + b + 1)):
            s = band_matrix[i - j, j]
            for k in range(max(0, i - b), j):
                s -= band_matrix[i - k, k] * band_matrix[j - k, k] * band_matrix[0, k]
            band_matrix[i - j, j] = s / d
    x = rhs.copy()
    for i in range(n):  # L y = rhs
        for k in range(max(0, i - b), i):
            x[i] -= band_matrix[i - k, k] * x[k]
    for i in range(n):
        x[i] /= band_matrix[0, i]
    for i in range(n - 1, -1, -1):  # Lᵀ x = y
        for k in range(i + 1, min(n, i + b + 1)):
            x[i] -= band_matrix[k - i, i] * x[k]
    return x


class ReducedPattern:
    """A tangent restricted to kept coordinates, assembled straight into its storage.

    Built by :meth:`ElasticKernel.reduced_pattern`. The storage is either CSR (``kind ==
    "csr"``, factorised by SuperLU) or the lower band of the symmetric matrix with its rows and
    columns permuted by reverse Cuthill-McKee (``kind == "banded"``, a compiled band LDLᵀ),
    chosen by the cost of the factorisation (n b² <= 2e7 flops): strips and beams are banded.
    """

    def __init__(self, kept, rows, cols, element_index, n_elements, block):
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        self.kept = kept
        m = len(kept)
        self.size = m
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
            targets = np.where(pr >= pc, (pr - pc) * m + pc, -1)
        else:
            key, inverse = np.unique(rows * m + cols, return_inverse=True)
            csr_rows, csr_cols = np.divmod(key, m)
            self.indptr = np.searchsorted(csr_rows, np.arange(m + 1))
            self.indices = csr_cols.astype(np.int32)
            self.shape = (len(key),)
            targets = inverse
        scatter = np.full(n_elements * block, -1, np.int64)
        scatter[element_index] = targets  # entries above the band's diagonal stay -1
        self.scatter = scatter.reshape(n_elements, block)

    def empty(self):
        """Zeroed storage for one assembly."""
        return np.zeros(int(np.prod(self.shape)))

    def solve(self, data, rhs):
        """Solve K x = rhs for the assembled data (band LDLᵀ or sparse LU); data is consumed.

        Raises
        ------
        numpy.linalg.LinAlgError, RuntimeError
            When the tangent is singular.
        """
        if self.kind == "banded":
            x = _banded_ldlt_solve(data.reshape(self.shape), np.ascontiguousarray(rhs[self.order]))
            if len(x) != len(rhs):
                raise np.linalg.LinAlgError("singular tangent (zero pivot)")
            out = np.empty_like(x)
            out[self.order] = x
            return out
        import scipy.sparse.linalg as spla

        matrix = sp.csc_matrix(sp.csr_matrix((data, self.indices, self.indptr),
                                             shape=(self.size, self.size)))
        return spla.splu(matrix).solve(rhs)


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

    @property
    def n_elements(self):
        return self._shape[0]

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

    def reduced_pattern(self, kept):
        """A :class:`ReducedPattern` for the tangent restricted to the coordinates ``kept``.

        Built once per set of kept coordinates and cached.
        """
        kept = np.asarray(kept, np.int64)
        key = kept.tobytes()
        if key not in self._patterns:
            column = np.full(self.n, -1, np.int64)
            column[kept] = np.arange(len(kept))
            rows, cols = column[self._rows], column[self._cols]
            keep = (rows >= 0) & (cols >= 0)
            nel, _, _, nb = self._shape
            self._patterns[key] = ReducedPattern(kept, rows[keep], cols[keep],
                                                 np.flatnonzero(keep), nel, 4 * nb * nb)
        return self._patterns[key]

    def reduced_force_and_tangent(self, displacement, pattern):
        """Full force and the tangent's data in ``pattern``'s storage."""
        data = pattern.empty()
        _, force = self._run(displacement, True, pattern.scatter, data)
        return force, data
