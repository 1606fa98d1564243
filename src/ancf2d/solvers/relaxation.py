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

solved by Newton with the consistent tangent K_r(z) + (1/h² + c/h) M_r: the compiled Newton
core that statics uses (:mod:`ancf2d.solvers.newton`), on the equation
R(z) = Tᵀ[Q - Q_e] + a M_r (z - z_n) + c with a = 1/h² + c/h and c = -M_r v_n/h (the
kernel's affine residual), the tangent reduced into the storage of
:class:`~ancf2d.linalg.ReducedPattern` (band LDLᵀ or SuperLU). Why backward Euler
and not the average-acceleration Newmark rule: it is L-stable, so the modes that the step does
not resolve (ω h ≫ 1) are annihilated within a step, whereas the trapezoidal rule keeps them
ringing at amplification → 1, and the residual, which weighs the modes by ω², would stall; its
first-order error only changes the transient, and at h = T/20 its numerical damping of the
lowest mode (≈ 15 % of c) is small. It is also the simplest. The Newton iteration reuses the
factorised matrix across iterations and steps while the residual falls by at least a factor 4
per iteration (then it only needs the elastic force, not the tangent), and refactorises at the
current state otherwise; ``newton_iterations`` counts the linear solves, ``factorizations``
the refactorisations. Each step is solved to a relative residual of max(tolerance/10, 1e-3 ×
the current static residual), or ten times that once Newton stagnates, or to the step
residual's round-off floor (1000 ε times its summed magnitudes, the mass terms included), or
until the Newton correction is at the round-off of the coordinates (1e3 ε ‖z‖) with the
residual below the square root of the step's tolerance (the static solver's tests): an
inexact step only perturbs the transient, and a state at rest is a fixed point of the step
whatever the inner tolerance. A step whose Newton iteration fails is halved and retried
(``cutbacks``); the step grows back after two steps (:mod:`ancf2d.solvers.stepping`, the
controller that statics shares).

