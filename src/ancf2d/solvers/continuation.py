r"""Arc-length continuation of the static equilibrium path (Crisfield's cylindrical method).

Load control fixes the load factor λ of each step and cannot pass a limit point, where the
load goes through a maximum along the path (the tangent turns singular there and Newton at a
slightly larger load has no nearby solution). Arc-length continuation makes λ an unknown and
adds a constraint on the size of the step instead: Crisfield's cylindrical arc length

    r(z, λ) = Tᵀ[Q(T z + g) - λ Q_e] = 0,      ‖z - z_n‖² = Δl²,

(M. A. Crisfield, "A fast incremental/iterative solution procedure that handles
'snap-through'", Computers & Structures 13 (1981) 55-62; Non-linear Finite Element Analysis
of Solids and Structures, vol. 1, Wiley 1991, Sec. 9.3). Each step is

* a **predictor** along the tangent, K δt = q (q = Tᵀ Q_e), Δλ = ± Δl / ‖δt‖, the sign that of
  the previous increment's projection on δt, Δz_{n-1} · δt (so that the path goes on through a
  limit point, where δt changes direction; the first step goes up in λ);
* **corrector** iterations: with K at the iterate, δr = -K⁻¹ r and δt = K⁻¹ q, the iterate
  moves by δr + δλ δt with δλ a root of the quadratic ‖Δz + δr + δλ δt‖² = Δl²; of the two real
  roots the one whose new increment makes the smaller angle with the old one (the larger
  (Δz + δr + δλ δt) · Δz) is taken, so that the iteration does not turn back along the path.
  Complex roots, a singular tangent, a growing or non-finite residual or too many
  iterations fail the step;
* a failed step is retried with half the arc length; a converged one adapts the next arc
  length to the effort, Δl ← Δl √(5 / iterations), within [Δl/2, 2 Δl] (no upper bound:
  past a buckling load the displacement per unit load grows by orders of magnitude).

The first arc length is the length of the last converged increment: of the last load step
where "auto" switches from load control, or of a first load step of Δλ₀ = 1/``load_steps``,
halved until Newton converges to a stable state (a large first step can land on a far-away,
unstable equilibrium: at p = 100 one load step of 0.2 gives an inverted clamp corner and a
negative eigenvalue); where that first step is the whole load (``load_steps`` = 1) and
converges to a stable state, it is the answer. A step is converged by
the static solver's tests (the residual relative to ‖q‖ below the tolerance, or at its
round-off floor, with a small increment; or an increment at the coordinates' round-off). The
continuation stops at λ = 1: when a step crosses it, Newton at λ = 1 from the linear
interpolation between the two states gives the answer; where that Newton fails the step is
retried shorter. After every converged step the tangent is factorised at the converged state
(it serves the next predictor) and its negative pivots count its negative eigenvalues.
"""

import numpy as np

from ..errors import SolverError
from ..linalg import solve_storage
from .convergence import is_at_roundoff
from .newton import factorize_tangent, new_work, residual_and_floor, static_equation

GROWTH, TARGET_ITERATIONS = 2.0, 5


class _Tangent:
    """The problem's compiled arrays: residual, tangent factorisation and solves."""

    def __init__(self, problem, reduced_load):
        self.problem = problem
        self.arrays = problem._prepare()
        self.linear = self.arrays[2]
        self.load = reduced_load
        self.scale = float(np.linalg.norm(reduced_load))
        self.work = new_work(reduced_load.shape[0])

    def residual(self, z, load_factor):
        """(r(z, λ) (a copy), ‖r‖ / ‖q‖, its round-off floor / ‖q‖)."""
        buffer = self.work.residual
        norm, floor = residual_and_floor(self.arrays[0], self.arrays[1],
                                         static_equation(self.problem.external_force,
                                                         load_factor), z, buffer,
                                         self.work.static)
        return buffer.copy(), norm / self.scale, floor / self.scale

    def factorize(self, z):
        return factorize_tangent(*self.arrays, z)

    def solve(self, rhs):
        s = self.linear
        return solve_storage(s.kind, s.key, s.storage, s.band_rows, s.order,
                             np.ascontiguousarray(rhs, dtype=float))


def _corrector(tangent, problem, z0, load0, z, load, arc):
    """Corrector iterations of one arc-length step from the predicted (z, λ); returns
    (z, λ, iterations, relative residual) or None when the step fails."""
    previous = np.inf
    growth = 0
    for iteration in range(1, problem.max_iterations + 1):
        r, norm, floor = tangent.residual(z, load)
        if not np.isfinite(norm):
            return None
        growth = growth + 1 if norm > previous else 0
        if growth >= 3 or norm > 1e6 * max(previous, 1.0):
            return None
        previous = norm
        if not tangent.factorize(z):
            return None
        dr = -tangent.solve(r)
        dt = tangent.solve(tangent.load)
        if not (np.all(np.isfinite(dr)) and np.all(np.isfinite(dt))):
            return None
        dz = z - z0
        base = dz + dr
        a, b, c = dt @ dt, 2.0 * (dt @ base), base @ base - arc * arc
        disc = b * b - 4.0 * a * c
        if disc < 0.0 or a == 0.0:
            return None
        root = np.sqrt(disc)
        candidates = ((-b + root) / (2.0 * a), (-b - root) / (2.0 * a))
        dl = max(candidates, key=lambda x: (base + x * dt) @ dz)
        correction = dr + dl * dt
        z = z + correction
        load += dl
        problem.stats.newton_iterations += 1
        step = float(np.linalg.norm(correction))
        r, norm, floor = tangent.residual(z, load)
        if (norm <= max(problem.tolerance, floor) and step <= problem.increment_tolerance) \
                or is_at_roundoff(step, norm, z, problem._extent, problem.tolerance):
            return z, load, iteration, norm
    return None


