"""Storage and factorisation of reduced symmetric matrices Tᵀ A T, callable from compiled code.

The tangent and mass matrices of a model live in the kernel's CSR pattern; the supports'
elimination u = T z + g reduces them to Tᵀ A T. :class:`ReducedPattern` maps the CSR data to the
storage of the reduced matrix with a sparse operator built once (or, where T is a selection,
with the place of each entry, composed with the element loop's scatter map so that the loop
adds the tangent straight into the storage), and chooses that storage by the cost of
factorising it:

* ``banded``: the lower band of the matrix with rows and columns permuted by reverse
  Cuthill-McKee, factorised in place by a compiled LDLᵀ without pivoting (strips and beams);
* ``csr``: the compressed rows of the (symmetric) pattern, which are also its compressed
  columns, with the values by columns (entry (i, j) at the place of (j, i): the CSC of the
  matrix, which SuperLU and CHOLMOD read in place, with no copy at each factorisation: 40 MB
  at 6e4 unknowns of 2432), factorised by SuperLU (plane meshes with several cells across,
  where the band would cost more than n b² = 4e6 flops) in symmetric mode: a minimum-degree
  ordering of A + Aᵀ and diagonal pivots, an LDLᵀ without pivoting like the band's. On a
  32 x 8 strip of 2432 (1780 unknowns) it factorises in 9.6 ms against 27 ms for the band and
  35 ms for SuperLU's default (column ordering, partial pivoting), with 2.6 times less fill.

:func:`factorize_storage` and :func:`solve_storage` are compiled (numba) and serve both kinds,
so that a compiled time-step loop factorises and solves without returning to Python; for the
``csr`` kind they call SuperLU (or CHOLMOD) through a C callback, :mod:`.sparse_call`, which
keeps the factors in a slot owned by a :class:`Factorization` and released with it.
"""

import numpy as np
import scipy.sparse as sp

from . import patterns, sparse_call
from ._jit import njit
from .compiled.abi import LinearSystem
from .sparse_call import FACTORIZE, SOLVE, call_sparse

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


