"""The set-up of large meshes (issue 16): the kernel's sparsity pattern and scatter map, the
reduced pattern and its operator, the lower triangle that CHOLMOD reads, each CHOLMOD
provider, and a model that builds no scikit-fem basis for statics. Each compiled construction
is checked against the plain definition it replaces, on meshes with irregular numbering."""

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from _scenes import QUAD_CANTILEVER
from conftest import quad_strip, tri_strip

from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.linalg import ReducedPattern
from ancf2d.model import Material, Model
from ancf2d.patterns import element_pattern
from ancf2d.sparse_call import lower_by_columns

MATERIAL = Material(1e7, 0.3, 0.1, 7800.0)


def _renumbered(mesh, seed):
    """The same mesh with its nodes numbered at random (irregular patterns)."""
    order = np.random.default_rng(seed).permutation(mesh.p.shape[1])
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    cells = type(mesh)(mesh.p[:, order], inverse[mesh.t], sort_t=False)
    return cells.with_boundaries({"left": lambda x: np.isclose(x[0], 0.0)})


def _model(code, seed=0):
    family = get_element(code)
    mesh = quad_strip(2.0, 1.0, 5, 3, distort=0.2) if family.cell == "quad" else \
        tri_strip(2.0, 1.0, 5, 3, distort=0.2)
    return Model(_renumbered(mesh, seed), family, MATERIAL)


@pytest.mark.parametrize("code", ["2432", "2412", "2332", "2312"])
def test_vector_pattern_is_the_element_coupling(code):
    """indices hold, row by row in increasing order, exactly the coordinates coupled by some
    element, and scatter[e, k] is where entry k of element e's matrix lands."""
    model = _model(code, seed=3)
    elements = model.kernel._elem
    indptr, indices, scatter = element_pattern(elements, model.n_scalar)
    nel, nb = elements.shape
    coordinates = (2 * elements[:, :, None] + np.arange(2)).reshape(nel, 2 * nb)  # (a, c)
    rows = np.repeat(coordinates, 2 * nb, axis=1).ravel()
    cols = np.tile(coordinates, (1, 2 * nb)).ravel()
    coupling = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(model.n, model.n))
    coupling.sum_duplicates()
    assert np.array_equal(indptr, coupling.indptr)
    assert np.array_equal(indices, coupling.indices)
    assert indices.dtype == np.int32 and scatter.dtype == np.int32
    entry_rows = np.repeat(np.arange(model.n), np.diff(indptr))
    assert np.array_equal(entry_rows[scatter.ravel()], rows)
    assert np.array_equal(indices[scatter.ravel()], cols)


def _eliminations(model):
    """A clamp (T a selection) and a clamp with a pin inside a cell (T couples the cell)."""
    out = []
    for extra in (False, True):
        constraints = Constraints(model.n)
        constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
        if extra:
            constraints.add(point_rows(model, (1.3, 0.55), "pin"), "pin")
        out.append(eliminate(constraints.matrix, np.zeros(len(constraints)), model.n))
    return out


@pytest.mark.parametrize("code", ["2432", "2332"])
@pytest.mark.parametrize("band_flops", [1e12, 0.0])
def test_reduced_pattern_holds_the_reduced_matrix(code, band_flops):
    """Both storages hold Tᵀ K T entry for entry (the band: its lower part in the RCM order);
    the operator's terms come in increasing K position (the summation order), its indices are
    int32 and scipy's view of it shares the compiled loops' arrays. A selection T has no
    operator: the element loop assembles into the storage the same bits."""
    from ancf2d.kernel import assemble
    from ancf2d.linalg import Factorization

    model = _model(code, seed=5)
    kernel = model.kernel
    u = 1e-3 * np.random.default_rng(2).standard_normal(model.n)
    _, data = kernel.tangent_data(u)
    K = sp.csr_matrix((data, kernel._indices, kernel._indptr), shape=(model.n, model.n))
    for elimination in _eliminations(model):
        dense = (elimination.T.T @ K @ elimination.T).toarray()
        pattern = ReducedPattern(kernel._indptr, kernel._indices, elimination.T,
                                 band_flops=band_flops)
        storage = pattern.reduce(data)
        scale = np.abs(dense).max()
        if pattern.kind == "csr":
            assert np.allclose(pattern.as_sparse(storage).toarray(), dense, rtol=0,
                               atol=1e-13 * scale)
        else:
            band = storage.reshape(pattern.shape)
            permuted = dense[np.ix_(pattern.order, pattern.order)]
            lower = np.zeros_like(permuted)
            for k in range(pattern.shape[0]):
                lower += np.diag(band[k, :pattern.size - k], -k)
            assert np.allclose(lower, np.tril(permuted), rtol=0, atol=1e-13 * scale)
            assert np.count_nonzero(np.tril(permuted, -pattern.shape[0])) == 0
        op_indptr, op_indices, op_data = pattern.operator_arrays()
        assert op_indptr.dtype == op_indices.dtype == np.int32
        assert pattern.scatters_directly == elimination.is_selection
        if pattern.scatters_directly:
            assert len(op_indptr) == len(op_indices) == len(op_data) == 0
            factorization = Factorization(pattern, np.full(pattern.storage_size, np.nan))
            assemble(kernel.element_arrays(into=factorization), u, np.zeros(model.n), True,
                     False)
            assert factorization.storage.tobytes() == storage.tobytes()
            continue
        for s in range(len(op_indptr) - 1):
            terms = op_indices[op_indptr[s]:op_indptr[s + 1]]
            assert np.all(np.diff(terms) > 0)
        view = sp.csr_matrix((op_data, op_indices, op_indptr))
        assert np.shares_memory(view.indices, op_indices)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lower_by_columns_is_the_lower_triangle(seed):
    """Any CSC pattern (not symmetric, empty rows and columns): its lower triangle."""
    matrix = sp.random(40, 40, density=0.08, random_state=seed, format="csc")
    matrix.sort_indices()
    source, indices, indptr = lower_by_columns(matrix.indptr, matrix.indices)
    lower = sp.csc_matrix((matrix.data[source], indices, indptr), shape=matrix.shape)
    expected = sp.tril(matrix).tocsc()
    expected.sort_indices()
    assert np.array_equal(lower.indptr, expected.indptr)
    assert np.array_equal(lower.indices, expected.indices)
    assert np.array_equal(lower.data, expected.data)


