"""The 3D view (``flowlight view``): the real window under Xvfb, driven by its scripted
mode and by real X input (xdotool), checked from its screenshots and what it reports.

Nothing here waits a guessed time: the scripted run ends by itself, and the test that
types real keys reads the state the window writes at every frame (``--state``) and
waits, with a generous deadline, until the window reports what it did."""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flowlight.apps.view import Settings, ViewSession, load_script, shell_lights
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import read_image
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Sphere
from flowlight.render.camera import Camera

WINDOW = "960x600"
DEADLINE = 180.0
"""Seconds to wait for the window: generous, so that a loaded machine is slow, not red."""
LEFT, RIGHT = [4.0, 8.0, 10.0], [20.0, 8.0, 10.0]
"""The point light left and right of the sphere (which starts at x = 8), above it."""


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def display():
    """A private Xvfb server for this module's windows (-displayfd: Xvfb picks a free
    display number itself and writes it once it accepts connections)."""
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip() if select.select([pipe], [], [], DEADLINE)[0] else ""
    if not number:
        server.kill()
        raise RuntimeError("Xvfb did not start")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=DEADLINE)


def _env(display) -> dict:
    env = dict(os.environ, DISPLAY=display)
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _command(*args) -> list[str]:
    return [sys.executable, "-m", "flowlight.apps.view", "--size", WINDOW, "--font-scale", "1.0", "--report", *map(str, args)]


@pytest.fixture(scope="module")
def shots(display, tmp_path_factory):
    """One scripted run on the GL backend (the window's own context): the light left of
    the sphere, per pixel then fixed-function with the light held (paused), then the
    light moved to the right. Returns the folder and the exit report."""
    tmp = tmp_path_factory.mktemp("view")
    script = [
        {"set": {"iterations_per_frame": 32}},
        {"light": LEFT},
        {"wait": 25},
        {"set": {"paused": True}},
        {"wait": 1},
        {"screenshot": str(tmp / "left.png")},
        {"key": "m"},
        {"wait": 1},
        {"screenshot": str(tmp / "left-ff.png")},
        {"key": "m"},
        {"light": RIGHT},
        {"set": {"paused": False}},
        {"wait": 25},
        {"set": {"paused": True}},
        {"wait": 1},
        {"screenshot": str(tmp / "right.png")},
    ]
    path = tmp / "script.json"
    path.write_text(json.dumps(script))
    done = subprocess.run(_command("--backend", "gl", "--script", path), env=_env(display), capture_output=True, text=True,
                          timeout=DEADLINE, cwd=tmp)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports and reports[-1]["event"] == "exit", done.stdout
    (tmp / "report.json").write_text(json.dumps(reports[-1]))  # kept beside the screenshots, for a look after a failure
    return tmp, reports[-1]


def sphere_on_screen(info: dict):
    """The sphere's centre (x, y window pixels from the top left) and radius in pixels,
    from the camera, view rectangle and sphere a screenshot's report gives."""
    x, y, w, h = info["view"]
    cam = info["camera"]
    camera = Camera(cam["yaw"], cam["pitch"], cam["distance"], tuple(cam["target"]) if cam["target"] else None, cam["fov"])
    grid = tuple(info["cells"])
    matrix = camera.view_projection(grid, w / h)

    def project(point):
        clip = matrix @ np.append(point, 1.0)
        ndc = clip[:3] / clip[3]
        return np.array([x + (ndc[0] + 1) / 2 * w, y + (1 - ndc[1]) / 2 * h])

    centre = np.asarray(info["sphere"]["centre"], np.float64)
    eye, target = camera.eye_and_target(grid)
    side = np.cross(target - eye, (0.0, -1.0, 0.0))
    side /= np.linalg.norm(side)
    middle = project(centre)
    return middle, float(np.linalg.norm(project(centre + info["sphere"]["radius"] * side) - middle))


def regions(shape, info, label: float = 40.0):
    """Masks of a screenshot: well inside the sphere's disk (its left and right parts,
    and all of it), and the rest of the 3D view well away from it (walls and floor, the
    mode's label along the top left out)."""
    (cx, cy), r = sphere_on_screen(info)
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    d = np.hypot(xx + 0.5 - cx, yy + 0.5 - cy)
    x, y, w, h = info["view"]
    view = (xx >= x) & (xx < x + w) & (yy >= y + label) & (yy < y + h)
    inside = d < 0.8 * r
    return {
        "sphere": inside,
        "left": inside & (xx + 0.5 < cx - 0.25 * r),
        "right": inside & (xx + 0.5 > cx + 0.25 * r),
        "walls": view & (d > 1.15 * r + 3),
    }


def brightness(shot: np.ndarray) -> np.ndarray:
    return shot[..., :3].max(axis=-1) * 255.0


# --------------------------------------------------------------------------- window-free
def test_shell_lights_of_an_even_light_are_ambient():
    light = np.full((12, 12, 12, 3), 0.25, np.float32)
    lights = shell_lights(light, Sphere((6.0, 6.0, 6.0), 2.0), fudge=1.0)
    assert np.allclose(lights.ambient, 0.25, rtol=0.0, atol=1e-7), lights.ambient
    assert np.abs(lights.colours).max() < 1e-7 and len(lights.directions) == 8


