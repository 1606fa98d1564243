"""The command line's contract under hostile input, as one checker shared by the fault tests
and the fuzz suite.

:func:`run_cli` runs :func:`ancf2d.cli.main` in-process with standard output and error
captured at the file-descriptor level (so that whatever a library prints straight to fd 2 is
seen too); :func:`check_contract` asserts the contract of ``ancf2d run``:

* exit status 0, 2 or 3 (or 130 for a run the harness interrupted on purpose);
* on failure exactly one line on stderr, starting ``error: ``; on success only ``warning: `` /
  ``note: `` lines (besides the compiled code's one-time ``ancf2d: `` notices); never a
  traceback;
* on success with ``--json``: strict JSON (no NaN/Infinity), every number finite, and the
  ``-o`` file equal to it;
* on failure no output file; never a temporary of ours left in the output folder.
"""

import contextlib
import io
import json
import math
import os
import signal
import sys
import tempfile
from pathlib import Path

from ancf2d.cli import main
from ancf2d.io.shell import Interrupted

ALLOWED = {0, 2, 3}
INTERRUPTED = 130


@contextlib.contextmanager
def _fd_capture():
    """Capture fds 1 and 2 (and sys.stdout/err) into files; yields a dict filled on exit."""
    result = {}
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as out_file, tempfile.TemporaryFile() as err_file:
        saved = os.dup(1), os.dup(2)
        os.dup2(out_file.fileno(), 1)
        os.dup2(err_file.fileno(), 2)
        out_text, err_text = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out_text), contextlib.redirect_stderr(err_text):
                yield result
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            for name, handle, text in (("out", out_file, out_text), ("err", err_file, err_text)):
                handle.seek(0)
                result[name] = text.getvalue() + handle.read().decode("utf-8", "replace")


class _Alarm(Exception):
    pass


def run_cli(argv, time_limit=None):
    """``main(argv)`` in-process: (status, stdout, stderr).

    ``time_limit`` (s): after it the harness sends the run SIGINT (the CLI's own handler turns
    it into the interrupt line and status 130), so that a hostile but valid scene that asks for
    a long solve costs at most that long.
    """
    previous = None
    status = None
    if time_limit is not None:
        def alarm(signum, frame):  # as if the user pressed Ctrl-C
            raise Interrupted(signal.SIGINT)

        previous = signal.signal(signal.SIGALRM, alarm)
        signal.setitimer(signal.ITIMER_REAL, time_limit)
    try:
        with _fd_capture() as captured:
            try:
                status = main([str(a) for a in argv])
            except SystemExit as exit_:  # argparse
                status = exit_.code
            except Interrupted:  # the alarm came after main() had returned: not a result
                status = None
            finally:
                if time_limit is not None:
                    signal.setitimer(signal.ITIMER_REAL, 0)
    finally:
        if time_limit is not None:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    return status, captured["out"], captured["err"]


def _reject_constant(name):
    raise ValueError(f"non-strict JSON constant {name}")


def _finite_numbers(value, where="results"):
    if isinstance(value, float):
        assert math.isfinite(value), f"{where} = {value!r}"
    elif isinstance(value, dict):
        for key, item in value.items():
            _finite_numbers(item, f"{where}.{key}")
    elif isinstance(value, list):
        for index, item in enumerate(value):
            _finite_numbers(item, f"{where}[{index}]")


def our_temporaries(folder):
    """Temporaries of ancf2d's naming left in ``folder`` (and one level below)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    found = [p for p in folder.iterdir() if ".ancf2d-" in p.name]
    for sub in folder.iterdir():
        if sub.is_dir():
            found += [p for p in sub.iterdir() if ".ancf2d-" in p.name]
    return found


def check_contract(status, out, err, *, json_out=True, output=None, allow_interrupt=False):
    """Assert the contract above; return the parsed results on success (else None)."""
    allowed = ALLOWED | ({INTERRUPTED} if allow_interrupt else set())
    assert status in allowed, f"exit status {status}; stderr:\n{err}"
    assert "Traceback" not in err and "Traceback" not in out, err
    assert "Exception ignored" not in err, err
    # the one-time notices of the compiled code ("ancf2d: compiling the solver, first run
    # only ...", a cache fallback) come before any work: progress, not part of the answer
    lines = [line for line in err.splitlines() if not line.startswith("ancf2d: ")]
    if output is not None:
        assert not our_temporaries(Path(output).parent), our_temporaries(Path(output).parent)
    if status != 0:
        assert len(lines) == 1, f"stderr is not one line:\n{err}"
        assert lines[0].startswith("error: "), err
        if output is not None:
            assert not Path(output).exists(), "an output was left by a failed run"
        return None
    for line in lines:
        assert line.startswith(("warning: ", "note: ")), f"unexpected stderr line {line!r}"
    if not json_out:
        return None
    results = json.loads(out, parse_constant=_reject_constant)
    _finite_numbers(results)
    if output is not None:
        assert json.loads(Path(output).read_text(), parse_constant=_reject_constant) == results
    return results
