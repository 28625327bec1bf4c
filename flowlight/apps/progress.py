"""The progress of a run, on stderr: a bar on a terminal, plain lines on a terminal whose
width is unknown (a pty nobody sized, a serial console), nothing elsewhere.

A run to a tolerance shows what decides when it ends: the estimated error falling
towards the tolerance, on a log scale (the error falls by about rho per iteration, so
the bar moves at a steady pace), and the time left from the measured contraction rho,
``log(tolerance / error) / log(rho)`` iterations at the measured time per iteration. A
fixed number of iterations shows the count.

May import: nothing of flowlight's.
"""

from __future__ import annotations

import math
import os
import sys
import time

BAR_INTERVAL = 0.1
"""Seconds between redraws of the bar."""
LINE_INTERVAL = 2.0
"""Seconds between plain lines."""
_EIGHTHS = " ▏▎▍▌▋▊▉"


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
    text = f"{x:.1e}"
    return text.replace(".0e", "e")


def duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, secs = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    return f"{minutes // 60} h {minutes % 60:02d} min"


def bar(fraction: float, width: int) -> str:
    """A bar ``width`` characters long, ``fraction`` of it filled, in eighths."""
    fraction = min(max(fraction, 0.0), 1.0)
    eighths = int(fraction * width * 8)
    full, part = divmod(eighths, 8)
    text = "█" * full + (_EIGHTHS[part] if full < width else "")
    return text.ljust(width)


class _Progress:
    """The drawing: ``_show(head, fraction, tail)`` as a bar ``head NN%|....| tail`` or as
    a plain line, throttled; :meth:`close` removes the bar."""

    def __init__(self, label: str, stream=None, clock=time.monotonic):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.width = terminal_width(self.stream)
        self.start = clock()
        self.last = -math.inf
        self.drawn = False

    def _due(self) -> float | None:
        now = self.clock()
        if now - self.last < (BAR_INTERVAL if self.width else LINE_INTERVAL):
            return None
        self.last = now
        return now

    def _show(self, head: str, fraction: float | None, tail: str, line: str) -> None:
        if self.width is None:
            self.stream.write(line + "\n")
        else:
            room = self.width - 1  # the last column would wrap on some terminals
            text = head
            if fraction is not None:
                left = f"{head} {100 * min(max(fraction, 0.0), 1.0):3.0f}%|"
                right = f"| {tail}"
                space = room - len(left) - len(right)
                text = left + bar(fraction, space) + right if space >= 5 else f"{head} {100 * fraction:3.0f}% {tail}"
            self.stream.write("\r" + text[:room].ljust(room))
        self.stream.flush()
        self.drawn = True

    def _seconds_per_iteration(self, done: int, now: float) -> float:
        return (now - self.start) / done if done else math.nan

    def close(self) -> None:
        if self.drawn and self.width is not None:
            self.stream.write("\r" + " " * (self.width - 1) + "\r")
            self.stream.flush()


class IterationProgress(_Progress):
    """A fixed number of iterations: the count done, and the time left at the pace so far."""

    def __init__(self, label: str, total: int, stream=None, clock=time.monotonic):
        super().__init__(label, stream, clock)
        self.total = total

    def update(self, done: int, _total=None) -> None:
        now = self._due()
        if now is None:
            return
        left = duration((self.total - done) * self._seconds_per_iteration(done, now))
        fraction = done / self.total if self.total else 1.0
        self._show(
            f"{self.label}: {done}/{self.total}", fraction, f"{left} left",
            f"{self.label}: {done} of {self.total} iterations ({100 * fraction:.0f}%), {left} left",
        )


class ToleranceProgress(_Progress):
    """A run to a tolerance: the estimated error against the tolerance, on a log scale
    from the first estimate, and the time left from the measured contraction rho."""

    def __init__(self, label: str, tolerance: float, stream=None, clock=time.monotonic):
        super().__init__(label, stream, clock)
        self.tolerance = float(tolerance)
        self.first = None  # the first finite estimate: 0% of the way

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

    def update(self, done: int, error: float, rho: float) -> None:
        """``error``: the estimated error after ``done`` iterations (inf where unknown);
        ``rho``: the measured contraction per iteration (nan where unknown)."""
        if self.first is None and math.isfinite(error) and error > 0:
            self.first = error
        now = self._due()
        if now is None:
            return
        target = short_number(self.tolerance)
        if self.first is None or not math.isfinite(error):
            text = f"{self.label}: {done} iterations, estimating the error (tolerance {target})"
            self._show(text, None, "", text)
            return
        left = duration(self.iterations_left(error, rho) * self._seconds_per_iteration(done, now))
        fraction = self.fraction(error)
        self._show(
            f"{self.label}: est. error {error:.1e} -> {target}", fraction, f"{left} left",
            f"{self.label}: est. error {error:.1e} -> {target} after {done} iterations ({100 * fraction:.0f}%), about {left} left",
        )