def _laplacian(k, shift=0.0):
    line = sp.diags([np.full(k - 1, -1.0), np.full(k, 2.0), np.full(k - 1, -1.0)], [-1, 0, 1])
    return sp.csr_matrix(sp.kronsum(line, line) + shift * sp.eye(k * k))


def test_cvxopt_plan_keeps_its_analysis_and_refuses_indefinite_matrices(monkeypatch, capfd):
    """cvxopt's CHOLMOD: the symbolic analysis is made once per plan and reused for new
    values; an indefinite matrix is refused (None: SuperLU takes over), also when the user
    has asked cvxopt for its LDLᵀ of any sign, and cvxopt's options are left as they were."""
    cholmod = pytest.importorskip("cvxopt.cholmod")
    from ancf2d.sparse_backends import CholeskyPlan

    monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", "cvxopt")
    matrix = _laplacian(30)
    plan = CholeskyPlan(matrix.indptr, matrix.indices, matrix.shape[0])
    assert plan.provider == "cvxopt"
    rhs = np.random.default_rng(4).standard_normal(matrix.shape[0])
    x = plan.factor(matrix.data).solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) < 1e-13 * np.linalg.norm(rhs)
    analysis = plan._symbolic
    scaled = 3.0 * matrix
    y = plan.factor(scaled.data).solve(rhs)
    assert plan._symbolic is analysis
    assert np.linalg.norm(scaled @ y - rhs) < 1e-13 * np.linalg.norm(rhs)
    monkeypatch.setitem(cholmod.options, "supernodal", 0)
    indefinite = _laplacian(30, shift=-0.5)
    assert plan.factor(indefinite.data) is None
    assert cholmod.options == {"supernodal": 0}
    out, _ = capfd.readouterr()
    assert out == ""


@pytest.mark.parametrize("provider", ["cvxopt", "sksparse-minimal"])
def test_static_answer_is_the_same_with_each_cholmod_provider(monkeypatch, provider):
    pytest.importorskip("cvxopt" if provider == "cvxopt" else "sksparse_minimal")
    from ancf2d import Scene, problem_from_scene
    from ancf2d.sparse_backends import CholeskyPlan

    factored = []
    original = CholeskyPlan.factor

    def factor(self, data):
        factors = original(self, data)
        factored.append((self.provider, factors is not None))
        return factors

    monkeypatch.setattr(CholeskyPlan, "factor", factor)
    scene = Scene.from_dict(QUAD_CANTILEVER)
    tips = {}
    for choice in (provider, "superlu"):
        monkeypatch.setenv("ANCF2D_SPARSE_SOLVER", choice)
        factored.clear()
        result = problem_from_scene(scene).solve()
        if choice == "superlu":
            assert factored == []
        else:  # every factorisation by CHOLMOD (the tangent is positive definite)
            assert factored and all(item == (provider, True) for item in factored)
        tips[choice] = np.asarray(result.probes["tip"].displacement)
    assert np.allclose(tips[provider], tips["superlu"], rtol=1e-9, atol=0)


def test_statics_build_no_basis_and_the_basis_is_the_same_when_asked():
    """A static run with point loads never builds the scikit-fem basis (its values at every
    point are the largest set-up arrays); asked for, it is scikit-fem's CellBasis, numbered as
    the model, and the kernel built in blocks of elements is the same as in one."""
    from ancf2d import Scene, problem_from_scene
    from ancf2d import model as model_module

    scene = (Scene.from_dict(QUAD_CANTILEVER).replace("mesh.rectangle.nx", 8)
             .replace("mesh.rectangle.ny", 2))
    problem = problem_from_scene(scene)
    problem.solve()
    model = problem.model
    assert "basis" not in model.__dict__
    reference = skfem.CellBasis(model.mesh, model.family.make_scalar(),
                                intorder=model.family.intorder)
    assert np.array_equal(model.basis.element_dofs, reference.element_dofs)
    assert np.array_equal(model.basis.dx, reference.dx)
    gradients = np.stack([np.stack([b[0].grad[0], b[0].grad[1]], axis=-1)
                          for b in reference.basis], axis=-1)
    assert np.array_equal(model.kernel._d, gradients)
    blocked = model_module._BLOCK
    try:
        model_module._BLOCK = 3
        again = Model(model.mesh, model.family, model.material)
    finally:
        model_module._BLOCK = blocked
    assert np.array_equal(again.kernel._d, model.kernel._d)
    assert np.array_equal(again.kernel._w, model.kernel._w)
