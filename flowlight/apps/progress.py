"""The progress of a run, on stderr, drawn by tqdm: a bar on a terminal, plain lines on a
terminal whose width is unknown (a pty nobody sized, a serial console), nothing
elsewhere (tqdm's ``disable=None``: off where the stream is not a terminal).

A run to a tolerance shows what decides when it ends: the estimated error falling
towards the tolerance, on a log scale (the error falls by about rho per iteration, so
the bar moves at a steady pace), and the time left from the measured contraction rho,
``log(tolerance / error) / log(rho)`` iterations at the measured time per iteration. A
fixed number of iterations shows the count.

What is ours, and why tqdm does not do it: the log-scale fraction and the time left from
rho (fed to tqdm as ``n`` of ``total=1`` and a ``{left}`` field of its ``bar_format``,
through ``format_dict``, as tqdm's documentation shows for extra fields), the time left
in words (2.3 s, 4 min 05 s: tqdm's is 00:02); the width, read from ``COLUMNS`` or the
terminal and None where neither says (tqdm takes the width of an unsized pty, 0, as -1
columns); and the plain lines, one a ``LINE_INTERVAL``, where the width is unknown (tqdm
only redraws one line with ``\\r``; ``display`` is the method its documentation says to
override for another output).

May import: nothing of flowlight's.
"""

from __future__ import annotations

import math
import os
import sys

from tqdm import tqdm

BAR_INTERVAL = 0.1
"""Seconds between redraws of the bar."""
LINE_INTERVAL = 2.0
"""Seconds between plain lines."""


def terminal_width(stream) -> int | None:
    """The columns of the terminal ``stream`` writes to: ``COLUMNS`` where set, else the
    terminal's own size; None where neither says (the size of an unsized pty is 0)."""
    columns = os.environ.get("COLUMNS", "")
    if columns.isdigit() and int(columns) > 0:
        return int(columns)
    try:
        return os.get_terminal_size(stream.fileno()).columns or None
    except (AttributeError, OSError, ValueError):
        return None


def short_number(x: float) -> str:
    """1e-03, 2.5e-04: the tolerance as a user wrote it, near enough."""
    return f"{x:.1e}".replace(".0e", "e")


def duration(seconds: float) -> str:
    """2.3 s, 4 min 05 s, 1 h 02 min; ``?`` where unknown."""
    if not math.isfinite(seconds):
        return "?"
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, secs = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    return f"{minutes // 60} h {minutes % 60:02d} min"


class _Progress(tqdm):
    """tqdm on ``stream`` (stderr by default) with the fields of :attr:`fields` in its
    formats, ``bar_format`` on a terminal of known width, else ``line_format`` as plain
    lines; ``clock`` replaces tqdm's timer (tests). Subclasses draw through
    :meth:`progress`, which sets ``n`` and the fields; tqdm decides when to redraw."""

    monitor_interval = 0  # no monitor thread: the run calls update often enough

    def __init__(self, label: str, total, bar_format: str, line_format: str, fields: dict, stream=None, clock=None):
        stream = stream if stream is not None else sys.stderr
        width = terminal_width(stream)
        # tqdm's __init__ draws the first frame, which reads these
        self.plain = width is None
        self.line_format = line_format
        self.fields = dict(fields)
        super().__init__(
            desc=label, total=total, file=stream, disable=None, leave=False,
            # the last column would wrap on some terminals; None: plain lines (ours)
            ncols=None if width is None else width - 1, dynamic_ncols=False,
            mininterval=LINE_INTERVAL if width is None else BAR_INTERVAL,
            miniters=0,  # redraw by time alone: n is not a steady count here
            bar_format=bar_format,
        )
        if clock is not None and not self.disable:
            self._time = clock
            self.start_t = self.last_print_t = clock()

    @property
    def format_dict(self):
        d = super().format_dict
        d.update(self.fields)
        if self.plain:
            d.update(bar_format=self.line_format, ncols=None)
        return d

    def display(self, msg=None, pos=None):
        if not self.plain:
            return super().display(msg, pos)
        if msg is None:  # close() clears a bar with msg="": a plain line stays
            self.fp.write(self.__str__() + "\n")
            self.fp.flush()
        return msg is None

    def _elapsed(self) -> float:
        return self._time() - self.start_t

    def _show(self, n: float, **fields) -> None:
        self.fields.update(fields)
        self.update(n - self.n)  # tqdm's throttle: drawn at most once an interval


class IterationProgress(_Progress):
    """A fixed number of iterations: the count done, and the time left at the pace so far."""

    def __init__(self, label: str, total: int, stream=None, clock=None):
        super().__init__(
            label, max(int(total), 1),  # tqdm shows no percentage of a total of 0
            "{desc}: {n}/{total} {percentage:3.0f}%|{bar}| {left} left",
            "{desc}: {n} of {total} iterations ({percentage:.0f}%), {left} left",
            {"left": "?"}, stream, clock,
        )

    def progress(self, done: int, _total=None) -> None:
        """``done`` of the iterations have run (the callback of ``Simulation.run``)."""
        if self.disable:
            return
        seconds = self._elapsed() / done * (self.total - done) if done else math.nan
        self._show(done, left=duration(seconds))


class ToleranceProgress(_Progress):
    """A run to a tolerance: the estimated error against the tolerance, on a log scale
    from the first estimate, and the time left from the measured contraction rho."""

    _ESTIMATING = "{desc}: {done} iterations, estimating the error (tolerance {target})"
    _ESTIMATES = (  # the bar, the plain line
        "{desc}: est. error {error} -> {target} {percentage:3.0f}%|{bar}| {left} left",
        "{desc}: est. error {error} -> {target} after {done} iterations ({percentage:.0f}%), about {left} left",
    )

    def __init__(self, label: str, tolerance: float, stream=None, clock=None):
        self.tolerance = float(tolerance)
        self.first = None  # the first finite estimate: 0% of the way
        fields = {"done": 0, "target": short_number(self.tolerance)}
        super().__init__(label, 1.0, self._ESTIMATING, self._ESTIMATING, fields, stream, clock)

    def fraction(self, error: float) -> float:
        """How far, on a log scale, the error has come from the first estimate to the tolerance."""
        if error <= self.tolerance or self.first <= self.tolerance:
            return 1.0
        return min(max(math.log(self.first / error) / math.log(self.first / self.tolerance), 0.0), 1.0)

    def iterations_left(self, error: float, rho: float) -> float:
        """log(tolerance / error) / log(rho): the error falls by rho per iteration."""
        if error <= self.tolerance:
            return 0.0
        if not (0.0 < rho < 1.0):
            return math.inf
        return math.log(self.tolerance / error) / math.log(rho)

    def progress(self, done: int, error: float, rho: float) -> None:
        """``error``: the estimated error after ``done`` iterations (inf where unknown);
        ``rho``: the measured contraction per iteration (nan where unknown)."""
        if self.disable:
            return
        if self.first is None and math.isfinite(error) and error > 0:
            self.first = error
        if self.first is None or not math.isfinite(error):
            self.bar_format = self.line_format = self._ESTIMATING
            self._show(0.0, done=done)
            return
        self.bar_format, self.line_format = self._ESTIMATES
        seconds = self.iterations_left(error, rho) * self._elapsed() / done if done else math.nan
        self._show(self.fraction(error), done=done, error=f"{error:.1e}", left=duration(seconds))