def test_keys_move_the_light_and_the_sphere_apart():
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        light, sphere = tuple(session.light.position), tuple(session.sphere.centre)
        assert session.press("right") and session.light.position[0] == light[0] + 1
        assert tuple(session.sphere.centre) == sphere
        assert session.press("shift+pageup") and session.sphere.centre[1] == sphere[1] - 1
        assert session.press("m") and session.settings.mode == "fixed-function"
        assert session.press("]") and session.settings.fudge == pytest.approx(1.1, abs=0.0)
        assert not session.press("q")
        assert session.advance() and session.sim.iterations == Settings().iterations_per_frame
    finally:
        session.release()


def test_bad_script_and_2d_scene_are_one_clear_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('[{"set": {"modee": "pixel"}}]')
    with pytest.raises(FlowlightError, match="no such control"):
        load_script(bad)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "flowlight", "view", "builtin:room"], capture_output=True, text=True, env=env, timeout=DEADLINE)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: scene: builtin:room is 2D; flowlight view draws 3D scenes (2D ones: flowlight paint)"]


def _draw_both_ways(gl_context, mode: str, size=(320, 200)):
    """One frame of the view's session on the GL backend, drawn by its SceneDrawer into
    a framebuffer like the renderer's (display, linear, position, normal) twice: from
    the read-back volume and from the resident one (ResidentDisplay). Returns the two
    sets of attachments, the two exposures and the two sphere light sets."""
    import moderngl

    from flowlight.apps.view.draw import ResidentDisplay, SceneDrawer
    from flowlight.backends.gl import GLOptions
    from flowlight.render.surfaces import OBJECT_ALBEDO

    session = ViewSession(builtin_scene("cornell-bounce"), "gl", GLOptions(context=gl_context, pack="off"),
                          Settings(mode=mode, iterations_per_frame=24))
    drawer = SceneDrawer(gl_context, session.walls)
    display = ResidentDisplay(drawer, session.dyn)
    out = []
    try:
        assert session.dyn.path == "device"
        session.advance()
        drawer.set_sphere(session.sphere, OBJECT_ALBEDO)
        with drawer.renderer.current():
            textures = [gl_context.texture(size, 4, dtype="f4") for _ in range(4)]
            depth = gl_context.depth_renderbuffer(size)
            fbo = gl_context.framebuffer(color_attachments=textures, depth_attachment=depth)
        for way in (None, display):
            session.refresh()
            volume = session.volume(way)
            drawer.set_volume(volume)
            light_set = session.light_set(volume) if mode == "fixed-function" else None
            with drawer.renderer.current():
                previous = gl_context.fbo
                fbo.use()
                fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
                drawer.draw((0, 0) + size, session.camera, mode, session.settings.fudge, session.settings.exposure, volume, light_set)
                pictures = [np.frombuffer(fbo.read(attachment=k, components=4, dtype="f4"), np.float32).reshape(size[1], size[0], 4)
                            for k in range(4)]
                previous.use()  # never leave a framebuffer bound that is released
                assert gl_context.error == "GL_NO_ERROR"
            out.append((pictures, session.settings.exposure, light_set))
        with drawer.renderer.current():
            for obj in [fbo, depth, *textures]:
                obj.release()
        return out
    finally:
        display.release()
        drawer.release()
        session.release()


@pytest.mark.parametrize("mode", ["pixel", "fixed-function"])
def test_resident_display_draws_what_the_read_back_draws(gl_context, mode):
    """The view drawn straight from the GL backend's textures (the total light's atlas
    made on the device, the exposure's and the fixed-function walls' vertex colours and
    the sphere's shell points sampled there) is the picture of the read-back path: the
    linear colour of every pixel bit for bit (2^-120 where subnormals flush), the
    exposure the same, the eight lights within float32 rounding (sampled in float32
    on the device, float64 on the host)."""
    from flowlight.model.compare import SUBNORMAL_SLACK

    from conftest import assert_same_light

    (read, read_exposure, read_lights), (resident, resident_exposure, resident_lights) = _draw_both_ways(gl_context, mode)
    drawn = read[2][..., 3] > 0  # object id + 1: where something was drawn
    assert drawn.mean() > 0.3 and read[1][drawn][:, :3].max() > 0, "the room is in the picture, lit"
    assert resident_exposure == read_exposure
    # per pixel everything is exact; fixed-function the walls are (their vertex colours
    # are the same rule), the sphere's eight lights come from float32 samples instead
    exact = drawn if mode == "pixel" else read[2][..., 3] == 1  # id 0 + 1: the walls
    for k in range(4):
        assert_same_light(resident[k][exact], read[k][exact], atol=SUBNORMAL_SLACK, context=f"attachment {k}")
    assert np.array_equal(read[2][..., 3], resident[2][..., 3]), "the same pixels drawn"
    if mode == "fixed-function":
        sphere = read[2][..., 3] == 2
        assert sphere.sum() > 100
        linear = read[1][sphere][:, :3]
        assert np.abs(resident[1][sphere][:, :3] - linear).max() <= 1e-5 * linear.max(), "float32 shell samples"
        assert np.array_equal(resident_lights.directions, read_lights.directions)
        scale = np.abs(read_lights.colours).max()
        assert np.allclose(resident_lights.colours, read_lights.colours, rtol=0.0, atol=scale * 1e-5), "float32 sampling"
        assert np.allclose(resident_lights.ambient, read_lights.ambient, rtol=1e-5, atol=0.0)


