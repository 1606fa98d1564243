"""The check that the supports hold every rigid motion of the body, before a static solve.

A static solution needs the constraint rows C (:mod:`ancf2d.constraints`) to stop every rigid
motion: of the whole body (two translations, one rotation) and of every part of the mesh that
moves rigidly on its own (:func:`rigid_pieces`: duplicated nodes, a loose part, parts joined at
a single node of a position-only element, which may turn as a mechanism about it).
:func:`check_restrained` tests this from C alone, with a rank decision that does not depend on
the scale or the position of the body, and names the free motion in its message.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .errors import ArgumentError

_J = np.array([[0.0, -1.0], [1.0, 0.0]])

RIGID_NAMES = ("translation along x", "translation along y", "rotation")


def rigid_pieces(model):
    """The parts of a mesh that move rigidly together: cell index arrays, one per piece.

    Two cells are joined rigidly when they share two vertices (an edge), or one vertex for the
    elements with slope coordinates (2332, 2432, 1222: the shared gradient stops a relative
    rotation). Cells of different pieces may still share single vertices of a position-only
    element (2312, 2412): a hinge, which :func:`check_restrained` tests as such.
    """
    t = model.mesh.t
    ncells, nvertices = t.shape[1], model.mesh.p.shape[1]
    if "u_x" in model.element.dofnames:
        # one shared vertex joins: the components of the cell-vertex graph (cells first, so
        # that their labels are those of the cell graph)
        indptr = np.concatenate([np.arange(ncells + 1) * t.shape[0],
                                 np.full(nvertices, t.size)])
        graph = sp.csr_matrix((np.ones(t.size), ncells + t.T.ravel(), indptr),
                              shape=(ncells + nvertices, ncells + nvertices))
        _, label = connected_components(graph, directed=False)
        label = label[:ncells]
        count = int(label.max()) + 1 if ncells else 0
    else:
        cell_of = np.repeat(np.arange(ncells), t.shape[0])
        incidence = sp.csr_matrix((np.ones(t.size), (cell_of, t.T.ravel())),
                                  shape=(ncells, nvertices))
        shared = (incidence @ incidence.T).tocoo()
        joined = (shared.data >= 2) & (shared.row != shared.col)
        graph = sp.csr_matrix((np.ones(int(joined.sum())),
                               (shared.row[joined], shared.col[joined])), shape=(ncells, ncells))
        count, label = connected_components(graph, directed=False)
    order = np.argsort(label, kind="stable")
    return np.split(order, np.cumsum(np.bincount(label, minlength=count))[:-1])


def _piece_modes(model, cells, extent):
    """Rigid motions of one piece in coordinates scaled by the body's size: (scalar dofs,
    modes (ndofs, 2, 3), the modes' norms, the piece's centre) with positions divided by
    ``extent`` and slopes as they are, so that the three motions (x, y, rotation about the
    centre) weigh alike whatever the units, the scale and the distance from the origin; the
    columns are scaled to unit norm."""
    dofs = np.unique(model.dofs.element_dofs[:, cells])
    reference = model.reference.reshape(-1, 2)[dofs]
    is_position = np.isin(dofs, model.dofs.nodal_dofs[0])
    modes = np.zeros((len(dofs), 2, 3))
    modes[is_position, 0, 0] = 1.0
    modes[is_position, 1, 1] = 1.0
    about = reference.copy()
    centre = about[is_position].mean(axis=0)
    about[is_position] = (about[is_position] - centre) / extent
    modes[:, :, 2] = about @ _J.T  # J (x - c)/L at positions, J s at slopes
    norms = np.sqrt(np.sum(modes**2, axis=(0, 1)))
    return dofs, modes / norms, norms, centre


def check_restrained(model, C):
    """Raise :class:`~ancf2d.errors.ArgumentError` (``C: the body is not held enough ...``, a
    ``ValueError``) if the constraints C leave a rigid motion of the body, or of a piece of it,
    free.

    A static solution needs every rigid motion to be stopped: of the whole body (two
    translations, one rotation) and, when the mesh falls into pieces (:func:`rigid_pieces`:
    duplicated nodes, a loose part, parts joined at a single node of a position-only
    element), of every piece, and every mechanism of pieces turning about shared nodes. These
    motions are the piecewise rigid ones that agree on the shared coordinates; the test is that
    C maps them (with the agreement rows) to a matrix of full column rank. The positions are
    scaled by the body's size, so that the decision is the same at every scale and offset, and
    the rank is found from the thin SVD of that (rows x 3 pieces) matrix: time and memory are
    linear in the number of constraint rows.
    """
    C = sp.csr_matrix(C)
    pieces = rigid_pieces(model)
    p = model.mesh.p
    extent = max(float(np.ptp(p)), np.finfo(float).tiny) if p.size else 1.0
    k = 3 * len(pieces)
    # every piece's motions at its scalar dofs; a dof of several pieces (a hinge) takes the
    # motion of the first and adds rows that make the others agree with it
    owner = np.full(model.n_scalar, -1)
    owner_modes = np.zeros((model.n_scalar, 2, 3))
    agreement, frames = [], []
    for index, cells in enumerate(pieces):
        dofs, modes, norms, centre = _piece_modes(model, cells, extent)
        frames.append((norms, centre))
        first = owner[dofs] < 0
        new_dofs = dofs[first]
        owner[new_dofs] = index
        owner_modes[new_dofs] = modes[first]
        for dof, mine in zip(dofs[~first], modes[~first], strict=True):
            earlier = owner[dof]
            for c in range(2):
                agreement.append((3 * index + np.arange(3), mine[c]))
                agreement.append((3 * earlier + np.arange(3), -owner_modes[dof, c]))
    scaling = np.ones(model.n)
    scaling[2 * model.dofs.nodal_dofs[0]] = extent
    scaling[2 * model.dofs.nodal_dofs[0] + 1] = extent
    scaled = _equilibrated(C, scaling)
    if not agreement and k <= _DENSE_MOTIONS:
        spectra = _dense_spectra(_dense_product(scaled, owner, owner_modes, k))
    else:
        motions = _motions(owner, owner_modes, k)
        pairs = len(agreement) // 2  # one agreement row per two entries
        agree = sp.csr_matrix(
            (np.concatenate([values for _, values in agreement]) if agreement else np.zeros(0),
             (np.repeat(np.arange(pairs), 6),
              np.concatenate([columns for columns, _ in agreement]) if agreement
              else np.zeros(0, int))), shape=(pairs, k))
        spectra = _spectra(scaled @ motions, agree)
    scale = max(s.max(initial=0.0) for _, s, _ in spectra)
    for columns, s, vt in spectra:
        free = np.flatnonzero(s <= 1e-10 * scale) if scale > 0.0 else np.arange(len(s))
        if free.size:
            motion = np.zeros(k)
            motion[columns] = vt[free[0]]
            raise ArgumentError("C", None,
                                _not_held_message(model, pieces, frames, extent, motion))


def _equilibrated(C, scaling):
    """D C diag(scaling), CSR, with D scaling each row to a largest magnitude of 1 (rows of
    zeros kept as they are): the entries (1/d_r) (C_rj s_j) in C's order, exact zeros dropped,
    as the products of scipy's ``diags(1/d) @ (C @ diags(s))`` give them."""
    C = sp.csr_matrix(C, dtype=float)
    if not C.has_canonical_format:  # duplicates or unsorted rows: scipy's products themselves
        scaled = C @ sp.diags(scaling)
        if scaled.shape[0]:
            row_scale = abs(scaled).max(axis=1).toarray().ravel()
            row_scale[row_scale == 0] = 1.0
            scaled = sp.diags(1.0 / row_scale) @ scaled
        return scaled
    data = C.data * scaling[C.indices]
    rows = np.repeat(np.arange(C.shape[0]), np.diff(C.indptr))
    row_scale = np.zeros(C.shape[0])
    np.maximum.at(row_scale, rows, np.abs(data))
    row_scale[row_scale == 0] = 1.0
    data = (1.0 / row_scale)[rows] * data
    scaled = sp.csr_matrix((data, C.indices.copy(), C.indptr.copy()), shape=C.shape)
    scaled.eliminate_zeros()
    return scaled


