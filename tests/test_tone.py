"""High dynamic range you can see (issue 25, item 1): the log tone curve, the default of
every display, shows builtin:room's far room beside its lit one; the linear
``1 - exp(-x)`` curve stays one option (or key) away; numpy and GLSL draw the same curve;
the colour bar's ticks are where the curve puts them.

The target, measured on each surface (:func:`room_reading`): the far room's open cells
read at least :data:`FAR_MEDIAN` (8-bit, the largest channel) at their median, while at
most :data:`NEAR_SATURATED` of the near room's open cells are saturated (a channel at
255)."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import flowlight
from flowlight.io import tone
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import read_picture

FAR_MEDIAN = 20
NEAR_SATURATED = 0.02
# light from 2^-24 to 2^12 in quarter stops, grey and coloured, and zero
LIGHT = np.concatenate([np.zeros((1, 3)), np.repeat(2.0 ** np.arange(-24, 12.01, 0.25)[:, None], 3, axis=1),
                        2.0 ** np.arange(-24, 12.01, 0.25)[:, None] * np.array([1.0, 0.55, 0.2])]).astype(np.float32)


def room_reading(cells: np.ndarray, scene=None) -> tuple[float, float]:
    """(far room's median, near room's saturated fraction) of an 8-bit picture of
    builtin:room given one pixel per cell (``cells`` (ny, nx, 3)): the open cells of the
    right half (past the dividing wall) and of the left half."""
    scene = scene or builtin_scene("room")
    t = np.asarray(scene.transmittance)
    cells = np.asarray(cells)
    assert cells.shape[:2] == t.shape, (cells.shape, t.shape)
    half = t.shape[1] // 2
    brightest = cells[..., :3].max(axis=-1)
    far = brightest[:, half + 1 :][t[:, half + 1 :] > 0]
    near = brightest[:, :half][t[:, :half] > 0]
    return float(np.median(far)), float((near >= 255).mean())


def cells_of(picture: np.ndarray, shape) -> np.ndarray:
    """One pixel per cell (its centre) of a picture that enlarges a grid of ``shape``."""
    ny, nx = shape
    h, w = picture.shape[:2]
    rows = ((np.arange(ny) + 0.5) * h / ny).astype(int)
    columns = ((np.arange(nx) + 0.5) * w / nx).astype(int)
    return picture[rows][:, columns]


# --------------------------------------------------------------------------- the curve
def test_log_curve_is_the_documented_one():
    x = np.array([[0.0, 0.0, 0.0], [4.0, 4.0, 4.0], [4.0 * 2.0**-8] * 3, [1e9, 0.5e9, 0.0], [4.0, 2.0, 1.0]])
    d = tone.curve(x, "log")
    assert d[0].tolist() == [0, 0, 0]
    np.testing.assert_allclose(d[1], 1.0, atol=1e-5)  # white at x = WHITE
    np.testing.assert_allclose(d[2], np.log2(1 + 2.0**8) / 16, rtol=1e-12)  # 8 stops down: half the display
    np.testing.assert_allclose(d[3], [1.0, 0.5, 0.0])  # the largest channel clips; the hue is kept
    np.testing.assert_allclose(d[4] / d[4][0], [1.0, 0.5, 0.25])
    assert (np.diff(tone.curve(LIGHT[1:146], "log")[:, 0]) >= 0).all()  # keeps order
    lin = tone.tone_map(LIGHT, 0.0, "linear")
    np.testing.assert_array_equal(lin, tone.srgb_encode(1.0 - np.exp(-LIGHT.astype(np.float64))).astype(np.float32))


def test_auto_exposure_of_each_curve():
    light = np.linspace(0.0, 1000.0, 1001)[:, None].repeat(3, axis=1)
    assert tone.auto_exposure(light) == pytest.approx(np.log2(2.0 / np.percentile(light[1:, 0], 99)))
    assert tone.auto_exposure(light, tone="log") == pytest.approx(np.log2(tone.WHITE / np.percentile(light[1:, 0], 99.5)))
    with pytest.raises(Exception, match="tone: 'filmic' is not one of log, linear"):
        tone.tone_map(light, 0.0, "filmic")


def _glsl_outputs(ctx, fragment_body: str, light: np.ndarray, uniforms: dict) -> np.ndarray:
    """``light`` (n, 3) through a fragment shader made of ``render/tonemap.glsl`` and
    ``fragment_body``, one texel per value, read back as float32."""
    from flowlight.backends.gl.context import glsl_prelude
    from flowlight.resources import glsl

    version = glsl_prelude(ctx.version_code)
    source = glsl("render/tonemap.glsl", version=version) + fragment_body
    vertex = version + "\nvoid main() { vec2 c = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1)); gl_Position = vec4(c * 2.0 - 1.0, 0.0, 1.0); }\n"
    program = ctx.program(vertex_shader=vertex, fragment_shader=source)
    n = len(light)
    texture = ctx.texture((n, 1), 3, np.ascontiguousarray(light, np.float32).tobytes(), dtype="f4")
    target = ctx.texture((n, 1), 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    try:
        texture.use(0)
        for name, value in {"u_light": 0, **uniforms}.items():
            program[name].value = value
        fbo.use()
        ctx.viewport = (0, 0, n, 1)
        ctx.vertex_array(program, []).render(mode=ctx.TRIANGLE_STRIP, vertices=4)
        return np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(n, 4)[:, :3]
    finally:
        for obj in (fbo, target, texture, program):
            obj.release()


@pytest.fixture(scope="module")
def gl_context():
    from flowlight.backends.gl.context import create_context

    ctx = create_context()
    yield ctx
    ctx.release()


@pytest.mark.parametrize("curve", tone.TONES)
@pytest.mark.parametrize("exposure, stops", [(-6.5, 16.0), (0.0, 6.0), (3.25, 9.5)])
def test_the_glsl_curve_is_numpys(gl_context, curve, exposure, stops):
    """``render/tonemap.glsl`` (the view's and render's) against :func:`tone.tone_map`:
    within float32 rounding, and the same 8-bit level give or take one."""
    body = "uniform sampler2D u_light;\nout vec4 colour;\nvoid main() { colour = vec4(tone_map(texelFetch(u_light, ivec2(gl_FragCoord.xy), 0).rgb), 1.0); }\n"
    shown = _glsl_outputs(gl_context, body, LIGHT, {"u_exposure": exposure, "u_tone": tone.TONE_CODES[curve], "u_tone_stops": stops})
    expected = tone.tone_map(LIGHT, exposure, curve, stops)
    assert np.abs(shown - expected).max() <= 2e-5, (curve, exposure, np.abs(shown - expected).max())
    assert np.abs(np.round(shown * 255) - np.round(expected * 255)).max() <= 1


def test_the_paint_shader_shows_numpys_curve(gl_context):
    """The paint demo's display program (``paint/display.frag`` with ``shade.glsl``) on a
    white (open, lampless) painting shows each curve as :func:`tone.tone_map` does."""
    from flowlight.backends.gl.context import program

    n = len(LIGHT)
    shader = program(gl_context, "paint/display.vert", "paint/display.frag")
    light = gl_context.texture((n, 1), 3, LIGHT.tobytes(), dtype="f4")
    painting = gl_context.texture((n, 1), 3, np.full((1, n, 3), 255, np.uint8).tobytes())
    target = gl_context.texture((n, 1), 4, dtype="f4")
    fbo = gl_context.framebuffer([target])
    vao = gl_context.vertex_array(shader, [])
    try:
        for curve, stops in (("log", 16.0), ("log", 7.0), ("linear", 16.0)):
            light.use(0)
            painting.use(1)
            shader["light"], shader["painting"] = 0, 1
            shader["exposure_scale"], shader["tone"], shader["tone_stops"] = 2.0**-3.0, tone.TONE_CODES[curve], stops
            shader["wall_colour"], shader["grid_lines"] = (0.16, 0.18, 0.24), False
            fbo.use()
            gl_context.viewport = (0, 0, n, 1)
            vao.render(mode=gl_context.TRIANGLE_STRIP, vertices=4)
            shown = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(n, 4)[:, :3]
            expected = tone.tone_map(LIGHT, -3.0, curve, stops)
            assert np.abs(shown - expected).max() <= 2e-5, (curve, np.abs(shown - expected).max())
    finally:
        for obj in (vao, fbo, target, painting, light):
            obj.release()


# --------------------------------------------------------------------------- the colour bar
@pytest.mark.parametrize("curve, stops", [("log", 16.0), ("log", 6.0), ("linear", 16.0)])
def test_the_colour_bar_ticks_sit_where_the_curve_puts_them(curve, stops):
    """Each tick's light, through the curve, is the bar's grey level under it."""
    from flowlight.io.annotate import bar_ticks

    exposure, width = -6.9, 500
    ticks = bar_ticks(exposure, curve, width, stops)
    assert len(ticks) >= 4 and ticks[0] == (0.0, 0)
    if curve == "log":
        expected = [10.0**k for k in range(-2, 3)] if stops == 16 else [10, 20, 50, 100, 200]  # 0.01 to 100; 10 to 200
        np.testing.assert_allclose([v for v, _ in ticks[1:]], expected)
        values = tone.log_light_at(np.linspace(0.0, 1.0, width), exposure, stops)
    else:
        values = np.linspace(0.0, tone.WHITE / 2.0**exposure, width)
    ramp = tone.tone_map(values[:, None].repeat(3, axis=1), exposure, curve, stops)[:, 0]
    for value, offset in ticks:
        level = tone.tone_map(np.full((1, 3), value), exposure, curve, stops)[0, 0]
        assert abs(ramp[offset] - level) <= 1.5 / 255 + abs(np.diff(ramp)).max(), (value, offset, ramp[offset], level)


# --------------------------------------------------------------------------- the targets
@pytest.fixture(scope="module")
def room_pictures(tmp_path_factory):
    """``flowlight run builtin:room --png`` under each curve (its own default command and
    ``--tone linear``)."""
    folder = tmp_path_factory.mktemp("room")
    pictures = {}
    for curve in tone.TONES:
        path = folder / f"{curve}.png"
        flowlight("run", "builtin:room", "--tolerance", "1e-3", "--png", path, *(["--tone", "linear"] if curve == "linear" else []))
        pictures[curve] = np.round(read_picture(path) * 255).astype(np.uint8)
    return pictures


def test_run_png_shows_the_far_room(room_pictures):
    scene = builtin_scene("room")
    far, near = room_reading(cells_of(room_pictures["log"], scene.shape), scene)
    assert far >= FAR_MEDIAN and near <= NEAR_SATURATED, (far, near)
    far, near = room_reading(cells_of(room_pictures["linear"], scene.shape), scene)
    assert far < 5, f"--tone linear is no longer today's curve (far room {far})"


def test_lesson_figures_show_the_far_room(tmp_path, monkeypatch):
    """Lesson 02's "light reaches the far room" figure, as the lesson makes it: the room
    after 2000 iterations of kernel 4, shown by :func:`flowlight.apps.teach.show`."""
    from flowlight import Simulation
    from flowlight.apps import teach

    monkeypatch.setenv("FLOWLIGHT_LESSON_OUT", str(tmp_path))
    scene = builtin_scene("room")
    with Simulation(scene, kernel=4) as sim:
        sim.step(2000)
        teach.show("02_room_after_2000", sim.light, scene.transmittance, scene.dense_emission())
    picture = np.round(read_picture(tmp_path / "02_room_after_2000.png") * 255).astype(np.uint8)
    far, near = room_reading(cells_of(picture, scene.shape), scene)
    assert far >= FAR_MEDIAN and near <= NEAR_SATURATED, (far, near)


def test_the_windows_switch_the_curve_by_key_and_option():
    """T (a row of each window's shortcut table) and ``--tone`` pick the curve in paint
    and the view; the paint session's auto exposure and range follow the curve."""
    import argparse

    from flowlight.apps.paint import Painting, PaintSession, add_arguments as paint_arguments
    from flowlight.apps.paint.session import SHORTCUTS as PAINT_KEYS
    from flowlight.apps.view.cli import add_arguments as view_arguments, starting_settings
    from flowlight.apps.view.session import SHORTCUTS as VIEW_KEYS, Settings
    from flowlight.model.errors import FlowlightError

    for keys in (PAINT_KEYS, VIEW_KEYS):
        row = next(s for s in keys if "t" in s.names)
        assert row.do == "tone_key" and "log" in row.action and "linear" in row.action, row
    session = PaintSession(Painting.from_scene(builtin_scene("room")))
    assert session.settings.tone == "log"
    light = np.zeros(session.painting.shape + (3,), np.float32)
    light[:, :48], light[:, 48:] = 100.0, 0.01
    log_exposure = session.exposure(light)
    assert log_exposure == pytest.approx(tone.auto_exposure(light, tone="log")) and session.tone_stops == tone.auto_stops(light)
    session.press("t")
    assert session.settings.tone == "linear" and session.status.startswith("tone: linear")
    assert session.exposure(light) == pytest.approx(tone.auto_exposure(light)) != log_exposure
    for add, settings in ((paint_arguments, None), (view_arguments, starting_settings)):
        parser = argparse.ArgumentParser()
        add(parser)
        args = parser.parse_args(["--tone", "linear"])
        assert args.tone == "linear"
        if settings is not None:
            assert settings(args).tone == "linear" and settings(parser.parse_args([])).tone == "log"
    with pytest.raises(FlowlightError, match="tone 'filmic' is not one of log, linear"):
        Settings(tone="filmic")
