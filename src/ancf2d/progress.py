"""A minimal progress bar on stderr, shown only when stderr is a terminal.

Long runs report their progress: transient integration its simulated time, statics the load
factor (and Newton iterations), dynamic relaxation the decades of the residual, advise the
levels done, sweeps the cases done; with ``--json`` or when stderr is piped or redirected the
bar stays silent, so that logs and machine-read output stay clean. Each update rewrites one
line (``\\r``) that never exceeds the terminal's width (a line that wrapped would leave one line
per update behind): the bar shrinks first, then the text is cut.
"""

import shutil
import sys
import time


def _duration(seconds):
    """``75.3 -> "1:15"``, ``4000 -> "1:06:40"``, ``8.2 -> "8 s"``."""
    seconds = int(round(max(seconds, 0.0)))
    if seconds < 60:
        return f"{seconds} s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes}:{seconds:02d}"
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}"


class _RedrawnLine:
    """A line on ``self.stream`` drawn over its previous version (``\\r``)."""

    _shown = 0

    def _draw(self, text):
        # blank what a longer previous line left behind
        self.stream.write("\r" + text + " " * max(self._shown - len(text), 0))
        self._shown = len(text)
        self.stream.flush()

    def close(self):
        """End the bar's line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


class ProgressBar(_RedrawnLine):
    """Progress of a quantity from 0 to ``total`` (e.g. simulated time in s), with an ETA.

    Parameters
    ----------
    total : float or None
        The value at completion; ``None`` when it is not known in advance: the bar then only
        counts (``label: 7 done, 12 s``), e.g. the levels that ``advise`` has run.
    label : str
        Shown before the bar.
    enabled : bool, optional
        Force on or off; by default on only when ``stream`` is a terminal.
    stream : file, optional
        Defaults to ``sys.stderr``.
    width : int
        Largest bar, characters.
    interval : float
        Least time between two redraws, s.
    columns : int, optional
        Width of the terminal; by default asked each redraw (``shutil.get_terminal_size``, which
        honours ``COLUMNS``).
    unit : str
        What the counter counts, when ``total`` is None.
    """

    def __init__(self, total, label="", enabled=None, stream=None, width=30, interval=0.1,
                 columns=None, unit="done"):
        self.stream = stream or sys.stderr
        counting = total is None
        self.enabled = (self.stream.isatty() if enabled is None else enabled) and \
            (counting or total > 0)
        self.total = None if counting else float(total)
        self.label, self.width, self.interval = label, width, interval
        self.columns, self.unit = columns, unit
        self._last = 0.0
        self._shown = 0
        self._start = time.perf_counter()

    def _columns(self):
        if self.columns is not None:
            return int(self.columns)
        return shutil.get_terminal_size(fallback=(80, 24)).columns

    def line(self, value, elapsed, columns, note=None):
        """The text of one update, at most ``columns - 1`` characters (``note`` last, cut
        first)."""
        room = max(columns - 1, 1)
        extra = f" {note}" if note else ""
        if self.total is None:
            text = f"{self.label} {value:g} {self.unit}, {_duration(elapsed)}".strip()
            return (text + extra)[:room]
        fraction = min(max(value / self.total, 0.0), 1.0)
        if fraction >= 1.0:
            eta = f"{_duration(elapsed)}"
        elif fraction > 0.0 and elapsed > 0.0:
            eta = f"ETA {_duration(elapsed * (1.0 - fraction) / fraction)}"
        else:
            eta = "ETA ?"
        tail = f" {100 * fraction:5.1f}% {value:.4g}/{self.total:.4g} {eta}"
        head = f"{self.label} " if self.label else ""
        bar_width = min(self.width, room - len(head) - len(tail) - len(extra) - 2)
        if bar_width >= 5:
            filled = int(round(fraction * bar_width))
            bar = "[" + "#" * filled + "-" * (bar_width - filled) + "]"
        else:  # no room for a bar: the numbers only, the least useful part cut
            bar = ""
            tail = tail.lstrip()
        return (head + bar + tail + extra)[:room]

    def __call__(self, value, note=None, force=False):
        """Report the current value (and a ``note`` after the bar, e.g. Newton iterations);
        draws at most every ``interval`` seconds unless ``force``."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if (now - self._last < self.interval and not force
                and (self.total is None or value < self.total)):
            return
        self._last = now
        self._draw(self.line(value, now - self._start, self._columns(), note))


class CountBar(_RedrawnLine):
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
        self._shown = 0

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
        tail = f" {done}/{self.total}{failures}, {eta}"
        room = max(shutil.get_terminal_size(fallback=(80, 24)).columns - 1, 1)
        if len(self.label) + len(tail) + self.width + 3 > room:  # narrow: no bar, then cut
            text = (f"{self.label}{tail}")[:room]
        else:
            text = f"{self.label} [{bar}]{tail}"
        self._draw(text)
