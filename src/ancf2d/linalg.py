"""Storage and factorisation of reduced symmetric matrices Tᵀ A T, callable from compiled code.

The tangent and mass matrices of a model live in the kernel's CSR pattern; the supports'
elimination u = T z + g reduces them to Tᵀ A T. :class:`ReducedPattern` maps the CSR data to the
storage of the reduced matrix with a sparse operator built once, and chooses that storage by
the cost of factorising it:

* ``banded``: the lower band of the matrix with rows and columns permuted by reverse
  Cuthill-McKee, factorised in place by a compiled LDLᵀ without pivoting (strips and beams);
* ``csr``: compressed rows, factorised by SuperLU (plane meshes with several cells across,
  where the band would cost more than n b² = 4e6 flops) in symmetric mode: a minimum-degree
  ordering of A + Aᵀ and diagonal pivots, an LDLᵀ without pivoting like the band's. On a
  32 x 8 strip of 2432 (1780 unknowns) it factorises in 9.6 ms against 27 ms for the band and
  35 ms for SuperLU's default (column ordering, partial pivoting), with 2.6 times less fill.

:func:`factorize_storage` and :func:`solve_storage` are compiled (numba) and serve both kinds,
so that a compiled time-step loop factorises and solves without returning to Python. For the
``csr`` kind they call SuperLU through numba's object mode; the call costs about a microsecond,
negligible beside a sparse factorisation. The SuperLU factors live in a slot of
``_SPARSE_SLOTS`` owned by a :class:`Factorization` and released with it.
"""

import itertools
import weakref

import numpy as np
import scipy.sparse as sp
from numba import objmode

from ._jit import njit

BANDED, SPARSE = 0, 1


@njit(cache=True)
def _banded_ldlt_factor(band_matrix):
    """LDLᵀ without pivoting of a symmetric matrix in lower band storage, in place.

    ``band_matrix[k, j] = A[j + k, j]`` (k = 0 … b) becomes L below and D on row 0. Returns
    False when a pivot vanishes (the matrix is singular to working precision): when it has
    lost all but 1e-14 of its own diagonal entry A_jj to cancellation. The test is relative to
    each coordinate's own diagonal (and so unchanged by a diagonal scaling of the matrix,
    like the factorisation itself) because coordinates of different kinds differ in stiffness
    by orders of magnitude: positions (m) and slopes (1) by the element size squared, 1e-14
    for a 0.1 µm element. Only a zero diagonal entry is measured against the largest one.
    """
    b = band_matrix.shape[0] - 1
    n = band_matrix.shape[1]
    scale = 0.0
    for j in range(n):
        scale = max(scale, abs(band_matrix[0, j]))
    for j in range(n):
        d = band_matrix[0, j]
        own = abs(d) if d != 0.0 else scale
        for k in range(max(0, j - b), j):
            ljk = band_matrix[j - k, k]
            d -= ljk * ljk * band_matrix[0, k]
        if abs(d) <= 1e-14 * own:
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
    """x with x[order] = (L D Lᵀ)⁻¹ rhs[order]: the band solve in the original numbering.

    Explicit loops, not fancy indexing: numba's fancy indexing compiles its shape-error
    formatting (string code, ~5 s on the first run)."""
    n = order.shape[0]
    permuted = np.empty(n)
    for i in range(n):
        permuted[i] = rhs[order[i]]
    x = _banded_ldlt_substitute(factors, permuted)
    out = np.empty(n)
    for i in range(n):
        out[order[i]] = x[i]
    return out


class _SparseSlot:
    """Where the SuperLU factors of one :class:`Factorization` of ``csr`` storage are kept."""

    def __init__(self, indptr, indices, size):
        self.indptr, self.indices, self.size = indptr, indices, size
        self.lu = None


_SPARSE_SLOTS = {}
_slot_keys = itertools.count(1)


def _sparse_factorize(key, data):
    """Object-mode callback: SuperLU of the csr storage ``data`` into slot ``key`` (CHOLMOD
    first where it is installed and the matrix positive definite, :mod:`.sparse_backends`)."""
    import scipy.sparse.linalg as spla

    from .sparse_backends import cholesky

    slot = _SPARSE_SLOTS[key]
    matrix = sp.csc_matrix(sp.csr_matrix((data, slot.indices, slot.indptr),
                                         shape=(slot.size, slot.size)))
    slot.lu = cholesky(matrix)
    if slot.lu is not None:
        return True
    try:
        slot.lu = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})
    except RuntimeError:  # a zero pivot
        slot.lu = None
        return False
    return True


def _sparse_solve(key, rhs):
    """Object-mode callback: solve with the SuperLU factors of slot ``key``."""
    return _SPARSE_SLOTS[key].lu.solve(rhs)


