"""The Newton core and the step controller that statics and relaxation share: the equation the
core solves, its chunks (the progress line of a long load step), and the halve-and-regrow
policy of both stepping solvers."""

import io
import math

import numpy as np
import pytest

from ancf2d import problem_from_scene
from ancf2d.compiled.abi import Equation
from ancf2d.progress import ProgressBar
from ancf2d.scene import validate_scene
from ancf2d.solvers import newton as core
from ancf2d.solvers.relaxation import RelaxationProblem
from ancf2d.solvers.static import StaticProblem
from ancf2d.solvers.stepping import StepController

L, H, B, E = 0.5, 0.05, 0.01, 2.0e6
EI = E * B * H**3 / 12


def strip(nx, p, ny=1):
    return validate_scene({
        "mesh": {"element": "2432", "rectangle": {"length": L, "height": H, "nx": nx, "ny": ny}},
        "material": {"E": E, "nu": 0.3, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, 0.0], "force": [0.0, -p * EI / L**2 / 2]},
                 {"at": [L, H], "force": [0.0, -p * EI / L**2 / 2]}],
        "analysis": {"type": "static"},
    })


def beam(n, p):
    return validate_scene({
        "mesh": {"element": "1222", "line": {"length": L, "n": n, "height": H}},
        "material": {"E": E, "nu": 0.3, "thickness": B},
        "support": [{"on": "left", "fix": "clamp"}],
        "load": [{"at": [L, 0.0], "force": [0.0, -p * EI / L**2]}],
        "analysis": {"type": "static"},
    })


def parts(scene):
    problem = problem_from_scene(scene)
    return problem.model, problem.elimination, problem.external_force


class Recorder:
    def __init__(self, enabled=True):
        self.calls, self.enabled = [], enabled

    def __call__(self, value, note=None, force=False):
        self.calls.append((value, note, force))


# ------------------------------------------------------------------------- the controller

def test_step_controller_halves_and_grows_back_after_two_easy_steps():
    steps = StepController(0.25, 0.25 * 1e-2, easy_iterations=6)
    assert steps.propose(1.0) == 0.25
    assert steps.reject() and steps.step == 0.125 and steps.failed == 0.25
    steps.accept(3)
    assert steps.step == 0.125  # one easy step: not yet
    steps.accept(7)  # a hard one starts the count again
    steps.accept(2)
    assert steps.step == 0.125
    steps.accept(6)
    assert steps.step == 0.25  # two easy steps in a row: doubled, up to the nominal step
    steps.accept(1)
    steps.accept(1)
    assert steps.step == 0.25
    assert steps.propose(0.1) == 0.1 and steps.step == 0.1  # cut to the rest of the interval
    assert steps.reject() and steps.reject() and steps.reject()  # 0.05, 0.025, 0.0125
    assert steps.reject() and steps.step == 0.00625
    assert steps.reject() and steps.step == 0.003125
    assert not steps.reject() and steps.failed == 0.003125  # 0.0015625 < 0.0025: give up
    every = StepController(1.0, 0.1)  # without easy_iterations every accepted step is easy
    every.reject()
    every.accept(100)
    every.accept(100)
    assert every.step == 1.0


def check_policy(increments, iterations, nominal, cutbacks, easy_iterations=None):
    """The increments of a run follow the controller: each is nominal / 2^k; a longer one is
    twice the one before, after at least two easy steps of that one; the halvings add up to
    the cut-backs."""
    level, run, halvings = 0, 0, 0
    for increment, count in zip(increments, iterations, strict=True):
        k = math.log2(nominal / increment)
        assert abs(k - round(k)) < 1e-6, increment
        k = round(k)
        if k > level:
            halvings += k - level
            run = 0
        elif k < level:
            assert k == level - 1 and run >= 2
            run = 0
        easy = easy_iterations is None or count <= easy_iterations
        run = run + 1 if easy else 0
        level = k
    assert halvings <= cutbacks  # failures at the smallest level add no accepted step
    return halvings


def test_statics_load_steps_follow_the_controller():
    model, elimination, force = parts(strip(8, 100.0, ny=2))
    problem = StaticProblem(model, elimination, force, load_steps=5, allow_inverted=True)
    problem.solve()
    loads = [0.0] + [load for load, _, _ in problem.stats.history]
    iterations = [count for _, count, _ in problem.stats.history]
    increments = np.diff(loads)
    assert problem.stats.cutbacks > 0
    halvings = check_policy(increments[:-1], iterations[:-1], 0.2, problem.stats.cutbacks, 6)
    assert halvings == problem.stats.cutbacks  # every cut-back was followed by a success


def test_relaxation_steps_follow_the_controller():
    model, elimination, force = parts(beam(8, 10.0))
    problem = RelaxationProblem(model, elimination, force, steps_per_period=4)
    problem.solve()
    stats = problem.stats
    times = [0.0] + [t for t, _, _ in stats.history]
    nominal = stats.period_s / 4
    assert stats.cutbacks > 0
    halvings = check_policy(np.diff(times), [1] * stats.pseudo_time_steps, nominal,
                            stats.cutbacks)
    assert halvings == stats.cutbacks
    assert np.diff(times)[-1] == pytest.approx(nominal)  # grown back to the nominal step


# ------------------------------------------------------------------------- the core

