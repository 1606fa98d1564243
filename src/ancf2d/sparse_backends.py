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


def wanted(size):
    """Whether a matrix of ``size`` unknowns goes to CHOLMOD first (installed and chosen)."""
    choice = os.environ.get("ANCF2D_SPARSE_SOLVER", "auto").strip().lower()
    if choice == "superlu" or (choice == "auto" and size < MIN_SIZE):
        return False
    return _cholmod_class() is not None


def factor(size, data, lower):
    """CHOLMOD's Cholesky factors of the symmetric matrix whose CSR data is ``data``, with
    ``lower`` from :func:`ancf2d.linalg.lower_by_columns` of its pattern; None where it is not
    positive definite (then SuperLU takes over)."""
    import scipy.sparse as sp

    source, lower_indices, lower_indptr = lower
    matrix = sp.csc_matrix((data[source], lower_indices, lower_indptr), shape=(size, size))
    try:
        with _quiet_stdout():
            return _Cholesky(_cholmod_class()(matrix))
    except ValueError:  # "Matrix is not positive definite!"
        return None


def cholesky(matrix):
    """CHOLMOD's Cholesky factors of a symmetric sparse matrix (its lower triangle is read),
    or None where CHOLMOD is not installed or not chosen, the matrix is too small for it under
    ``auto``, or it is not positive definite (then SuperLU takes over)."""
    if not wanted(matrix.shape[0]):
        return None
    import scipy.sparse as sp

    from .linalg import lower_by_columns

    csr = sp.csr_matrix(matrix)
    return factor(csr.shape[0], csr.data, lower_by_columns(csr.indptr, csr.indices))
