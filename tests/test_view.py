"""The 3D view (``flowlight view``): the real window under Xvfb, driven by its scripted
mode and by real X input (xdotool), checked from its screenshots and what it reports.

Nothing here waits a guessed time: the scripted run ends by itself, and the test that
types real keys reads the state the window writes at every frame (``--state``) and
waits, with a generous deadline, until the window reports what it did."""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from display import DEADLINE, wait_for
from helpers import flowlight
from flowlight.apps import explain
from flowlight.apps.view import Settings, ViewSession, load_script, overlays, shell_lights
from flowlight.apps.view.cli import add_arguments, start_session, starting_settings
from flowlight.apps.view.script import ViewScriptPlayer
from flowlight.apps.view.placement import default_light, default_sphere
from flowlight.apps.view import objects as view_objects
from flowlight.apps.view import saved
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import WALL_COLOUR, read_image, tone_map
from flowlight.light.fixedfunction import LightSet
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere
from flowlight.render.eightlights import eight_light_errors
from flowlight.render.camera import Camera
from flowlight.render.surfaces import Surfaces, object_surfaces, object_vertex_colours

WINDOW = "960x600"
SCREEN = (1280, 800)  # the private display's size (tests/display.py): full screen fills it
EQUATION_RTOL = 1e-5
"""The fixed-function vertex shader against numpy's equation (docs/render.md, tests/test_render.py)."""
LEFT, RIGHT = [4.0, 8.0, 10.0], [20.0, 8.0, 10.0]
"""The point light left and right of the sphere (which starts at x = 8), above it."""
SHADOW_LIGHT, SHADOW_SPHERE = [5.0, 10.0, 4.0], [10.0, 12.0, 12.0]
"""The light in front of the sphere, on the camera's side: the sphere's shadow falls on
the back wall (z = 23) beside it, where the home camera sees it clear of the sphere."""
BACK_WALL = 23.0


# --------------------------------------------------------------------------- helpers (the display fixture and wait_for: tests/display.py)
def _env(display, state_dir) -> dict:
    """The window's environment: the private display, and a folder of its own for the
    saved view states (never the user's)."""
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(state_dir))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _command(*args) -> list[str]:
    return [sys.executable, "-m", "flowlight.apps.view", "--size", WINDOW, "--font-scale", "1.0", "--report", *map(str, args)]


def _run_script(display, tmp, name, script, *extra):
    """Run the window on the GL backend with ``script`` (saved as ``name``.json in
    ``tmp``; the view states in ``tmp``/state); its exit report and its stderr."""
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(script))
    done = subprocess.run(_command("--backend", "gl", "--script", path, *extra), env=_env(display, tmp / "state"),
                          capture_output=True, text=True, timeout=DEADLINE, cwd=tmp)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports and reports[-1]["event"] == "exit", done.stdout
    (tmp / f"{name}-report.json").write_text(json.dumps(reports[-1]))  # kept beside the screenshots, for a look after a failure
    return reports[-1], done.stderr


def _xdo(env, *args) -> str:
    done = subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True, timeout=DEADLINE)
    assert done.returncode == 0, f"xdotool {' '.join(map(str, args))}: {done.stderr}"
    return done.stdout


def _settle(name: str) -> list:
    """Run 8 frames of 100 iterations, hold the light, and take the screenshot ``name``."""
    return [{"set": {"paused": False}}, {"wait": 8}, {"set": {"paused": True}}, {"wait": 1}, {"screenshot": name}]


@pytest.fixture(scope="module")
def shots(display, tmp_path_factory):
    """One scripted run on the GL backend (the window's own context): the light left of
    the sphere, per pixel, then with the light held (paused) the sphere fixed-function
    (M; its drawn colours probed), then the walls with vertex colours too (V); then the
    light moved to the right, and the overlays on (8, E, L) and off again; then, the
    exposure held, the light in front of the sphere with it and without it (Del); then a
    box and a sphere added (B, S) and the selection moved (Tab); then K (a screenshot of
    its status line) and N. Quitting saves the view state. Returns the folder and the
    exit report."""
    tmp = tmp_path_factory.mktemp("view")
    script = [
        {"set": {"iterations_per_frame": 100}},  # 800 iterations in 8 frames: few frames drawn (llvmpipe's cost)
        {"light": LEFT},
        {"wait": 8},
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
        {"wait": 8},
        {"set": {"paused": True}},
        {"wait": 1},
        {"screenshot": str(tmp / "right.png")},
        {"key": "8"},
        {"key": "e"},
        {"key": "l"},
        {"wait": 1},
        {"screenshot": str(tmp / "overlays.png")},
        {"key": "8"},
        {"key": "e"},
        {"key": "l"},
        {"set": {"auto_exposure": False}},  # the exposure the auto exposure found, held for the next two shots
        {"light": SHADOW_LIGHT},
        {"object": SHADOW_SPHERE},
        *_settle(str(tmp / "shadow.png")),
        {"key": "delete"},
        *_settle(str(tmp / "bare.png")),
        {"key": "b"},
        {"key": "s"},
        {"key": "tab"},
        {"orbit": [20, 5]},
        {"key": "k", "screenshot": str(tmp / "kernel.png")},  # kernel 18: a new simulation on the window's context, its resident display made again
        {"key": "n"},  # a step: the status line (the screenshot's) cleared
        {"wait": 1},
    ]
    report, _ = _run_script(display, tmp, "script", script)
    return tmp, report


