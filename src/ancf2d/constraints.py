"""Linear constraints C e = d on the coordinates, and their exact elimination.

Every support of a scene is a set of linear equations in the nodal coordinates: holding a
material point is S(X) e = X, holding a slope is a row of the identity, a slider holds one
component. The rows are collected in a sparse C; the right-hand side holds the undeformed
values, d = C e_ref, so supports keep what they touch where it was.

:func:`eliminate` solves the constraints exactly (no penalty): it splits the coordinates into
independent ones z and dependent ones (one per independent row of C, picked by a
column-pivoted QR of the constrained columns) and returns e = T z + g, which satisfies C e = d
for every z. Redundant rows (a corner node held by two boundaries) are detected and dropped;
contradictory ones are an error.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from . import limits
from .errors import InputError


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
    """Rows acting on the chosen components (0 = x, 1 = y) of scalar functionals."""
    scalar_rows = sp.csr_matrix(scalar_rows)
    blocks = []
    for c in components:
        pick = sp.csr_matrix(([1.0], ([0], [c])), shape=(1, 2))
        blocks.append(sp.kron(scalar_rows, pick, format="csr"))
    return sp.vstack(blocks, format="csr")


def _unit_rows(dofs, n_scalar):
    dofs = np.asarray(dofs)
    return sp.csr_matrix((np.ones(len(dofs)), (np.arange(len(dofs)), dofs)),
                         shape=(len(dofs), n_scalar))


COMPONENTS = {"clamp": (0, 1), "pin": (0, 1), "x": (0,), "y": (1,)}


def boundary_rows(model, boundary, fix, key="support.on"):
    """Constraint rows that hold a named boundary.

    Plane bodies: every material point of the boundary is held (``clamp`` and ``pin`` alike,
    since a held edge of a continuum cannot rotate) or one component of it (``x``/``y``). For
    the slope elements this holds the positions and the slope along the boundary, t_x r_x +
    t_y r_y = t, at the boundary's nodes (t: unit tangent, averaged over the node's boundary
    facets); for 2412/2312 the positions. Beam ends: ``pin`` holds the position, ``clamp``
    the position and the slope direction (r'·n = 0 with n the undeformed normal), ``x``/``y``
    one position component.
    """
    comps = COMPONENTS[fix]
    nodes = model.boundary_nodes(boundary, key)
    n_scalar = model.n_scalar
    dofnames = model.element.dofnames
    position = model.basis.nodal_dofs[0, nodes]
    rows = [_component_rows(_unit_rows(position, n_scalar), comps)]
    if model.is_beam:
        if fix == "clamp":
            slope = model.basis.nodal_dofs[dofnames.index("u_x"), nodes]
            rows.append(_component_rows(_unit_rows(slope, n_scalar), (1,)))
        return sp.vstack(rows, format="csr")
    if "u_x" in dofnames:
        tangents = _nodal_tangents(model, boundary, nodes)
        ux = model.basis.nodal_dofs[dofnames.index("u_x"), nodes]
        uy = model.basis.nodal_dofs[dofnames.index("u_y"), nodes]
        k = len(nodes)
        scalar = sp.csr_matrix((np.concatenate([tangents[:, 0], tangents[:, 1]]),
                                (np.tile(np.arange(k), 2), np.concatenate([ux, uy]))),
                               shape=(k, n_scalar))
        rows.append(_component_rows(scalar, comps))
    return sp.vstack(rows, format="csr")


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


def point_rows(model, point, fix, key="support.at"):
    """Constraint rows that hold a material point X (anywhere in the body).

    ``pin``: S(X) e = X. ``x``/``y``: that component. ``clamp``: the position and, for a plane
    body, no rotation at X, (∂r_y/∂x - ∂r_x/∂y)(X) = 0, which makes the polar rotation of F
    vanish there; for a beam the slope direction, r'_y(X) = 0.
    """
    comps = COMPONENTS[fix]
    model._require_on_axis(point, key)
    values = model.shape_matrix([point], key=key)
    rows = [_component_rows(values, comps)]
    if fix == "clamp":
        if model.is_beam:
            rows.append(_component_rows(model.shape_matrix([point], 0, key=key), (1,)))
        else:
            dx = _component_rows(model.shape_matrix([point], 0, key=key), (1,))
            dy = _component_rows(model.shape_matrix([point], 1, key=key), (0,))
            rows.append(dx - dy)
    return sp.vstack(rows, format="csr")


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
    InputError
        If the constraints contradict each other.
    """
    C = sp.csr_matrix(C)
    d = np.asarray(d, float)
    m = C.shape[0]
    if m:  # equilibrate the rows so that the rank decision does not depend on their scale
        row_scale = abs(C).max(axis=1).toarray().ravel()
        row_scale[row_scale == 0] = 1.0
        C = sp.diags(1.0 / row_scale) @ C
        d = d / row_scale
    C = sp.csc_matrix(C)
    if m == 0:
        eye = sp.identity(n, format="csr")
        return Elimination(eye, np.zeros(n), np.arange(n), np.array([], int), 0)
    involved = np.flatnonzero(np.diff(C.indptr))
    limits.require_memory(limits.dense_bytes(m, len(involved)),
                          f"support: eliminating {m:,} constraint rows on {len(involved):,} "
                          "coordinates (a dense QR)", "support fewer nodes, or use fewer cells")
    dense = C[:, involved].toarray()
    q, r, piv = la.qr(dense, pivoting=True, mode="economic")
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > 1e-10 * diag[0])) if len(diag) else 0
    rhs = q[:, :rank].T @ d
    residual = d - q[:, :rank] @ rhs
    if np.linalg.norm(residual) > 1e-9 * max(1.0, np.linalg.norm(d)):
        raise InputError("support: the supports contradict each other")
    r11, r12 = r[:rank, :rank], r[:rank, rank:]
    coupling = la.solve_triangular(r11, r12) if r12.size else np.zeros((rank, 0))
    offset = la.solve_triangular(r11, rhs)
    coupling[np.abs(coupling) < 1e-14 * max(1.0, np.abs(coupling).max(initial=0.0))] = 0.0
    dependent = involved[piv[:rank]]
    coupled = involved[piv[rank:]]
    is_dependent = np.zeros(n, bool)
    is_dependent[dependent] = True
    independent = np.flatnonzero(~is_dependent)
    column_of = np.full(n, -1)
    column_of[independent] = np.arange(len(independent))
    # rows of T: identity on the independent coordinates, -R11⁻¹R12 on the dependent ones
    dep_rows, dep_cols = np.nonzero(coupling)
    rows = np.concatenate([independent, dependent[dep_rows]])
    cols = np.concatenate([np.arange(len(independent)), column_of[coupled[dep_cols]]])
    vals = np.concatenate([np.ones(len(independent)), -coupling[dep_rows, dep_cols]])
    T = sp.csr_matrix((vals, (rows, cols)), shape=(n, len(independent)))
    g = np.zeros(n)
    g[dependent] = offset
    return Elimination(T, g, independent, dependent, rank)


RIGID_NAMES = ("translation along x", "translation along y", "rotation")


def check_restrained(model, C):
    """Raise InputError if the constraints leave a rigid-body motion of the body free.

    A static solution needs every plane rigid motion (two translations, one rotation) to be
    stopped by some constraint: the columns of C Φ (Φ the rigid modes) must have rank 3.
    """
    modes = model.rigid_modes()
    product = np.asarray(C @ modes) if C.shape[0] else np.zeros((1, 3))
    if product.shape[0] < 3:  # zero rows keep vt 3 x 3 (and add zero singular values)
        product = np.vstack([product, np.zeros((3 - product.shape[0], 3))])
    _, s, vt = np.linalg.svd(product, full_matrices=False)  # not the m x m left factor
    scale = s.max(initial=0.0)
    free = [vt[i] for i in range(3) if i >= len(s) or s[i] <= 1e-10 * scale or scale == 0.0]
    if free:
        mode = free[0]
        name = RIGID_NAMES[int(np.argmax(np.abs(mode)))]
        raise InputError(f"support: the body is not held enough for a static solution "
                         f"(a {name} is free; the stiffness is singular)")
