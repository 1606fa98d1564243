"""Reduced storage and its factorisations (band LDLᵀ and SuperLU) from Python and from
compiled code."""

import numpy as np
import pytest
import scipy.sparse as sp
from _scenes import QUAD_CANTILEVER

from ancf2d._jit import njit
from ancf2d.constraints import Constraints, boundary_rows
from ancf2d.constraints import eliminate as eliminate_constraints
from ancf2d.elements import get_element
from ancf2d.linalg import BANDED, SPARSE, ReducedPattern, factorize_storage, solve_storage
from ancf2d.mesh import create_rectangle
from ancf2d.model import Material, Model


@pytest.fixture(scope="module")
def clamped_plate():
    """A clamped 2432 plate: its tangent at a deformed state and the elimination."""
    model = Model(create_rectangle(1.0, 0.4, 4, 2), get_element("2432"),
                  Material(1e6, 0.3, 0.01, 1000.0))
    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
    elimination = eliminate_constraints(constraints.matrix, np.zeros(len(constraints)), model.n)
    rng = np.random.default_rng(3)
    _, data = model.kernel.tangent_data(1e-2 * rng.standard_normal(model.n))
    reduced = elimination.reduce_matrix(sp.csr_matrix(
        (data, model.kernel._indices, model.kernel._indptr), shape=(model.n, model.n)))
    return model, elimination, data, reduced.toarray()


@pytest.mark.parametrize("band_flops, kind", [(1e12, "banded"), (0.0, "csr")])
def test_both_storages_solve_the_reduced_tangent(clamped_plate, band_flops, kind):
    model, elimination, data, dense = clamped_plate
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=band_flops)
    assert pattern.kind == kind
    rhs = np.random.default_rng(0).standard_normal(pattern.size)
    x = pattern.factorize(pattern.reduce(data)).solve(rhs)
    assert np.linalg.norm(dense @ x - rhs) < 1e-10 * np.linalg.norm(rhs) * np.linalg.cond(dense)
    # the compiled entry points give the same (what a compiled step loop calls)
    factorization = pattern.factorize(pattern.reduce(data))
    storage = pattern.reduce(data)
    assert factorize_storage(pattern.kind_code, factorization.key, storage, pattern.band_rows)
    y = solve_storage(pattern.kind_code, factorization.key, storage, pattern.band_rows,
                      pattern.order, rhs)
    assert pattern.kind_code == (BANDED if kind == "banded" else SPARSE)
    assert np.allclose(x, y, rtol=1e-12, atol=0)


@pytest.mark.parametrize("band_flops", [1e12, 0.0])
def test_singular_matrix_is_reported(clamped_plate, band_flops):
    model, elimination, data, _ = clamped_plate
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=band_flops)
    with pytest.raises(np.linalg.LinAlgError):
        pattern.factorize(pattern.reduce(np.zeros_like(data)))


def test_sparse_slots_are_released(clamped_plate):
    from ancf2d import sparse_call

    model, elimination, data, _ = clamped_plate
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=0.0)
    before = len(sparse_call._SPARSE_SLOTS)
    factorization = pattern.factorize(pattern.reduce(data))
    assert len(sparse_call._SPARSE_SLOTS) == before + 1
    del factorization
    assert len(sparse_call._SPARSE_SLOTS) == before


def _clamped_and_pinned_inside_a_cell(model):
    """A clamp on the left edge and a pin at a point inside a cell, which couples the
    coordinates of the cell (a general T, not a selection)."""
    from ancf2d.constraints import point_rows

    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
    constraints.add(point_rows(model, (0.6, 0.15), "pin"), "pin")
    return eliminate_constraints(constraints.matrix, np.zeros(len(constraints)), model.n)


@pytest.mark.parametrize("support", ["clamp", "pin off the nodes"])
def test_csr_storage_is_the_reduced_matrix(clamped_plate, support):
    """The csr storage holds Tᵀ K T entry for entry: for a selection T (a clamp on nodes, whose
    triplets are already in CSR order and skip the sort) and for a general T (a pin at a point
    inside a cell couples the coordinates of the cell)."""
    model, elimination, data, dense = clamped_plate
    if support != "clamp":
        elimination = _clamped_and_pinned_inside_a_cell(model)
        dense = elimination.reduce_matrix(sp.csr_matrix(
            (data, model.kernel._indices, model.kernel._indptr),
            shape=(model.n, model.n))).toarray()
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=0.0)
    reduced = pattern.as_sparse(pattern.reduce(data))
    assert reduced.has_canonical_format
    assert np.allclose(reduced.toarray(), dense, rtol=0, atol=1e-12 * np.abs(dense).max())