def _camera(info: dict) -> Camera:
    cam = info["camera"]
    return Camera(cam["yaw"], cam["pitch"], cam["distance"], tuple(cam["target"]) if cam["target"] else None, cam["fov"])


def project(info: dict, point) -> np.ndarray:
    """``point`` (x, y, z cells) in window pixels (x, y from the top left), by the camera
    and view rectangle a report gives."""
    x, y, w, h = info["view"]
    clip = _camera(info).view_projection(tuple(info["cells"]), w / h) @ np.append(np.asarray(point, np.float64), 1.0)
    ndc = clip[:3] / clip[3]
    return np.array([x + (ndc[0] + 1) / 2 * w, y + (1 - ndc[1]) / 2 * h])


def sphere_on_screen(info: dict):
    """The (first) sphere's centre (x, y window pixels from the top left) and radius in
    pixels, from the camera, view rectangle and objects a screenshot's report gives."""
    sphere = next(o for o in info["objects"] if o["kind"] == "sphere")
    camera, grid = _camera(info), tuple(info["cells"])
    centre = np.asarray(sphere["centre"], np.float64)
    eye, target = camera.eye_and_target(grid)
    side = np.cross(target - eye, (0.0, -1.0, 0.0))
    side /= np.linalg.norm(side)
    middle = project(info, centre)
    return middle, float(np.linalg.norm(project(info, centre + sphere["radius"] * side) - middle))


def disk(shape, centre, radius: float) -> np.ndarray:
    yy, xx = np.mgrid[: shape[0], : shape[1]]
    return np.hypot(xx + 0.5 - centre[0], yy + 0.5 - centre[1]) < radius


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


def test_shell_lights_of_a_box_in_an_even_light_are_ambient():
    light = np.full((12, 12, 12, 3), 0.5, np.float32)
    lights = shell_lights(light, Box((3.0, 4.0, 5.0), (7.0, 8.0, 6.0)), fudge=1.0)
    assert np.allclose(lights.ambient, 0.5, rtol=0.0, atol=1e-7), lights.ambient
    assert np.abs(lights.colours).max() < 1e-7


def test_keys_move_the_light_and_the_selected_object_apart():
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        light, sphere = tuple(session.light.position), tuple(session.objects[0].centre)
        assert session.press("right") and session.light.position[0] == light[0] + 1
        assert tuple(session.objects[0].centre) == sphere
        assert session.press("shift+pageup") and session.objects[0].centre[1] == sphere[1] - 1
        assert session.dyn.objects == session.objects  # what the simulation occludes with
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
        through_sphere = int(session.selected_object.centre[2])
        assert overlays.shown_slice(session) == through_sphere
        assert session.press("'") and overlays.shown_slice(session) == through_sphere + 1
        for _ in range(40):
            session.press(";")
        assert overlays.shown_slice(session) == 0
        assert session.state()["walls"] == "vertex"
        session.settings.slice = -1
        session.press("delete")  # none selected: the slice view frames the middle slice, nothing else is measured
        assert overlays.shown_slice(session) == session.scene.shape[0] // 2
        measured = overlays.Overlays(None).measure(session, session.volume(), drawer=None)
        assert measured == {"light_sets": [], "object_colours": None}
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
    # the arrows touch a box's surface too (the selected object may be either)
    box = Box((2.0, 3.0, 4.0), (6.0, 5.0, 8.0))
    heads = np.array([head for _, head, _ in overlays.light_arrows(shell_lights(ramp, box, 1.0), box)])
    on_face = np.isclose(heads, box.low, atol=1e-9) | np.isclose(heads, box.high, atol=1e-9)
    inside = (heads >= np.array(box.low) - 1e-9).all(axis=1) & (heads <= np.array(box.high) + 1e-9).all(axis=1)
    assert on_face.any(axis=1).all() and inside.all(), heads


def test_k_rebuilds_the_simulation_with_the_next_kernel_from_dark():
    """K cycles 6, 18, 26: each a new Simulation and DynamicSimulation (the old ones
    released), the light from dark (the status says so), the light's position, the
    objects, the camera and the settings kept; a kernel that is not 3D is refused."""
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy", settings=Settings(kernel=18))
    try:
        assert session.sim.config.kernel == 18 and session.state()["kernel"] == 18
        for key in ("right", "b", "]", "m"):
            session.press(key)
        session.orbit_camera(yaw=25.0)
        assert session.advance() and session.volume().max() > 0
        kept = {k: v for k, v in session.state().items() if k not in ("kernel", "iterations")}
        old_sim, old_dyn = session.sim, session.dyn
        released = []
        for old in (old_sim, old_dyn):
            old.release = lambda old=old, release=old.release: (released.append(old), release())[1]
        assert session.press("k")
        assert session.settings.kernel == session.sim.config.kernel == 26 and session.state()["kernel"] == 26
        assert session.sim is not old_sim and session.dyn is not old_dyn and session.dyn.sim is session.sim
        assert released == [old_dyn, old_sim]  # the frame first, then the simulation it ran on
        assert session.sim.iterations == 0 and "from dark" in session.status and session.sim.light.max() == 0.0  # the flowed light: dark
        assert {k: v for k, v in session.state().items() if k not in ("kernel", "iterations")} == kept
        assert session.dyn.lights == [session.light] and session.dyn.objects == session.objects
        assert session.advance() and session.sim.light.max() > 0  # the new kernel's light flows
        assert session.press("k") and session.settings.kernel == 6 and session.press("k") and session.settings.kernel == 18
        with pytest.raises(FlowlightError, match="kernel: 8 is not a 3D kernel"):
            session.set_kernel(8)
        assert session.sim.config.kernel == 18  # refused: the simulation left running
        ViewScriptPlayer([]).apply({"set": {"kernel": 26}}, session, None)  # a script's set, as K
        assert session.settings.kernel == session.sim.config.kernel == 26 and session.sim.iterations == 0
    finally:
        session.release()