The run stops when ‖r(z)‖ ≤ tolerance ‖Tᵀ Q_e‖ (the static criterion) and the damping force is
negligible too, ‖c M_r ż‖ ≤ tolerance ‖Tᵀ Q_e‖ (so that a state passing through equilibrium
with speed does not count as converged); or, where the tolerance asks for more than double
precision gives, when the body is at rest to the round-off of its coordinates: a nominal step
at the current speed, h ‖ż‖, changes z by at most 1e3 ε ‖z‖, with ‖r(z)‖ below √tolerance
‖Tᵀ Q_e‖ (:func:`~ancf2d.solvers.convergence.is_at_roundoff`, the static Newton's test on its
correction). The residual of a slender body has a floor far above the force round-off: the
strains are small differences of large coordinates (positions and slopes), so an error of one
ulp in the coordinates moves the residual by about ε ‖|K_r| |z|‖, measured 1e-8 of the load on
a 2432 strip of 20 x 4 cells with L/h = 50 at every load scale (the kernel works on the
displacement, so that floor is relative to it). Below the floor the run would never stop;
at rest to round-off it agrees with Newton's answer to ~1e-12. The round-off test is relative
to ‖z‖ (plus ‖g‖ of prescribed displacements), not to the body's size as in the static test:
under a small load, 1e3 ε times the body's size would pass a body still moving by far more
than the round-off of its displacement. A run that
gets to neither within ``max_steps`` steps raises :class:`~ancf2d.errors.SolverError` with
the residual reached and the pseudo-time.
"""

import math
import time

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._jit import prepare
from ..compiled.abi import Equation, NewtonSettings
from ..errors import SolverError
from .convergence import is_at_roundoff, vector_norm
from .inversion import check_inversion
from .linear import tiny_load_answer
from .newton import FACTORED, FACTORIZATIONS, ITERATIONS, factorize_at, iterate, new_work, newton
from .status import CONVERGED, Record
from .stepping import StepController

PERIOD_METHODS = ("eigen", "trial")

#: Below this many unknowns the eigenproblem is solved densely.
DENSE_LIMIT = 64
#: Up to this many unknowns a failed sparse eigensolve falls back to a dense one.
DENSE_FALLBACK_LIMIT = 3000


class RelaxationStats(Record):
    """Counters of a dynamic-relaxation solve."""

    def __init__(self):
        self.pseudo_time_steps = 0
        self.period_s = None
        self.newton_iterations = 0
        self.factorizations = 0
        self.cutbacks = 0
        self.pseudo_time_s = 0.0
        self.relative_residual = None
        self.min_jacobian = None  # smallest det F (beam: |r'|) of the answer
        self.wall_time_s = 0.0
        self.period_wall_time_s = 0.0
        self.history = []  # (pseudo-time, relative residual, damping)

    def as_dict(self):
        """The stats of the results JSON. ``load_steps`` is 1 (the full load from the start)
        and ``cutbacks`` counts halved pseudo-time steps, as the static keys of that name."""
        return {"pseudo_time_steps": self.pseudo_time_steps, "period_s": self.period_s,
                "newton_iterations": self.newton_iterations, "wall_time_s": self.wall_time_s,
                "relative_residual": self.relative_residual,
                "factorizations": self.factorizations, "load_steps": 1,
                "cutbacks": self.cutbacks, "min_jacobian": self.min_jacobian}


class RelaxationProblem:
    """A static problem solved by damped dynamic relaxation; it owns its integrator.

    Parameters
    ----------
    model, elimination, external_force
        As for :class:`~ancf2d.solvers.static.StaticProblem`; the load Q_e is applied in full
        from the start.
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
        self.external_force = np.ascontiguousarray(external_force, dtype=float)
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
        self._compiled = None
        self._factored_shift = None
        self._offset_norm = float(vector_norm(np.ascontiguousarray(elimination.g, dtype=float)))

    def prepare(self):
        """Build the compiled step's arrays and load its code: the element loop, the Newton
        core, the factorisation, the stop test and the inversion check (set-up time, not
        solve time)."""
        self.model.kernel.prepare()
        self.model.kernel.prepare_min_jacobian()
        _, _, work = self._prepare()
        z = np.zeros(work.residual.shape[0])
        prepare(is_at_roundoff, 1.0, 1.0, z, 1.0, 1.0)  # the stop at rest
        prepare(vector_norm, z)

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
        return self.model.mass_for(self.density)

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
    def _prepare(self):
        """The compiled step's arrays, built once: (ElementArrays, Reduction, LinearSystem) of
        the kernel and the reduced pattern, M_r as a
        :class:`~ancf2d.compiled.abi.ReducedMass` (CSR and the tangent's storage) and the
        Newton core's work record."""
        if self._compiled is None:
            from ..compiled.abi import ReducedMass
            from ..linalg import Factorization

            kernel, elim = self.model.kernel, self.elimination
            pattern = kernel.reduced_pattern(elim)
            mass = sp.csr_matrix(self._reduced_mass())
            mass.sort_indices()
            self._mass_csr = mass
            reduced_mass = ReducedMass(mass.indptr.astype(np.int64),
                                       mass.indices.astype(np.int64),
                                       np.ascontiguousarray(mass.data, dtype=float),
                                       pattern.reduce(kernel.pattern_data(self.mass_matrix)))
            self._factors = Factorization(pattern, np.empty(pattern.storage_size))
            arrays = (kernel.element_arrays(magnitude=True, into=self._factors),
                      kernel.reduction(elim), self._factors.linear_system())
            work = new_work(pattern.size)
            self._compiled = (arrays, reduced_mass, work)
            # the compiled entries of the step (ElasticKernel.compiled_entry: no per-call type
            # dispatch); every argument has its type by construction
            z = np.zeros(pattern.size)
            self._newton = kernel.compiled_entry(
                newton, elim, *arrays, Equation(self.external_force, 1.0, reduced_mass, 1.0, z,
                                                z), z, self._settings(1.0, 1.0), work, 1)
            self._factorize_at = kernel.compiled_entry(factorize_at, elim, *arrays,
                                                       reduced_mass.storage, 1.0, z)
        return self._compiled

    def _settings(self, scale, relative):
        """The Newton core's settings for a step taken where the static residual is
        ``relative``: tolerance max(tolerance/10, 1e-3 relative), ``loose`` ten times that once
        Newton stagnates, no test on the increment, the factors kept while the residual falls
        by a factor 4, the coordinates' round-off relative to themselves (the kernel works on
        displacements, so their round-off scales with them)."""
        return NewtonSettings(scale, max(0.1 * self.tolerance, 1e-3 * relative), np.inf,
                              self._offset_norm, self.max_iterations, False,
                              max(self.tolerance, 1e-2 * relative), 0.25, 4)

    def _step(self, z0, v0, h, damping, settings):
        """One backward-Euler step from (z0, v0) (compiled Newton core). Returns (z, r): the
        state and its static residual r(z) = Tᵀ[Q - Q_e]; None when Newton fails."""
        arrays, mass, work = self._prepare()
        stats = self.stats
        shift = 1.0 / h**2 + damping / h
        if not work.counts[FACTORED] or self._factored_shift != shift:
            work.counts[FACTORED] = 0
            stats.factorizations += 1
            if not self._factorize_at(*arrays, mass.storage, shift, z0):  # at the step's start
                return None
            work.counts[FACTORED], self._factored_shift = 1, shift
        z = z0 + h * v0
        equation = Equation(self.external_force, 1.0, mass, shift, z0.copy(),
                            -(self._mass_csr @ v0) / h)
        report = None
        if self.progress is not None and getattr(self.progress, "enabled", True):
            def report(iteration, norm):
                self.progress(self._progress_shown, f"{stats.pseudo_time_steps} steps; step "
                              f"{stats.pseudo_time_steps + 1}: Newton iteration {iteration}, "
                              f"residual {norm:.2e}", force=False)
        status = iterate(self._newton, (*arrays, equation, z, settings, work), work,
                         settings.max_iterations, report)
        stats.newton_iterations += int(work.counts[ITERATIONS])
        stats.factorizations += int(work.counts[FACTORIZATIONS])
        if status != CONVERGED:
            return None
        return z, work.static.copy()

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
        self._prepare()
        mass = self._mass_csr
        v = np.zeros_like(z)
        t, moving = 0.0, 0.0
        steps = StepController(nominal, nominal * 2.0**-12)
        relative = float(vector_norm(self._Tt @ self.model.kernel.force(elim.expand(z))
                                        - self._reduced_load)) / scale
        stats.relative_residual = relative
        while stats.pseudo_time_steps < self.max_steps:
            h = steps.propose()
            step = self._step(z, v, h, damping, self._settings(scale, relative))
            if step is None:
                stats.cutbacks += 1
                self._prepare()[2].counts[FACTORED] = 0
                if not steps.reject():
                    stats.wall_time_s = time.perf_counter() - start
                    raise SolverError(
                        f"dynamic relaxation: Newton failed on the pseudo-time step after t = "
                        f"{t:.6g} s even with a step of {steps.failed:.3g} s (T = {period:.6g} "
                        f"s); last converged pseudo-time {t:.6g} s ({t / period:.3g} periods, "
                        f"{stats.pseudo_time_steps} steps) with relative residual "
                        f"{relative:.3g}", displacement=self.displacement)
                continue
            z_new, static = step
            v = (z_new - z) / h
            z, t = z_new, t + h
            stats.pseudo_time_steps += 1
            self.displacement = elim.expand(z)
            relative = float(vector_norm(static)) / scale
            moving = damping * float(vector_norm(mass @ v)) / scale
            stats.relative_residual, stats.pseudo_time_s = relative, t
            stats.history.append((t, relative, moving))
            if self.progress is not None:
                self._report(stats.history[0][1] if stats.history else relative, relative,
                             moving)
            if (relative <= self.tolerance and moving <= self.tolerance) or is_at_roundoff(
                    nominal * float(vector_norm(v)), relative, z, self._offset_norm,
                    self.tolerance):
                stats.wall_time_s = time.perf_counter() - start
                return self.displacement
            steps.accept()
        stats.wall_time_s = time.perf_counter() - start
        raise SolverError(
            f"dynamic relaxation did not reach the tolerance {self.tolerance:.3g} within "
            f"max_steps = {self.max_steps} pseudo-time steps: relative residual {relative:.3g} "
            f"(damping force {moving:.3g}); last converged pseudo-time {t:.6g} s "
            f"({t / period:.3g} periods of T = {period:.6g} s)",
            displacement=self.displacement)
