"""Sparsity patterns built once per model, in vectorised NumPy and scipy.sparse.

* :func:`element_pattern`: the CSR pattern of the coupling of the coordinates by the elements
  and the map of each element matrix entry into its data (the kernel's tangent);
* :func:`reduced_pattern`: the CSR pattern of Tᵀ K T for an elimination u = T z + g
  (:func:`selected_pattern` where T is a selection numbered in order: K's entries between
  free coordinates);
* :func:`bandwidth`, :func:`storage_places`, :func:`selected_places` and :func:`operator`:
  the reduced matrix's storage (lower band in a given numbering, or CSR by columns) and the
  map from K's CSR data to it (:class:`ancf2d.linalg.ReducedPattern`).

The work is done by scipy.sparse's compiled routines (sparse products, BSR to CSR, CSR to
CSC, sampling of CSR entries by bisection in their rows) and NumPy's array operations: no
compiled code of this package to load in a fresh process or to compile on a first run.
"""

import numpy as np
import scipy.sparse as sp


def _ones(n):
    """A structural pattern's data (no product or sum of them is zero)."""
    return np.ones(n, dtype=bool)


def _compressed(kind, data, indices, indptr, shape):
    """A scipy CSR or CSC array (``kind``) of these arrays, its indptr in the indices' integer
    type where it fits (scipy then keeps both arrays as they are, without copies)."""
    if indptr[-1] < np.iinfo(indices.dtype).max:
        indptr = indptr.astype(indices.dtype, copy=False)
    return kind((data, indices, indptr), shape=shape)


def _lookup(matrix, rows, columns):
    """``matrix[rows[k], columns[k]]`` for each k (entries known to be stored), by bisection
    in the (sorted) rows of a CSR matrix."""
    if len(rows) == 0:
        return np.zeros(0, matrix.dtype)
    return matrix[rows, columns]


def element_pattern(elements, n_scalar):
    """CSR pattern of the element coupling of the 2 n_scalar coordinates and the scatter map.

    Coordinate 2 a + c is component c of scalar DOF a; row 2 a + c holds, in increasing order,
    the coordinates 2 b + d of every scalar DOF b that shares an element with a.

    Parameters
    ----------
    elements : ndarray of int, shape (nel, nb)
        The scalar DOF of each element.
    n_scalar : int
        Number of scalar DOF.

    Returns
    -------
    indptr : ndarray of int64, shape (2 n_scalar + 1,)
    indices : ndarray
        int32 where the element matrices have fewer than 2³¹ entries in all (then so has the
        pattern; always within ``limits.MAX_CELLS``), else int64.
    scatter : ndarray, shape (nel, 4 nb²), of the dtype of ``indices``
        ``scatter[e, k]``: the place in the CSR data of entry k of element e's (2nb x 2nb)
        matrix, row-major over (a, c), (b, d).
    """
    nel, nb = elements.shape
    index = np.int32 if nel * 4 * nb * nb < 2**31 else np.int64
    # the scalar pattern: Eᵀ E of the element-DOF incidence E (nel x n_scalar), rows sorted
    incidence = sp.csr_array((_ones(nel * nb), elements.ravel(), np.arange(0, nel * nb + 1, nb)),
                             shape=(nel, n_scalar))
    scalar = incidence.T.tocsr() @ incidence
    del incidence
    scalar.sort_indices()
    s_indptr = scalar.indptr.astype(np.int64)
    s_indices = scalar.indices.astype(index, copy=False)
    # rows 2 a and 2 a + 1 each hold scalar row a's columns b as 2 b, 2 b + 1: the CSR of the
    # block pattern with 2 x 2 blocks
    blocks = sp.bsr_array((np.ones((len(s_indices), 2, 2), bool), s_indices, s_indptr),
                          blocksize=(2, 2), shape=(2 * n_scalar, 2 * n_scalar)).tocsr()
    indptr = blocks.indptr.astype(np.int64)
    indices = blocks.indices.astype(index, copy=False)
    del blocks
    width = np.diff(s_indptr)
    # entry (2 a + c, 2 b + d) at indptr[2 a + c] + 2 (place of b in scalar row a) + d, that
    # is 2 s_indptr[a] + 2 (place of (a, b) in the scalar pattern) + 2 c width[a] + d
    places = _compressed(sp.csr_array, np.arange(len(s_indices), dtype=index), s_indices,
                         s_indptr, (n_scalar, n_scalar))
    dof = elements.astype(scalar.indices.dtype)
    rows = np.repeat(dof, nb, axis=1).ravel()  # pair (e, a, b): DOF a, DOF b of e
    columns = np.tile(dof, (1, nb)).ravel()
    place = _lookup(places, rows, columns).astype(index, copy=False).reshape(nel, nb, nb)
    del places, rows, columns, dof, scalar
    # rows (e, a), columns (b, d): 2 s_indptr[a] + 2 place + d, then c = 0 and c = 1
    by_d = np.repeat(place, 2, axis=2).reshape(nel * nb, 2 * nb)
    by_d *= 2
    by_d += (2 * s_indptr[elements]).astype(index).reshape(nel * nb, 1)
    by_d += np.arange(2, dtype=index)[np.arange(2 * nb) % 2]
    del place
    scatter = np.empty((nel * nb, 2, 2 * nb), index)
    scatter[:, 0] = by_d
    np.add(by_d, (2 * width[elements]).astype(index).reshape(nel * nb, 1), out=scatter[:, 1])
    return indptr, indices, scatter.reshape(nel, 4 * nb * nb)


