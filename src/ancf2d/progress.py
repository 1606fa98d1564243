"""A minimal progress bar on stderr, shown only when stderr is a terminal.

Long runs report their progress: transient integration its simulated time, statics the load
factor (and Newton iterations), dynamic relaxation the decades of the residual; with ``--json``
or when stderr is piped or redirected the bar stays silent, so that logs and machine-read output
stay clean.
"""

import sys
import time


class ProgressBar:
    """Progress of a quantity from 0 to ``total`` (e.g. simulated time in s).

    Parameters
    ----------
    total : float
        The value at completion.
    label : str
        Shown before the bar.
    enabled : bool, optional
        Force on or off; by default on only when ``stream`` is a terminal.
    stream : file, optional
        Defaults to ``sys.stderr``.
    """

    def __init__(self, total, label="", enabled=None, stream=None, width=30, interval=0.1):
        self.stream = stream or sys.stderr
        self.enabled = (self.stream.isatty() if enabled is None else enabled) and total > 0
        self.total, self.label, self.width, self.interval = float(total), label, width, interval
        self._last = 0.0
        self._start = time.perf_counter()

    def __call__(self, value, note=None, force=False):
        """Report the current value (and a ``note`` after the bar, e.g. Newton iterations);
        draws at most every ``interval`` seconds unless ``force``."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < self.interval and value < self.total and not force:
            return
        self._last = now
        fraction = min(max(value / self.total, 0.0), 1.0)
        filled = int(round(fraction * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {100 * fraction:5.1f}% "
                          f"({value:.4g}/{self.total:.4g}, {now - self._start:.1f} s)"
                          + (f" {note}" if note else "") + "\033[K")
        self.stream.flush()

    def close(self):
        """End the bar's line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


class CountBar:
    """Progress of a count of tasks (sweep cases): done / total, failures, ETA.

    Shown only when ``stream`` is a terminal (or ``enabled``); called as ``bar(done, failed)``.

    Parameters
    ----------
    total : int
        Number of tasks.
    label : str
        Shown before the bar.
    enabled : bool, optional
        Force on or off; by default on only when ``stream`` is a terminal.
    stream : file, optional
        Defaults to ``sys.stderr``.
    """

    def __init__(self, total, label="", enabled=None, stream=None, width=30):
        self.stream = stream or sys.stderr
        self.enabled = (self.stream.isatty() if enabled is None else enabled) and total > 0
        self.total, self.label, self.width = int(total), label, width
        self._start = time.perf_counter()
        self._first = None  # (time, done) when counting began: cases taken from disk are free

    def __call__(self, done, failed=0):
        """Report ``done`` finished tasks of which ``failed`` failed."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._first is None:
            self._first = (now, done)
        fraction = min(max(done / self.total, 0.0), 1.0)
        filled = int(round(fraction * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        begun, base = self._first
        rate = (done - base) / (now - begun) if done > base and now > begun else 0.0
        eta = f"ETA {(self.total - done) / rate:.0f} s" if rate > 0 and done < self.total \
            else f"{now - self._start:.1f} s"
        failures = f", {failed} failed" if failed else ""
        self.stream.write(f"\r{self.label} [{bar}] {done}/{self.total}{failures}, {eta}   ")
        self.stream.flush()

    def close(self):
        """End the bar's line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
