"""The vectorised sparsity patterns (ancf2d.patterns, through ElasticKernel and ReducedPattern)
give exactly the arrays of the compiled passes they replace (kernel._patterns,
linalg._reduced_storage), on varied meshes, supports and storages."""

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from conftest import quad_strip, tri_strip

from ancf2d import kernel as kernel_module
from ancf2d import linalg
from ancf2d._jit import call_compiled
from ancf2d.constraints import Constraints, boundary_rows, eliminate, point_rows
from ancf2d.elements import get_element
from ancf2d.mesh import create_rectangle, load_mesh
from ancf2d.model import Material, Model

MATERIAL = Material(1e7, 0.3, 0.1, 7800.0)
MESHES = "meshes"


def _slanted(mesh_type, base):
    p = base.p.copy()
    p[0] += 0.5 * p[1]  # the left edge is the line x = y / 2
    return mesh_type(p, base.t, sort_t=False).with_boundaries(
        {"left": lambda x: np.isclose(x[0], 0.5 * x[1])})


def _renumbered(mesh, seed):
    order = np.random.default_rng(seed).permutation(mesh.p.shape[1])
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return type(mesh)(mesh.p[:, order], inverse[mesh.t], sort_t=False).with_boundaries(
        {"left": lambda x: np.isclose(x[0], 0.0)})


def _beam(n):
    from ancf2d.problem import build_model
    from ancf2d.scene import Scene

    scene = Scene.from_dict({"mesh": {"element": "1222", "line": {"length": 1.0, "n": n,
                                                                   "height": 0.1}},
                             "material": {"E": 1e6, "nu": 0.3, "thickness": 0.1},
                             "analysis": {"type": "static"}})
    return build_model(scene)


CASES = {
    "2432 rectangle": lambda: Model(create_rectangle(1.0, 0.4, 6, 3), get_element("2432"),
                                    MATERIAL),
    "2432 renumbered": lambda: Model(_renumbered(quad_strip(2.0, 1.0, 5, 3, 0.2), 1),
                                     get_element("2432"), MATERIAL),
    "2412 renumbered": lambda: Model(_renumbered(quad_strip(2.0, 1.0, 4, 3, 0.2), 2),
                                     get_element("2412"), MATERIAL),
    "2332 slanted": lambda: Model(_slanted(skfem.MeshTri1, tri_strip(2.0, 1.0, 4, 3)),
                                  get_element("2332"), MATERIAL),
    "2312 renumbered": lambda: Model(_renumbered(tri_strip(2.0, 1.0, 4, 2, 0.2), 3),
                                     get_element("2312"), MATERIAL),
    "2432 gmsh": lambda: Model(load_mesh(f"{MESHES}/cantilever_quads_unstructured.msh"),
                               get_element("2432"), MATERIAL),
    "2332 gmsh": lambda: Model(load_mesh(f"{MESHES}/cantilever_tri_unstructured.msh"),
                               get_element("2332"), MATERIAL),
    "1222 beam": lambda: _beam(9),
}


def _eliminations(model):
    """Nothing held, a clamp (a selection), a slider (x held: a selection on a straight
    edge, not on the slanted one), a clamp with a pin inside a cell and a clamp with a point
    clamp (T couples a cell's coordinates)."""
    lo, hi = model.mesh.p.min(axis=1), model.mesh.p.max(axis=1)
    inside = lo + np.array([0.53, 0.41]) * (hi - lo)
    if model.mesh.p.shape[0] == 1 or np.ptp(model.mesh.p[1]) == 0:
        inside = np.array([0.53 * hi[0], 0.0])
    out = [eliminate(sp.csr_matrix((0, model.n)), np.zeros(0), model.n).T]
    for fix, extra in (("clamp", None), ("x", None), ("clamp", "pin"), ("y", "clamp")):
        constraints = Constraints(model.n)
        constraints.add(boundary_rows(model, "left", fix), fix)
        if extra is not None:
            constraints.add(point_rows(model, tuple(inside), extra), extra)
        out.append(eliminate(constraints.matrix, np.zeros(len(constraints)), model.n).T)
    clamp = sp.csr_matrix(out[1])
    perm = np.random.default_rng(0).permutation(clamp.shape[1])
    out.append(sp.csr_matrix(clamp[:, perm]))  # a selection numbered out of order
    out.append(sp.csr_matrix(2.0 * clamp))  # not a selection: its entries are not 1
    return out


