"""The engine the paint demo computes its light on (issue 24, item 4): ``--backend auto``
chooses it by a short measured trial as the window opens.

The window has two ways to show the light: the GL engine on the window's own context,
drawn straight from its textures (nothing read back), or any other engine (OpenCL on
the CPU's cores with PoCL, numpy) whose light is read back and uploaded as a texture
each frame. Which is faster depends on the machine: on a GPU the resident GL path, on a
machine without one (Mesa's llvmpipe runs GL's flow on the same cores, slower than
PoCL) OpenCL with its read-back. So ``auto`` times one frame's light on each engine
that builds here, the way the frame does it (the iterations a frame asks for, then what
the display needs: for the resident GL path the GPU's work waited for, for the others
the light read back and uploaded to a texture on the window's context, and that waited
for), a few times alternated (:func:`flowlight.apps.pacing.fastest`), and keeps the
faster. :class:`EngineChoice` is the outcome: what was asked, what runs, the trial's
times and why; the panel, the status line at the start and ``--report`` say it.

May import what :mod:`flowlight.apps` may.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flowlight.apps.pacing import TRIAL_ROUNDS, fastest
from flowlight.apps.paint.session import simulation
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


def choose_engine(asked: str, backend: str, options, painting, settings, resident: bool = True) -> EngineChoice:
    """The engine to run ``painting`` under ``settings`` on: ``backend`` (the window's,
    with ``options``) unless ``asked`` is ``auto``; then the fastest of it and
    :data:`TRIED` by a trial (see the module; numpy against OpenCL where the GL engine
    is not built), without one where only one of them builds. ``resident``: the GL
    engine on the window's context is drawn from its textures (``--display auto``),
    else its light is read back too."""
    n = settings.iterations_per_frame
    if asked != "auto":
        return EngineChoice(asked, backend, options, n)
    ctx = getattr(options, "context", None)
    tried = {name: (options if name == backend else None) for name in dict.fromkeys((backend, *TRIED))}
    sims, left_out, texture = {}, {}, None
    try:
        for name, opts in tried.items():
            try:
                sims[name] = simulation(painting, settings, name, opts)
            except FlowlightError as exc:  # not built here, no device, or a painting that cannot converge
                left_out[name] = str(exc)
        if len(sims) < 2:
            name = next(iter(sims), backend)
            return EngineChoice(asked, name, tried.get(name, options), n, left_out=left_out)
        texture = ctx.texture(painting.shape[::-1], 3, dtype="f4") if ctx is not None else None
        trials = {name: _frame_light(sim, n, ctx, texture, resident and _drawn_from_textures(sim, ctx)) for name, sim in sims.items()}
        try:
            chosen, ms = fastest(trials, TRIAL_ROUNDS)
        except FlowlightError as exc:  # an engine failed on the way (its light overflowed): the window's own
            return EngineChoice(asked, backend, options, n, left_out={"trial": str(exc)})
        return EngineChoice(asked, chosen, tried[chosen], n, ms, left_out)
    finally:
        if texture is not None:
            texture.release()
        for sim in sims.values():
            sim.release()


def _drawn_from_textures(sim, ctx) -> bool:
    """The window draws ``sim``'s light straight from its engine's textures (as
    ``PaintWindow._light_view`` decides: the GL engine of the flow on the window's
    context ``ctx``; the lpv's GL engine is read back, its textures being coefficients)."""
    return ctx is not None and hasattr(sim.backend, "light_view") and getattr(sim.backend, "ctx", None) is ctx


def _frame_light(sim, n: int, ctx, texture, resident: bool):
    """One frame's light on ``sim`` as the window does it: ``n`` iterations, then, drawn
    from the engine's own textures (``resident``), the GPU's work waited for; else the
    light read back and uploaded to ``texture`` on the window's context ``ctx``."""

    def work() -> None:
        sim.step(n)
        if not resident:
            light = np.ascontiguousarray(sim.light, np.float32)
            if texture is not None:
                texture.write(light.tobytes())
        if ctx is not None:
            ctx.finish()

    return work