@njit(cache=True)
def factorize_storage(kind, key, storage, band_rows):
    """Factorise reduced storage in place (banded) or into SuperLU slot ``key`` (csr).

    Returns False when the matrix is singular to working precision.
    """
    if kind == BANDED:
        return _banded_ldlt_factor(storage.reshape((band_rows, storage.shape[0] // band_rows)))
    return call_sparse(FACTORIZE, key, storage, storage)


@njit(cache=True)
def solve_storage(kind, key, storage, band_rows, order, rhs):
    """Solve with a matrix factorised by :func:`factorize_storage`, in the reduced numbering."""
    if kind == BANDED:
        factors = storage.reshape((band_rows, storage.shape[0] // band_rows))
        return _banded_solve_permuted(factors, order, rhs)
    source = np.ascontiguousarray(rhs)
    x = np.empty(source.shape[0])
    call_sparse(SOLVE, key, source, x)
    return x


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
    diagonal); that of csr storage (SuperLU's or CHOLMOD's factors) is
    :func:`.sparse_call.negative_pivots`.
    """
    if kind == BANDED:
        return int(banded_negative_pivots(storage, band_rows))
    return sparse_call.negative_pivots(key, storage)


class Factorization:
    """A factorised reduced matrix of a :class:`ReducedPattern`; ``solve(rhs)``.

    ``key`` names its SuperLU slot (csr storage), so that compiled code can refactorise and
    solve through :func:`factorize_storage` and :func:`solve_storage`.
    """

    def __init__(self, pattern, storage):
        self.pattern, self.storage = pattern, storage
        self.key = 0
        if pattern.kind_code == SPARSE:
            self.key = sparse_call.open_slot(self, pattern.indptr, pattern.indices,
                                             pattern.size)

    def linear_system(self):
        """Pattern, operator, slot and storage as an
        :class:`~ancf2d.compiled.abi.LinearSystem`, for the compiled loops."""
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


def _operator_index(k_indptr, k_indices, t_indptr):
    """The dtype of the reduction operator's indices: int32 where its terms (at most the
    entries of K times the square of the most entries in a row of T) and K's entries are
    fewer than 2³¹ (always within ``limits.MAX_CELLS``): half the memory, and scipy's view of
    the operator (:meth:`ReducedPattern.reduce`) then shares the arrays."""
    widest = int(np.diff(t_indptr).max()) if len(t_indptr) > 1 else 0
    terms = len(k_indices) * widest * widest
    return np.int32 if max(terms, len(k_indices)) < 2**31 else np.int64


def _selected_columns(T):
    """The free coordinate of each coordinate (-1: held) where T (CSR, n x m) is a selection,
    its columns unit vectors of distinct coordinates; else None."""
    n, m = T.shape
    if T.nnz != m or not np.all(T.data == 1.0) or np.any(np.diff(T.indptr) > 1):
        return None
    column = np.full(n, -1, np.int32 if n < 2**31 else np.int64)
    rows = np.flatnonzero(np.diff(T.indptr))
    column[rows] = T.indices[T.indptr[rows]]
    if np.any(np.bincount(column[rows], minlength=m) != 1):
        return None
    return column


class ReducedPattern:
    """The reduced matrix Tᵀ A T of an elimination, with its storage chosen once.

    A sparse operator built once maps the kernel's CSR data of A straight to the storage of
    Tᵀ A T. The storage is either CSR (``kind == "csr"``, the values by columns: the CSC of
    the matrix, in the same arrays as the symmetric pattern; factorised by SuperLU) or the lower
    band of the symmetric matrix with its rows and columns permuted by reverse Cuthill-McKee
    (``kind == "banded"``, a compiled band LDLᵀ), chosen by the cost of the factorisation
    (n b² <= 4e6 flops): beams and thin strips are banded.

    Where T is a selection (its columns unit vectors: supports that hold whole coordinates,
    clamps and fixed x or y on nodes; :attr:`scatters_directly`) each entry of A is one entry
    of the storage or none, and no operator is built: :meth:`element_scatter` composes the
    element loop's scatter map with those places, so that the compiled loops assemble the
    reduced tangent straight into the storage (``Kernel.element_arrays(into=...)``), with the
    same sums in the same order as the operator's (the same bits) and without a buffer of A's
    data (-80 MB of 190 at 63k unknowns: operator 53, tangent data 26, less the map 23).

    Parameters
    ----------
    indptr, indices : ndarray
        CSR pattern of A (n x n).
    T : scipy.sparse matrix, shape (n, m)
        The elimination's map from independent to all coordinates.
    band_flops : float
        Largest cost n b² of a band factorisation for which the band storage is chosen.

    Notes
    -----
    The pattern of Tᵀ A T, its bandwidth, the places of the storage and the operator are
    found by :mod:`ancf2d.patterns` (vectorised NumPy and scipy.sparse; the pattern of A must
    be symmetric, with sorted rows, as the kernel's is); T's duplicate entries, if any, are
    summed first.
    """

    def __init__(self, indptr, indices, T, band_flops=4e6):
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        T = sp.csr_matrix(T)
        if not T.has_canonical_format:  # each T[a, i] once, the columns of a row in order
            T = T.copy()
            T.sum_duplicates()
        m = T.shape[1]
        self.size = m
        k_indptr = np.ascontiguousarray(indptr, np.int64)
        k_indices = np.ascontiguousarray(indices)  # the kernel's int32
        column = _selected_columns(T)
        self.scatters_directly = column is not None
        kept = None  # which entries of A lie between free coordinates, where found
        if column is not None and patterns.numbered_in_order(column):
            csr_indptr, csr_indices, kept = patterns.selected_pattern(k_indptr, k_indices,
                                                                      column)
        else:
            csr_indptr, csr_indices = patterns.reduced_pattern(k_indptr, k_indices, T)
        # nothing free (every coordinate held): an empty matrix, banded and trivially factorised
        if m:
            # (indptr as int32 where it fits, as the indices: scipy then copies neither)
            small = csr_indptr[-1] < 2**31
            graph = sp.csr_matrix((np.ones(len(csr_indices), np.int8), csr_indices,
                                   csr_indptr.astype(np.int32) if small else csr_indptr),
                                  shape=(m, m))
            order = reverse_cuthill_mckee(graph, symmetric_mode=True)
            del graph
        else:
            order = np.zeros(0, np.int32)
        position = np.empty(m, np.int64)
        position[order] = np.arange(m)
        index = _operator_index(k_indptr, k_indices, T.indptr)
        # the storage's places: int32 where the storage has fewer than 2³¹ entries (at most
        # the CSR's, or (b + 1) m <= min(m², m + sqrt(band_flops m)) for the band's)
        bound = max(len(indices), len(csr_indices), min(m * m, m + (band_flops * m) ** 0.5))
        self._entries_index = np.int32 if bound < 2**31 else np.int64
        band = patterns.bandwidth(csr_indptr, csr_indices, position)
        banded = float(m) * float(band) * float(band) <= band_flops
        self.kind = "banded" if banded else "csr"
        if banded:
            self.order, self.band = order, band
            self.shape = (band + 1, m)  # lower band: [i - j, j] for i >= j
        else:
            self.indptr, self.indices = csr_indptr, csr_indices
            self.shape = (len(csr_indices),)
            self.order, self.band = np.zeros(0, np.int64), 0
        self.kind_code = BANDED if banded else SPARSE
        if not banded:
            sparse_call.import_sparse_backends()
        self.band_rows = self.shape[0] if banded else 1
        self.order = np.ascontiguousarray(self.order, dtype=np.int64)
        self.storage_size = int(np.prod(self.shape))  # entries of the storage
        self._columns = len(indices)
        # what places the entries of A in the storage: K's pattern, the reduced numbering
        # and the reduced pattern (csr storage)
        self._storage = (k_indptr, k_indices, position, banded, csr_indptr, csr_indices)
        if self.scatters_directly:  # no operator: the entries of A are placed, not summed
            # kept until the element scatter map is composed with them; found again where
            # needed after that
            self._column = column
            self._entries = None
            self._entries = self._places(kept)
            del kept
            self._operator_arrays = (np.zeros(0, index), np.zeros(0, index), np.zeros(0))
            self._element_scatter = None
        else:
            operator = patterns.operator(k_indptr, k_indices, T, position, banded,
                                         self._csr_places(), self.storage_size, index)
            if index is np.int64 and max(len(operator[1]), len(k_indices)) < 2**31:
                operator = [operator[0].astype(np.int32), operator[1].astype(np.int32),
                            operator[2]]
            self._operator_arrays = tuple(operator)

    def _csr_places(self):
        """The places of the reduced pattern's entries (:func:`.patterns.csr_places`), for the
        csr storage; None for the band's."""
        _, _, _, banded, csr_indptr, csr_indices = self._storage
        if banded:
            return None
        return patterns.csr_places(csr_indptr, csr_indices, self.size, self._entries_index)

    def _places(self, kept=None):
        """entries[p]: the storage entry of A's entry p (-1: none), where T is a selection;
        entries[-1] = -1 (which keeps a -1 of a scatter map a -1: NumPy's indexing).
        ``kept``: which entries of A lie between free coordinates, where the caller has them
        (:func:`.patterns.selected_pattern`)."""
        if self._entries is not None:
            return self._entries
        k_indptr, k_indices, position, banded, csr_indptr, csr_indices = self._storage
        return patterns.selected_places(k_indptr, k_indices, self._column, kept, position,
                                        banded, (csr_indptr, csr_indices), self._entries_index)

    def element_scatter(self, scatter):
        """Where T is a selection (:attr:`scatters_directly`): the element loop's scatter map
        (``scatter[e, k]``: the place of element e's entry k in A's CSR data, or -1) composed
        with the place of each of those in the storage, so that the element loop assembles
        the reduced matrix straight into its storage, with no buffer of A's data and no
        operator (the same sums in the same order: the same bits). Built once per map, in
        the map's own integer type where it holds the storage's places (the element loop's
        compiled code is the same)."""
        if self._element_scatter is None or self._element_scatter[0] is not scatter:
            entries = self._places()
            self._entries = None  # (-14 MB during the solve at 63k unknowns)
            entries = entries.astype(np.result_type(scatter, entries), copy=False)
            self._element_scatter = (scatter, entries[scatter])
        return self._element_scatter[1]

    def reduce(self, data):
        """Storage of Tᵀ A T from the CSR data of A (in the kernel's pattern)."""
        if self.scatters_directly:  # each entry of the storage is one entry of A or none
            storage = np.zeros(self.storage_size + 1)  # the last: where -1 (none) lands
            storage[self._places()[:-1]] = np.asarray(data, dtype=float)
            return storage[:-1]
        op_indptr, op_indices, op_data = self._operator_arrays
        operator = sp.csr_matrix((op_data, op_indices, op_indptr),
                                 shape=(len(op_indptr) - 1, self._columns))
        return operator @ data

    def operator_arrays(self):
        """CSR arrays (indptr, indices, data) of the operator from A's data to the storage;
        empty where T is a selection (:meth:`element_scatter` takes its place)."""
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
        """The reduced matrix as a scipy sparse matrix (CSR storage only, which keeps it by
        columns: CSC; for diagnostics)."""
        if self.kind == "banded":
            raise ValueError("banded storage: no sparse view")
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.size, self.size))

    def solve(self, data, rhs):
        """Solve (Tᵀ A T) x = rhs for reduced storage ``data`` (consumed)."""
        return self.factorize(data).solve(rhs)