def _old_kernel(kernel, T):
    index = np.int32 if kernel._elem.size * 4 * kernel._elem.shape[1] < 2**31 else np.int64
    arrays = linalg.elimination_arrays(T)
    return call_compiled(kernel_module._patterns, kernel._elem, kernel._n_scalar,
                         np.empty(0, index), *arrays)


def _old_storage(k_indptr, k_indices, T, csr_indptr, csr_indices, position, band_flops,
                 entries_index):
    """What the compiled _reduced_storage gave ReducedPattern: (band, banded, operator,
    entries)."""
    T = sp.csr_matrix(T)
    t_indptr, t_indices, _, _ = linalg.elimination_arrays(T)
    k_indptr = np.ascontiguousarray(k_indptr, np.int64)
    column = linalg._selected_columns(T)
    index = linalg._operator_index(k_indptr, k_indices, t_indptr)
    entries = np.full(len(k_indices) + 1 if column is not None else 0, -1, entries_index)
    band, banded, *operator = call_compiled(
        linalg._reduced_storage, k_indptr, k_indices, t_indptr, t_indices,
        T.data.astype(float), csr_indptr, csr_indices, position, float(band_flops),
        np.empty(0, index), column is None,
        np.zeros(0, np.int64) if column is None else column.astype(np.int64), entries[:-1])
    if index is np.int64 and max(len(operator[1]), len(k_indices)) < 2**31:
        operator = [operator[0].astype(np.int32), operator[1].astype(np.int32), operator[2]]
    if column is not None:
        operator = (np.zeros(0, index), np.zeros(0, index), np.zeros(0))
    return int(band), bool(banded), operator, entries


def _same(ours, theirs):
    assert ours.dtype == theirs.dtype, (ours.dtype, theirs.dtype)
    assert ours.shape == theirs.shape and np.array_equal(ours, theirs)


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("band_flops", [1e12, 0.0, 4e6])
def test_patterns_are_the_compiled_passes(case, band_flops):
    model = CASES[case]()
    kernel = model.kernel
    seen = set()
    for T in _eliminations(model):
        old = _old_kernel(kernel, T)
        for ours, theirs in zip((kernel._indptr, kernel._indices, kernel._scatter), old[:3],
                                strict=True):
            _same(ours, theirs)
        pattern = linalg.ReducedPattern(kernel._indptr, kernel._indices, T, band_flops)
        seen.add((pattern.kind, pattern.scatters_directly))
        position = pattern._storage[2]
        _same(pattern._storage[4], old[3])
        _same(pattern._storage[5], old[4])
        band, banded, operator, entries = _old_storage(
            kernel._indptr, kernel._indices, T, old[3], old[4], position,
            band_flops, pattern._entries_index)
        assert (pattern.kind == "banded") == banded
        assert pattern.band == (band if banded else 0)
        for ours, theirs in zip(pattern.operator_arrays(), operator, strict=True):
            _same(ours, theirs)
        assert pattern.scatters_directly == (len(entries) > 0)
        if pattern.scatters_directly:
            _same(pattern._places(), entries)
            _same(pattern.element_scatter(kernel._scatter), entries[kernel._scatter])
            _same(pattern._places(), entries)  # found again after the composition
    expected = {(pattern.kind, True), (pattern.kind, False)}
    assert seen == expected  # selections and not, in the storage these band flops choose