#: At most this many rigid motions (3 per piece) are tested with dense arrays.
_DENSE_MOTIONS = 60


def _motions(owner, owner_modes, k):
    """The motions (n, k), CSR: coordinate 2 a + c of a scalar dof a of a piece moves by
    ``owner_modes[a, c]`` in the three columns 3 ``owner[a]`` + 0, 1, 2 (those of the piece
    that owns it; a dof of no piece stays put)."""
    dofs = np.flatnonzero(owner >= 0)
    coordinates = 2 * dofs[:, None] + np.arange(2)  # (dofs, 2)
    rows = np.repeat(coordinates.ravel(), 3)
    cols = np.repeat(3 * owner[dofs], 6) + np.tile(np.arange(3), 2 * len(dofs))
    return sp.csr_matrix((owner_modes[dofs].ravel(), (rows, cols)), shape=(2 * len(owner), k))


def _dense_product(scaled, owner, owner_modes, k):
    """The constraints on the motions, ``scaled @ motions`` as a dense (rows, k) array, without
    the sparse matrix of the motions: every entry (r, 2 a + c) of the CSR ``scaled`` adds its
    value times the motions of its scalar dof a's owner (``owner_modes[a, c]``, columns 3
    ``owner[a]`` + 0, 1, 2) to row r, in the row's order, as scipy's product sums them (the
    same bits: both sum from 0.0, so that no sum is -0.0, and the product's dropped zeros read
    0.0 as the sums do)."""
    m = scaled.shape[0]
    dense = np.zeros((m, k))
    row = np.repeat(np.arange(m), np.diff(scaled.indptr))
    dof, component = np.divmod(scaled.indices, 2)
    piece = owner[dof]
    held = piece >= 0  # a dof of no cell moves with no piece
    row, dof, component, piece = row[held], dof[held], component[held], piece[held]
    values = scaled.data[held]
    for j in range(3):
        np.add.at(dense, (row, 3 * piece + j), values * owner_modes[dof, component, j])
    return dense


