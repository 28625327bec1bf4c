"""The engine a window computes its light on (issue 24, item 4): ``--backend auto``
chooses it by a short measured trial as the window opens, for the paint demo
(:mod:`flowlight.apps.paint.engines`) and the view (:mod:`flowlight.apps.view.engines`).

A window has two ways to show the light: the GL engine on the window's own context,
drawn straight from its textures (nothing read back), or any other engine (OpenCL on
the CPU's cores with PoCL, numpy) whose light is read back and uploaded as a texture
each frame. Which is faster depends on the machine: on a GPU the resident GL path, on a
machine without one (Mesa's llvmpipe runs GL's flow on the same cores, slower than
PoCL) OpenCL with its read-back. So ``auto`` times one frame's light on each engine
that builds here, the way the window's frame does it (each window says how: its
``frame_work``), a few times alternated (:func:`flowlight.apps.pacing.fastest`), and
keeps the faster. :class:`EngineChoice` is the outcome: what was asked, what runs, the
trial's times and why; the panel, the status line at the start and ``--report`` say it.

May import: :mod:`flowlight.apps.pacing`, :mod:`flowlight.model`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from flowlight.apps.pacing import TRIAL_ROUNDS, fastest
from flowlight.model.errors import FlowlightError

TRIED = ("gl", "opencl")
"""The engines ``auto`` times against each other (the window's default first: a tie keeps it)."""


@dataclass
class EngineChoice:
    """The engine a window computes its light on, and why."""

    asked: str
    """The ``--backend`` given: auto, gl, opencl or numpy."""
    backend: str
    """The engine that runs."""
    options: object = None
    """Its options (the GL engine's: the window's context)."""
    iterations: int = 0
    """The iterations a frame of the trial ran."""
    ms: dict = field(default_factory=dict)
    """Each engine's median ms for one frame's light in the trial (empty without one)."""
    left_out: dict = field(default_factory=dict)
    """The engines ``auto`` could not try here, each with why (its error)."""

    @property
    def line(self) -> str:
        """What the window says: ``engine opencl (auto: a frame's light 2.7 ms, gl 8.7 ms)``,
        a frame's light being its iterations and what the display needs of them."""
        if self.asked != "auto":
            return f"engine {self.backend} (--backend {self.asked})"
        others = ", ".join(f"{name} {ms:.1f} ms" for name, ms in self.ms.items() if name != self.backend)
        if not others:
            alone = "; ".join(f"{name}: {why}" for name, why in self.left_out.items())
            return f"engine {self.backend} (auto: the only one that runs here{'; ' + alone if alone else ''})"
        return f"engine {self.backend} (auto: a frame's light {self.ms[self.backend]:.1f} ms, {others})"

    def record(self) -> dict:
        """The choice as the window's ``--report`` gives it (``engine``)."""
        return {"asked": self.asked, "backend": self.backend, "iterations": self.iterations,
                "ms": dict(self.ms), "left_out": dict(self.left_out), "line": self.line}


def choose(asked: str, backend: str, options, iterations: int, make, frame_work) -> EngineChoice:
    """The engine to run on: ``backend`` (the window's, with ``options``) unless
    ``asked`` is ``auto``; then the fastest of it and :data:`TRIED` by a trial (see the
    module), without one where only one of them builds. ``make(name, options)`` builds
    what one engine's frame runs on (a FlowlightError: not built here, no device, a scene
    it cannot converge with), with a ``release()``; ``frame_work(name, made)`` is a
    callable doing one frame's light on it and waiting for it; ``iterations`` is a
    frame's (reported). An engine failing in the trial leaves the window's own."""
    if asked != "auto":
        return EngineChoice(asked, backend, options, iterations)
    tried = {name: (options if name == backend else None) for name in dict.fromkeys((backend, *TRIED))}
    made, left_out = {}, {}
    try:
        for name, opts in tried.items():
            try:
                made[name] = make(name, opts)
            except FlowlightError as exc:
                left_out[name] = str(exc)
        if len(made) < 2:
            name = next(iter(made), backend)
            return EngineChoice(asked, name, tried.get(name, options), iterations, left_out=left_out)
        try:
            chosen, ms = fastest({name: frame_work(name, thing) for name, thing in made.items()}, TRIAL_ROUNDS)
        except FlowlightError as exc:  # an engine failed on the way (its light overflowed): the window's own
            return EngineChoice(asked, backend, options, iterations, left_out={"trial": str(exc)})
        return EngineChoice(asked, chosen, tried[chosen], iterations, ms, left_out)
    finally:
        for thing in made.values():
            thing.release()


__all__ = ["TRIED", "EngineChoice", "choose"]