def reduced_pattern(k_indptr, k_indices, T):
    """CSR pattern of Tᵀ K T: (i, j) where T[a, i] K[a, b] T[b, j] is stored for some a, b.

    Parameters
    ----------
    k_indptr, k_indices : ndarray
        CSR pattern of K (n x n).
    T : scipy.sparse CSR matrix, shape (n, m)

    Returns
    -------
    indptr : ndarray of int64, shape (m + 1,)
    indices : ndarray of int32
        The columns of each row, in increasing order.
    """
    n, m = T.shape
    K = _compressed(sp.csr_array, _ones(len(k_indices)), k_indices, k_indptr, (n, n))
    t = sp.csr_array((_ones(len(T.indices)), T.indices, T.indptr), shape=(n, m))
    product = t.T.tocsr() @ (K @ t)
    del K, t
    product = sp.csr_array(product)
    product.sort_indices()
    return product.indptr.astype(np.int64), product.indices.astype(np.int32)


def _row_reduce(ufunc, values, indptr, dtype=None):
    """``ufunc`` reduced over each non-empty row of a CSR pattern's entry ``values`` (in
    ``dtype``), and those rows."""
    rows = np.flatnonzero(np.diff(indptr))
    return ufunc.reduceat(values, indptr[rows], dtype=dtype), rows


def bandwidth(indptr, indices, position):
    """Largest |position[i] - position[j]| over the entries (i, j) of a CSR pattern (0 if
    none)."""
    if len(indices) == 0:
        return 0
    position = position.astype(np.int32 if len(position) < 2**31 else np.int64)
    columns = position[indices]
    lowest, rows = _row_reduce(np.minimum, columns, indptr)
    highest, _ = _row_reduce(np.maximum, columns, indptr)
    return int(max((position[rows] - lowest).max(), (highest - position[rows]).max()))


def storage_places(rows, columns, position, banded, places, dtype):
    """The storage entry of each entry (rows[k], columns[k]) of the reduced matrix (m x m).

    Band storage (``banded``): the lower band in the numbering ``position``, entry (i, j) at
    ``[pi - pj, pj]`` of the (b + 1) x m band flattened, -1 above the diagonal (pi < pj).
    CSR storage, by columns: the place of (j, i) in the reduced pattern, whose entries'
    places ``places`` (a CSR matrix of the pattern, data ``arange(nnz)``) hold.
    """
    if not banded:
        return _lookup(places, columns, rows).astype(dtype, copy=False)
    m = len(position)
    pi, pj = position[rows], position[columns]
    out = ((pi - pj) * m + pj).astype(dtype)
    out[pi < pj] = -1
    return out


def csr_places(indptr, indices, m, dtype):
    """The places of the entries of a CSR pattern (m x m) as a CSR matrix's data, for
    :func:`storage_places`."""
    return _compressed(sp.csr_array, np.arange(len(indices), dtype=dtype), indices, indptr,
                       (m, m))


def numbered_in_order(column):
    """Whether a selection's free coordinates (``column[a] >= 0``: the free coordinate of
    coordinate a) are numbered in increasing order of their coordinates."""
    free = column[column >= 0]
    return bool(np.all(free[1:] > free[:-1]))


def _select(k_indptr, k_indices, column):
    """K's entries under a selection T (coordinate a is the free coordinate ``column[a]``, or
    held: -1): for each stored entry p = (a, b) of K (CSR pattern ``k_indptr``,
    ``k_indices``), column[b] and whether a and b are both free."""
    j = column[k_indices]
    kept = np.repeat(column >= 0, np.diff(k_indptr))
    kept &= j >= 0
    return j, kept


def selected_pattern(k_indptr, k_indices, column):
    """The CSR pattern (indptr, indices) of Tᵀ K T (as :func:`reduced_pattern`) for T a
    selection (coordinate a is the free coordinate ``column[a]``, or held: -1) whose free
    coordinates are numbered in order (:func:`numbered_in_order`): the entries of K between
    free coordinates, renumbered, in K's order (which is theirs); and, for
    :func:`selected_places`, which entries of K those are."""
    j, kept = _select(k_indptr, k_indices, column)
    free = column >= 0
    counts = np.zeros(len(column), np.int64)  # the kept entries of each row of K
    if len(kept):
        per_row, rows = _row_reduce(np.add, kept, k_indptr, np.int64)
        counts[rows] = per_row
    indptr = np.zeros(np.count_nonzero(free) + 1, np.int64)
    np.cumsum(counts[free], out=indptr[1:])
    return indptr, j[kept].astype(np.int32, copy=False), kept


