"""The named records passed into the compiled loops (numba typed NamedTuples).

The compiled solver loops (the Newton core :mod:`ancf2d.solvers.newton`, ``continuation``,
``generalized_alpha``, ``central_difference``) take these instead of positional tuples and
float arrays of settings, so that every argument has a name and a documented unit. The arrays
are built once per problem in Python and passed as they are; numba types a NamedTuple by its
class and the types of its fields, so the records must keep their field types (arrays as
arrays, integers as integers) for the cached code to be reused.
"""

from typing import NamedTuple

import numpy as np


class ElementArrays(NamedTuple):
    """The compiled element loop's inputs (:func:`ancf2d.kernel.element_loop`) and buffers."""

    derivatives: np.ndarray  #: (nel, nq, 2, nb) derivatives of the scalar basis functions
    weights: np.ndarray  #: (nel, nq) quadrature weight x Jacobian x thickness
    elements: np.ndarray  #: (nel, nb) scalar DOF of each local function
    law: int  #: the law's id (:mod:`ancf2d.laws`)
    parameters: np.ndarray  #: the law's parameters
    scatter: np.ndarray  #: (nel, 4 nb²) positions of element entries in the tangent's data
    tangent: np.ndarray  #: buffer: the tangent's CSR data (nnz)
    magnitude: np.ndarray  #: buffer: summed magnitudes of the force contributions (n)
    placeholder: np.ndarray  #: a one-entry buffer passed for an unused magnitude or tangent


class Reduction(NamedTuple):
    """The elimination u = T z + g (T in CSR, n x m) and the buffers of the full vectors."""

    t_indptr: np.ndarray
    t_indices: np.ndarray
    t_data: np.ndarray
    offset: np.ndarray  #: g, m
    displacement: np.ndarray  #: buffer: u (n)
    force: np.ndarray  #: buffer: Q(u) (n), N


class LinearSystem(NamedTuple):
    """The reduced tangent's storage and factorisation (:class:`ancf2d.linalg.ReducedPattern`
    and its :class:`~ancf2d.linalg.Factorization`)."""

    kind: int  #: storage kind code (band or CSR)
    key: int  #: SuperLU slot of the factorisation (CSR storage)
    band_rows: int  #: rows of the band storage
    order: np.ndarray  #: the reduced coordinates' ordering (RCM for band storage)
    op_indptr: np.ndarray  #: the reduction operator: storage = op @ (kernel's tangent data)
    op_indices: np.ndarray
    op_data: np.ndarray
    storage: np.ndarray  #: the matrix's storage, holding its factors after factorisation


class ReducedMass(NamedTuple):
    """The reduced mass M_r = Tᵀ M T: CSR for products, and in the tangent's storage."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    storage: np.ndarray


class NewtonSettings(NamedTuple):
    """Settings of the Newton core (:func:`ancf2d.solvers.newton.newton`): the static Newton
    iterations and the pseudo-time steps of dynamic relaxation."""

    load_norm: float  #: ‖Tᵀ Q_e‖ at load factor 1, N: the residual's scale (statics: NaN,
    #: computed by :func:`~ancf2d.solvers.newton.static_newton`)
    tolerance: float  #: on the relative residual
    increment_tolerance: float  #: on the last increment, m (inf: no test)
    extent: float  #: length added to ‖z‖ in the coordinates' round-off test, m
    max_iterations: int
    line_search: bool
    loose: float  #: relative residual accepted once Newton stagnates (< 0: none)
    contraction: float  #: keep the factors while the residual falls below this fraction of
    #: the previous one (< 0: a fresh tangent at every iteration)
    max_stagnation: int  #: give up after this many stagnating iterations in a row (0: never)


class Equation(NamedTuple):
    """The equation R(z) = Tᵀ[Q(T z + g) - λ Q_e] + a M_r (z - z₀) + c = 0 of the Newton core,
    with the tangent K_r + a M_r: statics for a = 0, a backward-Euler step of dynamic
    relaxation for a = 1/h² + c_d/h and c = -M_r v₀/h."""

    external: np.ndarray  #: Q_e (n), N
    load_factor: float  #: λ
    mass: ReducedMass  #: M_r (empty arrays where a = 0)
    mass_factor: float  #: a, 1/s²
    start: np.ndarray  #: z₀ (m; empty where a = 0)
    constant: np.ndarray  #: c (m), N (empty where a = 0)


class NewtonWork(NamedTuple):
    """The Newton core's buffers and the state that it keeps between calls (a solve may be
    run in chunks of iterations, :func:`ancf2d.solvers.newton.iterate`)."""

    residual: np.ndarray  #: R at the current iterate (m), N
    static: np.ndarray  #: its static part Tᵀ[Q - λ Q_e] (m), N, where a != 0
    values: np.ndarray  #: float64: relative residual, its floor, the previous one, last step
    counts: np.ndarray  #: int64: iterations, growth, stagnation, started, factorizations,
    #: factors valid (kept across solves), negative pivots of the last factorisation


class FactorizedMass(NamedTuple):
    """The reduced mass in CSR and its factorisation (explicit integration)."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    kind: int
    key: int
    band_rows: int
    order: np.ndarray
    factors: np.ndarray


class AlphaSettings(NamedTuple):
    """Settings of the generalized-α loop (:func:`ancf2d.solvers.generalized_alpha.advance`)."""

    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float
    damping: float  #: mass-proportional α, 1/s
    dt: float  #: s
    t_end: float  #: s
    tolerance: float  #: Newton's, on the residual relative to ‖Tᵀ Q_e‖
    root_tolerance: float  #: √tolerance
    extent: float  #: size of the body, m
    max_newton: int  #: (the residual's scale ‖Tᵀ Q_e‖, 1 without a load, is the loop's own)


class CentralSettings(NamedTuple):
    """Settings of the central-difference loop."""

    damping: float  #: mass-proportional α, 1/s
    dt: float  #: s
    t_end: float  #: s

