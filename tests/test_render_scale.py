"""The 3D view's render scale (issue 24): the picture drawn at a fraction of the view's
pixels into a framebuffer of its own and scaled up into the view's rectangle
(:class:`flowlight.apps.view.draw.ScaledView`), at scale 1 bit for bit the picture the
drawer draws straight into a window; the automatic scale's rule
(:class:`flowlight.apps.pacing.RenderScale`) and the frame's parts
(:class:`flowlight.apps.pacing.FrameParts`), window-free. Nothing here times anything."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from flowlight.apps import pacing
from flowlight.apps.pacing import BUDGET_MS, DOWN_FRAMES, SCALES, UP_FRAMES, FrameParts, RenderScale, render_scale
from flowlight.io.builtins import builtin_scene
from flowlight.light.fixedfunction import LightSet
from flowlight.model.objects import Sphere
from flowlight.render.camera import Camera
from flowlight.render.surfaces import OBJECT_ALBEDO, wall_surfaces

WINDOW = (300, 200)
RECT = (90, 10, 197, 163)
"""The view's rectangle in the window-like framebuffer (GL pixels, y from the bottom):
odd sizes, off the origin, so that an offset or a rounding shows."""


def _pictures(gl_context, scales, mode="pixel", walls="pixel", tone="linear"):
    """The cornell-bounce room with a sphere, a smooth random light, drawn into a
    window-like framebuffer (one RGBA8 colour attachment and depth, cleared grey
    first): straight by the drawer with its four outputs (``None`` in ``scales``: the
    view before render scales) and through a ScaledView at each scale (one output).
    Returns {scale: (h, w, 4) uint8}."""
    from flowlight.apps.view.draw import ScaledView, SceneDrawer
    from flowlight.backends.gl.context import null_framebuffer

    scene = builtin_scene("cornell-bounce")
    rng = np.random.default_rng(24)
    light = (0.2 + rng.random(scene.shape + (3,))).astype(np.float32)
    drawer = SceneDrawer(gl_context, wall_surfaces(scene))
    scaled = ScaledView(drawer)
    sphere = Sphere((8.0, 17.0, 10.0), 3.5)
    lights = [LightSet(np.eye(3), np.full((3, 3), 0.3), np.array([0.1, 0.1, 0.1]))]
    out = {}
    try:
        drawer.set_volume(light)
        drawer.set_objects([sphere], OBJECT_ALBEDO)
        with drawer.renderer.current():
            _ = gl_context.error  # a flag an earlier test may have left (a framebuffer released while bound)
            colour = gl_context.texture(WINDOW, 4)
            depth = gl_context.depth_renderbuffer(WINDOW)
            fbo = gl_context.framebuffer(color_attachments=[colour], depth_attachment=depth)
            try:
                for scale in scales:
                    fbo.use()
                    gl_context.viewport = (0, 0, *WINDOW)
                    fbo.clear(0.3, 0.3, 0.3, 1.0)
                    args = (Camera(yaw=15.0, pitch=10.0), mode, 1.0, -1.0)
                    kwargs = dict(light_sets=lights if mode != "pixel" else None, walls=walls, tone=tone)
                    if scale is None:
                        drawer.draw(RECT, *args, **kwargs)
                    else:
                        scaled.draw(RECT, scale, *args, **kwargs)
                    data = np.frombuffer(fbo.read(components=4), np.uint8).reshape(WINDOW[1], WINDOW[0], 4)
                    out[scale] = data.copy()
            finally:
                null_framebuffer(gl_context).use()  # not the renderer's scratch: it goes with the drawer
                for obj in (fbo, depth, colour):
                    obj.release()
            assert gl_context.error == "GL_NO_ERROR"
    finally:
        scaled.release()
        drawer.release()
    return out


@pytest.mark.parametrize("mode,walls,tone", [("pixel", "pixel", "log"), ("pixel", "pixel", "linear"), ("fixed-function", "vertex", "log")])
def test_scale_one_is_the_drawers_picture_bit_for_bit(gl_context, mode, walls, tone):
    """At render scale 1 every pixel of the window is the one the view drew before
    render scales (the drawer's four-output program straight into the window), though
    the program now computes the display colour alone: the view's rectangle and the
    rest of the window, byte for byte, per pixel (the view's log tone curve and the
    linear one) and fixed-function."""
    pictures = _pictures(gl_context, [None, 1.0], mode, walls, tone)
    direct, scaled = pictures[None], pictures[1.0]
    x, y, w, h = RECT
    inside = direct[y:y + h, x:x + w]
    assert (inside[..., :3] != 76).any(axis=-1).mean() > 0.9, "the room fills the view"  # 0.3 grey is 76
    assert inside[..., :3].std() > 5, "the picture has detail to compare"
    differ = np.argwhere((direct != scaled).any(axis=-1))
    assert differ.size == 0, f"{len(differ)} pixels differ, the first at (row, column) {differ[0].tolist()}"


def test_a_lower_scale_draws_fewer_pixels_scaled_up_into_the_view_alone(gl_context):
    """At 0.5 the picture is drawn at half the view's sides (rounded up) and scaled up
    into the view's rectangle: the window outside it is untouched, the view's mean
    colour is the full picture's within a few levels, and the scaled-up picture is
    smoother than the full one (fewer pixels, bilinear)."""
    from flowlight.apps.view.draw import ScaledView

    assert ScaledView.scaled(RECT, 0.5) == (99, 82) and ScaledView.scaled(RECT, 1.0) == RECT[2:]
    assert ScaledView.scaled((0, 0, 3, 1), 0.1) == (1, 1)
    pictures = _pictures(gl_context, [1.0, 0.5])
    full, half = pictures[1.0].astype(float), pictures[0.5].astype(float)
    x, y, w, h = RECT
    outside = np.ones(full.shape[:2], bool)
    outside[y:y + h, x:x + w] = False
    assert (half[outside][:, :3] == 76).all(), "the window outside the view was drawn over"  # 0.3 grey
    a, b = full[y:y + h, x:x + w, :3], half[y:y + h, x:x + w, :3]
    assert abs(a.mean() - b.mean()) < 3.0, (a.mean(), b.mean())
    assert np.abs(np.diff(b, axis=1)).mean() < np.abs(np.diff(a, axis=1)).mean()
    assert not np.array_equal(a, b)


# --------------------------------------------------------------------------- the automatic scale, window-free
def test_auto_steps_down_when_over_the_budget_and_up_only_well_under_it():
    scale = RenderScale("auto")
    assert scale.auto and scale.value == SCALES[0] and scale.label == "auto 1.00"
    over, under, between = 2 * BUDGET_MS, 0.5 * BUDGET_MS, 0.9 * BUDGET_MS
    changes = [scale.frame(over) for _ in range(DOWN_FRAMES)]
    assert changes == [False] * (DOWN_FRAMES - 1) + [True] and scale.value == SCALES[1]
    for _ in range(10 * DOWN_FRAMES * len(SCALES)):
        scale.frame(over)
    assert scale.value == SCALES[-1], "at the smallest scale it stays"
    for _ in range(5 * UP_FRAMES):  # over 60% of the budget: no step up
        assert not scale.frame(between)
    ups = [scale.frame(under) for _ in range(UP_FRAMES)]
    assert ups == [False] * (UP_FRAMES - 1) + [True] and scale.value == SCALES[-2]
    scale.frame(over)
    scale.frame(under)  # one frame under breaks a run over
    assert not any(scale.frame(over) for _ in range(DOWN_FRAMES - 1))


def test_a_fixed_scale_never_changes_and_the_key_cycles():
    scale = RenderScale(0.5)
    assert not scale.auto and scale.label == "0.50"
    assert not any(scale.frame(10 * BUDGET_MS) for _ in range(100)) and scale.value == 0.5
    seen = []
    for _ in range(len(pacing.CYCLE)):
        scale.cycle()
        seen.append(scale.label)
    assert seen == ["0.35", "auto 1.00", "1.00", "0.75", "0.50"]
    odd = RenderScale(0.6)
    odd.cycle()
    assert odd.auto


@pytest.mark.parametrize("text,value", [("auto", "auto"), ("AUTO", "auto"), ("1", 1.0), ("0.5", 0.5), ("0.1", 0.1)])
def test_render_scale_option(text, value):
    assert render_scale(text) == value


@pytest.mark.parametrize("text", ["0", "1.5", "-1", "nan", "half", ""])
def test_render_scale_option_refuses(text):
    with pytest.raises(argparse.ArgumentTypeError, match="not auto or a number from 0.1 to 1"):
        render_scale(text)


def test_frame_parts_add_up_per_frame_and_leave_the_first_frames_out():
    parts = FrameParts()
    parts.mark("light")  # before the first frame: nothing to add to
    assert parts.frames == [] and parts.means() == {}
    for i in range(8):
        parts.start()
        parts.mark("light")
        parts.mark("3D view")
        parts.mark("light")  # a part marked twice in a frame adds up
    assert [sorted(f) for f in parts.frames] == [["3D view", "light"]] * 8
    means = parts.means(settled=5)  # frames 5 and 6: the last one may be unfinished
    assert set(means) == {"light", "3D view"} and all(v >= 0 for v in means.values())
    assert parts.means(settled=7) == {}