def test_the_slice_views_per_cell_error_is_the_eight_light_studys():
    """With E and L: an even light has no error at any cell of the slice; a ramp has
    some; the view's live light (a point light, the sphere) has some, and at every cell
    measured it is the eight-light study's measure of the whole volume there, the walls
    left out and drawn in the wall colour."""
    open_box = np.ones((12, 12, 12), np.float32)
    even = np.full((12, 12, 12, 3), 0.25, np.float32)
    index, worst, mean = overlays.slice_errors(even, open_box, 5, 1.0)
    assert len(index) == 144 and (index[:, 0] == 5).all() and worst.max() < 1e-6
    ramp = np.broadcast_to(np.linspace(0.0, 1.0, 12, dtype=np.float32)[None, None, :, None] ** 3, (12, 12, 12, 3)).copy()
    assert overlays.slice_errors(ramp, open_box, 5, 1.0)[1].max() > 0.01
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        session.advance()
        light, scene = session.volume(), session.scene
        z = overlays.shown_slice(session)
        index, worst, mean = overlays.slice_errors(light, scene.transmittance, z, 1.2)
        assert len(index) == int((scene.transmittance[z] > 0).sum()) and worst.max() > 0.01 and (mean <= worst).all()
        study_index, study_worst, study_mean = eight_light_errors(light, scene.transmittance, strategies=("corners",), counts=(8,), fudge=1.2)[("corners", 8)]
        where = {tuple(c): i for i, c in enumerate(study_index.tolist())}
        cells = [int(np.argmax(worst)), 0, len(index) // 2, len(index) - 1]
        for i in cells:
            j = where[tuple(index[i].tolist())]
            assert worst[i] == pytest.approx(study_worst[j], rel=1e-12, abs=0.0) and mean[i] == pytest.approx(study_mean[j], rel=1e-12, abs=0.0)
        picture = overlays.slice_error_picture(scene.shape, z, index, worst)
        assert picture.shape == scene.shape[1:] + (3,) and picture.dtype == np.uint8
        walls = scene.transmittance[z] == 0
        assert (picture[walls] == np.round(np.asarray(WALL_COLOUR) * 255)).all() and walls.any()
        hottest = tuple(index[int(np.argmax(worst))][1:])
        assert (picture[hottest] == np.round(overlays.false_colour(worst.max()) * 255)).all()
    finally:
        session.release()


class _Texture:
    """A stand-in for a moderngl texture: what the overlays set and release."""

    def __init__(self, size):
        self.size, self.filter, self.released = size, None, False

    def release(self):
        self.released = True


class _Context:
    NEAREST = "nearest"

    def texture(self, size, components, data):
        return _Texture(size)


def test_e_off_and_on_while_paused_measures_the_slice_again():
    """With L and E on, E off and on again (or L) while the light is held: the framed
    slice's error is measured again, not left unset behind a picture kept."""
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        session.advance()
        session.settings.paused = True
        volume, z = session.volume(), overlays.shown_slice(session)
        drawer = argparse.Namespace(object_mesh=lambda i: argparse.Namespace(surfaces=object_surfaces(session.objects[i])))
        shown = overlays.Overlays(_Context())
        for key in ("l", "e", "e", "e", "l", "l"):
            session.press(key)
            assert not session.advance() and session.volume() is volume  # paused: the same volume
            shown.measure(session, volume, drawer)
            if session.settings.slices and session.settings.errors:
                shown._slice_error_texture(session, volume, z)
                assert shown.slice_error is not None and shown.slice_error[0] == z, key
                assert shown.state(session)["slice_error"]["max"] > 0
            else:
                assert shown.slice_error is None, key
    finally:
        session.release()


def test_objects_are_added_selected_removed_and_picked():
    """S and B add a sphere and a box (each selected as it comes), Tab selects the next,
    Del removes the selected one; a ray from the camera through an object's centre on
    screen selects it, one through empty space keeps the selection; the simulation
    always has the session's objects."""
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        assert session.press("b") and isinstance(session.objects[1], Box) and session.selected == 1
        assert session.press("s") and isinstance(session.objects[2], Sphere) and session.selected == 2
        assert session.press("s") and session.press("s")  # S three times: each sphere beside the others, none stacked
        assert [type(o) for o in session.objects] == [Sphere, Box, Sphere, Sphere, Sphere]
        centres = [view_objects.centre(o) for o in session.objects]
        assert len({tuple(c) for c in centres}) == 5
        assert not any(view_objects.overlaps(a, b) for i, a in enumerate(session.objects) for b in session.objects[i + 1:])
        grid = np.array(session.scene.shape[::-1], np.float64)
        assert all((c - view_objects.half_size(o) >= 1.0).all() and (c + view_objects.half_size(o) <= grid - 1.0).all()
                   for c, o in zip(centres, session.objects))  # inside the grid
        session.press("delete")
        session.press("delete")
        assert session.press("tab") and session.selected == 0
        box = session.objects[1]
        assert session.press("tab") and session.move_object([0.0, 0.0, 1.0])
        assert session.objects[1].low[2] == box.low[2] + 1 and session.objects[1].high[2] == box.high[2] + 1
        assert session.dyn.objects == session.objects
        # picking: the box's centre on screen, from the home camera and a turned one
        for yaw in (0.0, 35.0):
            session.camera = Camera(yaw=yaw)
            matrix = session.camera.view_projection(session.scene.shape, 1.5)
            clip = matrix @ np.append(view_objects.centre(session.objects[1]), 1.0)
            session.select(0)
            assert session.pick(clip[:2] / clip[3], 1.5) == 1 and session.selected == 1
        assert session.pick((0.99, 0.99), 1.5) is None and session.selected == 1  # empty space: kept
        assert session.press("delete") and len(session.objects) == 2 and session.selected == 1
        assert isinstance(session.objects[1], Sphere) and session.dyn.objects == session.objects
        while session.objects:
            session.press("delete")
        assert session.selected is None and session.dyn.objects == []
        assert session.press("tab") and session.selected is None
        assert not session.move_object([1.0, 0.0, 0.0])
        for _ in range(view_objects.MAX_OBJECTS + 2):
            session.press("s")
        assert len(session.objects) == view_objects.MAX_OBJECTS and "at most" in session.status
        assert session.advance()  # the frame takes them all
    finally:
        session.release()


def test_a_ray_meets_a_sphere_and_a_box_where_it_enters():
    origin, direction = np.array([0.0, 5.0, 5.0]), np.array([1.0, 0.0, 0.0])
    assert view_objects.hit(Sphere((10.0, 5.0, 5.0), 2.0), origin, direction) == pytest.approx(8.0, abs=1e-12)
    assert view_objects.hit(Box((4.0, 4.0, 4.0), (6.0, 6.0, 6.0)), origin, direction) == pytest.approx(4.0, abs=1e-12)
    assert view_objects.hit(Box((4.0, 6.5, 4.0), (6.0, 7.0, 6.0)), origin, direction) is None
    assert view_objects.hit(Sphere((-10.0, 5.0, 5.0), 2.0), origin, direction) is None  # behind the eye
    objects = [Sphere((10.0, 5.0, 5.0), 2.0), Box((4.0, 4.0, 4.0), (6.0, 6.0, 6.0))]
    assert view_objects.pick(objects, origin, direction) == 1


def test_the_view_state_restores_and_a_bad_one_is_ignored(tmp_path):
    """What a session saves (camera, light, objects, selection, settings) another
    session of the same scene restores exactly; a file that is not JSON, has a bad
    field or another grid's state is one line and changes nothing."""
    scene = builtin_scene("cornell-bounce")
    first, second = ViewSession(scene, "numpy"), ViewSession(scene, "numpy")
    path = tmp_path / "view" / "state.json"
    try:
        fresh = saved.view_state(second)
        assert saved.restore_saved(second, path) == ""  # no file: nothing to say
        for key in ("b", "left", "pageup", "shift+right", "m", "v", "]", ".", "+", "k"):
            first.press(key)
        first.orbit_camera(yaw=30.0, pitch=10.0, zoom=0.8)
        saved.save(first, path)
        assert not [p.name for p in path.parent.iterdir() if p.name != path.name]  # no temporary left
        note = saved.restore_saved(second, path)
        assert note.startswith("view state restored from") and "\n" not in note
        assert saved.view_state(second) == saved.view_state(first) != fresh
        assert second.dyn.objects == second.objects and len(second.objects) == 2
        assert second.settings.kernel == second.sim.config.kernel == 18  # restored by a new simulation
        older = json.loads(path.read_text())
        del older["settings"]["walls"]  # a state saved before the walls had their own lighting
        del older["settings"]["kernel"]  # and before the kernel was a control: the one the view runs is kept
        path.write_text(json.dumps(older))
        second.settings.walls = "pixel"
        second.set_kernel(26)
        assert saved.restore_saved(second, path).startswith("view state restored") and second.settings.walls == "vertex"
        assert second.settings.kernel == second.sim.config.kernel == 26
        saved.save(first, path)
        third = ViewSession(scene, "numpy")
        try:
            before = saved.view_state(third)
            state = json.loads(path.read_text())
            bad = {
                "not json": "{not json",
                "bad mode": json.dumps(dict(state, settings=dict(state["settings"], mode="cartoon"))),
                "bad kernel": json.dumps(dict(state, settings=dict(state["settings"], kernel=8))),
                "iterations past the bounds": json.dumps(dict(state, settings=dict(state["settings"], iterations_per_frame=1000))),
                "bad object": json.dumps(dict(state, objects=[{"kind": "cone"}])),
                "another grid": json.dumps(dict(state, cells=[32, 32, 32])),
            }
            for why, text in bad.items():
                path.write_text(text)
                note = saved.restore_saved(third, path)
                assert note.startswith(f"view state {path} ignored: ") and "\n" not in note, (why, note)
                assert saved.view_state(third) == before, why
        finally:
            third.release()
    finally:
        first.release()
        second.release()


def test_options_given_win_over_the_saved_state(tmp_path, capsys):
    """--mode, --walls, --kernel and --iterations, where given, stay as given over the
    saved view state; what they do not give comes from it; --fresh neither restores
    nor saves."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    scene = builtin_scene("cornell-bounce")
    path = tmp_path / "view" / "state.json"
    first = ViewSession(scene, "numpy", settings=Settings(mode="fixed-function", walls="vertex", iterations_per_frame=64, kernel=18, fudge=1.5))
    try:
        saved.save(first, path)
    finally:
        first.release()
    cases = {
        (): ("fixed-function", "vertex", 64, 18),
        ("--iterations", "16", "--mode", "pixel"): ("pixel", "pixel", 16, 18),
        ("--kernel", "6", "--walls", "pixel"): ("fixed-function", "pixel", 64, 6),
        ("--fresh",): ("pixel", "pixel", 8, 6),
    }
    for argv, expected in cases.items():
        args = parser.parse_args(["--backend", "numpy", *argv])  # no engine trial: what is tested is the settings
        args.view_state = None if args.fresh else path  # as run_window sets it: --fresh saves nothing on quit
        session = start_session(args, scene, "numpy", None)
        try:
            s = session.settings
            assert (s.mode, s.walls, s.iterations_per_frame, s.kernel) == expected, argv
            assert session.sim.config.kernel == s.kernel and s.fudge == (1.0 if args.fresh else 1.5), argv
        finally:
            session.release()
    assert capsys.readouterr().err.count("flowlight: view state restored from") == 3


def test_the_state_file_of_a_scene(monkeypatch, tmp_path):
    monkeypatch.delenv(saved.STATE_ENV, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    assert saved.state_path("builtin:cornell") == tmp_path / "flowlight" / "view" / "builtin-cornell.json"
    a, b = saved.scene_key(str(tmp_path / "a" / "s.npz")), saved.scene_key(str(tmp_path / "b" / "s.npz"))
    assert a.startswith("s.npz-") and b.startswith("s.npz-") and a != b


def test_bad_script_and_2d_scene_are_one_clear_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('[{"set": {"modee": "pixel"}}]')
    with pytest.raises(FlowlightError, match="no such control"):
        load_script(bad)
    refused = {  # each bad value: one line naming the action and what is wrong, before any window opens
        '{"set": {"kernel": 8}}': "action 1: kernel 8 is not one of 6, 18, 26",
        '{"orbit": [1]}': "action 1: orbit [1] is not [dyaw, dpitch] (numbers)",
        '{"light": ["a", 1, 2]}': 'action 1: light ["a", 1, 2] is not [x, y, z] (numbers)',
        '{"set": {"fudge": "x"}}': "action 1: fudge 'x' is not a number in [0, 4]",
        '{"set": {"fudge": 5}}': "action 1: fudge 5 is not a number in [0, 4]",
        '{"probe": 3}': "action 1: probe 3 is not a file name",
        '{"set": {"paused": "false"}}': "action 1: paused 'false' is not true or false",
        '{"set": {"iterations_per_frame": 0}}': "action 1: iterations_per_frame 0 is not a whole number in [1, 512]",
        '{"set": {"mode": "cartoon"}}': "action 1: mode 'cartoon' is not one of pixel, fixed-function",
        '{"select": true}': "action 1: select true is not an object's index (0, 1, ...) or null",
        '{"wait": -1}': "action 1: wait -1 is not a whole number of frames",
        '{"camera": "1,2"}': "action 1: camera: '1,2' is not yaw,pitch,distance",
    }
    for action, why in refused.items():
        bad.write_text(f'[{{"wait": 1}}, {action}]')
        with pytest.raises(FlowlightError, match=re.escape(why)) as caught:
            load_script(bad)
        assert "\n" not in str(caught.value), action
    good = tmp_path / "good.json"
    good.write_text('[{"set": {"paused": false, "fudge": 2, "iterations_per_frame": 512, "kernel": 18}}, {"select": null}, {"orbit": [1, -2.5]}]')
    assert len(load_script(good)) == 3
    assert isinstance(Settings.checked("fudge", 2), float) and Settings.checked("iterations_per_frame", 512) == 512
    with pytest.raises(FlowlightError, match=r"iterations_per_frame 1000 is not a whole number in \[1, 512\]"):
        Settings(iterations_per_frame=1000)
    env = {"DISPLAY": "", "WAYLAND_DISPLAY": ""}  # no display (an empty name is none)
    done = flowlight("view", "builtin:room", env=env)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: scene: builtin:room is 2D; flowlight view draws 3D scenes (2D ones: flowlight paint)"]
    # --iterations keeps to the bounds the keys, the slider and the saved state keep to
    done = flowlight("view", "--iterations", "1000", env=env)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: iterations_per_frame 1000 is not a whole number in [1, 512]"]


def _draw_both_ways(gl_context, mode: str, size=(320, 200)):
    """One frame of the view's session on the GL backend, drawn by its SceneDrawer into
    a framebuffer like the renderer's (display, linear, position, normal) twice: from
    the read-back volume and from the resident one (ResidentDisplay). Returns the two
    sets of attachments, the two exposures, the two sphere light sets, and what the
    overlays measure each way (the error at the sphere's vertices, the slice view's
    volume)."""
    import moderngl

    from flowlight.apps.view.draw import ResidentDisplay, SceneDrawer
    from flowlight.backends.gl import GLOptions
    from flowlight.render.surfaces import OBJECT_ALBEDO

    session = ViewSession(builtin_scene("cornell-bounce"), "gl", GLOptions(context=gl_context, pack="off"),
                          Settings(mode=mode, iterations_per_frame=24))
    drawer = SceneDrawer(gl_context, session.walls)
    display = ResidentDisplay(drawer, session.dyn)
    out, made = [], []
    try:
        assert session.dyn.path == "device"
        session.advance()
        drawer.set_objects(session.objects, OBJECT_ALBEDO)
        with drawer.renderer.current():
            textures = [gl_context.texture(size, 4, dtype="f4") for _ in range(4)]
            depth = gl_context.depth_renderbuffer(size)
            fbo = gl_context.framebuffer(color_attachments=textures, depth_attachment=depth)
            made = [fbo, depth, *textures]
        for way in (None, display):
            session.refresh()
            volume = session.volume(way)
            drawer.set_volume(volume)
            light_sets = session.light_sets(volume) if mode == "fixed-function" else None
            with drawer.renderer.current():
                previous = gl_context.fbo
                try:
                    fbo.use()
                    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
                    drawer.draw((0, 0) + size, session.camera, mode, session.settings.fudge, session.settings.exposure, volume, light_sets)
                    pictures = [np.frombuffer(fbo.read(attachment=k, components=4, dtype="f4"), np.float32).reshape(size[1], size[0], 4)
                                for k in range(4)]
                finally:
                    previous.use()  # never leave a framebuffer bound that is released, failed or not
                assert gl_context.error == "GL_NO_ERROR"
            fudge = session.settings.fudge
            errors = overlays.object_errors(volume, shell_lights(volume, session.objects[0], fudge), drawer.object_mesh(0).surfaces, fudge)
            out.append((pictures, session.settings.exposure, light_sets[0] if light_sets else None, (errors, overlays.host_volume(session, volume))))
        return out
    finally:
        with drawer.renderer.current():
            for obj in made:
                obj.release()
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
    on the device, float64 on the host). The overlays work on the resident volume too:
    the error at the sphere's vertices (evaluated on the device) within float32 rounding
    of the read-back one, and the slice view's volume (read back) the same array."""
    from flowlight.model.compare import SUBNORMAL_SLACK

    from conftest import assert_same_light

    (read, read_exposure, read_lights, read_overlay), (resident, resident_exposure, resident_lights, resident_overlay) = _draw_both_ways(gl_context, mode)
    (read_errors, read_volume), (resident_errors, resident_volume) = read_overlay, resident_overlay
    assert isinstance(read_volume, np.ndarray) and np.array_equal(resident_volume, read_volume), "the slice view's volume"
    assert read_errors[2] > 0 and np.allclose(resident_errors[0], read_errors[0], rtol=0.0, atol=1e-4), "the error overlay"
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
    and that light set is the shell lights of the volume drawn (read back: exactly, the
    same numpy; resident: sampled on the device, within float32 rounding)."""
    tmp, report = shots
    probe = np.load(tmp / "left-ff.npz")
    lights = LightSet(probe["directions"], probe["light_colours"], probe["ambient"])
    assert str(probe["kind"]) == "sphere" and str(probe["display"]) == report["display"]
    again = shell_lights(probe["volume"], Sphere(tuple(probe["centre"]), float(probe["half_size"][0])), float(probe["fudge"]))
    assert np.array_equal(again.directions, lights.directions)
    slack = 0.0 if report["display"] == "readback" else 1e-5 * np.abs(again.colours).max()
    assert np.allclose(again.colours, lights.colours, rtol=0.0, atol=slack) and np.allclose(again.ambient, lights.ambient, rtol=1e-5 if slack else 0.0, atol=0.0)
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
    assert info["slice"] == int(np.floor(info["objects"][info["selected"]]["centre"][2]))
    cells = info["slice_error"]  # E and L both on: the framed slice's per-cell error measured
    assert cells["slice"] == info["slice"] and 0.0 < cells["mean"] <= cells["max"], cells
    before, after = (read_image(tmp / f)[..., :3] * 255.0 for f in ("right.png", "overlays.png"))
    mask = regions(before.shape[:2], info)
    chroma = lambda img: (img.max(axis=-1) - img.min(axis=-1))[mask["sphere"]].mean()  # noqa: E731
    assert chroma(after) > chroma(before) + 40, f"the sphere is not in false colour: chroma {chroma(before):.1f} -> {chroma(after):.1f}"
    frame = lambda img: int((np.abs(img - (255, 216, 64)).max(axis=-1) <= 2).sum())  # noqa: E731  the slice frame's yellow
    assert frame(after) > frame(before) + 100, f"no slice frame: {frame(before)} -> {frame(after)} yellow pixels"


def test_an_object_between_the_light_and_a_wall_darkens_the_wall(shots):
    """The light in front of the sphere: where the line from the light through the
    sphere's centre meets the back wall, the wall is darker with the sphere than after
    Del removed it (the same exposure, the light run 800 iterations each time); a patch
    of the back wall the sphere does not hide from the light changes little."""
    tmp, report = shots
    with_sphere = dict(report["screenshots"][str(tmp / "shadow.png")], cells=report["cells"])
    without = dict(report["screenshots"][str(tmp / "bare.png")], cells=report["cells"])
    assert with_sphere["light"] == SHADOW_LIGHT and with_sphere["objects"][0]["centre"] == SHADOW_SPHERE
    assert without["objects"] == [] and without["exposure"] == with_sphere["exposure"] and not without["auto_exposure"]
    light, centre = np.array(SHADOW_LIGHT), np.array(SHADOW_SPHERE)
    behind = light + (BACK_WALL - light[2]) / (centre[2] - light[2]) * (centre - light)  # on the back wall
    clear = np.array([3.0, 5.0, BACK_WALL])  # nothing between it and the light
    a, b = (brightness(read_image(tmp / f)) for f in ("shadow.png", "bare.png"))
    (cx, cy), r = sphere_on_screen(with_sphere)
    shadow, lit = (disk(a.shape, project(with_sphere, p), 4.0) for p in (behind, clear))
    assert not (shadow & disk(a.shape, (cx, cy), 1.1 * r)).any(), "the sphere hides the wall behind it from the camera"
    dark, bright = a[shadow].mean(), b[shadow].mean()
    assert dark < 0.75 * bright, f"the wall behind the sphere is not darker with it: {dark:.1f} with, {bright:.1f} without"
    assert abs(a[lit].mean() - b[lit].mean()) < 0.15 * b[lit].mean(), (a[lit].mean(), b[lit].mean())


def test_keys_add_select_and_remove_objects_in_the_window(shots):
    """Del removed the only sphere; then B and S added a box and a sphere (the sphere
    selected as it came), and Tab selected the box, which the window marks; K switched
    to kernel 18 from dark, saying so (the status line its screenshot shows), which N
    ran a frame of, clearing the line (issue 25, item 5: status lines clear when the
    next action comes)."""
    tmp, report = shots
    assert [o["kind"] for o in report["objects"]] == ["box", "sphere"] and report["selected"] == 0, report["objects"]
    # then K: kernel 18 from dark, and N: one frame of it, drawn from the new simulation's textures
    assert (report["kernel"], report["iterations"], report["display"]) == (18, 100, "resident"), report
    said = report["screenshots"][str(tmp / "kernel.png")]["status"]
    assert said == explain.kernel_line(18, light="the light from dark") and said.startswith("kernel 18: edges too: light now passes diagonal gaps"), said
    assert report["status"] == "", report["status"]


@pytest.fixture(scope="module")
def restored(display, shots):
    """A second window on the same scene (and state folder) after the first one quit,
    its script a click on the sphere and F11, kept open (--stay) until its --state file
    reports the screen filled (the X server resizes it when it will), then quit with a
    real Escape (its --screenshot written then): its state then, its exit report (with
    the folder of the screenshot) and stderr, and the first window's exit report."""
    tmp, first = shots
    sphere = next(o for o in first["objects"] if o["kind"] == "sphere")
    where = [float(v) for v in project(first, sphere["centre"])]
    script, state_file, env = tmp / "restore.json", tmp / "restore-state.json", _env(display, tmp / "state")
    script.write_text(json.dumps([{"wait": 2}, {"click": where}, {"key": "f11"}]))
    proc = subprocess.Popen(_command("--backend", "gl", "--script", script, "--stay", "--state", state_file, "--screenshot", tmp / "full.png"), env=env, cwd=tmp,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        filled = wait_for(proc, state_file, "the screen filled", lambda s: s["fullscreen"] and s["view"][0] + s["view"][2] == SCREEN[0])
        window = _xdo(env, "search", "--sync", "--onlyvisible", "--name", "flowlight view").split()[0]
        _xdo(env, "windowfocus", "--sync", window)
        _xdo(env, "key", "Escape")
        out, err = proc.communicate(timeout=DEADLINE)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-3000:]
    reports = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    assert reports and reports[-1]["event"] == "exit", out
    return first, dict(reports[-1], filled=filled, folder=tmp), err


def test_the_saved_view_state_restores(restored):
    """The camera (turned), the light, the objects, the settings and the exposure the
    first window quit with are where the second starts; it says so in one line."""
    first, second, stderr = restored
    for key in ("camera", "light", "objects", "mode", "fudge", "iterations_per_frame", "kernel", "exposure", "auto_exposure"):
        assert second[key] == first[key], (key, first[key], second[key])
    assert first["camera"]["yaw"] == 20.0, first["camera"]
    notes = [line for line in stderr.splitlines() if "view state" in line]
    assert len(notes) == 1 and notes[0].startswith("flowlight: view state restored from"), stderr[-2000:]


def test_a_click_selects_the_object_under_it_and_f11_fills_the_screen(restored):
    """The click selects the sphere; F11 fills the screen: the view reaches its right
    edge, and so does the picture the window draws (its screenshot on quit)."""
    first, second, _ = restored
    assert first["selected"] == 0 and second["selected"] == 1, (first["selected"], second["selected"])
    assert not first["fullscreen"] and second["fullscreen"] and second["filled"]["selected"] == 1
    x, y, w, h = second["view"]
    assert x + w == SCREEN[0] and first["view"][0] + first["view"][2] == float(WINDOW.split("x")[0]), (first["view"], second["view"])
    shot = read_image(second["folder"] / "full.png")
    assert shot.shape[:2] == SCREEN[::-1], f"the screenshot is {shot.shape[1]}x{shot.shape[0]}, not the screen"
    assert (shot[20, SCREEN[0] - 10] == 0).all(), "the view's black background does not reach the screen's right edge"


def test_real_keys_and_mouse_change_what_the_window_reports(display, tmp_path):
    """A real M and a real Right arrow (xdotool) reach the window's session: the mode
    it reports toggles and the light moves one cell along x; a real B adds a box (and
    selects it); Shift + a drag from the sphere rightwards selects the sphere and moves
    it along +x (the home camera's right), the box left where it was; Tab selects the
    box and Del removes it; Escape quits. The window starts with --fullscreen: it fills
    the 1280 x 800 screen; and with a corrupt saved view state, which it reports in one
    line and ignores (the defaults shown), and replaces by a good one on quit."""
    state_file = tmp_path / "window.json"
    env = _env(display, tmp_path / "state")
    corrupt = tmp_path / "state" / "view" / "builtin-cornell-bounce.json"
    corrupt.parent.mkdir(parents=True)
    corrupt.write_text('{"format": "flowlight-view-state", "version": 1, "cells": [24, 2')
    errors = tmp_path / "stderr.txt"
    with errors.open("w") as err:
        proc = subprocess.Popen(_command("--backend", "gl", "--fullscreen", "--state", state_file), env=env, cwd=tmp_path,
                                stdout=subprocess.DEVNULL, stderr=err)

    def xdo(*args):
        return _xdo(env, *args)

    def report(what, holds):
        return wait_for(proc, state_file, what, holds)

    try:
        first = report("laid-out frame", lambda s: s["frame"] >= 3)
        assert first["mode"] == "pixel"
        assert first["view"][0] + first["view"][2] == SCREEN[0], first["view"]
        scene = builtin_scene("cornell-bounce")  # the corrupt state ignored: the scene's defaults
        assert first["objects"] == [view_objects.as_data(default_sphere(scene))], first["objects"]
        assert first["light"] == list(default_light(scene).position) and first["camera"]["yaw"] == 0.0
        window = xdo("search", "--sync", "--onlyvisible", "--name", "flowlight view").split()[0]
        xdo("windowfocus", "--sync", window)
        xdo("key", "m")
        toggled = report("the mode toggled", lambda s: s["keys_pressed"] >= 1)
        assert (toggled["mode"], toggled["last_key"]) == ("fixed-function", "m"), toggled
        xdo("key", "Right")
        moved = report("the light moved", lambda s: s["keys_pressed"] >= 2)
        assert moved["last_key"] == "right" and moved["light"][0] == first["light"][0] + 1, moved
        assert moved["light"][1:] == first["light"][1:] and moved["objects"] == first["objects"]
        xdo("key", "b")
        boxed = report("a box", lambda s: s["keys_pressed"] >= 3)
        assert [o["kind"] for o in boxed["objects"]] == ["sphere", "box"] and boxed["selected"] == 1, boxed
        info = dict(boxed, cells=list(builtin_scene("cornell-bounce").shape))
        start = [int(round(v)) for v in project(info, boxed["objects"][0]["centre"])]
        xdo("mousemove", "--window", window, *start)
        report("the pointer on the sphere", lambda s: [round(v) for v in s["pointer"]] == start)
        xdo("keydown", "shift")
        xdo("mousedown", "1")
        report("a Shift drag", lambda s: s["dragging"] == "object")
        for step in range(1, 5):
            xdo("mousemove", "--window", window, start[0] + 10 * step, start[1])
        report("the pointer at the drag's end", lambda s: round(s["pointer"][0]) == start[0] + 40)
        xdo("mouseup", "1")
        xdo("keyup", "shift")
        dragged = report("the drag's end", lambda s: s["dragging"] is None)
        sphere, box = dragged["objects"]
        assert dragged["selected"] == 0 and box == boxed["objects"][1], dragged
        was = boxed["objects"][0]["centre"]
        assert sphere["centre"][0] > was[0] + 1.0 and sphere["centre"][1:] == pytest.approx(was[1:], abs=1e-9), (was, sphere)
        xdo("key", "Tab")
        assert report("Tab", lambda s: s["keys_pressed"] >= 4)["selected"] == 1
        xdo("key", "Delete")
        removed = report("Del", lambda s: s["keys_pressed"] >= 5)
        assert removed["objects"] == [sphere] and removed["selected"] == 0, removed
        xdo("key", "Escape")
        assert proc.wait(timeout=DEADLINE) == 0
        notes = [line for line in errors.read_text().splitlines() if "view state" in line]
        assert len(notes) == 1 and notes[0].startswith(f"flowlight: view state {corrupt} ignored: not JSON"), notes
        assert json.loads(corrupt.read_text())["objects"] == removed["objects"]  # saved on quit
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