def test_the_core_solves_the_relaxation_equation():
    """R(z) = Tᵀ[Q - Q_e] + a M_r (z - z₀) + c with its static part, against scipy."""
    model, elimination, force = parts(strip(4, 1.0))
    problem = RelaxationProblem(model, elimination, force)
    (kernel, reduction, _), mass, work = problem._prepare()
    rng = np.random.default_rng(3)
    m = elimination.T.shape[1]
    z, start, constant = (1e-3 * rng.standard_normal(m) for _ in range(3))
    a = 2.5e4
    equation = Equation(force, 1.0, mass, a, start, constant)
    norm, floor = core.residual_and_floor(kernel, reduction, equation, z, work.residual,
                                          work.static)
    static = elimination.reduce_vector(model.kernel.force(elimination.expand(z)) - force)
    mass_r = problem._reduced_mass()
    expected = static + a * (mass_r @ (z - start)) + constant
    np.testing.assert_allclose(work.static, static, rtol=1e-12, atol=1e-12 * np.abs(static).max())
    np.testing.assert_allclose(work.residual, expected, rtol=1e-12,
                               atol=1e-12 * np.abs(expected).max())
    assert norm == pytest.approx(np.linalg.norm(expected), rel=1e-12)
    terms = np.abs(a * (abs(mass_r) @ np.abs(z - start))) + np.abs(constant)
    assert floor >= 1000 * np.finfo(float).eps * np.linalg.norm(terms) > 0.0


@pytest.fixture()
def chunked(monkeypatch):
    """Every chunk of the Newton core one iteration long, and reported."""
    monkeypatch.setattr(core, "REPORT_INTERVAL", 0.0)


def test_statics_in_chunks_has_the_iterates_of_one_call_and_reports_them(chunked):
    model, elimination, force = parts(beam(16, 10.0))
    plain = StaticProblem(model, elimination, force, load_steps=2)
    expected = plain.solve()
    recorder = Recorder()
    reported = StaticProblem(model, elimination, force, load_steps=2, progress=recorder)
    assert np.array_equal(reported.solve(), expected)
    assert reported.stats.newton_iterations == plain.stats.newton_iterations
    notes = [note for _, note, force in recorder.calls if not force]
    first = plain.stats.history[0][1]
    # every iteration of a load step but its last (which ends the call) is reported
    assert len(notes) == plain.stats.newton_iterations - 2
    assert [note.split("iteration ")[-1].split(",")[0] for note in notes[:first - 1]] == \
        [str(k) for k in range(1, first)]
    assert "Newton at load factor 0.5: iteration 1, residual " in notes[0]
    during_first = [value for value, _, force in recorder.calls if not force][:first - 1]
    assert during_first == [0.0] * (first - 1)  # the bar stays at the last converged load


def test_relaxation_in_chunks_has_the_iterates_of_one_call(chunked):
    model, elimination, force = parts(beam(8, 1.0))
    plain = RelaxationProblem(model, elimination, force)
    expected = plain.solve()
    recorder = Recorder()
    reported = RelaxationProblem(model, elimination, force, progress=recorder)
    assert np.array_equal(reported.solve(), expected)
    assert reported.stats.newton_iterations == plain.stats.newton_iterations
    notes = [note for _, note, force in recorder.calls if not force and "Newton" in note]
    assert notes and "step 1: Newton iteration 1, residual " in notes[0]


def test_no_iteration_reports_without_a_drawn_line(chunked, monkeypatch):
    """Piped or with --json the bar is off (``enabled`` False): one call per load step."""
    reports = []
    original = core.iterate

    def spy(solve, arguments, work, max_iterations, report=None, after=()):
        reports.append(report)
        return original(solve, arguments, work, max_iterations, report, after)

    monkeypatch.setattr(core, "iterate", spy)
    model, elimination, force = parts(beam(8, 10.0))
    silent = Recorder(enabled=False)
    StaticProblem(model, elimination, force, load_steps=2, progress=silent).solve()
    assert reports == [None, None]
    assert all(force for _, _, force in silent.calls)  # only the load-step lines
    piped = io.StringIO()
    bar = ProgressBar(1.0, stream=piped)
    StaticProblem(model, elimination, force, load_steps=2, progress=bar).solve()
    assert reports[2:] == [None, None] and piped.getvalue() == ""


def test_a_long_load_step_shows_its_iterations_on_a_terminal(chunked):
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    bar = ProgressBar(1.0, label="load factor", stream=stream, interval=0.0, columns=200)
    model, elimination, force = parts(beam(16, 10.0))
    StaticProblem(model, elimination, force, load_steps=1, progress=bar).solve()
    bar.close()
    text = stream.getvalue()
    assert "Newton at load factor 1: iteration 1, residual " in text
    assert "Newton at load factor 1: iteration 5, residual " in text


def test_statics_and_relaxation_run_one_compiled_core(monkeypatch):
    """The same machine code: the core's argument types are those of one specialisation
    (loaded through numba's dispatchers, where they show; stored entries link numba's code)."""
    import numba

    monkeypatch.setenv("ANCF2D_NUMBA_ENTRIES", "0")
    model, elimination, force = parts(beam(8, 1.0))
    static = StaticProblem(model, elimination, force)
    static.solve()
    relaxation = RelaxationProblem(model, elimination, force)
    relaxation.solve()
    assert len(core.newton.signatures) == 1  # statics (through static_newton) and relaxation
    z = np.zeros(elimination.T.shape[1])
    arrays, mass, work = relaxation._prepare()
    step = Equation(force, 1.0, mass, 2.0, z.copy(), z.copy())
    types = [tuple(numba.typeof(value) for value in args) for args in (
        (*static._prepare(), core.static_equation(force, 0.5), z, static._core_settings(),
         static._work, 1),
        (*arrays, step, z, relaxation._settings(1.0, 1.0), work, 1))]
    assert types[0] == types[1]