@pytest.mark.parametrize("support", ["clamp", "pin off the nodes"])
def test_csr_storage_keeps_the_matrix_by_columns(clamped_plate, support):
    """Entry (i, j) of the reduced matrix lies at the pattern's place of (j, i): the storage is
    the matrix's CSC in the (symmetric) pattern's arrays, which SuperLU reads without a copy.
    Values that are not symmetric on K's pattern tell the two readings apart: the element
    loop's placement (a clamp) and the operator's sums (a pin inside a cell)."""
    model, elimination, _, _ = clamped_plate
    if support != "clamp":
        elimination = _clamped_and_pinned_inside_a_cell(model)
    data = np.random.default_rng(7).standard_normal(len(model.kernel._indices))
    dense = elimination.reduce_matrix(sp.csr_matrix(
        (data, model.kernel._indices, model.kernel._indptr), shape=(model.n, model.n))).toarray()
    assert np.abs(dense - dense.T).max() > 0.1 * np.abs(dense).max()
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=0.0)
    assert pattern.kind == "csr"
    assert pattern.scatters_directly == (support == "clamp")
    storage = pattern.reduce(data)
    by_columns = sp.csc_matrix((storage, pattern.indices, pattern.indptr),
                               shape=dense.shape).toarray()
    if support == "clamp":  # each entry placed, not summed: exactly
        assert np.array_equal(by_columns, dense)
    else:
        assert np.allclose(by_columns, dense, rtol=0, atol=1e-13 * np.abs(dense).max())
    assert np.array_equal(pattern.as_sparse(storage).toarray(), by_columns)


def _laplacian(k, shift=0.0):
    """The 5-point Laplacian on k x k points (positive definite), shifted by ``shift`` I."""
    line = sp.diags([np.full(k - 1, -1.0), np.full(k, 2.0), np.full(k - 1, -1.0)], [-1, 0, 1])
    return sp.csc_matrix(sp.kronsum(line, line) + shift * sp.eye(k * k))


@pytest.mark.parametrize("shift, positive_definite", [(0.0, True), (-0.5, False)])
def test_cholmod_backend_where_positive_definite_superlu_otherwise(monkeypatch, capfd, shift,
                                                                   positive_definite):
    pytest.importorskip("sksparse_minimal")
    from ancf2d import sparse_backends, sparse_call

    matrix = _laplacian(80, shift)  # 6400 unknowns: CHOLMOD's size under "auto"
    csr = sp.csr_matrix(matrix)
    slot_key = next(sparse_call._slot_keys)
    sparse_call._SPARSE_SLOTS[slot_key] = sparse_call._SparseSlot(csr.indptr, csr.indices,
                                                                  csr.shape[0])
    try:
        rhs = np.random.default_rng(1).standard_normal(csr.shape[0])
        for choice in ("auto", "superlu"):
            monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", choice)
            assert sparse_call._sparse_factorize(slot_key, csr.data.copy())
            used = type(sparse_call._SPARSE_SLOTS[slot_key].lu).__name__
            assert used == ("_Cholesky" if choice == "auto" and positive_definite
                            else "SuperLU")
            x = sparse_call._sparse_solve(slot_key, rhs)
            assert np.linalg.norm(matrix @ x - rhs) < 1e-10 * np.linalg.norm(rhs)
        assert sparse_backends.backend() == "superlu"  # the variable still says superlu
    finally:
        sparse_call._SPARSE_SLOTS.pop(slot_key)
    out, err = capfd.readouterr()
    assert out == ""  # CHOLMOD's "not positive definite" printf does not reach stdout


def test_small_matrices_stay_with_superlu_under_auto(monkeypatch):
    pytest.importorskip("sksparse_minimal")
    from ancf2d import sparse_backends

    monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", "auto")
    assert sparse_backends.cholesky(_laplacian(20)) is None
    monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", "cholmod")
    assert sparse_backends.cholesky(_laplacian(20)) is not None


def test_static_solve_is_the_same_with_either_sparse_backend(monkeypatch):
    pytest.importorskip("sksparse_minimal")
    from ancf2d import Scene, problem_from_scene

    scene = Scene.from_dict(QUAD_CANTILEVER)
    tips = {}
    for choice in ("cholmod", "superlu"):
        monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", choice)
        problem = problem_from_scene(scene)
        assert problem.solver._pattern.kind == "csr"
        result = problem.solve()
        tips[choice] = np.asarray(result.probes["tip"].displacement)
    assert np.allclose(tips["cholmod"], tips["superlu"], rtol=1e-9, atol=0)


