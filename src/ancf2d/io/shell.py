"""How the command line behaves towards its shell: signals, pipes, warnings, one-line errors.

One policy for every command (:class:`Session`):

* SIGINT (Ctrl-C) and SIGTERM raise :class:`Interrupted` wherever the program is; the open
  :class:`~ancf2d.io.atomic.Outputs` set removes its temporaries, and the command prints one
  line saying what was interrupted (and at which time or load factor, when known) and exits
  with 128 + the signal number (130, 143).
* Standard output closed early (``ancf2d run s.toml | head -c 10``): a quiet exit with status
  141 (128 + SIGPIPE), as a Unix tool killed by SIGPIPE; standard output that cannot be
  written (``> /dev/full``): one ``error:`` line, exit 2.
* Warnings of the libraries (numpy's overflow, scipy's, meshio's read past a defect) are kept
  off stderr while the command runs; a successful command reports them in one
  ``warning:`` line, a failing one only its ``error:`` line. Exceptions ignored in destructors
  ("Exception ignored in ...", e.g. a writer closed on a full disk) are not printed.
* Every message is passed through :func:`~ancf2d.errors.one_line`.
* What a check below the command line says about its argument (an
  :class:`~ancf2d.errors.ArgumentError`) the command says about its option
  (:func:`about_option`): ``--png a.jpg: unknown file type '.jpg' (use .png)``.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings
from contextlib import contextmanager

from ..errors import one_line

#: Exit status of a command whose standard output was closed (128 + SIGPIPE).
EXIT_PIPE = 128 + 13


@contextmanager
def about_option(option):
    """What a call inside says about its argument (an :class:`~ancf2d.errors.ArgumentError`),
    said about the command-line ``option`` that gave the value (an
    :class:`~ancf2d.errors.InputError`, exit status 2)."""
    from ..errors import ArgumentError, InputError

    try:
        yield
    except ArgumentError as error:
        raise InputError(error.for_option(option)) from None


class Interrupted(BaseException):  # noqa: N818 - like KeyboardInterrupt, not an error
    """SIGINT or SIGTERM arrived; ``signum`` is the signal."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StdoutError(Exception):
    """Standard output could not be written (not a closed pipe); ``error`` is the OSError."""

    def __init__(self, error: OSError):
        super().__init__(str(error))
        self.error = error


class PipeClosed(Exception):
    """Standard output was closed by its reader."""


class _Stdout:
    """sys.stdout with its write errors turned into :class:`PipeClosed` / :class:`StdoutError`."""

    def __init__(self, stream):
        self._stream = stream

    def _call(self, name, *args):
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise PipeClosed() from None
        except OSError as error:
            raise StdoutError(error) from None

    def write(self, text):
        return self._call("write", text)

    def flush(self):
        return self._call("flush")

    def __getattr__(self, name):
        return getattr(self._stream, name)


class Activity:
    """What the command is doing, for the message of an interrupt.

    ``what`` is a phrase (``"solving"``, ``"writing --vtk out"``); ``at`` where the solver
    is (the simulated time, the load factor), a string or a function giving one, when known.
    """

    def __init__(self) -> None:
        self.what = "starting"
        self.at = None
        self.written = False  # the outputs are committed: an interrupt no longer undoes them

    def __call__(self, what: str) -> None:
        self.what, self.at = what, None

    def describe(self) -> str:
        at = self.at
        if callable(at):
            try:
                at = at()
            except Exception:  # noqa: BLE001 - a half-built solver: say nothing about it
                at = None
        return self.what + (f" ({at})" if at else "")


class Session:
    """The policy above, for the duration of a ``with`` block; see the module docstring.

    Attributes
    ----------
    activity : Activity
        Set by the command as it goes.
    caught : list of warnings.WarningMessage
        The warnings kept off stderr.
    notes : list of str
        Lines for stderr if the command succeeds (``note: ...``).
    """

    def __init__(self) -> None:
        self.activity = Activity()
        self.caught: list[warnings.WarningMessage] = []
        self.notes: list[str] = []

    def _raise(self, signum, frame):
        raise Interrupted(signum)

    def __enter__(self) -> Session:
        self._handlers = {}
        for signum in (signal.SIGINT, signal.SIGTERM):
            try:
                self._handlers[signum] = signal.signal(signum, self._raise)
            except ValueError:  # not the main thread: leave signals alone
                break
        self._warnings = warnings.catch_warnings(record=True)
        self.caught = self._warnings.__enter__()
        self._unraisable = sys.unraisablehook
        sys.unraisablehook = lambda unraisable: None
        self._stdout = sys.stdout
        sys.stdout = _Stdout(sys.stdout)
        return self

    def __exit__(self, *exc) -> None:
        sys.stdout = self._stdout
        sys.unraisablehook = self._unraisable
        self._warnings.__exit__(*exc)
        for signum, handler in self._handlers.items():
            signal.signal(signum, handler)

    def warning_line(self) -> str | None:
        """One line summing up the caught warnings, or None."""
        if not self.caught:
            return None
        seen = []
        for item in self.caught:
            text = f"{item.category.__name__}: {item.message}"
            if text not in seen:
                seen.append(text)
        more = f" (and {len(seen) - 1} more)" if len(seen) > 1 else ""
        return one_line(f"warning: {seen[0]}{more}")

    @staticmethod
    def silence_stdout() -> None:
        """Point file descriptor 1 at /dev/null so that the final flush cannot fail again."""
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):  # not a real file (captured in tests)
            pass