def transposed_places(indptr, indices, m, dtype):
    """``out[s]``: the place of (j, i) for the entry s = (i, j) of a symmetric CSR pattern
    (m x m, columns in increasing order in each row): the places in CSC order (where the
    storage keeps its matrix by columns, entry (i, j) lies at the place of (j, i))."""
    places = _compressed(sp.csr_array, np.arange(len(indices), dtype=dtype), indices, indptr,
                         (m, m))
    return places.tocsc().data.astype(dtype, copy=False)


def selected_places(k_indptr, k_indices, column, kept, position, banded, csr, dtype):
    """For T a selection (coordinate a is the free coordinate ``column[a]``, or held: -1):
    ``out[p]``, the storage entry of each stored entry p = (a, b) of K, or -1 where a or b is
    held or the entry lies above the band's diagonal, and ``out[-1] = -1`` (so that indexing
    ``out`` keeps a -1 a -1); integers of ``dtype``. Each storage entry is the place of one p
    at most. ``kept``: where p lies between free coordinates (None: found here).

    Band storage (``banded``): as :func:`storage_places`. CSR storage (``csr``: the reduced
    pattern's (indptr, indices)), by columns: the place of (j, i) in the reduced pattern; where
    the free coordinates are numbered in order, K's entries between free coordinates are the
    pattern's in order (:func:`selected_pattern`), and those places are the transposed places
    (:func:`transposed_places`) in order.
    """
    if banded or not numbered_in_order(column):
        j, kept = _select(k_indptr, k_indices, column)
        kept = np.flatnonzero(kept)
        i = np.repeat(column, np.diff(k_indptr))[kept]
        places = None if banded else csr_places(*csr, len(position), dtype)
        out = np.full(len(k_indices) + 1, -1, dtype)
        out[kept] = storage_places(i, j[kept], position, banded, places, dtype)
        return out
    if kept is None:
        kept = _select(k_indptr, k_indices, column)[1]
    transposed = transposed_places(*csr, len(position), dtype)  # (before out: a lower peak)
    out = np.full(len(k_indices) + 1, -1, dtype)
    out[:-1][kept] = transposed
    return out


def operator(k_indptr, k_indices, T, position, banded, places, size, index):
    """The operator from the CSR data of K to the storage of Tᵀ K T, as CSR arrays.

    Storage entry s (:func:`storage_places`, ``size`` of them) is the sum of its terms
    T[a, i] T[b, j] K.data[p] over the stored entries p = (a, b) of K that reach it, in
    increasing p: row s of the operator holds those p (``indices``) and T[a, i] T[b, j]
    (``data``). ``T``: CSR with sorted indices and no duplicates, (n x m). Returns (indptr,
    indices, data), the first two of dtype ``index``.
    """
    n, entries = T.shape[0], len(k_indices)
    itype = np.int32 if max(entries, n, T.nnz) < 2**31 else np.int64
    t_indptr = T.indptr.astype(itype)
    width = np.diff(t_indptr)
    per_row = np.diff(k_indptr)
    count = np.repeat(width, per_row)
    count *= width[k_indices]  # the terms of each p: T's row a times T's row b
    total = int(count.sum(dtype=np.int64))
    wide = itype if total < 2**31 else np.int64
    by_p = np.zeros(entries + 1, wide)  # p's terms: by_p[p] ... by_p[p + 1] - 1
    np.cumsum(count, out=by_p[1:])
    qa, qb = np.empty(total, itype), np.empty(total, itype)  # T's entries in rows a, b
    # most p have one term: the entries of T's rows a and b, each alone in its row
    one = count == 1
    start = by_p[:-1][one]
    qa[start] = np.repeat(t_indptr[:-1], per_row)[one]
    qb[start] = t_indptr[k_indices[one]]
    del start, one
    many = np.flatnonzero(count > 1)  # the others (rows of T that couple coordinates): few
    if len(many):
        terms = count[many]
        p = np.repeat(many, terms)
        within = np.arange(len(p)) - np.repeat(np.cumsum(terms) - terms, terms)
        a = np.searchsorted(k_indptr, p, side="right") - 1
        b = k_indices[p]
        at = by_p[p] + within  # qa outer (T's row a), qb inner (row b)
        qa[at] = t_indptr[a] + within // width[b]
        qb[at] = t_indptr[b] + within % width[b]
        del terms, p, within, a, b, at
    del count
    data = T.data[qa]
    data *= T.data[qb]
    i = T.indices[qa]
    del qa
    j = T.indices[qb]
    del qb
    s = storage_places(i, j, position, banded, places, index)
    del i, j
    if banded:  # the band keeps the lower part only
        kept = s >= 0
        s, data = s[kept], data[kept]
        before = np.zeros(len(kept) + 1, wide)
        np.cumsum(kept, out=before[1:])
        del kept
        by_p = before[by_p]
        del before
    # by columns p (the terms are in increasing p), then by rows s: a stable bucket sort
    by_term = _compressed(sp.csc_array, data, s, by_p, (size, entries))
    del s, data, by_p
    out = by_term.tocsr()
    del by_term
    return out.indptr.astype(index, copy=False), out.indices.astype(index, copy=False), \
        out.data