@njit
def _factorize_then_solve(kind, key, storage, band_rows, order, rhs):
    """A compiled caller of the compiled entry points (as the Newton core is)."""
    if not factorize_storage(kind, key, storage, band_rows):
        return np.empty(0)
    return solve_storage(kind, key, storage, band_rows, order, rhs)


class _Broken(Exception):
    pass


@pytest.mark.parametrize("error", [_Broken, KeyboardInterrupt])
@pytest.mark.parametrize("operation", ["_sparse_factorize", "_sparse_solve"])
def test_what_the_sparse_call_raises_reaches_the_python_caller(clamped_plate, monkeypatch,
                                                               operation, error):
    """csr storage is factorised and solved from compiled code through a C callback: what the
    SuperLU (or CHOLMOD) call raises there is raised to the Python caller as it is, type and
    traceback, through compiled callers too (not printed and lost by ctypes); a singular matrix
    is a False, and the next call works."""
    from ancf2d import sparse_call

    model, elimination, data, dense = clamped_plate
    pattern = ReducedPattern(model.kernel._indptr, model.kernel._indices, elimination.T,
                             band_flops=0.0)
    factorization = pattern.factorize(pattern.reduce(data))
    rhs = np.random.default_rng(2).standard_normal(pattern.size)
    arguments = (SPARSE, factorization.key, pattern.reduce(data), 1, pattern.order, rhs)

    def broken(*args):
        raise error("raised in the callback")

    with monkeypatch.context() as patch:
        patch.setattr(sparse_call, operation, broken)
        with pytest.raises(error, match="raised in the callback") as raised:
            _factorize_then_solve(*arguments)
        assert raised.traceback[-1].name == "broken"
        with pytest.raises(error, match="raised in the callback"):
            factorization.factorize() if operation == "_sparse_factorize" else \
                factorization.solve(rhs)
    x = _factorize_then_solve(*arguments)
    assert np.linalg.norm(dense @ x - rhs) < 1e-8 * np.linalg.norm(rhs)
    singular = (SPARSE, factorization.key, np.zeros_like(arguments[2]), 1, pattern.order, rhs)
    assert _factorize_then_solve(*singular).shape == (0,)
    with pytest.raises(KeyError):  # a slot that does not exist
        factorize_storage(SPARSE, -1, arguments[2], 1)


@pytest.mark.parametrize("band_flops", [1e12, 0.0], ids=["banded", "csr"])
def test_a_selection_is_assembled_straight_into_the_storage(clamped_plate, monkeypatch,
                                                            band_flops):
    """Where T is a selection (a clamp) the element loop adds its entries straight into the
    reduced storage, through its scatter map composed with their places there: the same bits
    as the tangent's CSR data reduced by the operator, and so does ``reduce`` (before and
    after the scatter map); a T that
    couples coordinates (a pin inside a cell) keeps the operator."""
    from ancf2d import linalg
    from ancf2d.constraints import point_rows
    from ancf2d.kernel import assemble
    from ancf2d.linalg import Factorization

    model, elimination, data, _ = clamped_plate
    kernel = model.kernel
    direct = ReducedPattern(kernel._indptr, kernel._indices, elimination.T, band_flops)
    with monkeypatch.context() as patch:
        patch.setattr(linalg, "_selected_columns", lambda T: None)
        reference = ReducedPattern(kernel._indptr, kernel._indices, elimination.T, band_flops)
    assert direct.scatters_directly and not reference.scatters_directly
    assert len(direct.operator_arrays()[0]) == 0 and len(reference.operator_arrays()[0]) > 0
    u = 1e-2 * np.random.default_rng(5).standard_normal(model.n)
    _, data = kernel.tangent_data(u)
    expected = reference.reduce(data)
    assert expected.tobytes() == direct.reduce(data).tobytes()
    factorization = Factorization(direct, np.full(expected.shape, np.nan))
    arrays = kernel.element_arrays(into=factorization)
    assert arrays.tangent is factorization.storage
    assemble(arrays, u, np.zeros(model.n), True, False)
    assert factorization.storage.tobytes() == expected.tobytes()
    # the places, let go once composed with the scatter map, are found again for ``reduce``
    assert direct._entries is None
    assert direct.reduce(data).tobytes() == expected.tobytes()
    assert kernel.element_arrays(into=Factorization(reference, expected.copy())).tangent.shape \
        == (kernel.nnz,)

    constraints = Constraints(model.n)
    constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
    constraints.add(point_rows(model, (0.6, 0.15), "pin"), "pin")
    pinned = eliminate_constraints(constraints.matrix, np.zeros(len(constraints)), model.n)
    assert not ReducedPattern(kernel._indptr, kernel._indices, pinned.T,
                              band_flops).scatters_directly
