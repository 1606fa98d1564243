"""Optional faster factorisation of large reduced tangents: CHOLMOD, where it is installed.

SuperLU (scipy) is the factorisation that always works: :mod:`ancf2d.sparse_call` uses it in
symmetric mode for the ``csr`` storage of plane meshes (:mod:`ancf2d.linalg`). With the extra
``ancf2d[fast]`` (``pip install "ancf2d[fast]"``, wheels, no compiler needed) matrices of at
least :data:`MIN_SIZE` unknowns are first given to CHOLMOD's supernodal Cholesky. Two wheels
carry CHOLMOD, used in this order where installed (:data:`PROVIDERS`):

* ``cvxopt`` (CHOLMOD with AMD ordering and OpenBLAS): the symbolic analysis (ordering,
  elimination tree, supernodes) is done once per pattern (:class:`CholeskyPlan`) and only the
  numeric factorisation is repeated; about 3-5x faster than SuperLU on the tangents of 2432
  strips with 6e4 unknowns (benchmarks/README.md);
* ``sksparse-minimal`` (CHOLMOD with METIS and the reference BLAS): analysis and factorisation
  in every call, about twice as fast as SuperLU there.

CHOLMOD needs a positive definite matrix; where the tangent is not (past a limit point, under
compression beyond buckling) it refuses, and SuperLU factorises as before, so answers never
depend on the backend, only the time (and the last digits) do.

``ANCF2D_SPARSE_SOLVER`` picks: ``auto`` (the default: CHOLMOD where installed), ``superlu``
(always SuperLU), ``cholmod`` (CHOLMOD at every size; SuperLU still where it refuses), or a
provider by name, ``cvxopt`` or ``sksparse-minimal`` (that one at every size, for comparisons).
"""

import contextlib
import os
import sys

#: Smallest matrix (unknowns) given to CHOLMOD under ``auto``: below it both take milliseconds.
MIN_SIZE = 5000
#: The Python packages that carry CHOLMOD, in the order they are tried.
PROVIDERS = ("cvxopt", "sksparse-minimal")

_modules = {}  # provider -> its imported module, or False when not installed


def _installed(provider):
    if provider not in _modules:
        try:
            if provider == "cvxopt":
                import cvxopt.cholmod as module
            else:
                import sksparse_minimal as module
        except ImportError:
            module = False
        _modules[provider] = module
    return _modules[provider] or None


def _choice():
    """(the CHOLMOD provider chosen, or None for SuperLU alone; whether at every size)."""
    choice = os.environ.get("ANCF2D_SPARSE_SOLVER", "auto").strip().lower()
    if choice == "superlu":
        return None, False
    if choice in PROVIDERS:
        return (choice if _installed(choice) else None), True
    installed = [name for name in PROVIDERS if _installed(name)]
    return (installed[0] if installed else None), choice == "cholmod"


def backend():
    """The sparse backend in use: ``"cholmod"`` or ``"superlu"``."""
    return "superlu" if _choice()[0] is None else "cholmod"


def provider():
    """The CHOLMOD provider in use (one of :data:`PROVIDERS`), or None."""
    return _choice()[0]


def wanted(size):
    """Whether a matrix of ``size`` unknowns goes to CHOLMOD first (installed and chosen)."""
    name, every_size = _choice()
    return name is not None and (every_size or size >= MIN_SIZE)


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
    """CHOLMOD's factors (of either provider) with SuperLU's ``solve(rhs)``."""

    positive_definite = True

    def __init__(self, solve):
        self.solve = solve


def _cvxopt_solve(factor, rhs):
    """x with A x = rhs for cvxopt's CHOLMOD factors of A."""
    import numpy as np
    from cvxopt import matrix

    x = matrix(np.asarray(rhs, dtype=float))
    _installed("cvxopt").solve(factor, x)
    return np.array(x, dtype=float).ravel()


@contextlib.contextmanager
def _cvxopt_options():
    """cvxopt's CHOLMOD with its defaults for the duration: a supernodal L Lᵀ, which refuses
    a matrix that is not positive definite (a user's ``options['supernodal'] = 0`` would give
    an LDLᵀ of any sign, and a wrong stability count)."""
    options = _installed("cvxopt").options
    saved = dict(options)
    options.clear()
    options["supernodal"] = 2
    try:
        yield
    finally:
        options.clear()
        options.update(saved)


class CholeskyPlan:
    """CHOLMOD for the matrices of one CSC pattern (n x n, rows in increasing order in each
    column: the ``csr`` storage of :class:`ancf2d.linalg.ReducedPattern`, whose values are by
    columns): the map to the lower triangle that CHOLMOD reads
    (:func:`ancf2d.sparse_call.lower_by_columns`) and, with cvxopt, the symbolic analysis, made
    once; :meth:`factor` then gathers the values of each matrix."""

    def __init__(self, indptr, indices, size):
        from .sparse_call import lower_by_columns

        self.provider = provider()
        self.size = size
        self.source, self.lower_indices, self.lower_indptr = lower_by_columns(indptr, indices)
        self._matrix = self._symbolic = None

    def factor(self, data):
        """CHOLMOD's factors of the matrix whose CSC data is ``data`` (positive definite),
        with ``solve(rhs)``; None where it is not positive definite."""
        if self.provider == "cvxopt":
            return self._cvxopt_factor(data)
        import scipy.sparse as sp

        matrix = sp.csc_matrix((data[self.source], self.lower_indices, self.lower_indptr),
                               shape=(self.size, self.size))
        try:
            with _quiet_stdout():
                return _Cholesky(_installed("sksparse-minimal").SparseCholesky(matrix).solve_A)
        except ValueError:  # "Matrix is not positive definite!"
            return None

    def _cvxopt_factor(self, data):
        """The values are gathered into cvxopt's matrix in one expression, and the triangle's
        rows dropped once it holds them: no copy outlives its use into the numeric
        factorisation, which sets the peak memory of a large solve."""
        import numpy as np
        from cvxopt import matrix, spmatrix

        cholmod = _installed("cvxopt")
        with _cvxopt_options():
            if self._matrix is None:  # rows sorted in each column: the values stay in order
                self._matrix = spmatrix(
                    matrix(data[self.source]), matrix(self.lower_indices.astype(int)),
                    matrix(np.repeat(np.arange(self.size), np.diff(self.lower_indptr))),
                    (self.size, self.size))
                self.lower_indices = None  # in the matrix now
                self._symbolic = cholmod.symbolic(self._matrix, uplo="L")
            else:
                self._matrix.V = matrix(data[self.source])
            try:
                with _quiet_stdout():
                    cholmod.numeric(self._matrix, self._symbolic)
            except ArithmeticError:  # not positive definite
                return None
        factor = self._symbolic  # valid until this plan factorises again
        return _Cholesky(lambda rhs: _cvxopt_solve(factor, rhs))


def cholesky(matrix):
    """CHOLMOD's Cholesky factors of a symmetric sparse matrix (its lower triangle is read),
    or None where CHOLMOD is not installed or not chosen, the matrix is too small for it under
    ``auto``, or it is not positive definite (then SuperLU takes over)."""
    if not wanted(matrix.shape[0]):
        return None
    import scipy.sparse as sp

    csc = sp.csc_matrix(matrix)
    csc.sort_indices()
    return CholeskyPlan(csc.indptr, csc.indices, csc.shape[0]).factor(csc.data)