def _first_step(problem, tangent, z, load, increment):
    """A load step that sets the first arc length: Newton at λ + Δλ, the increment halved
    until Newton converges to a stable state (a large first step can land on an unstable,
    far-away equilibrium). Returns (z, λ, Δz)."""
    count = problem.stats.cutbacks
    while increment >= 1e-4 * (1.0 / problem.load_steps):
        trial, _, _, ok = problem._newton(z, load + increment, count=False)
        if ok and tangent.factorize(trial) and problem._factors.negative_pivots() == 0:
            problem.stats.load_steps += 1
            problem._record(trial, load + increment, 0)
            return trial, load + increment, trial - z
        problem.stats.cutbacks += 1
        increment *= 0.5
    raise SolverError(f"arc-length: no stable first load step from load factor {load:.6g} "
                      f"({problem.stats.cutbacks - count} cut-backs)")


def arc_length(problem, z, load, reduced_load, increment):
    """Follow the equilibrium path of a :class:`~ancf2d.solvers.static.StaticProblem` by
    arc-length continuation from the converged state (z, λ) up to λ = 1.

    Parameters
    ----------
    problem : StaticProblem
        Its tolerances, iteration limits and ``max_arc_steps``; its ``path`` and ``stats``
        receive the converged steps.
    z : ndarray
        Independent coordinates of the converged start, m (and dimensionless gradients).
    load : float
        Its load factor.
    reduced_load : ndarray
        q = Tᵀ Q_e, N.
    increment : float
        Load increment of the first step, where the path has fewer than two states; its
        length sets the first arc length (otherwise the last converged increment does).

    Returns
    -------
    ndarray
        z at λ = 1.

    Raises
    ------
    SolverError
        When a step fails at an arc length 1e-4 times the first, or after ``max_arc_steps``
        steps without reaching λ = 1.
    """
    tangent = _Tangent(problem, reduced_load)
    z = np.array(z, dtype=float)
    if len(problem.path) >= 2:
        previous = z - problem.path[-2].z  # the last converged increment Δz
    else:
        if not problem.path:
            if not tangent.factorize(z):
                raise SolverError(f"arc-length: the tangent is singular at the start, load "
                                  f"factor {load:.6g}")
            problem._record(z, load, problem._factors.negative_pivots())
        z, load, previous = _first_step(problem, tangent, z, load, increment)
        if load >= 1.0 - 1e-14:  # one load step of 1 (load_steps = 1) reached the answer
            return z
    arc = first = float(np.linalg.norm(previous))
    if not tangent.factorize(z):
        raise SolverError(f"arc-length: the tangent is singular at load factor {load:.6g}")
    for _ in range(problem.max_arc_steps):
        direction = tangent.solve(reduced_load)
        sign = 1.0 if previous is None or previous @ direction >= 0.0 else -1.0
        dl = sign * arc / float(np.linalg.norm(direction))
        result = _corrector(tangent, problem, z, load, z + dl * direction, load + dl, arc)
        final = None
        if result is not None and result[1] >= 1.0 > load:
            zs, ls = result[:2]
            guess = z + (1.0 - load) / (ls - load) * (zs - z)
            trial, _, final_norm, ok = problem._newton(guess, 1.0, count=False)
            final = trial if ok else None
            if final is None:
                result = None
        if result is None:
            problem.stats.cutbacks += 1
            arc *= 0.5
            if arc < 1e-4 * first:
                raise SolverError(
                    f"arc-length continuation failed even with an arc length of {2 * arc:.3g} "
                    f"({2 * arc / first:.3g} of the first); last converged load factor "
                    f"{load:.6g} after {problem.stats.arc_length_steps} arc-length steps; "
                    f"{problem.diagnosis(z)}", load_factor=load,
                    displacement=problem.elimination.expand(z))
            if not tangent.factorize(z):  # the failed corrector left other factors
                raise SolverError(f"arc-length: the tangent is singular at load factor "
                                  f"{load:.6g}")
            continue
        zs, ls, iterations, norm = result
        if final is not None:
            zs, ls, norm = final, 1.0, final_norm
        previous = zs - z
        z, load = zs, ls
        problem.stats.arc_length_steps += 1
        problem.stats.history.append((load, iterations, float(norm)))
        if not tangent.factorize(z):
            raise SolverError(f"arc-length: the tangent is singular at the converged load "
                              f"factor {load:.6g}")
        problem._record(z, load, problem._factors.negative_pivots())
        if final is not None:
            return z
        arc *= min(max(np.sqrt(TARGET_ITERATIONS / max(iterations, 1)), 1.0 / GROWTH), GROWTH)
    raise SolverError(f"arc-length continuation did not reach load factor 1 within "
                      f"{problem.max_arc_steps} steps; last converged load factor {load:.6g}",
                      load_factor=load, displacement=problem.elimination.expand(z))
