"""The search of ``ancf2d advise``: run candidates cheapest first, estimate, cross-check, choose.

:class:`Advisor` schedules the runs, estimates every level (:mod:`.estimate`), compares the
families with each other (a family is confirmed by another whose limit agrees), measures the
beam against the confirmed plane reference and picks the eligible level with the least solver
time (package docstring: "Locking honesty", "Choice and budget"). :func:`advise` is the Python
entry point.
"""

from __future__ import annotations

import copy
import math
import time

from ..errors import InputError, SolverError
from .budget import (
    BEAM_OWN_SHARE,
    DEFAULT_MAX_DOFS,
    DEFAULT_MAX_TIME,
    MAX_LEVELS,
    MAX_RESTARTS,
    REPEAT_BELOW_S,
    RETIME_FACTOR,
    RETIME_LIMIT_S,
    TIME_SHARE,
)
from .candidates import (
    BASE_ASPECT,
    BEAM,
    FAMILIES,
    ORDER_BAND,
    PLANE_FAMILIES,
    Candidate,
    Level,
    Run,
    solve_probe,
)
from .estimate import MIN_LEVELS, NOISE, TIME_BAND, analyse_sequence, relative_distance
from .strip import beam_mapping

__all__ = ["Advisor", "advise", "measure_run"]


def measure_run(solver, raw, path, probe):
    """Solve one model and time it: what a run of the search costs, here or on a dask worker.

    Returns ``{"value", "dofs", "timings", "elapsed_s", "failed"}``: a run that took less
    than ``REPEAT_BELOW_S`` is solved twice (``timings`` has both solver times); a
    :class:`~ancf2d.errors.SolverError` is ``failed`` (its message), not an exception.
    """
    from ..scene import validate_scene

    begin = time.perf_counter()
    try:
        scene = validate_scene(raw, path)
        value, dofs, wall = solver(scene, probe)
        elapsed = time.perf_counter() - begin
        timings = [wall]
        if elapsed < REPEAT_BELOW_S:  # cheap: time it twice, keep the best
            timings.append(solver(scene, probe)[2])
        return {"value": value, "dofs": int(dofs), "timings": timings, "elapsed_s": elapsed,
                "failed": None}
    except SolverError as error:
        return {"value": None, "dofs": None, "timings": [], "failed": str(error),
                "elapsed_s": time.perf_counter() - begin}


