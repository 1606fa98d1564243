"""SuperLU (or CHOLMOD) factors of ``csr`` storage, called from compiled code.

The ``csr`` storage of :class:`ancf2d.linalg.ReducedPattern` is factorised by SuperLU (or
CHOLMOD, :mod:`.sparse_backends`) into a slot of ``_SPARSE_SLOTS`` that a
:class:`~ancf2d.linalg.Factorization` owns (:func:`open_slot`) and releases with it. The
compiled :func:`~ancf2d.linalg.factorize_storage` and :func:`~ancf2d.linalg.solve_storage`
reach it through a C callback (:func:`_sparse_call`, a ctypes function registered with LLVM
under one symbol name, so the compiled code that calls it is cached like any other): only
integers cross (the operation, the slot, the arrays' addresses and length); a singular matrix
is a status, and what the call raises is raised in the compiled caller (:func:`call_sparse`).
Unlike numba's object-mode blocks, which compile at their first call in every process and
start numba's whole compiler (~50 MB, 0.3-1 s), a process that loads cached code compiles
nothing. The call costs a few microseconds, negligible beside a sparse factorisation.
"""

import ctypes
import itertools
import threading
import traceback
import weakref

import numpy as np
import scipy.sparse as sp
from llvmlite import binding as ll
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from ._jit import njit
from .superlu_pivots import pivots as superlu_pivots


class _SparseSlot:
    """Where the SuperLU (or CHOLMOD) factors of one :class:`~ancf2d.linalg.Factorization` of
    ``csr`` storage are kept, with CHOLMOD's plan for the pattern
    (:class:`.sparse_backends.CholeskyPlan`, made at its first use)."""

    def __init__(self, indptr, indices, size):
        self.indptr, self.indices, self.size = indptr, indices, size
        self.lu = None
        self.plan = None


_SPARSE_SLOTS = {}
_slot_keys = itertools.count(1)


def open_slot(owner, indptr, indices, size):
    """A new slot for the factors of ``owner``'s matrix (the ``csr`` storage of the pattern
    ``indptr``, ``indices``, ``size`` x ``size``), released with ``owner``: its key."""
    key = next(_slot_keys)
    _SPARSE_SLOTS[key] = _SparseSlot(indptr, indices, size)
    weakref.finalize(owner, _SPARSE_SLOTS.pop, key, None)
    return key


@njit(cache=True)
def _lower_by_columns(indptr, indices, lower_indptr, source):
    """The entries (i, j), i >= j, of a CSC pattern (rows in increasing order in each column:
    the tail of each column): counted into ``lower_indptr[j + 1]`` where ``source`` is empty,
    else their places into ``source`` (``lower_indptr`` then the column starts)."""
    place = source.shape[0] > 0
    for j in range(len(indptr) - 1):
        start = indptr[j + 1]
        while start > indptr[j] and indices[start - 1] >= j:
            start -= 1
        if place:
            for p in range(start, indptr[j + 1]):
                source[lower_indptr[j] + p - start] = p
        else:
            lower_indptr[j + 1] = indptr[j + 1] - start


def lower_by_columns(indptr, indices):
    """Where the lower triangle (diagonal included) of a CSC matrix (rows in increasing order
    in each column; the ``csr`` storage of :class:`~ancf2d.linalg.ReducedPattern` keeps its
    values so) sits in its data: (source, lower_indices, lower_indptr) with
    ``csc_matrix((data[source], lower_indices, lower_indptr))`` that triangle (all that CHOLMOD
    reads of a symmetric matrix), int32 where it fits. Built once per pattern, so that each
    factorisation only gathers its values; no temporaries beyond the result."""
    n = len(indptr) - 1
    index = np.int32 if len(indices) < 2**31 else np.int64
    indptr = np.ascontiguousarray(indptr, np.int64)
    indices = np.ascontiguousarray(indices, index)
    lower_indptr = np.zeros(n + 1, np.int64)
    _lower_by_columns(indptr, indices, lower_indptr, np.empty(0, index))
    np.cumsum(lower_indptr, out=lower_indptr)
    source = np.empty(lower_indptr[-1], index)
    _lower_by_columns(indptr, indices, lower_indptr, source)
    return source, indices[source], lower_indptr.astype(index)


def _sparse_factorize(key, data):
    """SuperLU of the csr storage ``data`` into slot ``key`` (CHOLMOD first where it is
    installed and the matrix positive definite, :mod:`.sparse_backends`); False where the
    matrix is singular (a zero pivot)."""
    import scipy.sparse.linalg as spla

    from . import sparse_backends

    slot = _SPARSE_SLOTS[key]
    slot.lu = None  # the old factors go before the new ones are made, not after
    if sparse_backends.wanted(slot.size):
        if slot.plan is None or slot.plan.provider != sparse_backends.provider():
            slot.plan = sparse_backends.CholeskyPlan(slot.indptr, slot.indices, slot.size)
        slot.lu = slot.plan.factor(data)
        if slot.lu is not None:
            return True
    # the storage keeps the matrix by columns: SuperLU reads it in place
    matrix = sp.csc_matrix((data, slot.indices, slot.indptr), shape=(slot.size, slot.size))
    try:
        slot.lu = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})
    except RuntimeError:  # a zero pivot
        slot.lu = None
        return False
    return True


