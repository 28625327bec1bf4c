"""The 3D view (``flowlight view``): the real window under Xvfb, driven by its scripted
mode and by real X input (xdotool), checked from its screenshots and what it reports.

Nothing here waits a guessed time: the scripted run ends by itself, and the test that
types real keys reads the state the window writes at every frame (``--state``) and
waits, with a generous deadline, until the window reports what it did."""

from __future__ import annotations

import argparse
import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flowlight.apps.view import Settings, ViewSession, load_script, overlays, shell_lights
from flowlight.apps.view.cli import add_arguments, starting_settings
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import read_image, tone_map
from flowlight.light.fixedfunction import LightSet
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Sphere
from flowlight.render.camera import Camera
from flowlight.render.surfaces import Surfaces, object_surfaces, object_vertex_colours

WINDOW = "960x600"
DEADLINE = 180.0
"""Seconds to wait for the window: generous, so that a loaded machine is slow, not red."""
EQUATION_RTOL = 1e-5
"""The fixed-function vertex shader against numpy's equation (docs/render.md, tests/test_render.py)."""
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
    the sphere, per pixel, then with the light held (paused) the sphere fixed-function
    (M; its drawn colours probed), then the walls with vertex colours too (V); then the
    light moved to the right, and the overlays on (8, E, L). Returns the folder and the
    exit report."""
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
        {"probe": str(tmp / "left-ff.npz")},
        {"key": "v"},
        {"wait": 1},
        {"screenshot": str(tmp / "left-ff-vertex.png")},
        {"key": "v"},
        {"key": "m"},
        {"light": RIGHT},
        {"set": {"paused": False}},
        {"wait": 25},
        {"set": {"paused": True}},
        {"wait": 1},
        {"screenshot": str(tmp / "right.png")},
        {"key": "8"},
        {"key": "e"},
        {"key": "l"},
        {"wait": 1},
        {"screenshot": str(tmp / "overlays.png")},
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


def test_m_lights_the_objects_v_the_walls_and_the_overlay_keys():
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        s = session.settings
        assert (s.mode, s.walls) == ("pixel", "pixel")
        assert session.press("m") and (s.mode, s.walls) == ("fixed-function", "pixel")
        assert session.press("v") and (s.mode, s.walls) == ("fixed-function", "vertex")
        for key, field in (("l", "slices"), ("8", "arrows"), ("e", "errors")):
            assert session.press(key) and getattr(s, field), key
        through_sphere = int(session.sphere.centre[2])
        assert overlays.shown_slice(session) == through_sphere
        assert session.press("'") and overlays.shown_slice(session) == through_sphere + 1
        for _ in range(40):
            session.press(";")
        assert overlays.shown_slice(session) == 0
        assert session.state()["walls"] == "vertex"
    finally:
        session.release()
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert starting_settings(parser.parse_args(["--mode", "fixed-function"])).walls == "vertex"
    assert starting_settings(parser.parse_args(["--mode", "fixed-function", "--walls", "pixel"])).walls == "pixel"
    assert starting_settings(parser.parse_args([])).walls == "pixel"


def test_eight_light_error_overlay_measures():
    """An even light is all ambient: no error at any vertex. A light that grows along x
    has one (the eight corners cannot follow a normal rule that differs per vertex).
    The overlay's colours come back through the renderer's tone map unchanged."""
    sphere = Sphere((6.0, 6.0, 6.0), 2.0)
    surfaces = object_surfaces(sphere)
    even = np.full((12, 12, 12, 3), 0.25, np.float32)
    per_vertex, worst, mean = overlays.object_errors(even, shell_lights(even, sphere, 1.0), surfaces, 1.0)
    assert per_vertex.shape == (len(surfaces.positions),) and np.abs(per_vertex).max() < 1e-6 and worst < 1e-6
    ramp = np.broadcast_to(np.linspace(0.0, 1.0, 12, dtype=np.float32)[None, None, :, None] ** 3, (12, 12, 12, 3)).copy()
    per_vertex, worst, mean = overlays.object_errors(ramp, shell_lights(ramp, sphere, 1.0), surfaces, 1.0)
    assert 0.0 < mean <= worst and per_vertex.max() == pytest.approx(worst, rel=1e-12)
    assert np.allclose(overlays.false_colour([0.0, 10.0]), [[0.1, 0.2, 0.9], [0.95, 0.15, 0.1]], rtol=0.0, atol=1e-12)
    shown = overlays.false_colour(np.linspace(0.0, 0.5, 7))
    for exposure in (-3.0, 0.0, 2.5):
        back = tone_map(overlays.linear_for_display(shown, exposure), exposure)
        assert np.abs(back - shown).max() < 1e-5, exposure  # float32 exp and log, a few ulps each


def test_bad_script_and_2d_scene_are_one_clear_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('[{"set": {"modee": "pixel"}}]')
    with pytest.raises(FlowlightError, match="no such control"):
        load_script(bad)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "flowlight", "view", "builtin:room"], capture_output=True, text=True, env=env, timeout=DEADLINE)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: scene: builtin:room is 2D; flowlight view draws 3D scenes (2D ones: flowlight paint)"]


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
    """M, the light held: the sphere changes (eight lights per vertex instead of the
    normal rule per pixel) and the walls' pixels do not (they stay per pixel; their
    lighting is V's). V then changes the walls (vertex colours, Gouraud between vertices
    where the two agree exactly) and leaves the sphere as it was. Both compared over
    the walls and floor well away from the sphere, and well inside its disk."""
    tmp, report = shots
    pixel, ff, vertex = (report["screenshots"][str(tmp / f)] for f in ("left.png", "left-ff.png", "left-ff-vertex.png"))
    assert [(i["mode"], i["walls"]) for i in (pixel, ff, vertex)] == [("pixel", "pixel"), ("fixed-function", "pixel"), ("fixed-function", "vertex")]
    assert pixel["exposure"] == ff["exposure"] == vertex["exposure"] and pixel["iterations"] == ff["iterations"] == vertex["iterations"]
    a, b, c = (brightness(read_image(tmp / f)) for f in ("left.png", "left-ff.png", "left-ff-vertex.png"))
    mask = regions(a.shape, dict(pixel, cells=report["cells"]))
    walls, sphere = np.abs(a - b)[mask["walls"]], np.abs(a - b)[mask["sphere"]]
    # the same program, volume and exposure draw the walls: equal but for a rounding of the 8-bit read
    assert walls.max() <= 1.0, f"M changed the walls: {int((walls > 1).sum())} pixels, by up to {walls.max():.0f} levels"
    assert sphere.mean() > 4.0, f"M did not change the sphere: mean {sphere.mean():.2f} levels"
    walls_v, sphere_v = np.abs(b - c)[mask["walls"]], np.abs(b - c)[mask["sphere"]]
    assert walls_v.mean() > 0.2, f"V did not change the walls: mean {walls_v.mean():.2f} levels"
    assert sphere_v.max() <= 1.0, f"V changed the sphere: by up to {sphere_v.max():.0f} levels"


def test_fixed_function_colours_are_the_host_evaluation(shots):
    """The sphere's colours as the window drew them fixed-function (read back from its
    drawing program by the probe) equal the host's fixed-function equation
    (``object_vertex_colours``) for the light set drawn, within the renderer's tolerance
    for that equation (docs/render.md: rel 1e-5, at most nine float32 products summed);
    and that light set is the shell lights of the volume drawn, exactly (the same numpy)."""
    tmp, report = shots
    probe = np.load(tmp / "left-ff.npz")
    lights = LightSet(probe["directions"], probe["light_colours"], probe["ambient"])
    centre, radius = probe["sphere"][:3], float(probe["sphere"][3])
    again = shell_lights(probe["volume"], Sphere(tuple(centre), radius), float(probe["fudge"]))
    assert np.array_equal(again.directions, lights.directions) and np.array_equal(again.colours, lights.colours)
    assert np.array_equal(again.ambient, lights.ambient)
    shot = report["screenshots"][str(tmp / "left-ff.png")]
    assert np.allclose(shot["lights"]["colours"], lights.colours, rtol=0.0, atol=0.0), "the screenshot was drawn with other lights"
    surfaces = Surfaces(probe["positions"], probe["normals"], np.zeros((0, 3), np.int32), probe["albedo"], np.zeros_like(probe["albedo"]))
    host = object_vertex_colours(lights, surfaces)
    drawn = probe["colours"]
    excess = np.abs(drawn - host) - EQUATION_RTOL * np.abs(host).max()
    worst = np.unravel_index(np.argmax(excess), excess.shape)
    assert (excess <= 0).all(), (f"{int((excess > 0).any(axis=1).sum())} of {len(host)} vertices differ beyond rel {EQUATION_RTOL:g}; "
                                 f"worst vertex {worst[0]} at {probe['positions'][worst[0]]}: drawn {drawn[worst]}, host {host[worst]}")
    assert host.max() > 0.05, "the sphere is unlit: the check would hold trivially"


def test_overlays_show_the_slices_arrows_and_error(shots):
    """8, E and L: the report says the overlays are on, with the error's figures; the
    sphere turns false colour (its pixels far more coloured than lit grey), the arrows
    and the slice view's frame add pixels of their colours."""
    tmp, report = shots
    info = dict(report["screenshots"][str(tmp / "overlays.png")], cells=report["cells"])
    assert (info["arrows"], info["errors"], info["slices"]) == (True, True, True)
    assert 0.0 < info["error_mean"] <= info["error_max"], info
    assert info["slice"] == int(np.floor(info["sphere"]["centre"][2]))
    before, after = (read_image(tmp / f)[..., :3] * 255.0 for f in ("right.png", "overlays.png"))
    mask = regions(before.shape[:2], info)
    chroma = lambda img: (img.max(axis=-1) - img.min(axis=-1))[mask["sphere"]].mean()  # noqa: E731
    assert chroma(after) > chroma(before) + 40, f"the sphere is not in false colour: chroma {chroma(before):.1f} -> {chroma(after):.1f}"
    frame = lambda img: int((np.abs(img - (255, 216, 64)).max(axis=-1) <= 2).sum())  # noqa: E731  the slice frame's yellow
    assert frame(after) > frame(before) + 100, f"no slice frame: {frame(before)} -> {frame(after)} yellow pixels"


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
