"""Transient dynamics with exact constraints: generalized-α, Dormand-Prince 5(4), central
difference.

Equations of motion (Eq. 22 with mass-proportional damping), in the displacement u of the
coordinates from the undeformed ones, with the supports eliminated exactly, u = T z + g:

    M_r z'' + α M_r z' + Tᵀ Q(T z + g) = Tᵀ Q_e,     M_r = Tᵀ M T,

M the constant consistent mass matrix (Eq. 21), α the damping coefficient (1/s), Q the elastic
force and Q_e the constant dead load (gravity and others). M_r is factorised once. The system
starts at rest in the undeformed configuration.

* ``generalized-alpha`` (Chung & Hulbert 1993; :mod:`ancf2d.solvers.generalized_alpha`):
  implicit, second order, with spectral radius ρ∞ at infinite frequency; ρ∞ = 1 gives no
  numerical dissipation. Newton on each step with the effective tangent
  (1-α_m)/(β h²) M_r + (1-α_f) γ/(β h) D_r + (1-α_f) K_r. The factorised tangent is kept while
  Newton contracts fast (ratio of successive residuals < 0.1) and is rebuilt otherwise;
  ``jacobian_evaluations`` counts the rebuilds. A step is converged when the residual is
  below ``newton_tolerance`` times the load, or when the last correction is at the
  coordinates' round-off with a residual below its square root (fine meshes in large
  rotation, see :mod:`ancf2d.solvers.convergence`).
* ``rk45``: explicit Dormand-Prince 5(4) with adaptive steps (scipy's RK45, like MATLAB's
  ode45, which the paper used), driven step by step so that rejections are counted.
* ``central-difference`` (:mod:`ancf2d.solvers.central_difference`): explicit, fixed step,
  second order (velocity Verlet; the damping term is treated implicitly in closed form since
  D = α M). Stable for h < 2/ω_max (undamped), ω_max the highest eigenfrequency of the
  constrained system.

The step loops of generalized-α and the central difference are compiled and run from one
output sample to the next in one call; this class samples, keeps the energy account and
checks explicit runs for a blow-up at every sample.

Mass and tangent are reduced by the support elimination's operator built once
(:class:`~ancf2d.linalg.ReducedPattern`): band LDLᵀ for strips and beams, SuperLU otherwise.

An explicit run that produces a non-finite state (tested every step), or whose total energy
grows beyond a hundred times the energy scale of the run (|Q_e|₁ times the body's size, with no
absolute floor: tested at every sample and at least every 100 steps), stops with
:class:`~ancf2d.errors.SolverError`, giving the estimated critical step 2/ω_max. The central
difference refuses α h >= 2 (the damping is not resolved). Every run records its energy
balance error (``energy_error``, J: the largest |total + dissipated − initial| at the samples)
and ``energy_scale``; a generalized-α run off by more than ``ENERGY_TOLERANCE`` times the scale
stops with :class:`~ancf2d.errors.SolverError` (its Newton iterations converged, but to a
motion that is not the body's: the step is too long).

Each output sample also records the smallest det F over the quadrature points (``min_jacobian``;
the stretch |r'| for a beam): a value <= 0 means that elements turned inside out, which the
St. Venant-Kirchhoff law does not prevent under strong compression.

Energy bookkeeping: kinetic ½ z'ᵀ M_r z', strain U(u), potential of the dead loads −Q_eᵀ u
(gravity and other loads separately), and the dissipated work ∫ α z'ᵀ M_r z' dt (trapezoidal
rule over the steps). Without damping, kinetic + strain + potentials is conserved by the
physics; with damping, that sum plus the dissipated work is.
"""

import math
import time

import numpy as np
import scipy.sparse.linalg as spla

from .._jit import prepare
from ..compiled.abi import AlphaSettings, CentralSettings, FactorizedMass, ReducedMass
from ..errors import ArgumentError, SolverError
from ..linalg import Factorization
from .generalized_alpha import (
    CLOCK_SIZE,
    DISSIPATED,
    ENERGY,
    FACTORED_STEP,
    FORCE_EVALUATIONS,
    JACOBIAN_EVALUATIONS,
    MEASURE,
    MIN_JACOBIAN,
    NEWTON_ITERATIONS,
    PREVIOUS_DISSIPATED,
    PREVIOUS_TIME,
    START,
    STEPS,
    TIME,
)
from .generalized_alpha import advance as advance_alpha
from .generalized_alpha import coefficients as alpha_coefficients
from .status import CONVERGED, NOT_CONVERGED, Record