def _spectra(product, agree):
    """The singular values and right singular vectors of the constraints on the motions,
    (columns, s, Vᵀ) per group of motions that some row couples (pieces that no row couples are
    tested apart: one thin SVD per group; the rows are the constraints' sparse ``product`` and
    the hinges' agreement rows ``agree``), where there are hinges or many motions; the others
    are :func:`_dense_spectra`'s, of the dense product: the same blocks, the same SVDs."""
    product = sp.vstack([product, agree], format="csc")
    pattern = abs(product)
    count, group = connected_components((pattern.T @ pattern).tocsr(), directed=False)
    blocks = []
    for g in range(count):
        columns = np.flatnonzero(group == g)
        block = product[:, columns].tocsr()
        blocks.append((columns, block[np.flatnonzero(np.diff(block.indptr))].toarray()))
    return _block_spectra(blocks)


def _dense_spectra(dense):
    """:func:`_spectra` of a dense product (rows, motions) of the constraints on the motions,
    with no hinges: the groups of motions that some row couples, in dense arrays."""
    nonzero = dense != 0.0
    count, group = _dense_components((nonzero.T.astype(float) @ nonzero.astype(float)) != 0.0)
    blocks = []
    for g in range(count):
        columns = np.flatnonzero(group == g)
        block = dense[:, columns]
        blocks.append((columns, block[np.any(nonzero[:, columns], axis=1)]))
    return _block_spectra(blocks)


def _block_spectra(blocks):
    """(columns, s, Vᵀ) of each block (columns, rows of the block): its singular values,
    padded with zeros to one per motion, and all of Vᵀ where it has fewer rows than motions."""
    spectra = []
    for columns, block in blocks:
        if not len(block):
            block = np.zeros((1, len(columns)))
        _, s, vt = np.linalg.svd(block, full_matrices=len(block) < len(columns))
        spectra.append((columns, np.concatenate([s, np.zeros(len(columns) - len(s))]), vt))
    return spectra


def _dense_components(adjacent):
    """(count, labels) of the connected components of a small undirected graph given as a
    dense boolean matrix, labelled as scipy's ``connected_components`` labels them (in the
    order of their lowest node), without building a sparse graph for a handful of nodes."""
    label = np.full(len(adjacent), -1)
    count = 0
    for start in range(len(adjacent)):
        if label[start] >= 0:
            continue
        label[start] = count
        stack = [start]
        while stack:
            node = stack.pop()
            for neighbour in np.flatnonzero(adjacent[node] & (label < 0)):
                label[neighbour] = count
                stack.append(neighbour)
        count += 1
    return count, label


def _motion_name(frame, extent, coefficients):
    """Name a piece's rigid motion from its coefficients on the scaled modes: a rotation (about
    the point that stays put) or, when that point lies far off, a translation."""
    norms, centre = frame
    a, b, theta = coefficients / norms  # ê = (a, b) + θ J (x - c)/L at the positions
    translation = extent * np.array([a, b])
    if theta != 0.0:
        fixed = centre + _J @ translation / theta
        if np.linalg.norm(fixed - centre) <= 100.0 * extent:
            return f"rotation about [{fixed[0]:.6g}, {fixed[1]:.6g}]"
    return RIGID_NAMES[0] if abs(a) >= abs(b) else RIGID_NAMES[1]


def _not_held_message(model, pieces, frames, extent, motion):
    """The message for a free motion (3 coefficients per piece)."""
    head = "the body is not held enough for a static solution"
    motion = motion.reshape(-1, 3)
    weights = np.linalg.norm(motion, axis=1)
    main = int(np.argmax(weights))
    name = _motion_name(frames[main], extent, motion[main])
    if len(pieces) == 1:
        return f"{head} (a {name} is free; the stiffness is singular)"
    moving = np.flatnonzero(weights > 0.1 * weights[main])
    p = model.mesh.p
    dim = p.shape[0]

    def where(index):
        vertices = np.unique(model.mesh.t[:, pieces[index]])
        centre = np.zeros(2)
        centre[:dim] = p[:, vertices].mean(axis=1)
        return (f"piece {index + 1} ({len(pieces[index])} cells around "
                f"[{centre[0]:.6g}, {centre[1]:.6g}])")

    intro = f"the mesh falls into {len(pieces)} pieces that are not joined rigidly"
    if len(moving) == 1:
        return (f"{head}: {intro}, and {where(main)} is free to move (a {name}; the stiffness "
                f"is singular)")
    sets = [set(np.unique(model.mesh.t[:, pieces[i]]).tolist()) for i in moving]
    hinges = sorted(set.union(*[a & b for i, a in enumerate(sets) for b in sets[i + 1:]]))
    about = ""
    if hinges:
        point = np.zeros(2)
        point[:dim] = p[:, hinges[0]]
        about = f" about the node at [{point[0]:.6g}, {point[1]:.6g}]"
    names = ", ".join(where(i) for i in moving)
    return (f"{head}: {intro}, and {names} can move against each other{about} (a mechanism; "
            f"the stiffness is singular)")