# --------------------------------------------------------------------------- the window
def test_moving_the_light_moves_the_lit_side(shots):
    tmp, report = shots
    assert report["backend"] == "gl" and report["path"] == "device", report
    sides = {}
    for name in ("left", "right"):
        info = dict(report["screenshots"][str(tmp / f"{name}.png")], cells=report["cells"])
        assert info["light"] == (LEFT if name == "left" else RIGHT) and info["mode"] == "pixel"
        shot = brightness(read_image(tmp / f"{name}.png"))
        mask = regions(shot.shape, info)
        sides[name] = (shot[mask["left"]].mean(), shot[mask["right"]].mean())
    (ll, lr), (rl, rr) = sides["left"], sides["right"]
    assert ll > 1.15 * lr, f"light on the left, the sphere's left half is not the lit one: left {ll:.1f}, right {lr:.1f}"
    assert rr > 1.15 * rl, f"light on the right, the sphere's right half is not the lit one: left {rl:.1f}, right {rr:.1f}"


def test_toggling_the_mode_changes_the_object_not_the_walls(shots):
    """Per pixel and fixed-function, the light held: the sphere changes (eight lights
    instead of the normal rule per pixel); the walls change only by their Gouraud
    interpolation between vertices, where the two modes agree exactly (docs/render.md):
    little, in a thin minority of pixels."""
    tmp, report = shots
    pixel, ff = (report["screenshots"][str(tmp / f)] for f in ("left.png", "left-ff.png"))
    assert (pixel["mode"], ff["mode"]) == ("pixel", "fixed-function")
    assert pixel["exposure"] == ff["exposure"] and pixel["iterations"] == ff["iterations"], (pixel, ff)
    a, b = (brightness(read_image(tmp / f)) for f in ("left.png", "left-ff.png"))
    mask = regions(a.shape, dict(pixel, cells=report["cells"]))
    diff = np.abs(a - b)
    walls, sphere = diff[mask["walls"]], diff[mask["sphere"]]
    assert np.median(walls) <= 1.0 and walls.mean() < 2.0, f"the walls changed: mean {walls.mean():.2f}, median {np.median(walls)}"
    assert sphere.mean() > 4 * max(walls.mean(), 0.5), f"the sphere did not change: mean {sphere.mean():.2f} (walls {walls.mean():.2f})"


def test_real_keys_change_what_the_window_reports(display, tmp_path):
    """A real M and a real Right arrow (xdotool) reach the window's session: the mode
    it reports toggles and the light moves one cell along x; Escape quits."""
    state_file = tmp_path / "window.json"
    env = _env(display)
    proc = subprocess.Popen(_command("--backend", "gl", "--state", state_file), env=env, cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def xdo(*args):
        done = subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True, timeout=DEADLINE)
        assert done.returncode == 0, f"xdotool {' '.join(map(str, args))}: {done.stderr}"
        return done.stdout

    def report(what, holds):
        deadline, state = time.monotonic() + DEADLINE, None
        while True:
            try:
                state = json.loads(state_file.read_text(encoding="utf-8"))  # replaced atomically
            except FileNotFoundError:
                pass
            if state is not None and holds(state):
                return state
            assert proc.poll() is None, f"the window exited ({proc.returncode}) before {what}; last state {state}"
            assert time.monotonic() < deadline, f"no {what} within {DEADLINE:g} s; last state {state}"
            time.sleep(0.02)  # the polling interval, not a guess at how long the window takes

    try:
        first = report("laid-out frame", lambda s: s["frame"] >= 3)
        assert first["mode"] == "pixel"
        window = xdo("search", "--sync", "--onlyvisible", "--name", "flowlight view").split()[0]
        xdo("windowfocus", "--sync", window)
        xdo("key", "m")
        toggled = report("the mode toggled", lambda s: s["keys_pressed"] >= 1)
        assert (toggled["mode"], toggled["last_key"]) == ("fixed-function", "m"), toggled
        xdo("key", "Right")
        moved = report("the light moved", lambda s: s["keys_pressed"] >= 2)
        assert moved["last_key"] == "right" and moved["light"][0] == first["light"][0] + 1, moved
        assert moved["light"][1:] == first["light"][1:] and moved["sphere"] == first["sphere"]
        xdo("key", "Escape")
        assert proc.wait(timeout=DEADLINE) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
