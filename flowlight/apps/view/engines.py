"""The engine the 3D view computes its light on (issue 24, item 4): ``--backend auto``
chooses it by a short measured trial as the window opens (:mod:`flowlight.apps.engines`:
the trial and :class:`EngineChoice`, shared with the paint demo).

The view's frame, as the trial times it (what ``ViewWindow.draw`` does each frame the
light changes, the light moving as a drag or the orbit moves it): one frame of the
dynamic simulation (the light moved, its iterations), then what the display needs. The
GL engine's device frame on the window's context is drawn from its textures (the
resident display, ``--display auto``): the atlas drawn on the device, the GPU's work
waited for. Every other engine (OpenCL, numpy; GL read back under ``--display
readback``) reads the total light back and uploads it as the renderer's atlas (the
lpv: its coefficients), waited for.

May import what :mod:`flowlight.apps` may.
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.engines import TRIED, EngineChoice, choose
from flowlight.apps.view.draw import drawn_on_device
from flowlight.apps.view.session import ViewSession
from flowlight.light.direct import PointLight

STEP = 0.25
"""How far (cells, along x) the trial's light moves each frame, to and fro."""


def choose_engine(asked: str, backend: str, options, scene, settings, resident: bool = True) -> EngineChoice:
    """The engine to run the view of ``scene`` under ``settings`` on: ``backend`` (the
    window's, with ``options``) unless ``asked`` is ``auto``; then the fastest of it and
    :data:`TRIED` by a trial of the view's frame (see the module). ``resident``: the GL
    engine's device frame on the window's context is drawn from its textures
    (``--display auto``), else its light is read back too."""
    ctx = getattr(options, "context", None)
    renderer = None
    if ctx is not None and asked == "auto":
        from flowlight.render import Renderer

        renderer = Renderer(ctx)
    try:
        return choose(asked, backend, options, settings.iterations_per_frame,
                      lambda name, opts: ViewSession(scene, name, opts, settings),
                      lambda name, session: _frame_light(session, settings.iterations_per_frame, renderer,
                                                         resident and _resident(name, session, ctx)))
    finally:
        if renderer is not None:
            renderer.release()


def _resident(name: str, session: ViewSession, ctx) -> bool:
    """The window draws ``session``'s light from its engine's textures
    (:func:`~flowlight.apps.view.draw.drawn_on_device`), its engine on the window's context ``ctx``."""
    return ctx is not None and getattr(session.options, "context", None) is ctx and drawn_on_device(name, session)


def _frame_light(session: ViewSession, n: int, renderer, resident: bool):
    """One view frame's light on ``session`` (see the module): the light moved by
    :data:`STEP` to and fro, ``n`` iterations, then the atlas drawn on the device
    (``resident``) or the light read back and uploaded with ``renderer`` (the window's
    context's; None: read back only), waited for."""
    light = session.light
    moved = [light, PointLight(tuple(v + (STEP if i == 0 else 0.0) for i, v in enumerate(light.position)), light.colour, light.intensity)]
    frames = [0]

    def work() -> None:
        frames[0] += 1
        session.dyn.frame(n, lights=[moved[frames[0] % 2]], objects=list(session.objects))
        if resident:
            session.dyn.total_light_texture()
        elif session.sim.variant.coefficients:
            coefficients = np.ascontiguousarray(session.dyn.total_coefficients(), np.float32)
            if renderer is not None:
                textures, _, _ = renderer.upload_coefficients(coefficients)
                for texture in textures:
                    texture.release()
        else:
            volume = session.dyn.total_light(np.float32)
            if renderer is not None:
                texture, _, _ = renderer.upload_volume(volume)
                texture.release()
        if renderer is not None:
            renderer.ctx.finish()
        else:
            session.sim.backend.finish()

    return work


__all__ = ["TRIED", "EngineChoice", "choose_engine"]
