"""Vectorised total-Lagrangian elastic force and tangent.

At every quadrature point q of every element e the position r = Σ_a e_a N_a (a over the scalar
DOF of the element, e_a ∈ R²) has m derivative vectors

    g_i = Σ_a e_a D_ia,      D_ia = derivative i of N_a at the undeformed point,

(r_x, r_y for a plane body; r', r'' for a beam). ``D`` and the quadrature weights are computed
once, on the undeformed mesh. The kernel works on the displacement u = e - e_ref: the law gets
h = Σ_a u_a D_ia and adds the exact undeformed gradients itself, so that small strains are not
lost to round-off in the absolute coordinates. A law gives W(g), ∂W/∂g and ∂²W/∂g∂g, and

    Q_a = Σ_q w_q Σ_i D_ia ∂W/∂g_i,      K_ab = Σ_q w_q Σ_ij D_ia ∂²W/∂g_i∂g_j D_jb   (2 x 2 blocks)

are Eq. (18) and its consistent tangent. Everything is batched over elements and quadrature
points; the sparse pattern of K and the scatter map into it are built once.
"""

import numpy as np
import scipy.sparse as sp


class ElasticKernel:
    """Elastic energy, force and tangent of one mesh for one law.

    Parameters
    ----------
    derivatives : ndarray, shape (nel, nq, m, nb)
        D[e, q, i, a]: derivative i of local scalar basis function a at quadrature point q.
    weights : ndarray, shape (nel, nq)
        Quadrature weight times Jacobian times any section factor (thickness), so that
        Σ_q w W is the element's energy in J.
    element_dofs : ndarray, shape (nel, nb)
        Global scalar DOF of each local basis function.
    n_scalar : int
        Number of global scalar DOF; the coordinate vector has 2 n_scalar entries, component c
        of scalar DOF a at index 2 a + c.
    law : object
        Provides ``energy(g)`` and ``second(g) -> (W, ∂W/∂g, ∂²W/∂g∂g)``.
    """

    def __init__(self, derivatives, weights, element_dofs, n_scalar, law):
        nel, nq, m, nb = derivatives.shape
        self.law = law
        self.n = 2 * n_scalar
        self._shape = (nel, nq, m, nb)
        self._elem = np.ascontiguousarray(element_dofs)
        self._d = np.ascontiguousarray(derivatives.reshape(nel, nq * m, nb))
        self._dt = np.ascontiguousarray(np.swapaxes(self._d, 1, 2))
        self._w = weights
        vector_dofs = (2 * self._elem[:, :, None] + np.arange(2)).reshape(nel, 2 * nb)
        self._vector_dofs = vector_dofs
        rows = np.repeat(vector_dofs, 2 * nb, axis=1).ravel()
        cols = np.tile(vector_dofs, (1, 2 * nb)).ravel()
        key, self._scatter = np.unique(rows.astype(np.int64) * self.n + cols, return_inverse=True)
        self._rows, self._cols = np.divmod(key, self.n)
        indptr = np.searchsorted(self._rows, np.arange(self.n + 1))
        self._indptr, self._indices = indptr, self._cols.astype(np.int32)

    @property
    def n_elements(self):
        return self._shape[0]

    def gradients(self, displacement):
        """Displacement part h (nel, nq, m, 2) of the derivative vectors, for u (2 n_scalar)."""
        nel, nq, m, _ = self._shape
        local = displacement.reshape(-1, 2)[self._elem]  # (nel, nb, 2)
        return np.matmul(self._d, local).reshape(nel, nq, m, 2)

    def energy(self, displacement):
        """Elastic strain energy, J."""
        return float(np.sum(self._w * self.law.energy(self.gradients(displacement))))

    def _element_forces(self, first):
        nel, nq, m, _ = self._shape
        weighted = (first * self._w[:, :, None, None]).reshape(nel, nq * m, 2)
        return np.matmul(self._dt, weighted)  # (nel, nb, 2)

    def force(self, displacement):
        """Generalised elastic force Q = ∂U/∂e, N (length 2 n_scalar)."""
        first = self.law.first(self.gradients(displacement))
        return np.bincount(self._vector_dofs.ravel(), self._element_forces(first).ravel(),
                           minlength=self.n)

    def force_and_tangent(self, displacement):
        """Elastic force and its consistent tangent K = ∂Q/∂e (CSR, symmetric)."""
        nel, nq, m, nb = self._shape
        _, first, second = self.law.second(self.gradients(displacement))
        force = np.bincount(self._vector_dofs.ravel(), self._element_forces(first).ravel(),
                            minlength=self.n)
        second = second * self._w[:, :, None, None, None, None]
        # T[e, q, i, c, d, b] = Σ_j H[e, q, i, c, j, d] D[e, q, j, b]
        d4 = self._d.reshape(nel, nq, m, nb)
        t = np.einsum("eqicjd,eqjb->eqicdb", second, d4, optimize=True)
        k = np.matmul(self._dt, t.reshape(nel, nq * m, 4 * nb))  # (nel, nb, [c, d, b'])
        k = k.reshape(nel, nb, 2, 2, nb).transpose(0, 1, 2, 4, 3).ravel()
        data = np.bincount(self._scatter, k, minlength=len(self._rows))
        tangent = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))
        return force, tangent

    def tangent(self, displacement):
        """Consistent tangent K = ∂Q/∂e (CSR)."""
        return self.force_and_tangent(displacement)[1]
