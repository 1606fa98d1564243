"""Optional faster factorisation of large reduced tangents: CHOLMOD, where it is installed.

SuperLU (scipy) is the factorisation that always works: :mod:`ancf2d.linalg` uses it in
symmetric mode for the ``csr`` storage of plane meshes. With the extra ``ancf2d[fast]``
(``pip install "ancf2d[fast]"``, the ``sksparse-minimal`` wheel: CHOLMOD with METIS, no compiler
needed) matrices of at least :data:`MIN_SIZE` unknowns are first given to CHOLMOD's supernodal
Cholesky, about twice as fast as SuperLU on the tangents of 2432 strips with 3e4-6e4 unknowns
(benchmarks/README.md). CHOLMOD needs a positive definite matrix; where the tangent is not (past
a limit point, under compression beyond buckling) it refuses, and SuperLU factorises as
before, so answers never depend on the backend, only the time does.

``ANCF2D_SPARSE_SOLVER`` picks: ``auto`` (the default: CHOLMOD where installed), ``superlu``
(always SuperLU) or ``cholmod`` (CHOLMOD at every size; SuperLU still where it refuses).
"""

import contextlib
import os
import sys

#: Smallest matrix (unknowns) given to CHOLMOD under ``auto``: below it both take milliseconds.
MIN_SIZE = 5000

_cholmod = None  # the SparseCholesky class once looked up; False when not installed


def backend():
    """The sparse backend in use: ``"cholmod"`` or ``"superlu"``."""
    choice = os.environ.get("ANCF2D_SPARSE_SOLVER", "auto").strip().lower()
    if choice == "superlu" or _cholmod_class() is None:
        return "superlu"
    return "cholmod"


def _cholmod_class():
    global _cholmod
    if _cholmod is None:
        try:
            from sksparse_minimal import SparseCholesky
        except ImportError:
            SparseCholesky = False
        _cholmod = SparseCholesky
    return _cholmod or None


@contextlib.contextmanager
def _quiet_stdout():
    """CHOLMOD prints its "not positive definite" warning with C's printf on file
    descriptor 1, which would end up in ``--json`` output: send it to /dev/null."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no file descriptor 1: nothing to protect
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        try:
            import ctypes

            ctypes.CDLL(None).fflush(None)  # C's buffer goes to /dev/null, not to stdout later
        except (OSError, AttributeError):
            pass
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


class _Cholesky:
    """CHOLMOD's factors with SuperLU's ``solve(rhs)``."""

    positive_definite = True

    def __init__(self, factor):
        self._factor = factor

    def solve(self, rhs):
        return self._factor.solve_A(rhs)


def _lower_by_columns(matrix):
    """The lower triangle (diagonal included) of a sparse matrix, in CSC: all that CHOLMOD
    reads of a symmetric matrix, without a copy of the whole."""
    import numpy as np
    import scipy.sparse as sp

    csr = sp.csr_matrix(matrix)
    n = csr.shape[0]
    rows = np.repeat(np.arange(n, dtype=csr.indices.dtype), np.diff(csr.indptr))
    keep = csr.indices <= rows
    indptr = np.zeros(n + 1, csr.indptr.dtype)
    np.cumsum(np.bincount(rows[keep], minlength=n), out=indptr[1:])
    del rows
    lower = sp.csr_matrix((csr.data[keep], csr.indices[keep], indptr), shape=csr.shape)
    return lower.tocsc()


def cholesky(matrix):
    """CHOLMOD's Cholesky factors of a symmetric sparse matrix (its lower triangle is read),
    or None where CHOLMOD is not installed or not chosen, the matrix is too small for it under
    ``auto``, or it is not positive definite (then SuperLU takes over)."""
    choice = os.environ.get("ANCF2D_SPARSE_SOLVER", "auto").strip().lower()
    if choice == "superlu" or (choice == "auto" and matrix.shape[0] < MIN_SIZE):
        return None
    factor_class = _cholmod_class()
    if factor_class is None:
        return None
    lower = _lower_by_columns(matrix)
    try:
        with _quiet_stdout():
            return _Cholesky(factor_class(lower))
    except ValueError:  # "Matrix is not positive definite!"
        return None
