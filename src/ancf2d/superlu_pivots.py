"""The pivots of scipy's SuperLU factors (the diagonal of U), read where SuperLU keeps them.

scipy's ``SuperLU`` object shows its factors only as ``L`` and ``U``, and the first use of
either converts both to new CSC matrices that the object then keeps: at 6e4 unknowns of 2432
(1.5e7 entries of L and U) 150 MB more at the peak of a static solve, only to count the
negative pivots of its stability report (:func:`ancf2d.sparse_call.negative_pivots`).
:func:`pivots` reads the diagonal of U in SuperLU's own storage instead, where U's diagonal
sits in L's supernodes (``SCformat``: column j of a supernode whose first column is f lists
the supernode's rows f, f + 1, ... first, so that (j, j) is its entry j - f, as scipy's own
conversion finds it): n values, no copy of the factors.

The layout of scipy's object (``scipy/sparse/linalg/_dsolve/_superluobject.h``, tested with
scipy 1.17) and SuperLU's (``slu_util.h``, ``supermatrix.h``: ``int_t`` a C int) is private,
so each read first checks it against what the object shows publicly: its size, the kinds
and shapes of L and U, both permutations and the number of entries, and, where each
diagonal entry is found, the row of its place; anything else, and :func:`pivots` returns
None (the caller then reads ``U.diagonal()``, as before).
"""

import ctypes

import numpy as np

# SuperLU's Stype_t, Dtype_t and Mtype_t (supermatrix.h)
_SLU_NC, _SLU_SC, _SLU_D, _SLU_TRLU, _SLU_TRU = 0, 3, 1, 1, 4
_NPY_DOUBLE = 12
_int_p = ctypes.POINTER(ctypes.c_int)


class _SuperMatrix(ctypes.Structure):
    _fields_ = [("Stype", ctypes.c_int), ("Dtype", ctypes.c_int), ("Mtype", ctypes.c_int),
                ("nrow", ctypes.c_int), ("ncol", ctypes.c_int), ("Store", ctypes.c_void_p)]


class _SCformat(ctypes.Structure):
    """L: supernodal columns; ``nsuper`` is the number of supernodes less one."""

    _fields_ = [("nnz", ctypes.c_int), ("nsuper", ctypes.c_int), ("nzval", ctypes.c_void_p),
                ("nzval_colptr", _int_p), ("rowind", _int_p), ("rowind_colptr", _int_p),
                ("col_to_sup", _int_p), ("sup_to_col", _int_p)]


class _NCformat(ctypes.Structure):
    _fields_ = [("nnz", ctypes.c_int), ("nzval", ctypes.c_void_p), ("rowind", _int_p),
                ("colptr", _int_p)]


class _SuperLUObject(ctypes.Structure):
    _fields_ = [("ob_refcnt", ctypes.c_ssize_t), ("ob_type", ctypes.c_void_p),
                ("m", ctypes.c_ssize_t), ("n", ctypes.c_ssize_t),
                ("L", _SuperMatrix), ("U", _SuperMatrix),
                ("perm_r", _int_p), ("perm_c", _int_p),
                ("cached_U", ctypes.c_void_p), ("cached_L", ctypes.c_void_p),
                ("py_csc_construct_func", ctypes.c_void_p), ("type", ctypes.c_int)]


def _ints(pointer, count):
    return np.ctypeslib.as_array(pointer, shape=(count,)) if count else np.zeros(0, np.intc)


def _layout_holds(lu, obj, L, U):
    """Whether the object read at ``lu``'s address is what ``lu`` shows publicly."""
    n = lu.shape[0]
    if (type(lu).__basicsize__ != ctypes.sizeof(_SuperLUObject) or obj.m != n or obj.n != n
            or obj.type != _NPY_DOUBLE or lu.shape[1] != n):
        return False
    if ((obj.L.Stype, obj.L.Dtype, obj.L.Mtype, obj.L.nrow, obj.L.ncol)
            != (_SLU_SC, _SLU_D, _SLU_TRLU, n, n)
            or (obj.U.Stype, obj.U.Dtype, obj.U.Mtype, obj.U.nrow, obj.U.ncol)
            != (_SLU_NC, _SLU_D, _SLU_TRU, n, n)):
        return False
    if L.nnz + U.nnz != lu.nnz or not 0 <= L.nsuper < max(n, 1):
        return False
    return (np.array_equal(_ints(obj.perm_r, n), lu.perm_r)
            and np.array_equal(_ints(obj.perm_c, n), lu.perm_c))


def pivots(lu):
    """The diagonal of U of a real ``scipy.sparse.linalg.SuperLU`` (``lu.U.diagonal()``),
    read in place; None where the object's layout is not the one this module knows."""
    if not (hasattr(lu, "perm_c") and lu.shape[0] == lu.shape[1]):
        return None
    obj = _SuperLUObject.from_address(id(lu))
    n = lu.shape[0]
    if not (obj.L.Store and obj.U.Store) or n == 0:
        return None if n else np.zeros(0)
    L = _SCformat.from_address(obj.L.Store)
    U = _NCformat.from_address(obj.U.Store)
    if not _layout_holds(lu, obj, L, U):
        return None
    supernodes = L.nsuper + 1
    column_start = _ints(L.nzval_colptr, n + 1).astype(np.int64)
    supernode = _ints(L.col_to_sup, n)
    first = _ints(L.sup_to_col, supernodes + 1)
    if (column_start[0] != 0 or np.any(np.diff(column_start) <= 0)
            or supernode.min() < 0 or supernode.max() != L.nsuper
            or first[0] != 0 or first[-1] != n or np.any(np.diff(first) <= 0)):
        return None
    column = np.arange(n)
    offset = column - first[supernode]
    if np.any(offset < 0) or np.any(offset >= np.diff(column_start)):
        return None
    row_start = _ints(L.rowind_colptr, n + 1).astype(np.int64)
    if row_start[0] != 0 or np.any(np.diff(row_start) < 0):
        return None
    # (j, j) is entry j - f of column j: its row in the supernode's row list must be j
    if not np.array_equal(_ints(L.rowind, int(row_start[-1]))[row_start[first[supernode]]
                                                               + offset], column):
        return None
    values = np.ctypeslib.as_array(ctypes.cast(L.nzval, ctypes.POINTER(ctypes.c_double)),
                                   shape=(int(column_start[-1]),))
    return values[column_start[:-1] + offset].copy()
