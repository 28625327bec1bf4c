"""The 3D view's drawing without a window: what a lesson or a doc shows where no display
is (a notebook in CI).

This module owns :func:`offscreen_view`: a :class:`~flowlight.apps.view.session.ViewSession`'s
frame drawn by the window's own drawing path (:class:`~flowlight.apps.view.draw.SceneDrawer`,
the overlays' measures and false colour, :class:`~flowlight.apps.view.overlays.Overlays`)
into a framebuffer on a headless GL context (EGL), and read back once. The window's
imgui parts (the panel, the arrows, the slice view) are not drawn: they need a window.
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.view.draw import SceneDrawer
from flowlight.apps.view.overlays import Overlays
from flowlight.render.renderer import Renderer, create_context
from flowlight.render.surfaces import OBJECT_ALBEDO


def offscreen_view(session, size=(640, 400)) -> np.ndarray:
    """``session``'s scene as its window draws it now (its objects, mode, walls,
    exposure, camera and, with ``settings.errors``, the error overlay on the selected
    object; the volume read back), ``size`` (width, height) pixels:
    8-bit RGB (height, width, 3), top row first."""
    ctx = create_context()
    renderer = Renderer(ctx)
    try:
        with renderer.current():  # entered once: the drawing below also uses ctx directly
            drawer = SceneDrawer(ctx, session.walls, renderer, pixel_walls=session.pixel_walls)
            overlays = Overlays(ctx)
            fbo = ctx.simple_framebuffer(tuple(size), components=4)
            try:
                volume = session.volume()
                drawer.show(session, volume)
                drawer.set_objects(session.objects, OBJECT_ALBEDO)
                shown = overlays.measure(session, volume, drawer)
                s = session.settings
                fbo.use()
                drawer.draw((0, 0, *size), session.camera, s.mode, s.fudge, s.exposure, volume, walls=s.walls, tone=session.tone, **shown)
                data = fbo.read(components=3, alignment=1)
            finally:
                fbo.release()
                overlays.release()
                drawer.release()  # and the renderer's programs
    finally:
        ctx.release()
    return np.frombuffer(data, np.uint8).reshape(size[1], size[0], 3)[::-1].copy()


__all__ = ["offscreen_view"]