@njit(cache=True)
def factorize_storage(kind, key, storage, band_rows):
    """Factorise reduced storage in place (banded) or into SuperLU slot ``key`` (csr).

    Returns False when the matrix is singular to working precision.
    """
    if kind == BANDED:
        return _banded_ldlt_factor(storage.reshape((band_rows, storage.shape[0] // band_rows)))
    with objmode(ok="boolean"):
        ok = _sparse_factorize(key, storage)
    return ok


@njit(cache=True)
def solve_storage(kind, key, storage, band_rows, order, rhs):
    """Solve with a matrix factorised by :func:`factorize_storage`, in the reduced numbering."""
    if kind == BANDED:
        factors = storage.reshape((band_rows, storage.shape[0] // band_rows))
        return _banded_solve_permuted(factors, order, rhs)
    with objmode(x="float64[:]"):
        x = _sparse_solve(key, rhs)
    return x


_sparse_calls_ready = False


def _warm_sparse_calls():
    """Run the object-mode SuperLU calls once on a 1 x 1 matrix.

    numba compiles object-mode blocks at their first call in every process, cache or not; the
    first one also starts numba's compiler (~0.5-1 s here). Done while a ``csr`` pattern is
    built, that is set-up time; each compiled loop's own blocks still compile at their first
    call (~0.1 s).
    """
    global _sparse_calls_ready
    if _sparse_calls_ready:
        return
    key = next(_slot_keys)
    _SPARSE_SLOTS[key] = _SparseSlot(np.array([0, 1]), np.array([0], np.int32), 1)
    try:
        storage = np.ones(1)
        factorize_storage(SPARSE, key, storage, 1)
        solve_storage(SPARSE, key, storage, 1, np.zeros(0, np.int64), np.ones(1))
    finally:
        _SPARSE_SLOTS.pop(key, None)
    _sparse_calls_ready = True


@njit(cache=True)
def banded_negative_pivots(storage, band_rows):
    """Negative pivots of a band LDLᵀ factorised in ``storage``: the negative entries of D
    (row 0 of the band); compiled, so that the Newton core counts them where it factorises."""
    n = storage.shape[0] // band_rows
    count = 0
    for j in range(n):
        if storage[j] < 0.0:
            count += 1
    return count


def negative_pivot_count(kind, key, storage, band_rows):
    """Negative pivots of a matrix factorised by :func:`factorize_storage`: the number of its
    negative eigenvalues (Sylvester's law of inertia; the factorisations do not pivot off the
    diagonal). For SuperLU the diagonal pivoting is checked (row and column permutations
    equal); where SuperLU had to pivot off the diagonal, the count is taken from the
    eigenvalues of the dense matrix instead. A CHOLMOD factorisation (:mod:`.sparse_backends`)
    exists only for a positive definite matrix: none.
    """
    if kind == BANDED:
        return int(banded_negative_pivots(storage, band_rows))
    slot = _SPARSE_SLOTS[key]
    lu = slot.lu
    if getattr(lu, "positive_definite", False):  # CHOLMOD factorises only these
        return 0
    if np.array_equal(lu.perm_r, lu.perm_c):
        return int(np.count_nonzero(lu.U.diagonal() < 0.0))
    matrix = sp.csr_matrix((storage, slot.indices, slot.indptr), shape=(slot.size, slot.size))
    return int(np.count_nonzero(np.linalg.eigvalsh(matrix.toarray()) < 0.0))


class Factorization:
    """A factorised reduced matrix of a :class:`ReducedPattern`; ``solve(rhs)``.

    ``key`` names its SuperLU slot (csr storage), so that compiled code can refactorise and
    solve through :func:`factorize_storage` and :func:`solve_storage`.
    """

    def __init__(self, pattern, storage):
        self.pattern, self.storage = pattern, storage
        self.key = 0
        if pattern.kind_code == SPARSE:
            self.key = next(_slot_keys)
            _SPARSE_SLOTS[self.key] = _SparseSlot(pattern.indptr, pattern.indices, pattern.size)
            weakref.finalize(self, _SPARSE_SLOTS.pop, self.key, None)

    def linear_system(self):
        """Pattern, operator, slot and storage as an
        :class:`~ancf2d.compiled.abi.LinearSystem`, for the compiled loops."""
        from .compiled.abi import LinearSystem

        p = self.pattern
        return LinearSystem(p.kind_code, self.key, p.band_rows, p.order, *p.operator_arrays(),
                            self.storage)

    def factorize(self):
        """Factorise ``storage`` (in place for band storage). Raises LinAlgError if singular."""
        if not factorize_storage(self.pattern.kind_code, self.key, self.storage,
                                 self.pattern.band_rows):
            raise np.linalg.LinAlgError("singular matrix (zero pivot)")
        return self

    def solve(self, rhs):
        p = self.pattern
        return solve_storage(p.kind_code, self.key, self.storage, p.band_rows, p.order,
                             np.ascontiguousarray(rhs, dtype=float))

    def negative_pivots(self):
        """Number of negative eigenvalues of the factorised matrix (its inertia, by Sylvester's
        law): the negative entries of D of the band LDLᵀ, or of the diagonal of SuperLU's U in
        symmetric mode (diagonal pivots, so P A Pᵀ = L U with U = D Lᵀ)."""
        return negative_pivot_count(self.pattern.kind_code, self.key, self.storage,
                                    self.pattern.band_rows)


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
    """The reduced matrix Tᵀ A T of an elimination, with its storage chosen once.

    A sparse operator built once maps the kernel's CSR data of A straight to the storage of
    Tᵀ A T. The storage is either CSR (``kind == "csr"``, factorised by SuperLU) or the lower
    band of the symmetric matrix with its rows and columns permuted by reverse Cuthill-McKee
    (``kind == "banded"``, a compiled band LDLᵀ), chosen by the cost of the factorisation
    (n b² <= 4e6 flops): beams and thin strips are banded.

    Parameters
    ----------
    indptr, indices : ndarray
        CSR pattern of A (n x n).
    T : scipy.sparse matrix, shape (n, m)
        The elimination's map from independent to all coordinates.
    band_flops : float
        Largest cost n b² of a band factorisation for which the band storage is chosen.
    """

    def __init__(self, indptr, indices, T, band_flops=4e6):
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        T = sp.csr_matrix(T)
        m = T.shape[1]
        self.size = m
        rows, cols, source, weight = _reduction_triplets(
            indptr.astype(np.int64), indices.astype(np.int64), T.indptr.astype(np.int64),
            T.indices.astype(np.int64), T.data.astype(float))
        key = rows * m + cols
        # already in CSR order without repeats (T a selection that keeps the order of the
        # coordinates, as for supports on nodes): no sorting needed below
        in_order = len(key) > 0 and bool(np.all(key[1:] > key[:-1]))
        if in_order:
            graph = sp.csr_matrix((np.ones(len(rows)), cols, np.searchsorted(rows, np.arange(
                m + 1))), shape=(m, m))
        else:
            graph = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m))
        # nothing free (every coordinate held): an empty matrix, banded and trivially factorised
        order = (reverse_cuthill_mckee(graph, symmetric_mode=True) if m
                 else np.zeros(0, np.int32))
        position = np.empty(m, np.int64)
        position[order] = np.arange(m)
        band = int(np.max(np.abs(position[rows] - position[cols]), initial=0))
        self.kind = "banded" if m * band * band <= band_flops else "csr"
        if self.kind == "banded":
            self.order, self.band = order, band
            self.shape = (band + 1, m)  # lower band: [i - j, j] for i >= j
            pr, pc = position[rows], position[cols]
            lower = pr >= pc
            targets = ((pr - pc) * m + pc)[lower]
            source, weight = source[lower], weight[lower]
        else:
            if in_order:  # each entry is its own target
                targets = None
            else:
                key, targets = np.unique(key, return_inverse=True)
            csr_rows, csr_cols = np.divmod(key, m)
            self.indptr = np.searchsorted(csr_rows, np.arange(m + 1))
            self.indices = csr_cols.astype(np.int32)
            self.shape = (len(key),)
            self.order, self.band = np.zeros(0, np.int64), 0
        self.kind_code = BANDED if self.kind == "banded" else SPARSE
        if self.kind_code == SPARSE:
            _warm_sparse_calls()
        self.band_rows = self.shape[0] if self.kind == "banded" else 1
        self.order = np.ascontiguousarray(self.order, dtype=np.int64)
        shape = (int(np.prod(self.shape)), len(indices))
        if targets is None:  # one source entry per storage entry, in order
            self._operator = sp.csr_matrix((weight, source, np.arange(len(source) + 1)),
                                           shape=shape)
        else:
            self._operator = sp.csr_matrix((weight, (targets, source)), shape=shape)

    def reduce(self, data):
        """Storage of Tᵀ A T from the CSR data of A (in the kernel's pattern)."""
        return self._operator @ data

    def operator_arrays(self):
        """CSR arrays (indptr, indices, data) of the operator from A's data to the storage."""
        if getattr(self, "_operator_arrays", None) is None:
            op = self._operator
            self._operator_arrays = (op.indptr.astype(np.int64), op.indices.astype(np.int64),
                                     np.ascontiguousarray(op.data, dtype=float))
        return self._operator_arrays

    def factorize(self, data):
        """Factorise reduced storage ``data`` (consumed); returns a :class:`Factorization`.

        Raises
        ------
        numpy.linalg.LinAlgError
            When the matrix is singular.
        """
        return Factorization(self, np.ascontiguousarray(data, dtype=float)).factorize()

    def as_sparse(self, data):
        """The reduced matrix as a scipy sparse matrix (CSR storage only; for diagnostics)."""
        if self.kind == "banded":
            raise ValueError("banded storage: no sparse view")
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.size, self.size))

    def solve(self, data, rhs):
        """Solve (Tᵀ A T) x = rhs for reduced storage ``data`` (consumed)."""
        return self.factorize(data).solve(rhs)
