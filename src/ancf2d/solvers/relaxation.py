r"""Static equilibrium by damped dynamic relaxation, the paper's method (Sec. 4, Eqs. 23-24).

Theory
------
Instead of solving the static equations Tᵀ[Q(u) - Q_e] = 0 by Newton with load stepping, follow
the motion of the body, released at rest in the undeformed state under the *full* dead load,

    M ü + D u̇ + Q(u) = Q_e,        D = (4π/T) M,                              (23), (24)

until it comes to rest. With the supports eliminated, u = T z + g, the motion is

    M_r z̈ + c M_r ż + r(z) = 0,    M_r = Tᵀ M T,  r(z) = Tᵀ[Q(T z + g) - Q_e],  c = 4π/T.

A state at rest (ż = z̈ = 0) satisfies r(z) = 0: the end of the motion is the static solution,
whatever the mass, the damping and the step of the integrator. Near a stable equilibrium the
linearised motion is a set of damped modes ẍ + c ẋ + ω² x = 0. T is the period of the lowest
mode, ω₁ = 2π/T, so c = 2ω₁: the lowest mode is damped critically (ζ₁ = c/(2ω₁) = 1) and
decays as (1 + ω₁t) e^{-ω₁t}; every higher mode is underdamped (ζ = ω₁/ω < 1) and its envelope
decays as e^{-ct/2} = e^{-2πt/T}, a factor e^{-2π} ≈ 1/535 per period, whatever its frequency.
A relative residual of 1e-10 is thus reached after about four to six periods. Unlike Newton
from the undeformed state, the motion cannot jump: it feels the load gradually, which is why
the method is robust where Newton with a single load step fails (large loads, strongly
nonlinear paths). It costs more than Newton where Newton works.

Period
------
``period_method = "eigen"`` (the default) solves K_r φ = ω² M_r φ for the lowest ω, with K_r the
reduced linear stiffness at the undeformed state: sparse, by ARPACK in shift-invert mode about
σ = 0 (one sparse factorisation of K_r, the cost of a Newton iteration, plus a few solves), dense
for tiny systems. It is deterministic, independent of the size and form of the load, and
accurate to round-off. ``"trial"`` does what the paper did (a test simulation): a short
*undamped* run from rest under the load, here linearised about the undeformed state (so that
the period does not depend on the load's size, and no undamped nonlinear run is needed), with
the average-acceleration Newmark rule (no numerical damping, period error (ω₁h)²/12 ≈ 5e-4
at h = T/80); T is twice the time of the first turning point, the first zero of the velocity
of the static-deflection coordinate q(t) = z_sᵀ M_r z(t), z_s = K_r⁻¹ Tᵀ Q_e (a projection that
suppresses the higher modes: they enter the velocity of q with weight (ω₁/ω)³). It measures the
lowest mode *that the load excites*; a load orthogonal to the lowest mode (say, pure axial
tension of a beam) gives the period of the mode it drives instead. ``period`` skips the
estimate. Any period > 0 leads to the same static solution; a poor one only costs steps.

Without ``material.density`` a fictitious density of 1 kg/m³ is used: the static solution does
not depend on the mass (see above); the period (``period_s``) is then that of the fictitious
body, in the same pseudo-time in which a given ``period`` is read.

Integrator
----------
Fine meshes are stiff, ω_max/ω₁ ~ 1e3 - 1e5, so an explicit method would need steps h < 2/ω_max,
i.e. 1e3 - 1e5 steps per period. The equations are integrated instead by the implicit
**backward Euler** rule with the fixed step h = T / ``steps_per_period``:

    v_{n+1} = (z_{n+1} - z_n)/h,  a_{n+1} = (v_{n+1} - v_n)/h,
    R(z_{n+1}) = M_r (a_{n+1} + c v_{n+1}) + r(z_{n+1}) = 0,

solved by Newton with the consistent tangent K_r(z) + (1/h² + c/h) M_r. Why backward Euler
and not the average-acceleration Newmark rule: it is L-stable, so the modes that the step does
not resolve (ω h ≫ 1) are annihilated within a step, whereas the trapezoidal rule keeps them
ringing at amplification → 1, and the residual, which weighs the modes by ω², would stall; its
first-order error only changes the transient, and at h = T/20 its numerical damping of the
lowest mode (≈ 15 % of c) is small. It is also the simplest. The Newton iteration reuses the
factorised tangent across iterations and steps while the residual falls by at least a factor 4
per iteration (then it only needs the elastic force, not the tangent), and refactorises at the
current state otherwise; ``newton_iterations`` counts the linear solves, ``factorizations``
the refactorisations. Each step is solved to a relative residual of max(tolerance/10, 1e-3 ×
the current static residual), or ten times that once Newton stagnates (the round-off floor of
the residual of a fine mesh can lie near tolerance/10): an inexact step only perturbs the
transient, and a state at rest is a fixed point of the step whatever the inner tolerance. A
step whose Newton iteration fails is halved and retried (``cutbacks``); the step grows back
after easy steps.

The run stops when ‖r(z)‖ ≤ tolerance ‖Tᵀ Q_e‖ (the static criterion) and the damping force is
negligible too, ‖c M_r ż‖ ≤ tolerance ‖Tᵀ Q_e‖ (so that a state passing through equilibrium
with speed does not count as converged). A run that does not get there within ``max_steps``
steps raises :class:`~ancf2d.errors.SolverError` with the residual reached and the pseudo-time.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .convergence import vector_norm
from .inversion import check_inversion
from .linear import tiny_load_answer

PERIOD_METHODS = ("eigen", "trial")

#: Below this many unknowns the eigenproblem is solved densely.
DENSE_LIMIT = 64
#: Up to this many unknowns a failed sparse eigensolve falls back to a dense one.
DENSE_FALLBACK_LIMIT = 3000


@dataclass
class RelaxationStats:
    """Counters of a dynamic-relaxation solve."""

    pseudo_time_steps: int = 0
    period_s: float | None = None
    newton_iterations: int = 0
    factorizations: int = 0
    cutbacks: int = 0
    pseudo_time_s: float = 0.0
    relative_residual: float | None = None
    min_jacobian: float | None = None  # smallest det F (beam: |r'|) of the answer
    wall_time_s: float = 0.0
    period_wall_time_s: float = 0.0
    history: list = field(default_factory=list)  # (pseudo-time, relative residual, damping)

    def as_dict(self):
        """The stats of the results JSON. ``load_steps`` is 1 (the full load from the start)
        and ``cutbacks`` counts halved pseudo-time steps, as the static keys of that name."""
        return {"pseudo_time_steps": self.pseudo_time_steps, "period_s": self.period_s,
                "newton_iterations": self.newton_iterations, "wall_time_s": self.wall_time_s,
                "relative_residual": self.relative_residual,
                "factorizations": self.factorizations, "load_steps": 1,
                "cutbacks": self.cutbacks, "min_jacobian": self.min_jacobian}


class _StepFailed(Exception):
    """Internal: Newton on one pseudo-time step failed."""


class RelaxationProblem:
    """A static problem solved by damped dynamic relaxation; it owns its integrator.

    Parameters
    ----------
    model : ancf2d.model.Model
    elimination : ancf2d.constraints.Elimination
        The supports, eliminated for the displacement u.
    external_force : ndarray
        Dead generalised load Q_e, N, applied in full from the start.
    tolerance : float
        Relative residual ‖Tᵀ(Q - Q_e)‖ / ‖Tᵀ Q_e‖ at convergence (the damping force must be
        below it too).
    period : float, optional
        Period T of the lowest vibration mode, s; skips the estimate.
    period_method : {"eigen", "trial"}
        How to estimate T when ``period`` is not given (see the module docstring).
    max_steps : int
        Pseudo-time steps allowed before giving up.
    steps_per_period : int
        The step is h = T / steps_per_period.
    max_iterations : int
        Newton iterations per step before the step is halved.
    density : float, optional
        Mass density, kg/m³; default the material's, or 1 kg/m³ when it has none (the static
        solution does not depend on it).
    progress : callable, optional
        ``progress(fraction, note, force=...)`` after each pseudo-time step: the fraction of
        the decades from the first step's residual down to the tolerance
        (:class:`ancf2d.progress.ProgressBar`).
    allow_inverted : bool
        Accept a state at rest with det F <= 0 somewhere (``analysis.allow_inverted``).
    """

    def __init__(self, model, elimination, external_force, tolerance=1e-10, period=None,
                 period_method="eigen", max_steps=10000, steps_per_period=20,
                 max_iterations=25, density=None, progress=None, allow_inverted=False):
        if period_method not in PERIOD_METHODS:
            raise ValueError(f"period_method must be one of {PERIOD_METHODS}")
        if period is not None and not period > 0:
            raise ValueError("period must be > 0")
        self.model = model
        self.elimination = elimination
        self.external_force = np.asarray(external_force, float)
        self.tolerance = float(tolerance)
        self.period = None if period is None else float(period)
        self.period_method = period_method
        self.max_steps = int(max_steps)
        self.steps_per_period = int(steps_per_period)
        self.max_iterations = int(max_iterations)
        self.allow_inverted = bool(allow_inverted)
        if density is None:
            density = model.material.density if model.material.density is not None else 1.0
        self.density = float(density)
        self.stats = RelaxationStats()
        self.progress = progress  # progress(fraction of the residual's decades, note)
        self._progress_shown = 0.0
        self.displacement = None  # the last converged state, also after a failure
        self._Tt = elimination.T.T.tocsr()
        self._reduced_load = self._Tt @ self.external_force
        self._mass_r = None
        self._lu = None
        self._lu_shift = None

    def prepare(self):
        """Load the compiled element loop (set-up time, not solve time)."""
        self.model.kernel.prepare()

    def _report(self, first, relative, moving):
        """The progress bar: decades of max(residual, damping force) from the first step's
        residual down to the tolerance."""
        now = max(relative, moving, self.tolerance)
        span = math.log10(max(first, 10.0 * self.tolerance) / self.tolerance)
        fraction = min(max(1.0 - math.log10(now / self.tolerance) / span, 0.0), 1.0)
        fraction = self._progress_shown = max(fraction, self._progress_shown)  # never back
        self.progress(fraction, f"{self.stats.pseudo_time_steps} steps, residual "
                                f"{relative:.2e}", force=fraction == 1.0)

    # -- operators ---------------------------------------------------------------------------
    @property
    def mass_matrix(self):
        """The full mass matrix ρ b ∫ Sᵀ S (kg) with the density of this problem."""
        model = self.model
        return sp.kron(model.scalar_mass * (self.density * model.section_area), sp.eye(2),
                       format="csr")

    def _reduced_mass(self):
        """M_r = Tᵀ M T (CSC), built once."""
        if self._mass_r is None:
            self._mass_r = self.elimination.reduce_matrix(self.mass_matrix)
        return self._mass_r

    def _linear_stiffness(self):
        """Reduced tangent stiffness K_r at the state g (the undeformed one for a scene)."""
        tangent = self.model.kernel.tangent(self.elimination.g)
        return self.elimination.reduce_matrix(tangent)

    # -- period ------------------------------------------------------------------------------
    def eigen_period(self):
        """T = 2π/ω₁ from K_r φ = ω² M_r φ at the undeformed state, s."""
        stiffness, mass = self._linear_stiffness(), self._reduced_mass()
        n = stiffness.shape[0]
        omega2 = None
        if n > DENSE_LIMIT:
            try:
                start = np.random.default_rng(0).standard_normal(n)
                omega2 = float(spla.eigsh(stiffness, k=1, M=mass, sigma=0.0, which="LM",
                                          v0=start, return_eigenvectors=False)[0])
            except (spla.ArpackError, spla.ArpackNoConvergence, RuntimeError) as error:
                if n > DENSE_FALLBACK_LIMIT:
                    raise SolverError(f"the lowest vibration period could not be computed "
                                      f"({error}); give analysis.period") from None
        if omega2 is None:
            omega2 = float(la.eigh(stiffness.toarray(), mass.toarray(), eigvals_only=True,
                                   subset_by_index=[0, 0])[0])
        if not omega2 > 0.0 or not math.isfinite(omega2):
            raise SolverError(f"the linear stiffness is not positive definite (lowest "
                              f"eigenvalue {omega2:.3g}): no vibration period")
        return 2.0 * math.pi / math.sqrt(omega2)

    def trial_period(self, steps_per_half=40, max_steps=800):
        """T from a short undamped trial run (linearised, average acceleration), s.

        The run starts at rest under the load; T is twice the time of the first zero of the
        velocity of q = z_sᵀ M_r z (z_s the linear static deflection), found by linear
        interpolation between steps. The first step size is T_R / (2 steps_per_half), T_R ≤ T
        the period of the Rayleigh quotient of z_s; it is refined if the turning point comes
        too early and enlarged if it does not come within ``max_steps``.
        """
        stiffness, mass = self._linear_stiffness(), self._reduced_mass()
        load = self._reduced_load
        if not np.any(load):
            raise SolverError("a trial run needs a load; give analysis.period or use "
                              "period_method = \"eigen\"")
        try:
            static = spla.splu(stiffness).solve(load)
        except RuntimeError:
            raise SolverError("the linear stiffness is singular: no vibration period") from None
        weight = mass @ static
        rayleigh = float(static @ load) / float(static @ weight)
        if not rayleigh > 0.0:
            raise SolverError("the linear stiffness is not positive definite: no vibration "
                              "period")
        h = 2.0 * math.pi / math.sqrt(rayleigh) / (2 * steps_per_half)
        for _ in range(8):
            turning, steps = self._trial_run(stiffness, mass, load, weight, h, max_steps)
            if turning is None:
                h *= 4.0
                continue
            if steps >= steps_per_half // 2:
                # the trapezoidal rule lengthens the period: tan(Ω h/2) = ω h/2 for a mode
                return math.pi * h / math.tan(math.pi * h / (2.0 * turning))
            h = turning / steps_per_half
        raise SolverError("the trial run found no turning point; give analysis.period or use "
                          "period_method = \"eigen\"")

    @staticmethod
    def _trial_run(stiffness, mass, load, weight, h, max_steps):
        """Undamped linear run from rest; (time of the first turning point or None, steps)."""
        lu = spla.splu(sp.csc_matrix(stiffness + (4.0 / h**2) * mass))
        z = np.zeros(len(load))
        v = np.zeros_like(z)
        mass_a = load.copy()  # M_r a_0 = load - K_r z_0
        speed = 0.0
        for step in range(1, max_steps + 1):
            z_new = lu.solve(load + mass @ ((4.0 / h**2) * z + (4.0 / h) * v) + mass_a)
            mass_a = (4.0 / h**2) * (mass @ (z_new - z)) - (4.0 / h) * (mass @ v) - mass_a
            v = 2.0 / h * (z_new - z) - v
            z = z_new
            new_speed = float(weight @ v)
            if step > 1 and new_speed <= 0.0 < speed:
                return h * (step - 1 + speed / (speed - new_speed)), step
            speed = new_speed
        return None, max_steps

    def estimate_period(self):
        """The period T used for the damping and the step, s (given, eigen or trial)."""
        if self.period is not None:
            return self.period
        if self.period_method == "trial":
            return self.trial_period()
        return self.eigen_period()

    # -- one step ----------------------------------------------------------------------------
    def _factor(self, z, shift):
        tangent = self.elimination.reduce_matrix(
            self.model.kernel.tangent(self.elimination.expand(z)))
        try:
            self._lu = spla.splu(sp.csc_matrix(tangent + shift * self._reduced_mass()))
        except RuntimeError:  # singular
            self._lu = None
            raise _StepFailed from None
        self._lu_shift = shift
        self.stats.factorizations += 1

    def _step(self, z0, v0, h, damping, inner, loose):
        """One backward-Euler step. Returns (z, v, r): state and static residual r(z).

        Converged when the step residual is below ``inner``, or below ``loose`` once Newton
        stagnates (the round-off floor of the residual).
        """
        mass = self._reduced_mass()
        shift = 1.0 / h**2 + damping / h
        if self._lu is None or self._lu_shift != shift:
            self._factor(z0, shift)
        kernel, elim = self.model.kernel, self.elimination
        z = z0 + h * v0
        previous, growth, stagnation = math.inf, 0, 0
        for _ in range(self.max_iterations):
            static = self._Tt @ kernel.force(elim.expand(z)) - self._reduced_load
            residual = mass @ (shift * (z - z0) - v0 / h) + static
            norm = float(vector_norm(residual))
            if not math.isfinite(norm):
                raise _StepFailed
            stagnation = stagnation + 1 if norm > 0.5 * previous else 0
            if norm <= inner or (norm <= loose and stagnation):
                return z, (z - z0) / h, static
            growth = growth + 1 if norm > previous else 0
            if growth >= 3 or stagnation >= 4:
                raise _StepFailed
            if norm > 0.25 * previous:  # slow: a fresh tangent at the current state
                self._factor(z, shift)
            dz = self._lu.solve(-residual)
            if not np.all(np.isfinite(dz)):
                raise _StepFailed
            z = z + dz
            self.stats.newton_iterations += 1
            previous = norm
        raise _StepFailed

    # -- driver ------------------------------------------------------------------------------
    def solve(self):
        """Relax (:meth:`_solve`) and check that the state at rest has no inverted element
        unless ``allow_inverted`` (``stats.min_jacobian``). Returns u."""
        displacement = self._solve()
        check_inversion(self.model, displacement, self.stats, self.allow_inverted,
                        "state at rest")
        return displacement

    def _solve(self):
        """Relax from rest in the undeformed state under the full load.

        Returns
        -------
        ndarray
            The displacement u of all coordinates at rest (e = e_ref + u).

        Raises
        ------
        SolverError
            When the tolerance is not reached within ``max_steps`` steps, or a step fails even
            when cut back; the message gives the residual reached and the last converged
            pseudo-time.
        """
        start = time.perf_counter()
        stats, elim = self.stats, self.elimination
        z = elim.restrict(np.zeros(self.model.n))
        self.displacement = elim.expand(z)
        scale = float(vector_norm(self._reduced_load))
        if scale == 0.0:
            stats.period_s = self.period
            stats.relative_residual = 0.0
            stats.wall_time_s = time.perf_counter() - start
            return self.displacement
        tiny = tiny_load_answer(self.model, elim, self.external_force)
        if tiny is not None:  # the linear answer is exact to round-off: nothing to relax
            self.displacement = tiny
            stats.period_s = self.period
            stats.relative_residual = 0.0
            stats.wall_time_s = time.perf_counter() - start
            return self.displacement
        period = self.estimate_period()
        stats.period_s = period
        stats.period_wall_time_s = time.perf_counter() - start
        damping = 4.0 * math.pi / period
        nominal = period / self.steps_per_period
        mass = self._reduced_mass()
        v = np.zeros_like(z)
        t, h, easy, moving = 0.0, nominal, 0, 0.0
        relative = float(vector_norm(self._Tt @ self.model.kernel.force(elim.expand(z))
                                        - self._reduced_load)) / scale
        stats.relative_residual = relative
        while stats.pseudo_time_steps < self.max_steps:
            inner = max(0.1 * self.tolerance, 1e-3 * relative) * scale
            loose = max(self.tolerance, 1e-2 * relative) * scale
            try:
                z_new, v_new, static = self._step(z, v, h, damping, inner, loose)
            except _StepFailed:
                stats.cutbacks += 1
                easy = 0
                h *= 0.5
                self._lu = None
                if h < nominal * 2.0**-12:
                    stats.wall_time_s = time.perf_counter() - start
                    raise SolverError(
                        f"dynamic relaxation: Newton failed on the pseudo-time step after t = "
                        f"{t:.6g} s even with a step of {2 * h:.3g} s (T = {period:.6g} s); "
                        f"last converged pseudo-time {t:.6g} s ({t / period:.3g} periods, "
                        f"{stats.pseudo_time_steps} steps) with relative residual "
                        f"{relative:.3g}", displacement=self.displacement) from None
                continue
            z, v, t = z_new, v_new, t + h
            stats.pseudo_time_steps += 1
            self.displacement = elim.expand(z)
            relative = float(vector_norm(static)) / scale
            moving = damping * float(vector_norm(mass @ v)) / scale
            stats.relative_residual, stats.pseudo_time_s = relative, t
            stats.history.append((t, relative, moving))
            if self.progress is not None:
                self._report(stats.history[0][1] if stats.history else relative, relative,
                             moving)
            if relative <= self.tolerance and moving <= self.tolerance:
                stats.wall_time_s = time.perf_counter() - start
                return self.displacement
            easy += 1
            if h < nominal and easy >= 2:
                h, easy = min(2.0 * h, nominal), 0
        stats.wall_time_s = time.perf_counter() - start
        raise SolverError(
            f"dynamic relaxation did not reach the tolerance {self.tolerance:.3g} within "
            f"max_steps = {self.max_steps} pseudo-time steps: relative residual {relative:.3g} "
            f"(damping force {moving:.3g}); last converged pseudo-time {t:.6g} s "
            f"({t / period:.3g} periods of T = {period:.6g} s)",
            displacement=self.displacement)
