"""Where a sweep runs: dask.distributed clients and clusters, and sending the cases out.

By default a :class:`distributed.LocalCluster` of worker processes (one thread each, as many as
cores) listening on 127.0.0.1 only, without a dashboard unless asked; or an existing cluster
(:func:`connect`). :func:`execute` sends the cases that are not already done to the workers,
biggest first, and collects them as they finish.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from ..errors import InputError
from .cases import STATUS_OK, STATUS_SOLVER, Case, cost
from .store import load_done, write_case

#: dask settings of the sweep's own LocalCluster. The nanny sets MALLOC_TRIM_THRESHOLD_=65536
#: in its workers by default, which makes glibc return every large array to the system and
#: fault it in again: +25 % CPU (5x the system time, 7x the page faults) for a 64 x 8 case.
LOCAL_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def default_workers() -> int:
    """As many workers as cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def local_cluster(workers=None, dashboard=False):
    """A LocalCluster of ``workers`` processes (one thread each) on 127.0.0.1.

    No dashboard unless ``dashboard`` (then on a free port of 127.0.0.1; it needs bokeh); the
    scheduler's other HTTP routes listen on a free port of 127.0.0.1 too (not 8787, which
    another cluster may hold). Its workers keep glibc's default memory trimming
    (:data:`LOCAL_CONFIG`) and exit without the interpreter's tear-down when the cluster
    closes (:class:`~ancf2d.sweeps.worker.QuickExit`).
    """
    import logging

    import dask
    from distributed import LocalCluster

    from .worker import QuickExit

    workers = default_workers() if workers is None else int(workers)
    address = "127.0.0.1:0"
    with dask.config.set(LOCAL_CONFIG):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            host="127.0.0.1", scheduler_port=0,
                            dashboard_address=address if dashboard else None,
                            scheduler_kwargs=None if dashboard else {"dashboard_address": address},
                            plugins={QuickExit()}, silence_logs=logging.ERROR)


class LocalStart:
    """A :func:`local_cluster` and its client, started in a background thread.

    The sweep starts its cluster this way before it validates and hashes the cases, so that
    the workers start (a new Python each, importing distributed) while this process imports
    the scene and element modules and checks every case. :meth:`client` waits for it;
    :meth:`close` waits and closes whatever was started (a start that failed raises only
    from :meth:`client`).
    """

    def __init__(self, workers=None, dashboard=False):
        import threading

        self.workers, self.dashboard = workers, dashboard
        self._cluster = self._client = self._error = None
        self._thread = threading.Thread(target=self._start, name="ancf2d-sweep-cluster",
                                        daemon=True)
        self._thread.start()

    def _start(self):
        try:
            from distributed import Client

            self._cluster = local_cluster(self.workers, self.dashboard)
            self._client = Client(self._cluster)
        except BaseException as error:  # noqa: BLE001 - raised again by client()
            self._error = error

    def client(self):
        """The started client (waits for the start; raises what made it fail)."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._client

    def close(self):
        """Close the client and the cluster (after waiting for the start)."""
        self._thread.join()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._cluster = self._client = None


def connect(address, timeout=10):
    """A Client of the scheduler at ``address``; an InputError if it cannot be reached."""
    from distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(f"--scheduler {address}: cannot connect: {error}") from None


@contextlib.contextmanager
def client_for(workers=None, scheduler=None):
    """A dask client for ``--workers N`` (a LocalCluster of its own, closed at the end) or
    ``--scheduler ADDRESS``; ``None`` when neither is given (run in this process)."""
    if scheduler is None and workers is None:
        yield None
        return
    from distributed import Client

    cluster = None
    if scheduler is not None:
        client = connect(scheduler)
    else:
        cluster = local_cluster(workers)
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def check_dashboard():
    """An InputError if the dashboard's package (bokeh) is missing."""
    import importlib.util

    if importlib.util.find_spec("bokeh") is None:
        raise InputError("--dashboard needs bokeh (pip install 'bokeh>=3.1')")


def _path(scene) -> str | None:
    return None if scene.path is None else str(scene.path)


def pending(cases: list[Case], out=None, keep_results=False) -> tuple[list, list[Case]]:
    """(outcomes in case order, ``None`` where not done; the cases still to run). With
    ``keep_results`` nothing is taken from ``out``."""
    outcomes: list = [None] * len(cases)
    todo = []
    for number, case in enumerate(cases):
        done = load_done(Path(out), case) if out is not None and not keep_results else None
        if done is None:
            todo.append(case)
        else:
            outcomes[number] = done
    return outcomes, todo


def execute(cases: list[Case], client, out=None, progress=None, keep_results=False,
            done=None) -> tuple[list[dict], int]:
    """Run the cases not already in ``out`` on ``client``; returns (outcomes in case order,
    how many were taken from ``out``). With ``keep_results`` every case runs (none is taken
    from ``out``) and each outcome holds its :class:`~ancf2d.result.Result` (``"result"``).

    Every worker first runs the warm-up (:class:`~ancf2d.sweeps.worker.WarmUp`). Cases of the
    same hash run once. They go out biggest first (:func:`~ancf2d.sweeps.cases.cost`; dask
    runs the tasks of one ``map`` in their order), so that a big case does not start last and
    keep one worker busy alone at the end. Each outcome is written to ``out`` (atomically)
    as soon as it arrives; ``progress``, if given, is called with ``(done, failed)`` after
    each case. ``done``: what :func:`pending` gave for these arguments, if the caller has it
    already.
    """
    from distributed import KilledWorker, as_completed

    from .. import __version__
    from .worker import WarmUp, run_case, samples

    out = None if out is None else Path(out)
    outcomes, todo = pending(cases, out, keep_results) if done is None else done
    position = {id(case): number for number, case in enumerate(cases)}
    skipped = len(cases) - len(todo)
    failed = sum(o["status"] != STATUS_OK for o in outcomes if o is not None)
    if progress is not None:
        progress(skipped, failed)
    if not todo:
        return outcomes, skipped
    client.register_plugin(WarmUp(samples(c.scene for c in todo)))
    by_key: dict[str, list[Case]] = {}
    suffix = "-result" if keep_results else ""
    for case in todo:
        by_key.setdefault(f"ancf2d-case-{case.hash}{suffix}", []).append(case)
    order = sorted(by_key, key=lambda k: -cost(by_key[k][0].scene))  # stable: ties by case
    first = [by_key[key][0] for key in order]
    futures = client.map(run_case, [c.scene.raw for c in first], [_path(c.scene) for c in first],
                         [__version__] * len(first), [keep_results] * len(first), key=order,
                         retries=0)
    finished = skipped
    for future in as_completed(futures):
        try:
            outcome, keep = future.result(), True
        except KilledWorker as error:  # the case itself killed workers (memory?): not kept,
            outcome, keep = {"status": STATUS_SOLVER, "results": None, "wall_time_s": None,
                             "message": f"the case killed its worker repeatedly ({error})"}, \
                False  # so that a rerun tries again
        for case in by_key[future.key]:
            outcomes[position[id(case)]] = outcome
            if out is not None and keep:
                write_case(out, case, outcome)
            finished += 1
            failed += outcome["status"] != STATUS_OK
        future.release()
        if progress is not None:
            progress(finished, failed)
    return outcomes, skipped