def _sparse_solve(key, rhs):
    """The solution of a system with the factors of slot ``key``."""
    return _SPARSE_SLOTS[key].lu.solve(rhs)


def negative_pivots(key, storage):
    """Negative pivots of the factors in slot ``key`` of the csr storage ``storage``: the
    negative entries of the diagonal of SuperLU's U, where the pivoting is diagonal (row and
    column permutations equal); where SuperLU had to pivot off the diagonal, the count is
    taken from the eigenvalues of the dense matrix instead. A CHOLMOD factorisation
    (:mod:`.sparse_backends`) exists only for a positive definite matrix: none."""
    slot = _SPARSE_SLOTS[key]
    lu = slot.lu
    if getattr(lu, "positive_definite", False):  # CHOLMOD factorises only these
        return 0
    if np.array_equal(lu.perm_r, lu.perm_c):
        diagonal = superlu_pivots(lu)  # in SuperLU's storage: no copy of L and U (150 MB at 6e4)
        return int(np.count_nonzero((lu.U.diagonal() if diagonal is None else diagonal) < 0.0))
    matrix = sp.csc_matrix((storage, slot.indices, slot.indptr), shape=(slot.size, slot.size))
    return int(np.count_nonzero(np.linalg.eigvalsh(matrix.toarray()) < 0.0))


def import_sparse_backends():
    """Import SuperLU (scipy.sparse.linalg, ~50 ms) and the CHOLMOD providers that
    :mod:`.sparse_backends` chooses from, as a ``csr`` pattern is built: set-up time, not the
    first factorisation's."""
    import scipy.sparse.linalg  # noqa: F401

    from . import sparse_backends

    sparse_backends.provider()


FACTORIZE, SOLVE = 0, 1
_SYMBOL = "ancf2d_sparse_call"  # the name under which compiled code calls the callback
_CALL_TYPE = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_int64,
                              ctypes.c_int64, ctypes.c_int64)
_pending = threading.local()  # the exception a callback raised, until compiled code raises it


def _array_at(address, size):
    """The ``size`` float64 at ``address`` (an array of compiled code) as a NumPy array."""
    if size == 0:
        return np.empty(0)
    return np.frombuffer((ctypes.c_double * size).from_address(address), np.float64)


def _sparse_operation(operation, key, source, size, target):
    data = _array_at(source, size)
    if operation == FACTORIZE:
        return 1 if _sparse_factorize(key, data) else 0
    _array_at(target, size)[:] = _sparse_solve(key, data)
    return 1


def _sparse_call(operation, key, source, size, target):
    """The callback that compiled code calls for ``csr`` storage (through :func:`call_sparse`):
    factorise the ``size`` values at address ``source`` into slot ``key`` (``FACTORIZE``), or
    solve for the right-hand side at ``source`` into ``target`` (``SOLVE``). Returns 1, 0 where
    the matrix is singular, or, where the call raised, the address of the exception, kept
    here until the compiled caller raises it."""
    try:
        return _sparse_operation(operation, key, source, size, target)
    except BaseException as error:  # noqa: BLE001 - a KeyboardInterrupt too: raised by the caller
        # the frames of the traceback hold views of compiled code's arrays, freed later
        traceback.clear_frames(error.__traceback__)
        _pending.error = error
        return id(error)


# one callback per process, kept for the process's lifetime (a reload of this module keeps it)
_CALLBACK = globals().get("_CALLBACK") or _CALL_TYPE(_sparse_call)
ll.add_symbol(_SYMBOL, ctypes.cast(_CALLBACK, ctypes.c_void_p).value)


@intrinsic
def call_sparse(typingctx, operation, key, source, target):
    """``_sparse_call(operation, key, source.data, source.size, target.data)`` from compiled
    code, through the symbol :data:`_SYMBOL`: True where it succeeded, False where the matrix
    is singular; an exception the callback raised is raised in the compiled caller, as an
    object-mode block would (numba's status "Python exception set").

    Its code is compiled into its callers, whose cache entries numba keys by their own source
    files: after a change here, clear the cache (``*.nbi``, ``*.nbc``)."""
    if not (isinstance(source, types.Array) and isinstance(target, types.Array)):
        return None
    signature = types.boolean(types.int64, types.int64, source, target)

    def codegen(context, builder, signature, args):
        word = ir.IntType(64)
        function = cgutils.get_or_insert_function(builder.module,
                                                  ir.FunctionType(word, [word] * 5), _SYMBOL)
        arrays = [context.make_array(kind)(context, builder, value)
                  for kind, value in zip(signature.args[2:], args[2:], strict=True)]
        status = builder.call(function, [args[0], args[1],
                                          builder.ptrtoint(arrays[0].data, word),
                                          arrays[0].nitems,
                                          builder.ptrtoint(arrays[1].data, word)])
        with builder.if_then(builder.icmp_unsigned(">", status, word(1)), likely=False):
            pyapi = context.get_python_api(builder)
            gil = pyapi.gil_ensure()
            error = builder.inttoptr(status, pyapi.pyobj)
            kind = pyapi.object_type(error)
            pyapi.err_set_object(kind, error)
            pyapi.decref(kind)
            pyapi.gil_release(gil)
            context.call_conv.return_exc(builder)
        return builder.icmp_unsigned("==", status, word(1))

    return signature, codegen
