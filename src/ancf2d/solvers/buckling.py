r"""Linear buckling: the critical load factors and mode shapes of the reference state.

Along the load path u(λ) of a dead load λ Q_e the reduced tangent K(λ) = Tᵀ K(u(λ)) T loses
its definiteness where it turns singular. Linearised about the reference state (u = g, the
supports' offset; the undeformed body),

    K(λ) ≈ K₀ + λ K₁,    K₀ = Tᵀ K(g) T,    K₁ = Tᵀ [∂K/∂u · u₁] T,    u₁ = T K₀⁻¹ Tᵀ Q_e,

with u₁ = du/dλ at λ = 0 the linear response to the load, so K₁ = dK/dλ there (the load
derivative of the tangent: for a column it is minus the geometric stiffness of the axial
force). The critical load factors are the λ of the generalised eigenproblem

    (K₀ + λ K₁) φ = 0,   i.e.   -K₁ φ = μ K₀ φ,   λ = 1/μ,

of which the smallest positive ones are reported (K₀ is positive definite for a body held
against rigid motion; negative λ would be critical for the reversed load). K₁ is the
directional derivative of the compiled tangent along u₁, by central differences with one
Richardson step, D(ε) = [K(g + ε u₁) - K(g - ε u₁)] / 2ε, K₁ = [4 D(ε/2) - D(ε)] / 3,
ε u₁ of 1e-3 of the body's size: exact up to round-off for the St. Venant-Kirchhoff plane
elements (the tangent is quadratic in u, so D(ε) is already exact) and O(ε⁴) for the beam.
The eigenproblem is solved densely (scipy's ``eigh``) up to ``dense_limit`` unknowns and by
Lanczos for the largest μ (``eigsh``, K₀ factorised by SuperLU) above: those are well
separated from the mass of μ near 0 (the stiff modes), so that it converges in few steps.
"""

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError
from .status import Record


class Buckling(Record):
    """Critical load factors (ascending, > 0) and mode shapes: ``modes[i]`` is the
    coordinate displacement u of mode i (length ``model.n``), scaled so that the nodal
    displacement component largest in magnitude is +1 m; ``wall_time_s`` of the analysis."""

    def __init__(self, load_factors, modes, wall_time_s=0.0):
        self.load_factors = load_factors
        self.modes = modes
        self.wall_time_s = wall_time_s


def _reduced_tangent(model, elimination, u):
    T = sp.csr_matrix(elimination.T)
    return sp.csr_matrix(T.T @ model.kernel.tangent(u) @ T)


def load_derivative(model, elimination, external_force):
    """(K₀, K₁) of the reduced tangent at the reference state, sparse (see the module)."""
    import scipy.sparse.linalg as spla

    g = elimination.expand(np.zeros(elimination.T.shape[1]))
    k0 = _reduced_tangent(model, elimination, g)
    q = elimination.reduce_vector(external_force)
    u1 = elimination.apply(spla.splu(sp.csc_matrix(k0)).solve(q))
    size = model.extent
    largest = float(np.max(np.abs(u1)))
    if largest == 0.0:
        raise SolverError("buckling: the loads do not load the body (Tᵀ Q_e = 0)")
    eps = 1e-3 * size / largest

    def central(h):
        return (_reduced_tangent(model, elimination, g + h * u1)
                - _reduced_tangent(model, elimination, g - h * u1)) / (2.0 * h)

    k1 = (4.0 * central(0.5 * eps) - central(eps)) / 3.0
    return k0, sp.csr_matrix(k1)


def linear_buckling(model, elimination, external_force, modes=1, dense_limit=200):
    """The lowest ``modes`` critical load factors of the dead load Q_e and their modes.

    Parameters
    ----------
    model : ancf2d.model.Model
    elimination : ancf2d.constraints.Elimination
        The supports.
    external_force : ndarray
        Q_e at load factor 1, N.
    modes : int
        How many critical load factors to report.
    dense_limit : int
        Largest number of unknowns solved densely.

    Returns
    -------
    Buckling

    Raises
    ------
    SolverError
        When the load has no positive critical factor (or fewer than asked: then those found
        are named).
    """
    import time

    import scipy.linalg as sla
    import scipy.sparse.linalg as spla

    start = time.perf_counter()
    k0, k1 = load_derivative(model, elimination, external_force)
    m = k0.shape[0]
    if m <= dense_limit:
        mu, phi = sla.eigh(-k1.toarray(), k0.toarray())
    else:
        lu = spla.splu(sp.csc_matrix(k0))
        inverse = spla.LinearOperator((m, m), matvec=lu.solve, dtype=float)
        mu, phi = spla.eigsh(-k1, k=min(modes + 4, m - 1), M=k0, Minv=inverse, which="LA")
    keep = mu > 1e-12 * max(float(np.max(np.abs(mu))), 1e-300)
    mu, phi = mu[keep], phi[:, keep]
    order = np.argsort(-mu)[:modes]
    if len(order) < modes:
        found = ", ".join(f"{1 / v:.6g}" for v in mu[order]) or "none"
        raise SolverError(f"buckling: {modes} critical load factors asked for, the load has "
                          f"{len(order)} positive ones ({found}); a load that only stretches "
                          f"the body does not buckle it")
    factors = 1.0 / mu[order]
    shapes = []
    nodes = model.mesh.p.T
    if nodes.shape[1] == 1:  # a beam's line mesh
        nodes = np.column_stack([nodes[:, 0], np.zeros(len(nodes))])
    for index in order:
        u = elimination.apply(phi[:, index])
        moved = model.shape_matrix(nodes) @ u.reshape(-1, 2)
        flat = moved.ravel()
        scale = flat[np.argmax(np.abs(flat))]
        shapes.append(u / scale)
    return Buckling(factors, np.array(shapes), time.perf_counter() - start)


class BucklingStats(Record):
    """Counters of a buckling analysis."""

    def __init__(self, modes=0, wall_time_s=0.0):
        self.modes = modes
        self.wall_time_s = wall_time_s

    def as_dict(self):
        return {"modes": self.modes, "wall_time_s": self.wall_time_s}


class BucklingProblem:
    """Linear buckling of a scene's loads, with the solver protocol of the static problems:
    :meth:`solve` returns the displacement of the reference state (u = g) and leaves the
    :class:`Buckling` in ``buckling``.

    Parameters
    ----------
    model, elimination, external_force
        As for :func:`linear_buckling`.
    modes : int
        Number of critical load factors.
    """

    def __init__(self, model, elimination, external_force, modes=1):
        self.model, self.elimination = model, elimination
        self.external_force = np.asarray(external_force, float)
        self.modes = int(modes)
        self.stats = BucklingStats()
        self.buckling = None

    def solve(self):
        self.buckling = linear_buckling(self.model, self.elimination, self.external_force,
                                        modes=self.modes)
        self.stats = BucklingStats(len(self.buckling.load_factors), self.buckling.wall_time_s)
        return self.elimination.expand(np.zeros(self.elimination.T.shape[1]))
