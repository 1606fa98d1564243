"""The sparsity patterns of :mod:`ancf2d.patterns` (through ElasticKernel and ReducedPattern)
against dense brute-force constructions of the same facts, on small meshes with irregular
numbering, selections and not, and both storages: the kernel's pattern is the structure of
the sum of the element couplings and its scatter map places each element entry at its (row,
column); the reduced pattern is the structure of |T|ᵀ |K| |T|, numbered by scipy's reverse
Cuthill-McKee on it; the band is the largest distance from the diagonal in that numbering;
the operator's rows hold, for each storage entry, the products T[a, i] T[b, j] of the entries
p = (a, b) of K that reach it in increasing p; a selection's places are the storage entry of
each entry of K."""

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import quad_strip, tri_strip
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.linalg import ReducedPattern
from ancf2d.mesh import load_mesh
from ancf2d.model import Material, Model
from ancf2d.patterns import element_pattern

MATERIAL = Material(1e7, 0.3, 0.1, 7800.0)


def _renumbered(mesh, seed):
    """The same mesh with its nodes numbered at random (irregular patterns)."""
    order = np.random.default_rng(seed).permutation(mesh.p.shape[1])
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return type(mesh)(mesh.p[:, order], inverse[mesh.t], sort_t=False).with_boundaries(
        {"left": lambda x: np.isclose(x[0], 0.0)})


def _beam():
    from ancf2d.problem import build_model
    from ancf2d.scene import Scene

    return build_model(Scene.from_dict({
        "mesh": {"element": "1222", "line": {"length": 1.0, "n": 7, "height": 0.1}},
        "material": {"E": 1e6, "nu": 0.3, "thickness": 0.1}, "analysis": {"type": "static"}}))


MODELS = {
    "2432": lambda: Model(_renumbered(quad_strip(2.0, 1.0, 4, 2, 0.2), 1),
                          get_element("2432"), MATERIAL),
    "2412": lambda: Model(_renumbered(quad_strip(2.0, 1.0, 3, 2, 0.2), 2),
                          get_element("2412"), MATERIAL),
    "2332": lambda: Model(_renumbered(tri_strip(2.0, 1.0, 3, 2, 0.2), 3),
                          get_element("2332"), MATERIAL),
    "2312 gmsh": lambda: Model(load_mesh("meshes/cantilever_tri_8x2.msh"),
                               get_element("2312"), MATERIAL),
    "1222": _beam,
}


def _eliminations(model):
    """T of: a clamp (a selection), the same numbered out of order (a selection), twice the
    clamp (not a selection: its entries are 2) and a clamp with a pin inside a cell (T
    couples the cell's coordinates)."""
    def clamped(extra):
        constraints = Constraints(model.n)
        constraints.add(boundary_rows(model, "left", "clamp"), "clamp")
        if extra:
            lo, hi = model.mesh.p.min(axis=1), model.mesh.p.max(axis=1)
            inside = lo + [0.53, 0.41][:len(lo)] * (hi - lo)  # (a beam's mesh: x alone)
            constraints.add(point_rows(model, (inside[0], inside[1] if len(lo) > 1 else 0.0),
                                       "pin"), "pin")
        return sp.csr_matrix(eliminate(constraints.matrix, np.zeros(len(constraints)),
                                       model.n).T)

    clamp = clamped(False)
    shuffled = sp.csr_matrix(clamp[:, np.random.default_rng(0).permutation(clamp.shape[1])])
    return {"clamp": clamp, "shuffled": shuffled, "scaled": sp.csr_matrix(2.0 * clamp),
            "pin": clamped(True)}


def _dense_coupling(elements, n):
    """Which coordinates share an element (dense, n x n), and each element entry's (row,
    column) in the row-major order (a, c), (b, d) of the element matrix."""
    nel, nb = elements.shape
    coordinates = (2 * elements[:, :, None] + np.arange(2)).reshape(nel, 2 * nb)
    rows = np.repeat(coordinates, 2 * nb, axis=1)
    columns = np.tile(coordinates, (1, 2 * nb))
    coupled = np.zeros((n, n), bool)
    coupled[rows, columns] = True
    return coupled, rows, columns


def _csr_of_dense(structure):
    """CSR (indptr, indices) of a dense structure, rows in increasing column order."""
    rows, columns = np.nonzero(structure)
    return np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=len(structure)))]), \
        columns


@pytest.mark.parametrize("name", list(MODELS))
def test_element_pattern_is_the_element_coupling(name):
    model = MODELS[name]()
    elements = model.kernel._elem
    indptr, indices, scatter = element_pattern(elements, model.n_scalar)
    coupled, rows, columns = _dense_coupling(elements, model.n)
    expected_indptr, expected_indices = _csr_of_dense(coupled)
    assert indptr.dtype == np.int64 and indices.dtype == scatter.dtype == np.int32
    assert np.array_equal(indptr, expected_indptr)
    assert np.array_equal(indices, expected_indices)
    entry_rows = np.repeat(np.arange(model.n), np.diff(indptr))
    assert scatter.shape == rows.shape
    assert np.array_equal(entry_rows[scatter], rows)
    assert np.array_equal(indices[scatter], columns)