INTEGRATORS = ("generalized-alpha", "rk45", "central-difference")


def _central_difference():
    """The central difference's compiled step loop, imported where a scene uses it (its
    module's dispatchers cost a generalized-α scene's set-up ~1.5 ms)."""
    from .central_difference import advance

    return advance

#: A generalized-α run fails when its energy balance is off by more than this many times the
#: energy scale (|Q_e|₁ times the body's size; ``energy_error`` and ``energy_scale`` in the
#: stats): the Newton iterations converged, but the motion is not the body's.
ENERGY_TOLERANCE = 1.0


class DynamicStats(Record):
    """Counters of a transient run."""

    def __init__(self):
        self.steps = 0  #: accepted time steps
        self.rejected_steps = 0  #: steps halved by the adaptive integrator (rk45)
        self.newton_iterations = 0  #: over all steps (implicit integrators)
        self.jacobian_evaluations = 0  #: effective-tangent assemblies and factorisations
        self.force_evaluations = 0  #: elastic-force (residual) evaluations
        self.wall_time_s = 0.0  #: the integration alone, s (set-up is ``setup_s``)
        self.min_jacobian = 1.0  # smallest det F (plane) or stretch |r'| (beam) at the samples
        self.energy_error = 0.0  # J, largest |total + dissipated - initial| at the samples
        self.energy_scale = 0.0  # J, |Q_e|_1 times the body's size

    def as_dict(self):
        return dict(self.__dict__)


class Trajectory(Record):
    """Sampled output of a run: times, reduced states and energies."""

    def __init__(self):
        self.t = []
        self.displacement = []  # full u at each sample
        self.velocity = []  # full du/dt at each sample, m/s
        self.kinetic = []
        self.strain = []
        self.gravity = []
        self.external = []
        self.dissipated = []

    @property
    def total(self):
        return [k + s + g + e for k, s, g, e in zip(self.kinetic, self.strain, self.gravity,
                                                    self.external, strict=True)]


