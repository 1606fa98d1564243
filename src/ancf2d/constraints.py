"""Linear constraints C e = d on the coordinates, and their exact elimination.

Every support of a scene is a set of linear equations in the nodal coordinates: holding a
material point is S(X) e = X, holding a slope is a row of the identity, a slider holds one
component. The rows are collected in a sparse C; the right-hand side holds the undeformed
values, d = C e_ref, so supports keep what they touch where it was.

:func:`eliminate` solves the constraints exactly (no penalty): it splits the coordinates into
independent ones z and dependent ones (one per independent row of C: a held coordinate itself,
or picked by a column-pivoted QR of each block of rows that share coordinates) and returns
e = T z + g, which satisfies C e = d for every z. Redundant rows (a corner node held by two
boundaries) are detected and dropped; contradictory ones are an error.

Whether the rows hold every rigid motion of the body is checked in :mod:`ancf2d.restraint`.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from . import limits
from .errors import ArgumentError


@dataclass
class Constraints:
    """Accumulates rows of C and remembers what each block is for (for messages)."""

    n: int

    def __post_init__(self):
        self._blocks = []
        self.labels = []

    def add(self, rows, label):
        """Append rows (sparse or dense, shape (k, n)) of C."""
        rows = sp.csr_matrix(rows)
        if rows.shape[1] != self.n:
            raise ValueError("constraint rows have the wrong number of columns")
        if rows.shape[0]:
            self._blocks.append(rows)
            self.labels.append(label)

    @property
    def matrix(self):
        """The constraint matrix C (m, n), CSR."""
        if not self._blocks:
            return sp.csr_matrix((0, self.n))
        return sp.vstack(self._blocks, format="csr")

    def __len__(self):
        return sum(b.shape[0] for b in self._blocks)


def _component_rows(scalar_rows, components):
    """Rows acting on the chosen components (0 = x, 1 = y) of scalar functionals: for each
    component c in turn, every scalar row with its column a moved to coordinate 2 a + c."""
    scalar_rows = sp.csr_matrix(scalar_rows)
    k, n_scalar = scalar_rows.shape
    nnz = int(scalar_rows.indptr[-1])
    indptr = np.concatenate([np.zeros(1, np.int64)] + [scalar_rows.indptr[1:] + b * nnz
                                                       for b in range(len(components))])
    indices = np.concatenate([2 * scalar_rows.indices[:nnz] + c for c in components])
    data = np.tile(scalar_rows.data[:nnz], len(components))
    return sp.csr_matrix((data, indices, indptr), shape=(k * len(components), 2 * n_scalar))


def _stacked_rows(blocks, n):
    """CSR rows (m, n) of ``blocks`` [(columns, values)], each a (k, w) pair: k rows of w
    entries, in the blocks' order and in each row's order (explicit zeros kept), built at once:
    the arrays that stacking one scipy matrix per block gives, without making them."""
    columns = np.concatenate([c.ravel() for c, _ in blocks]).astype(np.int64)
    values = np.concatenate([np.asarray(v, float).ravel() for _, v in blocks])
    counts = np.concatenate([np.full(len(c), c.shape[1]) for c, _ in blocks])
    indptr = np.zeros(len(counts) + 1, np.int64)
    np.cumsum(counts, out=indptr[1:])
    return sp.csr_matrix((values, columns, indptr), shape=(len(counts), n))


COMPONENTS = {"clamp": (0, 1), "pin": (0, 1), "x": (0,), "y": (1,)}


def boundary_rows(model, boundary, fix):
    """Constraint rows that hold a named boundary.

    Plane bodies: every material point of the boundary is held (``clamp`` and ``pin`` alike,
    since a held edge of a continuum cannot rotate) or one component of it (``x``/``y``). For
    the slope elements this holds the positions and the slope along the boundary, t_x r_x +
    t_y r_y = t, at the boundary's nodes (t: unit tangent, averaged over the node's boundary
    facets); for 2412/2312 the positions. Beam ends: ``pin`` holds the position, ``clamp``
    the position and the slope direction (r'·n = 0 with n the undeformed normal), ``x``/``y``
    one position component.

    The rows come component by component (all the x rows of a kind of rows, then the y rows):
    the positions, then the slopes.

    Raises :class:`~ancf2d.errors.ArgumentError` (``boundary = ...``) if the mesh has no
    boundary of that name.
    """
    comps = COMPONENTS[fix]
    try:
        nodes = model.boundary_nodes(boundary)
    except ArgumentError as error:
        raise error.renamed("boundary") from None
    dofnames = model.element.dofnames
    position = model.dofs.nodal_dofs[0, nodes]
    ones = np.ones((len(nodes), 1))
    blocks = [(2 * position[:, None] + c, ones) for c in comps]
    if model.is_beam:
        if fix == "clamp":
            slope = model.dofs.nodal_dofs[dofnames.index("u_x"), nodes]
            blocks.append((2 * slope[:, None] + 1, ones))
    elif "u_x" in dofnames:
        tangents = _nodal_tangents(model, boundary, nodes)
        slopes = np.column_stack([model.dofs.nodal_dofs[dofnames.index("u_x"), nodes],
                                  model.dofs.nodal_dofs[dofnames.index("u_y"), nodes]])
        blocks += [(2 * slopes + c, tangents) for c in comps]
    return _stacked_rows(blocks, model.n)


def _nodal_tangents(model, boundary, nodes):
    """Unit tangent of a boundary at its nodes: the mean of the adjacent facets' tangents."""
    facets = model.mesh.facets[:, model.boundary_facets(boundary)]
    p = model.mesh.p
    edge = (p[:, facets[1]] - p[:, facets[0]]).T
    edge /= np.linalg.norm(edge, axis=1)[:, None]
    reference = np.zeros((p.shape[1], 2))
    for end in (0, 1):
        reference[facets[end]] = edge  # any adjacent facet fixes the sense at the node
    tangent = np.zeros_like(reference)
    for end in (0, 1):
        sense = np.sign(np.sum(edge * reference[facets[end]], axis=1))
        np.add.at(tangent, facets[end], edge * sense[:, None])
    tangent = tangent[nodes]
    return tangent / np.linalg.norm(tangent, axis=1)[:, None]


def point_rows(model, point, fix):
    """Constraint rows that hold a material point X (anywhere in the body).

    ``pin``: S(X) e = X. ``x``/``y``: that component. ``clamp``: the position and, for a plane
    body, no rotation at X, (∂r_y/∂x - ∂r_x/∂y)(X) = 0, which makes the polar rotation of F
    vanish there; for a beam the slope direction, r'_y(X) = 0.

    Raises :class:`~ancf2d.errors.ArgumentError` (``point = ...``) for a point outside the
    body or, for a beam, off its axis.
    """
    comps = COMPONENTS[fix]
    model._require_on_axis(point)
    values = model.point_shape_matrix(point)
    rows = [_component_rows(values, comps)]
    if fix == "clamp":
        if model.is_beam:
            rows.append(_component_rows(model.point_shape_matrix(point, 0), (1,)))
        else:
            dx = _component_rows(model.point_shape_matrix(point, 0), (1,))
            dy = _component_rows(model.point_shape_matrix(point, 1), (0,))
            rows.append(dx - dy)
    return rows[0] if len(rows) == 1 else sp.vstack(rows, format="csr")  # one: as stacked


@dataclass
class Elimination:
    """Exact elimination e = T z + g of C e = d.

    Attributes
    ----------
    T : scipy.sparse.csr_matrix, shape (n, n - r)
    g : ndarray, shape (n,)
    independent : ndarray of int
        Indices of the coordinates kept as unknowns z (z = e[independent]).
    dependent : ndarray of int
        Indices of the coordinates solved for.
    rank : int
        Number of independent constraint rows r.
    """

    T: sp.csr_matrix
    g: np.ndarray
    independent: np.ndarray
    dependent: np.ndarray
    rank: int

    def expand(self, z):
        """Full coordinates e = T z + g."""
        if self.is_selection:  # T only places z: no sparse product needed
            e = self.g.copy()
            e[self.independent] = z
            return e
        return self.T @ z + self.g

    def apply(self, z):
        """T z (a velocity, or any change of the independent coordinates: no offset). Where
        T is a selection, z placed among zeros; ``z + 0.0`` gives -0.0 the sign the sparse
        product gives it (0.0 + 1.0 (-0.0) = 0.0), so both are the same bits."""
        if self.is_selection:
            e = np.zeros(self.T.shape[0])
            e[self.independent] = z + 0.0
            return e
        return self.T @ z

    def restrict(self, e):
        """Independent coordinates z of a full vector that satisfies the constraints."""
        return e[self.independent]

    @cached_property
    def Tt(self):
        """Tᵀ, CSR (cached: it is applied to every residual)."""
        return self.T.T.tocsr()

    @cached_property
    def is_selection(self):
        """True when T only picks coordinates (supports that hold single coordinates)."""
        return self.T.nnz == self.T.shape[1]

    def reduce_vector(self, vector):
        """Tᵀ v."""
        return vector[self.independent] if self.is_selection else self.Tt @ vector

    def reduce_matrix(self, matrix):
        """Tᵀ A T for a sparse square matrix A (CSC)."""
        if self.is_selection:
            return matrix[self.independent][:, self.independent].tocsc()
        return (self.Tt @ matrix @ self.T).tocsc()


def eliminate(C, d, n):
    """Eliminate the constraints C e = d exactly.

    The rows are split into blocks that share no coordinate (the connected components of the
    graph that links each row to the coordinates it involves), and each block is eliminated
    on its own: a row that holds a single coordinate directly, any other block by a
    column-pivoted QR of its dense rows and columns (a few coordinates of a node or a cell).
    Time and memory are linear in the number of rows for supports made of such blocks, which
    every support of a scene is; a block that couples many coordinates costs its dense QR.

    Parameters
    ----------
    C : sparse matrix, shape (m, n)
    d : ndarray, shape (m,)
    n : int

    Returns
    -------
    Elimination

    Raises
    ------
    ArgumentError
        ``C: the constraints contradict each other`` (a ``ValueError``), or ``C: eliminating
        ... (a dense QR): would need about ...``: a block of coupled rows whose dense QR would
        not fit in memory (:func:`ancf2d.limits.memory_shortfall`).
    """
    C = sp.csr_matrix(C, dtype=float, copy=True)
    C.eliminate_zeros()
    d = np.asarray(d, float)
    m = C.shape[0]
    if m == 0:
        eye = sp.identity(n, format="csr")
        return Elimination(eye, np.zeros(n), np.arange(n), np.array([], int), 0)
    # equilibrate the rows so that the rank decision does not depend on their scale
    if C.has_canonical_format:  # each entry times its row's factor, as diags(f) @ C gives it
        row_of = np.repeat(np.arange(m), np.diff(C.indptr))
        row_scale = np.zeros(m)
        np.maximum.at(row_scale, row_of, np.abs(C.data))
        row_scale[row_scale == 0] = 1.0
        C.data = (1.0 / row_scale)[row_of] * C.data
        C.eliminate_zeros()  # an underflow, as the product drops it
    else:
        row_scale = abs(C).max(axis=1).toarray().ravel()
        row_scale[row_scale == 0] = 1.0
        C = sp.csr_matrix(sp.diags(1.0 / row_scale) @ C)
    d = d / row_scale
    row_of = np.repeat(np.arange(m), np.diff(C.indptr))
    if np.all(np.diff(C.indptr) == 1) and len(np.unique(C.indices)) == m:
        # every row holds a coordinate of its own (supports of single coordinates)
        single = np.ones(m, bool)
        row_label, counts = np.zeros(m, int), np.zeros(1, int)
    else:
        # components of the bipartite graph rows (0 … m-1) - coordinates (m … m+n-1)
        graph = sp.csr_matrix((np.ones(C.nnz), (row_of, m + C.indices)), shape=(m + n, m + n))
        _, label = connected_components(graph, directed=False)
        row_label = label[:m]
        counts = np.bincount(row_label, minlength=label.max() + 1)
        width = np.bincount(label[m + C.indices], minlength=label.max() + 1)
        # selections: a component of one row holding one coordinate
        single = (np.diff(C.indptr) == 1) & (counts[row_label] == 1) & (width[row_label] == 1)
    rows = np.flatnonzero(single)
    first = C.indptr[rows]
    dependent = [C.indices[first]]
    offset = [d[rows] / C.data[first]]
    coupling_rows, coupling_cols, coupling_vals = [], [], []
    residual2 = 0.0
    order = np.argsort(row_label, kind="stable")
    bounds = np.searchsorted(row_label[order], np.arange(len(counts) + 1))
    for component in np.unique(row_label[~single]):
        block_rows = order[bounds[component]:bounds[component + 1]]
        block = C[block_rows]
        involved = np.unique(block.indices)
        if not involved.size:  # rows of zeros: redundant, or contradictory if d != 0
            residual2 += float(d[block_rows] @ d[block_rows])
            continue
        shortfall = limits.memory_shortfall(limits.dense_bytes(len(block_rows), involved.size))
        if shortfall is not None:
            raise ArgumentError("C", None, f"eliminating {len(block_rows):,} coupled constraint "
                                f"rows on {involved.size:,} coordinates (a dense QR): "
                                f"{shortfall}; support fewer nodes, or use fewer cells")
        dep, off, coupling, coupled, res2 = _eliminate_block(block[:, involved].toarray(),
                                                             d[block_rows])
        residual2 += res2
        dependent.append(involved[dep])
        offset.append(off)
        i, j = np.nonzero(coupling)
        coupling_rows.append(involved[dep][i])
        coupling_cols.append(involved[coupled][j])
        coupling_vals.append(coupling[i, j])
    if np.sqrt(residual2) > 1e-9 * max(1.0, np.linalg.norm(d)):
        raise ArgumentError("C", None, "the constraints contradict each other")
    dependent = np.concatenate(dependent).astype(int)
    offset = np.concatenate(offset)
    is_dependent = np.zeros(n, bool)
    is_dependent[dependent] = True
    independent = np.flatnonzero(~is_dependent)
    column_of = np.full(n, -1)
    column_of[independent] = np.arange(len(independent))
    g = np.zeros(n)
    g[dependent] = offset
    if not coupling_rows:  # T places z: one 1 in each independent row, in column order
        indptr = np.zeros(n + 1, np.int64)
        np.cumsum(~is_dependent, out=indptr[1:])
        T = sp.csr_matrix((np.ones(len(independent)), np.arange(len(independent)), indptr),
                          shape=(n, len(independent)))
        return Elimination(T, g, independent, dependent, len(dependent))
    # rows of T: identity on the independent coordinates, -R11⁻¹R12 on the dependent ones
    dep_rows = np.concatenate([np.zeros(0, int), *coupling_rows])
    dep_cols = np.concatenate([np.zeros(0, int), *coupling_cols])
    dep_vals = np.concatenate([np.zeros(0), *coupling_vals])
    T = sp.csr_matrix((np.concatenate([np.ones(len(independent)), -dep_vals]),
                       (np.concatenate([independent, dep_rows]),
                        np.concatenate([np.arange(len(independent)), column_of[dep_cols]]))),
                      shape=(n, len(independent)))
    return Elimination(T, g, independent, dependent, len(dependent))


def _eliminate_block(dense, d):
    """Column-pivoted QR elimination of one block of (equilibrated) rows, in the block's
    column numbering: (dependent columns, their offsets, the coupling R11⁻¹R12 (rank, k -
    rank), the coupled columns, the squared residual of the right-hand side)."""
    q, r, piv = la.qr(dense, pivoting=True, mode="economic")
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > 1e-10 * diag[0])) if len(diag) else 0
    rhs = q[:, :rank].T @ d
    residual = d - q[:, :rank] @ rhs
    r11, r12 = r[:rank, :rank], r[:rank, rank:]
    coupling = la.solve_triangular(r11, r12) if r12.size else np.zeros((rank, 0))
    offset = la.solve_triangular(r11, rhs)
    coupling[np.abs(coupling) < 1e-14 * max(1.0, np.abs(coupling).max(initial=0.0))] = 0.0
    return piv[:rank], offset, coupling, piv[rank:], float(residual @ residual)
