"""The false colour the view's overlays share (the eight-light error, the lag), its
scale drawn in imgui, and the 8-bit pictures they show as moderngl textures.

This module owns :func:`false_colour`, :func:`colour_scale`, :func:`nearest_texture`
and :func:`imgui_colour`; :mod:`flowlight.apps.view.overlays` and
:mod:`flowlight.apps.view.lag` draw with them.
"""

from __future__ import annotations

import numpy as np


def false_colour(values, full_scale: float) -> np.ndarray:
    """Display colours (..., 3) in [0, 1] for ``values`` from 0 (blue) through green and
    yellow to ``full_scale`` and above (red)."""
    t = np.clip(np.asarray(values, np.float64) / full_scale, 0.0, 1.0)[..., None]
    stops = np.array([[0.1, 0.2, 0.9], [0.1, 0.8, 0.3], [0.95, 0.9, 0.1], [0.95, 0.15, 0.1]])
    position = t * (len(stops) - 1)
    low = np.minimum(np.floor(position).astype(int), len(stops) - 2)[..., 0]
    frac = position - low[..., None]
    return stops[low] * (1 - frac) + stops[low + 1] * frac


def nearest_texture(ctx, picture: np.ndarray, old=None):
    """An 8-bit RGB picture (h, w, 3) as a texture sampled NEAREST, ``old`` (the one it
    replaces, or None) released."""
    if old is not None:
        old.release()
    texture = ctx.texture((picture.shape[1], picture.shape[0]), 3, np.ascontiguousarray(picture).tobytes())
    texture.filter = (ctx.NEAREST, ctx.NEAREST)
    return texture


def colour_scale(imgui, width: float, full_scale: float) -> None:
    """The false colour's scale, 0 to ``full_scale``, a text line high and ``width``
    wide, at the cursor."""
    draw = imgui.get_window_draw_list()
    x0, y0 = imgui.get_cursor_screen_pos()
    height, steps = imgui.get_text_line_height(), 32
    for i, colour in enumerate(false_colour(np.linspace(0, full_scale, steps), full_scale)):
        draw.add_rect_filled((x0 + width * i / steps, y0), (x0 + width * (i + 1) / steps + 1, y0 + height), imgui_colour(colour))
    imgui.dummy((width, height))


def imgui_colour(colour) -> int:
    """An imgui colour (ABGR, opaque) from display RGB in [0, 1]."""
    r, g, b = (int(round(float(np.clip(c, 0.0, 1.0)) * 255)) for c in colour[:3])
    return 0xFF000000 | (b << 16) | (g << 8) | r


__all__ = ["colour_scale", "false_colour", "imgui_colour", "nearest_texture"]