class Advisor:
    """Search for the cheapest trusted model; see the package docstring.

    Parameters
    ----------
    scene : ancf2d.scene.Scene
    tol : float
        Relative accuracy target, 0 < tol < 1.
    probe : str, optional
        Probe name (default: the scene's first).
    elements : iterable of str, optional
        Restrict the families.
    max_dofs : int
    max_time : float
        Total seconds of advice (runs are not started beyond it).
    progress : callable, optional
        ``progress(elapsed_s, label)`` after each run.
    solver : callable, optional
        ``solver(scene, probe) -> (value, dofs, wall_time_s)``; default :func:`solve_probe`.
    client : distributed.Client, optional
        Where the runs go (each round's together); default: this process.
    """

    def __init__(self, scene, tol, probe=None, elements=None, max_dofs=DEFAULT_MAX_DOFS,
                 max_time=DEFAULT_MAX_TIME, progress=None, solver=None, base_aspect=None,
                 client=None):
        if not (isinstance(tol, (int, float)) and 0.0 < tol < 1.0):
            raise InputError(f"--tol {tol!r}: must satisfy 0 < tol < 1")
        if max_dofs < 1:
            raise InputError(f"--max-dofs {max_dofs!r}: must be >= 1")
        if not max_time > 0:
            raise InputError(f"--max-time {max_time!r}: must be > 0")
        self.scene, self.tol = scene, float(tol)
        self.max_dofs, self.max_time = int(max_dofs), float(max_time)
        self.progress, self.solver = progress, solver or solve_probe
        if not scene.probes:
            raise InputError("advise needs a probe: the scene has no [probes]; add one, "
                             "e.g. tip = [x, y]")
        if probe is None:
            probe = next(iter(scene.probes))
        elif probe not in scene.probes:
            raise InputError(f"--probe {probe!r}: no such probe (the scene has: "
                             f"{', '.join(scene.probes)})")
        self.probe = probe
        if scene.mesh.file is not None:
            raise InputError("mesh.file: advise refines structured meshes (mesh.rectangle or "
                             "mesh.line) and does not support mesh files; refine the file's "
                             "mesh yourself and compare")
        self.kind = "beam" if scene.mesh.line is not None else "plane"
        self.dynamic = scene.analysis.type == "dynamic"
        self.noise = NOISE[scene.analysis.type]
        if elements is not None:
            elements = [str(e).strip() for e in elements]
            unknown = [e for e in elements if e not in FAMILIES]
            if unknown or not elements:
                raise InputError(f"--elements {','.join(elements)}: unknown element "
                                 f"{', '.join(unknown) or '(none given)'} (choose from "
                                 f"{', '.join(FAMILIES)})")
        self.base_aspect = {**BASE_ASPECT, **(base_aspect or {})}
        self.notes: list[str] = []
        self.candidates = self._candidates(set(elements) if elements else None)
        if not self.candidates:
            raise InputError(f"--elements {','.join(elements)}: none of these families fits "
                             f"the scene ({'; '.join(self.notes)})")
        self.cache: dict[str, Run] = {}
        self.client = client        # a distributed.Client: each round's runs go out together
        self.in_flight: dict = {}   # spec key -> future of measure_run
        self._threads = None        # worker threads of the client's cluster
        self.start = None
        self.reference = None
        self.reference_confirmed = False
        self.best = None

    # -- set-up -------------------------------------------------------------------------------
    def _candidates(self, wanted):
        raw = self.scene.raw
        candidates = []
        if self.kind == "beam":
            if wanted is None or BEAM in wanted:
                candidates.append(Candidate(BEAM, "beam", copy.deepcopy(raw)))
            for e in sorted((wanted or set()) - {BEAM}):
                self.notes.append(f"{e}: a line scene is advised as a beam only")
            return candidates
        for element in PLANE_FAMILIES:
            if wanted is None or element in wanted:
                base = copy.deepcopy(raw)
                base["mesh"] = dict(base["mesh"], element=element)
                candidates.append(Candidate(element, "plane", base,
                                            aspect=self.base_aspect[element]))
        if wanted is None or BEAM in wanted:
            beam, how = beam_mapping(raw)
            if beam is None:
                self.notes.append(f"1222 not a candidate: {how}")
            else:
                candidates.append(Candidate(BEAM, "beam", beam, mapping=how))
        return candidates

    def elapsed(self):
        return time.perf_counter() - self.start if self.start is not None else 0.0

    # -- runs -----------------------------------------------------------------------------------
    def _execute(self, spec):
        if spec.key in self.cache:
            return self.cache[spec.key]
        future = self.in_flight.pop(spec.key, None)
        if future is not None:
            outcome = future.result()
        else:
            outcome = measure_run(self.solver, spec.raw, self.scene.path, self.probe)
        run = Run(spec, elapsed_s=outcome["elapsed_s"], failed=outcome["failed"])
        if outcome["failed"] is None:
            run.value, spec.dofs = outcome["value"], outcome["dofs"]
            run.timings = list(outcome["timings"])
            run.wall_time_s = min(run.timings)
        self.cache[spec.key] = run
        if self.progress is not None:
            self.progress(self.elapsed(), f"{spec.element} {spec.mesh_label} {spec.step_label}")
        return run

    def _submit(self, pending):
        """With a client: keep every worker thread busy with the runs the search will most
        likely take next: the pending runs (one per candidate: the round) cheapest first, at
        most as many in flight as the cluster has threads, within the time budget. The serial
        choice below then takes them as it needs them, so its decisions do not change."""
        if self.client is None:
            return
        if self._threads is None:
            self._threads = max(1, sum(self.client.nthreads().values()))
        busy = sum(not future.done() for future in self.in_flight.values())
        for (_, elapsed), _, _, spec in sorted(pending, key=lambda x: (x[0][0], x[1])):
            if busy >= self._threads:
                break
            if spec.key in self.cache or spec.key in self.in_flight \
                    or self.elapsed() + elapsed > self.max_time:
                continue
            self.in_flight[spec.key] = self.client.submit(
                measure_run, self.solver, spec.raw, self.scene.path, self.probe, pure=False)
            busy += 1

    def _predict(self, candidate, spec):
        """(predicted solver time, predicted elapsed time) of a spec, from its sequence."""
        runs = [r for r in (candidate.space_runs if spec.phase == "space"
                            else candidate.time_runs) if not r.failed]
        if spec.phase == "space" and not runs and candidate.time_runs:
            runs = [r for r in candidate.time_runs if not r.failed]
        if not runs:
            return 0.0, 0.0
        last = runs[-1]
        if spec.phase == "space":
            factor = (spec.dofs / max(last.spec.dofs, 1)) ** 1.2
        else:
            factor = 1.6 if candidate.time_ratio == 10.0 else 2.0
        return (last.wall_time_s or 0.0) * factor, last.elapsed_s * factor

    # -- analysis -------------------------------------------------------------------------------
    def analyse(self):
        """Estimate every level, pick the reference, cross-check, measure the beam."""
        for c in self.candidates:
            c.flags = list(c.notes)
            c.time_error = 0.0
            time_trusted = True
            if self.dynamic:
                offset, runs = c.time_sequence()
                band = TIME_BAND[c.base["analysis"]["integrator"]]
                c.time_est = analyse_sequence([r.value for r in runs], c.time_ratio, band,
                                              self.noise)
                if c.star is not None:
                    c.time_error = c.time_est.errors[c.star - offset]
                    time_trusted = c.time_est.trusted
                else:
                    time_trusted = False
                if not c.time_est.trusted and runs:
                    c.flags += [f"time: {r}" for r in c.time_est.reasons]
            runs = c.space_sequence()
            band = ORDER_BAND[c.element]
            c.space_est = analyse_sequence([r.value for r in runs], 2.0, band, self.noise)
            errors = []
            for index, e in enumerate(c.space_est.errors):
                if e is None:
                    errors.append(None)
                    continue
                errors.append(e + c.verified.get(index, c.time_error))
            c.errors = errors
            c.trusted = c.space_est.trusted and time_trusted
            c.flags += list(c.space_est.reasons) if not c.space_est.trusted else []
            c.limit = c.space_est.limit if c.space_est.method in ("richardson", "converged",
                                                                  "bounded") else None
            c.claim = errors[-1] if errors and errors[-1] is not None else None
            c.limit_difference = None
            c.is_reference = False
        own = [c for c in self.candidates
               if c.kind == self.kind and c.trusted and c.limit is not None
               and c.claim is not None]

        def agree(a, b):
            return relative_distance(a.limit, b.limit) <= a.claim + b.claim

        def confirms(other, c):
            return other is not c and agree(c, other) and other.claim <= max(self.tol, c.claim)

        confirmed = [c for c in own if any(confirms(o, c) for o in own)]
        pool = confirmed or own
        ref = min(pool, key=lambda c: c.claim) if pool else None
        self.reference = ref
        single = sum(1 for c in self.candidates if c.kind == self.kind) < 2
        for c in self.candidates:
            c.confirmed = c.kind == self.kind and (single or c in confirmed)
        self.reference_confirmed = ref is not None and ref.confirmed
        if ref is not None:
            ref.is_reference = True
            for c in own:
                if c is ref:
                    continue
                c.limit_difference = relative_distance(c.limit, ref.limit)
                if not agree(c, ref):
                    c.trusted = False
                    c.flags.append(f"limit disagrees with {ref.element}'s by "
                                   f"{c.limit_difference:.2e} > claimed {c.claim:.2e} + "
                                   f"{ref.claim:.2e} (locking or pre-asymptotic): not trusted")
        for c in self.candidates:
            if c.kind == self.kind:
                continue
            runs = c.space_sequence()
            if ref is None or not self.reference_confirmed:
                c.trusted = False
                if runs:
                    c.flags.append(f"no confirmed {self.kind} reference (two families that "
                                   "agree) to measure the beam's model error against")
                continue
            c.errors = [relative_distance(r.value, ref.limit) + ref.claim for r in runs]
            c.trusted = c.confirmed = bool(runs)
            c.claim = c.errors[-1] if runs else None
            base = c.limit if c.limit is not None else (runs[-1].value if runs else None)
            if base is not None:
                c.limit_difference = relative_distance(base, ref.limit)
                c.flags.append(f"measured against {ref.element}'s limit (includes the model "
                               f"error, about {c.limit_difference:.1e})")
        for c in own:
            if c.trusted and not c.confirmed:
                c.flags.append("not confirmed: no other family's limit agrees within the "
                               "claimed errors (at most tol)")
        self.best = self._choose()

    def eligible(self):
        """Every :class:`~.candidates.Level` that may be chosen."""
        out = []
        for c in self.candidates:
            if not (c.trusted and c.confirmed):
                continue
            space = c.space_sequence()
            # a level of the scene's own model is certified by a finer one: the finest level's
            # estimate rests on the order staying as observed, which nothing checks
            last = len(space) - 1 if c.kind == self.kind and c.space_est.method != "converged" \
                else len(space)
            for index, (run, e) in enumerate(zip(space, c.errors, strict=False)):
                if e is not None and e <= self.tol and index < last:
                    out.append(Level(c, index, run, e))
        return out

    def _choose(self):
        levels = self.eligible()
        if not levels:
            return None
        return min(levels, key=lambda x: (x.run.wall_time_s, x.run.spec.dofs))

    # -- scheduling -------------------------------------------------------------------------------
    def _has_hope(self, c, runs):
        """Whether a level of ``c`` cheaper than the best could still become eligible."""
        if self.best is None:
            return True
        best_wall = self.best.run.wall_time_s
        space = c.space_sequence()
        for index, run in enumerate(runs):
            if run.failed or run.wall_time_s >= best_wall:
                continue
            if not any(run is s for s in space):
                return True  # a time level: the candidate's cheapest models are still open
            e = c.errors[index] if index < len(c.errors) else None
            if e is None or (e <= self.tol and not c.trusted):
                return True
        return False

    def _next(self, c):
        """The next model of candidate ``c`` to run, or None (``c.status`` says why)."""
        if c.stopped:
            c.status = c.stopped
            return None
        if any(e.candidate is c for e in self.eligible()):
            c.status = "meets the tolerance"
            return None
        if self.dynamic and c.star is None:
            offset, runs = c.time_sequence()
            est = c.time_est
            if est is not None and est.trusted:
                fits = [i for i, e in enumerate(est.errors)
                        if e is not None and e <= TIME_SHARE * self.tol]
                if fits:
                    c.star = offset + fits[0]
                    self.analyse()
                    return self._next(c)
            j = len(c.time_runs)
            if j >= MAX_LEVELS:
                c.stopped = c.status = "time step not certified within the levels allowed"
                return None
            spec = c.spec("time", 0, j)
            return self._admit(c, spec, c.time_runs)
        space = c.space_sequence()
        if self._step_suspect(c, space):
            # the meshes stopped converging at a size the step's own error could explain:
            # finer meshes add stiff modes the step does not resolve; try the next step
            c.restarts += 1
            c.suspect_restarts += 1
            c.notes.append(f"meshes at {space[-1].spec.step_label} stopped converging at the "
                           "size of the time error; restarted at the next step")
            c.abandoned += c.space_runs
            c.space_runs = []
            c.star += 1
            self.analyse()
            return self._next(c)
        if c.space_runs and c.space_runs[-1].failed:
            failed = c.space_runs[-1]
            offset, runs = c.time_sequence()
            if self.dynamic and c.restarts < MAX_RESTARTS and c.star + 1 < offset + len(runs):
                # the kept step is too long for a finer mesh: take the next (certified, more
                # accurate) step and restart the mesh sequence with it
                c.restarts += 1
                c.notes.append(f"{failed.spec.mesh_label} failed at {failed.spec.step_label}; "
                               f"meshes restarted at the next step")
                c.abandoned += c.space_runs
                c.space_runs = []
                c.star += 1
                self.analyse()
                return self._next(c)
            c.stopped = c.status = f"run failed: {failed.failed}"
            return None
        if c.kind != self.kind and space:
            own = c.space_est
            own_error = own.errors[-1] if own is not None and own.errors else None
            if own_error is not None and own_error <= BEAM_OWN_SHARE * self.tol \
                    and own.method != "finest":
                c.status = "beam converged: its model error is what is left"
                return None
        k = len(c.space_runs)
        if k >= MAX_LEVELS:
            c.status = f"{MAX_LEVELS} levels"
            return None
        spec = c.spec("space", k, c.star if self.dynamic else None)
        if spec.dofs > self.max_dofs:
            c.status = f"next mesh ({spec.dofs} DOF) exceeds --max-dofs {self.max_dofs}"
            return None
        return self._admit(c, spec, c.space_runs)

    def _step_suspect(self, c, space):
        """Whether an untrusted mesh sequence may be spoiled by the kept time step."""
        if not self.dynamic or c.kind != self.kind or len(space) < MIN_LEVELS \
                or c.space_est is None or c.space_est.trusted or c.restarts >= MAX_RESTARTS \
                or c.suspect_restarts >= 1:
            return False
        offset, runs = c.time_sequence()
        if c.star + 1 >= offset + len(runs):
            return False
        last = relative_distance(space[-1].value, space[-2].value)
        return last <= 3.0 * c.time_error

    def _admit(self, c, spec, runs):
        wall, _ = self._predict(c, spec)
        needed = c.kind == self.kind and not self.reference_confirmed \
            and any(x.kind != self.kind for x in self.candidates)
        if self.best is not None and self.best.candidate is not c \
                and wall > self.best.run.wall_time_s \
                and not needed and not self._has_hope(c, runs):
            c.status = "stopped: further levels cost more than the best model so far"
            return None
        return spec

    def search(self):
        """Run models cheapest first until every candidate has stopped."""
        self.start = time.perf_counter() if self.start is None else self.start
        self._warm_up()
        self.analyse()
        while True:
            pending = []
            for order, c in enumerate(self.candidates):
                spec = self._next(c)
                if spec is not None:
                    pending.append((self._predict(c, spec), order, c, spec))
            if not pending:
                break
            self._submit(pending)
            (wall, elapsed), _, c, spec = min(pending, key=lambda x: (x[0][0], x[1]))
            if self.elapsed() + elapsed > self.max_time:
                c.stopped = c.status = f"--max-time {self.max_time:g} s reached"
                continue
            run = self._execute(spec)
            (c.time_runs if spec.phase == "time" else c.space_runs).append(run)
            self.analyse()
        for future in self.in_flight.values():  # runs the search did not need
            future.cancel()
        self.in_flight.clear()
        for _ in range(8):
            self._retime()
            self.analyse()
            if not self._verify_best():
                break
        return self.best

    def _warm_up(self):
        """Run a tiny model of every family once (imports, compiled kernels), untimed; with a
        client also on every worker (:class:`ancf2d.sweeps.worker.WarmUp`)."""
        from ..scene import validate_scene

        if self.client is not None:
            from ..sweeps.worker import WarmUp

            path = None if self.scene.path is None else str(self.scene.path)
            self.client.register_plugin(WarmUp([(c.base, path) for c in self.candidates]))
        for c in self.candidates:
            spec = c.spec("time", 0, 0) if self.dynamic else c.spec("space", 0)
            raw = spec.raw
            if self.dynamic:
                a = raw["analysis"]
                a["t_end"] = min(a["t_end"], 3 * a["dt"])
                a["output_dt"] = min(a["output_dt"], a["t_end"])
            try:
                self.solver(validate_scene(raw, self.scene.path), self.probe)
            except SolverError:
                pass

    def _verify_best(self):
        """Dynamics: measure the best model's time error on its own mesh (one finer step).

        Returns whether a run was made (then the choice may change).
        """
        if not self.dynamic or self.best is None:
            return False
        c, index, run, _ = self.best
        if c.kind != self.kind or index in c.verified:
            return False
        if self.elapsed() + 2 * run.elapsed_s > self.max_time:
            c.notes.append("time error not checked on the chosen mesh (--max-time)")
            return False
        finer = self._execute(c.spec("space", index, c.star + 1))
        if finer.failed:
            c.verified[index] = math.inf
        else:
            low, high = TIME_BAND[c.base["analysis"]["integrator"]]
            p = min(max(c.time_est.order or high, low), high)
            r = c.time_ratio
            c.verified[index] = relative_distance(run.value, finer.value) * r**p / (r**p - 1.0)
        return True

    def _retime(self):
        """Re-time the fastest eligible levels (best of three) to damp timing noise."""
        levels = self.eligible()
        if not levels:
            return
        fastest = min(x.run.wall_time_s for x in levels)
        for _c, _index, run, _e in levels:
            if run.wall_time_s > RETIME_FACTOR * fastest or run.wall_time_s > RETIME_LIMIT_S:
                continue
            from ..scene import validate_scene

            while len(run.timings) < 3 and self.elapsed() + run.elapsed_s <= self.max_time:
                scene = validate_scene(run.spec.raw, self.scene.path)
                _, _, wall = self.solver(scene, self.probe)
                run.timings.append(wall)
                run.wall_time_s = min(run.timings)

    # -- report -----------------------------------------------------------------------------------
    def chosen_scene(self, level=None):
        """Raw data of the chosen (or given) level's scene, title noting the advice."""
        level = level or self.best
        if level is None:
            return None
        c, _index, run, e = level
        raw = copy.deepcopy(run.spec.raw)
        title = raw.get("title", "")
        note = (f"ancf2d advise: {c.element} {run.spec.mesh_label}"
                f"{' ' + run.spec.step_label if run.spec.step_label else ''}, "
                f"est. error {e:.1e}")
        raw["title"] = f"{title} [{note}]" if title else f"[{note}]"
        return raw

    def best_effort(self):
        """The level with the smallest trusted estimate (or any estimate) when none qualifies."""
        trusted, other = [], []
        for c in self.candidates:
            for index, (run, e) in enumerate(zip(c.space_sequence(), c.errors, strict=False)):
                if e is not None:
                    (trusted if c.trusted else other).append(Level(c, index, run, e))
        pool = trusted or other
        return min(pool, key=lambda x: x.estimate) if pool else None

    def report(self):
        """The JSON-serialisable report (:func:`.report.build_report`)."""
        from .report import build_report

        return build_report(self)


def advise(scene, tol, probe=None, elements=None, max_dofs=DEFAULT_MAX_DOFS,
           max_time=DEFAULT_MAX_TIME, progress=None, solver=None, base_aspect=None,
           client=None):
    """Run the advice on a validated scene; return the :class:`Advisor` (searched).

    ``client`` (a :class:`distributed.Client`): the next run of every candidate goes out to
    its workers at once; the search takes the same decisions from the same numbers as
    without it (runs it does not need are cancelled). A custom ``solver`` must then be
    picklable.

    ``advisor.report()`` is the JSON report, ``advisor.best`` the chosen
    :class:`~.candidates.Level` ``(candidate, index, run, estimate)`` or None,
    ``advisor.candidates`` the families with their runs (``run.value``: the probe
    displacement, (samples, 2)).
    """
    advisor = Advisor(scene, tol, probe=probe, elements=elements, max_dofs=max_dofs,
                      max_time=max_time, progress=progress, solver=solver,
                      base_aspect=base_aspect, client=client)
    advisor.search()
    return advisor