def _reference_terms(k_indptr, k_indices, T, places):
    """The operator's rows by brute force: every term (s, p, T[a, i] T[b, j]) over the
    entries p = (a, b) of K and the entries of T's rows a and b, with ``places[(i, j)]`` the
    storage entry of (i, j) (absent: not stored), sorted by (s, p)."""
    T = T.tocsr()
    terms = []
    for a in range(len(k_indptr) - 1):
        for p in range(k_indptr[a], k_indptr[a + 1]):
            b = k_indices[p]
            for qa in range(T.indptr[a], T.indptr[a + 1]):
                for qb in range(T.indptr[b], T.indptr[b + 1]):
                    s = places.get((T.indices[qa], T.indices[qb]))
                    if s is not None:
                        terms.append((s, p, T.data[qa] * T.data[qb]))
    terms.sort(key=lambda term: term[:2])
    return terms


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("band_flops", [1e12, 0.0])
def test_reduced_pattern_is_the_brute_force_one(name, band_flops):
    model = MODELS[name]()
    kernel = model.kernel
    k_indptr, k_indices = kernel._indptr, kernel._indices
    K = sp.csr_matrix((np.ones(len(k_indices)), k_indices, k_indptr), shape=(model.n,) * 2)
    data = np.random.default_rng(1).standard_normal(len(k_indices))
    for label, T in _eliminations(model).items():
        pattern = ReducedPattern(k_indptr, k_indices, T, band_flops)
        m = T.shape[1]
        structure = (abs(T).T @ K @ abs(T)).toarray() != 0
        reduced_indptr, reduced_indices = _csr_of_dense(structure)
        order = reverse_cuthill_mckee(sp.csr_matrix(structure), symmetric_mode=True)
        position = np.empty(m, int)
        position[order] = np.arange(m)
        i, j = np.nonzero(structure)
        band = int(np.abs(position[i] - position[j]).max())
        assert pattern.kind == ("banded" if m * band * band <= band_flops else "csr"), label
        if pattern.kind == "banded":
            assert np.array_equal(pattern.order, order) and pattern.band == band
            # (i, j) at [pi - pj, pj] of the lower band, none above the diagonal
            kept = position[i] >= position[j]
            places = dict(zip(zip(i[kept], j[kept], strict=True),
                              (position[i] - position[j])[kept] * m + position[j][kept],
                              strict=True))
        else:
            assert np.array_equal(pattern.indptr, reduced_indptr)
            assert np.array_equal(pattern.indices, reduced_indices)
            assert pattern.indptr.dtype == np.int64 and pattern.indices.dtype == np.int32
            # by columns: (i, j) at the place of (j, i) in the pattern (i, j sorted by rows)
            places = dict(zip(zip(j, i, strict=True), range(len(i)), strict=True))
        terms = _reference_terms(k_indptr, k_indices, T, places)
        storage = np.zeros(pattern.storage_size)
        for s, p, factor in terms:  # the sums in increasing p
            storage[s] += factor * data[p]
        dense = (T.T @ sp.csr_matrix((data, k_indices, k_indptr)) @ T).toarray()
        if pattern.kind == "banded":
            band_rows = storage.reshape(pattern.shape)
            permuted = dense[np.ix_(order, order)]
            for k in range(pattern.shape[0]):
                assert np.allclose(band_rows[k, :m - k], np.diag(permuted, -k), rtol=0,
                                   atol=1e-12 * np.abs(dense).max())
        else:
            assert np.allclose(pattern.as_sparse(storage).toarray(), dense, rtol=0,
                               atol=1e-12 * np.abs(dense).max())
        reduced = pattern.reduce(data)
        assert reduced.tobytes() == storage.tobytes(), label  # the same sums, the same bits
        assert pattern.scatters_directly == (label in ("clamp", "shuffled")), label
        if pattern.scatters_directly:
            entries = pattern._places()
            expected = np.full(len(k_indices) + 1, -1)
            for s, p, _ in terms:
                expected[p] = s
            assert entries.dtype == np.int32 and np.array_equal(entries, expected)
            assert np.array_equal(pattern.element_scatter(kernel._scatter),
                                  expected[kernel._scatter])
            assert np.array_equal(pattern._places(), expected)  # found again, after that
            continue
        op_indptr, op_indices, op_data = pattern.operator_arrays()
        assert op_indptr.dtype == op_indices.dtype == np.int32
        rows = np.repeat(np.arange(len(op_indptr) - 1), np.diff(op_indptr))
        assert [(s, p, factor) for s, p, factor in zip(rows, op_indices, op_data,
                                                       strict=True)] == terms
