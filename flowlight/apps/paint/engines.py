"""The engine the paint demo computes its light on (issue 24, item 4): ``--backend auto``
chooses it by a short measured trial as the window opens (:mod:`flowlight.apps.engines`:
the trial and :class:`EngineChoice`, shared with the view).

Paint's frame, as the trial times it: the iterations a frame asks for, then what the
display needs: for the resident GL path the GPU's work waited for, for the others the
light read back and uploaded to a texture on the window's context, and that waited for.

May import what :mod:`flowlight.apps` may.
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.engines import TRIED, EngineChoice, choose
from flowlight.apps.paint.session import simulation


def choose_engine(asked: str, backend: str, options, painting, settings, resident: bool = True) -> EngineChoice:
    """The engine to run ``painting`` under ``settings`` on: ``backend`` (the window's,
    with ``options``) unless ``asked`` is ``auto``; then the fastest of it and
    :data:`TRIED` by a trial (:func:`flowlight.apps.engines.choose`; numpy against
    OpenCL where the GL engine is not built). ``resident``: the GL engine on the
    window's context is drawn from its textures (``--display auto``), else its light is
    read back too."""
    ctx = getattr(options, "context", None)
    texture = ctx.texture(painting.shape[::-1], 3, dtype="f4") if ctx is not None and asked == "auto" else None
    try:
        return choose(asked, backend, options, settings.iterations_per_frame, lambda name, opts: simulation(painting, settings, name, opts),
                      lambda name, sim: _frame_light(sim, settings.iterations_per_frame, ctx, texture,
                                                     resident and drawn_from_textures(sim, ctx)))
    finally:
        if texture is not None:
            texture.release()


def drawn_from_textures(sim, ctx) -> bool:
    """Whether the window draws ``sim``'s light straight from its engine's textures: the
    GL engine of the flow on the window's context ``ctx`` (the lpv's GL engine is read
    back, its textures being coefficients). The window and the engine trial ask this."""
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


__all__ = ["TRIED", "EngineChoice", "choose_engine"]
