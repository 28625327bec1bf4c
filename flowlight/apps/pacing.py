"""Where a demo window's frame goes, and holding a frame budget (issue 24).

- :class:`FrameParts`: a frame's time cut into named parts by marks the window makes as
  the frame goes (the light, the read-out, the 3D view, imgui's controls, imgui's draw,
  the swap); with ``sync`` (``--timing``) each mark first waits for the GPU
  (``ctx.finish()``), so that a part holds its own GPU work and not the one before it
  (a little slower so). The means over the settled frames go into ``--report``.
- :func:`fastest`: the fastest of a few ways to do one frame's work (the light on one
  engine or another, ``--backend auto``), by a short measured trial: each timed a few
  times, alternated, the medians compared.
- :class:`RenderScale`: the fraction of the view's pixels the 3D picture is drawn at
  (``--render-scale``): fixed, or ``auto``, chosen from the window's own frame times to
  hold :data:`BUDGET_MS`, a step down as soon as a few frames are over it, a step up
  only after many frames well under it, so that a scripted run settles.

May import: nothing of flowlight.
"""

from __future__ import annotations

import argparse
import statistics
import time

BUDGET_MS = 1e3 / 30
"""The frame the automatic render scale holds: 30 frames a second (issue 24's target)."""
SCALES = (1.0, 0.85, 0.7, 0.6, 0.5, 0.42, 0.35, 0.3, 0.25)
"""The render scales ``auto`` chooses from, largest first."""
CYCLE = ("auto", 1.0, 0.75, 0.5, 0.35)
"""What the render scale key steps through."""
DOWN_FRAMES = 3
"""``auto`` steps down after this many frames in a row over the budget."""
UP_FRAMES = 30
"""... and up after this many in a row under :data:`UP_MARGIN` of it."""
UP_MARGIN = 0.6
SMALLEST = 0.1
"""The smallest fixed render scale ``--render-scale`` takes."""
TRIAL_ROUNDS = 3
"""How many times :func:`fastest` times each way, after one untimed run of each."""


def fastest(trials: dict, rounds: int = TRIAL_ROUNDS, clock=time.perf_counter) -> tuple[str, dict[str, float]]:
    """The fastest of ``trials`` (name -> a callable doing one frame's work and waiting
    for it) and each one's median ms: each run once untimed (kernels built, first
    uploads), then ``rounds`` times, alternated (A B A B ...) so that a machine's load
    falls on all alike; a tie goes to the first named."""
    if not trials:
        raise ValueError("fastest: no trials")
    for work in trials.values():
        work()
    times: dict[str, list[float]] = {name: [] for name in trials}
    for _ in range(rounds):
        for name, work in trials.items():
            start = clock()
            work()
            times[name].append((clock() - start) * 1e3)
    ms = {name: statistics.median(values) for name, values in times.items()}
    return min(ms, key=lambda name: (ms[name], list(trials).index(name))), ms


def render_scale(text: str):
    """``--render-scale``'s value (an argparse type): ``auto`` or a number from :data:`SMALLEST` to 1."""
    if str(text).strip().lower() == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not SMALLEST <= value <= 1.0:  # NaN fails too
        raise argparse.ArgumentTypeError(f"{text!r} is not auto or a number from {SMALLEST:g} to 1")
    return value


class RenderScale:
    """The render scale now (:attr:`value`), fixed or automatic (:attr:`auto`)."""

    def __init__(self, choice="auto", budget_ms: float = BUDGET_MS):
        self.budget_ms = budget_ms
        self.set(choice)

    def set(self, choice) -> None:
        """``auto`` (from the largest scale down) or a fixed scale."""
        self.auto = choice == "auto"
        self.value = SCALES[0] if self.auto else float(choice)
        self._over = self._under = 0

    @property
    def label(self) -> str:
        """What the screen shows: ``auto 0.50`` or ``0.50``."""
        return f"{'auto ' if self.auto else ''}{self.value:.2f}"

    def cycle(self) -> None:
        """The key: the next of :data:`CYCLE` (from a fixed scale not in it: auto)."""
        now = "auto" if self.auto else self.value
        index = CYCLE.index(now) if now in CYCLE else -1
        self.set(CYCLE[(index + 1) % len(CYCLE)])

    def frame(self, ms: float) -> bool:
        """One frame of ``ms`` milliseconds seen; ``auto`` may change the scale (True
        where it did). A fixed scale never changes."""
        if not self.auto:
            return False
        self._over = self._over + 1 if ms > self.budget_ms else 0
        self._under = self._under + 1 if ms < UP_MARGIN * self.budget_ms else 0
        index = SCALES.index(self.value)
        if self._over >= DOWN_FRAMES and index + 1 < len(SCALES):
            self.value = SCALES[index + 1]
        elif self._under >= UP_FRAMES and index > 0:
            self.value = SCALES[index - 1]
        else:
            return False
        self._over = self._under = 0
        return True


class FrameParts:
    """A frame's time in named parts (see the module): :meth:`start` at the frame's
    start, :meth:`mark` at the end of each part (its time since the last mark: a part
    marked twice in a frame adds up), the means over the settled frames in :meth:`means`."""

    def __init__(self, ctx=None, sync: bool = False):
        self.ctx, self.sync = ctx, sync
        self.frames: list[dict] = []
        self._last = None

    def start(self) -> None:
        """A new frame begins now."""
        self.frames.append({})
        self._last = time.perf_counter()

    def mark(self, name: str) -> None:
        """The part ``name`` of this frame ends now (waiting for the GPU first with ``sync``)."""
        if not self.frames:
            return
        if self.sync and self.ctx is not None:
            self.ctx.finish()
        now = time.perf_counter()
        part = self.frames[-1]
        part[name] = part.get(name, 0.0) + now - self._last
        self._last = now

    def means(self, settled: int = 5) -> dict:
        """Each part's mean ms over the frames after the first ``settled`` (the last,
        unfinished one left out); {} before there are any."""
        done = self.frames[settled:-1] if len(self.frames) > settled + 1 else []
        names = [name for frame in done for name in frame]
        return {name: sum(f.get(name, 0.0) for f in done) * 1e3 / len(done) for name in dict.fromkeys(names)}
