"""SuperLU's pivots read in its own storage (:mod:`ancf2d.superlu_pivots`) are ``U.diagonal()``,
and the stability count uses them without converting the factors."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ancf2d import linalg, sparse_call, superlu_pivots
from ancf2d.superlu_pivots import pivots

SYMMETRIC = {"diag_pivot_thresh": 0.0, "options": {"SymmetricMode": True}}


def grid_laplacian(nx, ny, shift):
    """The 5-point Laplacian of an nx x ny grid less ``shift``: indefinite for a shift above
    its smallest eigenvalue, with supernodes of several columns in its factors."""
    def path(k):
        return sp.diags([-np.ones(k - 1), 2 * np.ones(k), -np.ones(k - 1)], [-1, 0, 1])
    laplacian = sp.kron(path(ny), sp.eye(nx)) + sp.kron(sp.eye(ny), path(nx))
    return sp.csc_matrix(laplacian - shift * sp.eye(nx * ny))


def random_symmetric(n, seed):
    rng = np.random.default_rng(seed)
    a = sp.random(n, n, density=min(1.0, 6.0 / n), random_state=rng)
    return sp.csc_matrix(a + a.T + sp.diags(3.0 * rng.standard_normal(n)))


@pytest.mark.parametrize("matrix", [grid_laplacian(30, 20, 0.0), grid_laplacian(30, 20, 1.3),
                                    random_symmetric(1, 0), random_symmetric(7, 1),
                                    random_symmetric(500, 2)],
                         ids=["definite grid", "indefinite grid", "1x1", "7x7", "500x500"])
@pytest.mark.parametrize("permc_spec", ["MMD_AT_PLUS_A", "COLAMD", "NATURAL"])
@pytest.mark.parametrize("symmetric", [True, False], ids=["symmetric mode", "partial pivoting"])
def test_pivots_are_the_diagonal_of_u(matrix, permc_spec, symmetric):
    lu = spla.splu(matrix, permc_spec=permc_spec, **(SYMMETRIC if symmetric else {}))
    diagonal = pivots(lu)
    assert diagonal is not None  # the layout of this scipy is the one the module reads
    assert np.array_equal(diagonal, lu.U.diagonal())


def test_pivots_of_an_indefinite_grid_count_its_negative_eigenvalues():
    matrix = grid_laplacian(30, 20, 1.3)
    lu = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", **SYMMETRIC)
    assert np.array_equal(lu.perm_r, lu.perm_c)
    negative = np.count_nonzero(np.linalg.eigvalsh(matrix.toarray()) < 0.0)
    assert negative > 1
    assert np.count_nonzero(pivots(lu) < 0.0) == negative


def test_pivots_refuse_what_is_not_a_superlu_object():
    assert pivots(object()) is None
    assert pivots(np.eye(3)) is None


def test_the_stability_count_reads_the_pivots_in_place(monkeypatch):
    """The count of a csr factorisation (SuperLU: CHOLMOD left out) comes from the pivots
    read in place, without the conversion of L and U; where they cannot be read it falls back
    to ``U.diagonal()`` with the same count."""
    monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", "superlu")
    matrix = sp.csr_matrix(grid_laplacian(30, 20, 1.3))
    expected = np.count_nonzero(np.linalg.eigvalsh(matrix.toarray()) < 0.0)
    pattern = linalg.ReducedPattern(matrix.indptr, matrix.indices, sp.eye(matrix.shape[0]),
                                    band_flops=0.0)
    assert pattern.kind == "csr"
    storage = pattern.reduce(matrix.data)
    factors = pattern.factorize(storage)
    lu = sparse_call._SPARSE_SLOTS[factors.key].lu
    converted = superlu_pivots._SuperLUObject.from_address(id(lu))  # its cache of L and U
    assert factors.negative_pivots() == expected
    assert not converted.cached_U and not converted.cached_L
    monkeypatch.setattr(sparse_call, "superlu_pivots", lambda lu: None)
    assert factors.negative_pivots() == expected
    assert converted.cached_U and converted.cached_L