class DynamicProblem:
    """A transient problem that owns its integrator.

    Parameters
    ----------
    model, elimination
        As for :class:`~ancf2d.solvers.static.StaticProblem`.
    gravity_force, other_force : ndarray
        Constant generalised loads (N): gravity, and all other dead loads.
    integrator : str
        One of ``INTEGRATORS`` (another is an :class:`~ancf2d.errors.ArgumentError`).
    t_end, dt : float
        End time and step (first step for rk45), s.
    rho_inf : float
        Spectral radius at infinity of generalized-α, 0 <= ρ∞ <= 1.
    rtol, atol : float
        Tolerances of rk45 (atol in m and m/s).
    damping : float
        Mass-proportional damping α, 1/s.
    output_dt : float
        Sampling interval of the trajectory, s.
    progress : callable, optional
        Called with the current time after each step (for a progress bar).
    """

    def __init__(self, model, elimination, gravity_force, other_force,
                 integrator="generalized-alpha", t_end=1.0, dt=1e-3, rho_inf=0.9, rtol=1e-6,
                 atol=1e-9, damping=0.0, output_dt=0.01, max_newton=25, newton_tolerance=1e-8,
                 progress=None):
        if integrator not in INTEGRATORS:
            raise ArgumentError("integrator", repr(integrator), "unknown integrator "
                                f"(choose one of {', '.join(INTEGRATORS)})")
        self.model = model
        self.elimination = elimination
        self.gravity_force = np.asarray(gravity_force, float)
        self.other_force = np.asarray(other_force, float)
        self.integrator = integrator
        self.t_end, self.dt = float(t_end), float(dt)
        self.rho_inf, self.rtol, self.atol = float(rho_inf), float(rtol), float(atol)
        self.damping, self.output_dt = float(damping), float(output_dt)
        self.max_newton, self.newton_tolerance = int(max_newton), float(newton_tolerance)
        self.progress = progress
        self.stats = DynamicStats()
        kernel = model.kernel
        self._pattern = kernel.reduced_pattern(elimination)
        self._mass_data = self._pattern.reduce(kernel.pattern_data(model.mass_matrix))
        self.mass = elimination.reduce_matrix(model.mass_matrix).tocsr()  # for products
        self._mass_csr = (self.mass.indptr, self.mass.indices, self.mass.data)
        self._mass_factors = None
        self.load = elimination.reduce_vector(self.gravity_force + self.other_force)
        self.trajectory = Trajectory()
        if integrator == "rk45":  # imported here, outside the timed solve
            from scipy.integrate import RK45

            self._rk45_class = RK45
        self._dissipated = 0.0
        self._alpha = None  # generalized-α's compiled arrays, once built (_alpha_run)

    # -- pieces ------------------------------------------------------------------------------
    @property
    def _mass_lu(self):
        """M_r factorised, on first use: generalized-α's loop factorises it itself for the
        initial acceleration (one compiled entry to load, not three)."""
        if self._mass_factors is None:
            self._mass_factors = self._pattern.factorize(self._mass_data.copy())
        return self._mass_factors

    def expand(self, z):
        return self.elimination.expand(z)

    def internal(self, z):
        """Reduced elastic force Tᵀ Q(u), u = T z + g (one compiled call)."""
        self.stats.force_evaluations += 1
        return self.model.kernel.reduced_force(z, self.elimination)

    def acceleration(self, z, v):
        """z'' = M_r⁻¹ (Tᵀ(Q_e − Q)) − α z'."""
        return self._mass_lu.solve(self.load - self.internal(z)) - self.damping * v

    def energies(self, z, v):
        u = self.expand(z)
        return self._energies(u, v, self.model.kernel.energy(u))

    def _energies(self, u, v, strain):
        """(kinetic, strain, gravity potential, potential of the other dead loads), J."""
        return (0.5 * float(v @ (self.mass @ v)), strain, -float(self.gravity_force @ u),
                -float(self.other_force @ u))

    def _measures(self, u):
        """Strain energy (J) and smallest det F (or beam stretch) at the displacement u: in
        generalized-α's compiled step loop where it runs (the one entry a process loads for
        the whole integration), else by the kernel's own calls (the same compiled functions:
        the same bits)."""
        if self._alpha is None:
            return self.model.kernel.energy(u), self.model.min_jacobian(u)
        arrays, measure = self._alpha
        reduction = arrays[1]
        reduction.displacement[:] = u  # the step loop's scratch buffer between calls
        clock = measure[1]
        clock[MEASURE] = 1.0
        self._advance_alpha(*arrays, *measure, 0.0)
        return float(clock[ENERGY]), float(clock[MIN_JACOBIAN])

    def critical_step(self):
        """Estimated stable step of the explicit central difference, 2/ω_max (s)."""
        stiffness = self.elimination.reduce_matrix(self.model.kernel.tangent(
            np.zeros(self.model.n)))
        n = stiffness.shape[0]
        if n <= 400:
            import scipy.linalg as la

            omega2 = la.eigh(stiffness.toarray(), self.mass.toarray(), eigvals_only=True)[-1]
        else:
            omega2 = spla.eigsh(stiffness, k=1, M=self.mass, which="LM",
                                return_eigenvectors=False)[0]
        return 2.0 / math.sqrt(max(omega2, 1e-300))

    def _record(self, t, z, v, dissipated=None):
        u = self.expand(z)
        strain, smallest = self._measures(u)
        kinetic, strain, gravity, external = self._energies(u, v, strain)
        traj = self.trajectory
        traj.t.append(t)
        traj.displacement.append(u)
        traj.velocity.append(self.elimination.apply(v))  # the supports hold still: g constant
        traj.kinetic.append(kinetic)
        traj.strain.append(strain)
        traj.gravity.append(gravity)
        traj.external.append(external)
        traj.dissipated.append(self._dissipated if dissipated is None else dissipated)
        self._check_balance(t)
        self.stats.min_jacobian = min(self.stats.min_jacobian, smallest)

    def _dissipated_over(self, dense, t0, t1):
        """∫ α vᵀ M_r v dt over [t0, t1] of a dense output y(t) = (z, v), by Simpson's rule."""
        if self.damping == 0.0 or t1 <= t0:
            return 0.0
        m = self.mass.shape[0]
        rates = [self._dissipation_rate(dense(t)[m:]) for t in (t0, 0.5 * (t0 + t1), t1)]
        return (t1 - t0) / 6.0 * (rates[0] + 4.0 * rates[1] + rates[2])

    def _dissipation_rate(self, v):
        if self.damping == 0.0:
            return 0.0
        return self.damping * float(v @ (self.mass @ v))

    def _check_balance(self, t):
        """Update ``energy_error`` with the last sample; an implicit run whose energy balance
        is off by more than ``ENERGY_TOLERANCE`` times the energy scale fails: the step is too
        long for the motion (generalized-α converges at every step, but to a wrong motion)."""
        traj, stats = self.trajectory, self.stats
        balance = traj.kinetic[-1] + traj.strain[-1] + traj.gravity[-1] + traj.external[-1] \
            + traj.dissipated[-1]
        if len(traj.t) == 1:
            self._initial_energy = balance
            stats.energy_scale = self._energy_scale()
        error = abs(balance - self._initial_energy)
        stats.energy_error = max(stats.energy_error, error)
        if (self.integrator == "generalized-alpha" and stats.energy_scale > 0.0
                and error > ENERGY_TOLERANCE * stats.energy_scale):
            raise SolverError(
                f"generalized-alpha: the energy balance is off by {error:.3g} J at t = {t:.6g} s,"
                f" more than {ENERGY_TOLERANCE:g} times the run's energy scale "
                f"{stats.energy_scale:.3g} J (the dead loads times the body's size): the step "
                f"dt = {self.dt:g} s is too long for this motion; the balance held up to the "
                f"sample at t = {traj.t[-2] if len(traj.t) > 1 else 0.0:.6g} s", time=t)

    def _check_explicit(self, t, z, v, scale):
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(v))):
            self._unstable(t, "the state became non-finite")
        kinetic, strain, gravity, external = self.energies(z, v)
        total = kinetic + strain + gravity + external + self._dissipated
        if abs(total) > 100.0 * scale:
            self._unstable(t, f"the energy grew to {total:.3g} J (scale {scale:.3g} J)")

    def _unstable(self, t, what):
        critical = self.critical_step()
        raise SolverError(f"{self.integrator} is unstable at t = {t:.6g} s: {what}; step "
                          f"dt = {self.dt:g} s, estimated stable step 2/omega_max = "
                          f"{critical:.3g} s; last converged time {self.trajectory.t[-1]:.6g} s",
                          time=t)

    def _extent(self):
        """Size of the body, m."""
        return self.model.extent

    def _energy_scale(self):
        """The run's work scale, J: |Q_e|₁ times the body's size (no absolute floor, so that
        a run under tiny loads is judged against its own energies)."""
        return float(np.linalg.norm(self.gravity_force + self.other_force, 1) * self._extent())

    # -- driver ------------------------------------------------------------------------------
    def solve(self):
        """Integrate from rest to ``t_end``. Returns the :class:`Trajectory`."""
        start = time.perf_counter()
        m = self.mass.shape[0]
        z, v = np.zeros(m), np.zeros(m)
        if self.integrator == "generalized-alpha":  # its step loop measures the samples
            self._alpha_run(z, v)
        self._record(0.0, z, v)
        step = {"generalized-alpha": self._run_generalized_alpha, "rk45": self._run_rk45,
                "central-difference": self._run_central_difference}[self.integrator]
        step(z, v)
        self.stats.wall_time_s = time.perf_counter() - start
        return self.trajectory

    def _sample_times(self):
        count = int(math.floor(self.t_end / self.output_dt + 1e-9))
        times = [self.output_dt * k for k in range(1, count + 1)]
        if not times or times[-1] < self.t_end - 1e-12:
            times.append(self.t_end)
        return times

    def _advance_samples(self, t0, z0, v0, t1, z1, v1, samples, dissipated0=None):
        """Record samples in (t0, t1] by cubic Hermite interpolation of z (linear in v and in
        the dissipated work, which is ``dissipated0`` at t0 and the current value at t1)."""
        h = t1 - t0
        if dissipated0 is None:
            dissipated0 = self._dissipated
        while samples and samples[0] <= t1 + 1e-12:
            ts = samples.pop(0)
            s = (ts - t0) / h if h > 0 else 1.0
            h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
            h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
            z = h00 * z0 + h10 * h * v0 + h01 * z1 + h11 * h * v1
            v = (1 - s) * v0 + s * v1
            self._record(ts, z, v, (1 - s) * dissipated0 + s * self._dissipated)

    def _drive(self, advance, arrays, z, v, on_failure, on_chunk=None, longest=np.inf,
               start=0.0):
        """Run a compiled step loop ``advance(*arrays, before, clock, counters, t_stop)`` in
        chunks that end at the output samples and progress updates, and last at most
        ``longest`` seconds of simulated time; sample between them.

        ``on_failure(status, t)`` raises for a status other than ``CONVERGED``; ``on_chunk(t,
        z, v)`` runs after each chunk; ``start`` goes to ``clock[START]``.
        """
        before = (np.empty_like(z), np.empty_like(v))
        clock = np.zeros(CLOCK_SIZE)
        clock[[DISSIPATED, FACTORED_STEP, PREVIOUS_DISSIPATED, START]] = (
            self._dissipated, -1.0, self._dissipated, start)
        counters = np.zeros(4, np.int64)
        samples = self._sample_times()
        chunk = min(self.t_end / 200 if self.progress else np.inf, longest)
        stats = self.stats
        while clock[TIME] < self.t_end - 1e-12:
            t_stop = min(samples[0] if samples else self.t_end,
                         clock[TIME] + chunk)
            status = advance(*arrays, before, clock, counters, t_stop)
            stats.steps = int(counters[STEPS])
            stats.newton_iterations = int(counters[NEWTON_ITERATIONS])
            stats.jacobian_evaluations = int(counters[JACOBIAN_EVALUATIONS])
            stats.force_evaluations += int(counters[FORCE_EVALUATIONS])
            counters[FORCE_EVALUATIONS] = 0
            self._dissipated = float(clock[DISSIPATED])
            if status != CONVERGED:
                on_failure(status, float(clock[TIME]))
            if on_chunk is not None:
                on_chunk(float(clock[TIME]), z, v)
            self._advance_samples(clock[PREVIOUS_TIME], *before, clock[TIME], z, v, samples,
                                  float(clock[PREVIOUS_DISSIPATED]))
            if self.progress:
                self.progress(float(clock[TIME]))

    def _compiled_reduction(self):
        return self.model.kernel.reduction(self.elimination)

    def prepare(self):
        """Load the compiled code of the integrator (from the cache; compiled on a first run)
        while the problem is set up, so that ``stats.wall_time_s`` is the integration alone:
        generalized-α's step loop (which also measures the samples), or the element loop and
        det F pass of the samples and the other integrators' force."""
        m = self.mass.shape[0]
        z, v = np.zeros(m), np.zeros(m)
        before = (np.empty(m), np.empty(m))
        clock, counters = np.zeros(CLOCK_SIZE), np.zeros(4, np.int64)
        if self.integrator == "generalized-alpha":
            self._alpha_entry(self._alpha_arrays(z, v), (before, clock, counters))
            return
        self.model.kernel.prepare()
        self.model.kernel.prepare_min_jacobian()  # the samples' det F
        if self.integrator == "central-difference":
            prepare(_central_difference(), *self._central_arrays(z, v), before,
                          clock, counters, 0.0)
        else:
            self.model.kernel.reduced_force(z, self.elimination)
        self.stats.force_evaluations = 0

    def _alpha_arrays(self, z, v):
        """The compiled generalized-α loop's arrays for the state (z, v); the loop sets the
        acceleration from the equation of motion before its first step (``clock[START]``)."""
        am, af, gamma, beta = alpha_coefficients(self.rho_inf)
        a = np.zeros_like(z)
        kernel, pattern = self.model.kernel, self._pattern
        storage = np.empty(int(np.prod(pattern.shape)))
        # the effective tangent, kept across calls (its SuperLU slot lives as long as it)
        self._factors = factors = Factorization(pattern, storage)
        arrays = (
            kernel.element_arrays(into=factors), self._compiled_reduction(),
            ReducedMass(*self._mass_csr, self._mass_data), factors.linear_system(),
            AlphaSettings(am, af, gamma, beta, self.damping, self.dt, self.t_end,
                          self.newton_tolerance, math.sqrt(self.newton_tolerance),
                          self._extent(), self.max_newton),
            self.load, (z, v, a))
        return arrays

    def _alpha_run(self, z, v):
        """Build generalized-α's compiled arrays for the state (z, v) (kept: the samples are
        measured with them), with the buffers of a measuring call."""
        m = z.shape[0]
        measure = ((np.empty(m), np.empty(m)), np.zeros(CLOCK_SIZE), np.zeros(4, np.int64))
        self._alpha = (self._alpha_arrays(z, v), measure)
        self._alpha_entry(*self._alpha)
        return self._alpha[0]

    def _alpha_entry(self, arrays, buffers):
        """The step loop's compiled entry for these arrays (``ElasticKernel.compiled_entry``:
        loaded once per kernel and elimination, then called without numba's per-call type
        dispatch, ~6 µs of its records at each of the ~200 calls of a run: every argument
        has its type by construction)."""
        self._advance_alpha = self.model.kernel.compiled_entry(
            advance_alpha, self.elimination, *arrays, *buffers, 0.0)
        return self._advance_alpha

    def _run_generalized_alpha(self, z, v):
        """Generalized-α (:mod:`ancf2d.solvers.generalized_alpha`): compiled runs of steps
        between output samples (and progress updates), sampled here."""
        arrays = self._alpha[0] if self._alpha is not None else self._alpha_run(z, v)

        def failure(status, t):
            if self.stats.steps == 0 and status != NOT_CONVERGED and self._mass_singular():
                raise SolverError("generalized-alpha: the reduced mass matrix is singular "
                                  "(no initial acceleration); no step taken", time=0.0)
            h = min(self.dt, self.t_end - t)
            what = ("Newton did not converge" if status == NOT_CONVERGED
                    else "the effective tangent is singular")
            raise SolverError(f"generalized-alpha: {what} at t = {t + h:.6g} s (dt = {h:g} s);"
                              f" last converged time {t:.6g} s", time=t + h)

        self._drive(self._advance_alpha, arrays, z, v, failure, start=1.0)

    def _mass_singular(self):
        try:
            self._mass_lu  # noqa: B018 - factorised for the test
        except np.linalg.LinAlgError:
            return True
        return False

    def _central_arrays(self, z, v):
        """The compiled central-difference loop's arrays for the state (z, v)."""
        a = self.acceleration(z, v)
        kernel, mass_lu = self.model.kernel, self._mass_lu
        pattern = mass_lu.pattern
        arrays = (
            kernel.element_arrays(tangent=False), self._compiled_reduction(),
            FactorizedMass(*self._mass_csr, pattern.kind_code, mass_lu.key, pattern.band_rows,
                           pattern.order, mass_lu.storage),
            CentralSettings(self.damping, self.dt, self.t_end),
            self.load, (z, v, a))
        return arrays

    def _run_central_difference(self, z, v):
        """Central difference (:mod:`ancf2d.solvers.central_difference`), compiled between
        the samples; the energy test of a blow-up at each sample.

        Refused when α h >= 2: the damping's half steps, v (1 - α h/2)/(1 + α h/2), then turn
        the velocity's sign every step, and the motion is not damped but made to ring (answers
        off by several times the accuracy of the step), a limit of the step like 2/ω_max.
        """
        if self.damping * self.dt >= 2.0:
            raise SolverError(
                f"central-difference: the damping is not resolved by the step: alpha dt = "
                f"{self.damping * self.dt:.3g} >= 2 (damping = {self.damping:g} 1/s, dt = "
                f"{self.dt:g} s) turns the velocity's sign every step; use dt < 2/alpha = "
                f"{2.0 / self.damping:.3g} s or an implicit integrator; last converged time 0 s",
                time=0.0)
        arrays = self._central_arrays(z, v)
        scale = self._energy_scale()

        def failure(status, t):
            self._unstable(t, "the state became non-finite")

        def check(t, z, v):
            self._check_explicit(t, z, v, scale)

        # the energy test at every sample, and at least every 100 steps
        self._drive(_central_difference(), arrays, z, v, failure, check, 100 * self.dt)

    def _run_rk45(self, z, v):
        RK45 = self._rk45_class

        m = len(z)

        def rhs(_, y):
            return np.concatenate([y[m:], self.acceleration(y[:m], y[m:])])

        solver = RK45(rhs, 0.0, np.concatenate([z, v]), self.t_end, rtol=self.rtol,
                      atol=self.atol, first_step=min(self.dt, self.t_end))
        samples = self._sample_times()
        scale = self._energy_scale()
        while solver.status == "running":
            t0 = solver.t
            before = solver.nfev
            message = solver.step()
            if solver.status == "failed":
                self._unstable(t0, f"rk45 failed ({message})")
            attempts = max(1, round((solver.nfev - before) / 6))
            self.stats.rejected_steps += attempts - 1
            self.stats.steps += 1
            y1 = solver.y
            z1, v1 = y1[:m], y1[m:]
            dense = solver.dense_output()
            dissipated0 = self._dissipated
            self._dissipated += self._dissipated_over(dense, t0, solver.t)
            self._check_explicit(solver.t, z1, v1, scale)
            while samples and samples[0] <= solver.t + 1e-12:
                ts = samples.pop(0)
                y = dense(min(ts, solver.t))
                self._record(ts, y[:m], y[m:],
                             dissipated0 + self._dissipated_over(dense, t0, min(ts, solver.t)))
            if self.progress:
                self.progress(solver.t)
