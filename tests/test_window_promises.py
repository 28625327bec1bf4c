"""The windows' promises (issue 26, docs/reliability.md "The windows"): the view on 3D
scenes without wall faces, the paint autosave that never loses work silently, the view's
memory check from the headers, and the annotated pictures' attribute.

In-process wherever a window is not needed: the view's drawer on the test session's
headless GL context, the paint session, the command's own checks."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight.apps.view import Settings, ViewSession
from flowlight.model.scene import Scene

WALLLESS = {
    "open box": (np.ones((6, 6, 6), np.float32), True),
    "solid box": (np.zeros((6, 6, 6), np.float32), False),
    "1x1x1": (np.ones((1, 1, 1), np.float32), True),
    "1x40x40": (np.ones((1, 40, 40), np.float32), True),
}
"""3D scenes whose walls have no faces between an open and a solid cell (their
transmittance, and whether a lamp sits in a corner)."""


def walless_scene(name: str) -> Scene:
    transmittance, lamp = WALLLESS[name]
    emission = np.zeros(transmittance.shape + (3,), np.float32)
    if lamp:
        emission[0, 0, 0] = 1.0
    return Scene(transmittance=transmittance, emission=emission, name=name.replace(" ", "-"))


# --------------------------------------------------------------------------- the view without wall faces
@pytest.mark.parametrize("name", list(WALLLESS))
def test_the_view_draws_a_scene_without_wall_faces(gl_context, name):
    """Item 6: a 3D scene with no wall faces (no surfaces at all) is drawn both ways the
    window draws it, from the GL backend's resident textures and from the read-back
    volume, per pixel and with vertex colours, the exposure sampled on an empty set of
    wall vertices: a picture of the background and the objects, no moderngl error."""
    from flowlight.apps.view.draw import ResidentDisplay, SceneDrawer
    from flowlight.backends.gl import GLOptions
    from flowlight.render.surfaces import OBJECT_ALBEDO

    session = ViewSession(walless_scene(name), "gl", GLOptions(context=gl_context, pack="off"), Settings(iterations_per_frame=2))
    assert len(session.walls.triangles) == 0 and len(session.walls.positions) == 0
    drawer = SceneDrawer(gl_context, session.walls)
    display = ResidentDisplay(drawer, session.dyn)
    size = (64, 40)
    try:
        with drawer.renderer.current():
            fbo = gl_context.simple_framebuffer(size, components=4)
        try:
            session.advance()
            drawer.set_objects(session.objects, OBJECT_ALBEDO)
            for way in (display, None):
                for mode, walls in (("pixel", "pixel"), ("fixed-function", "vertex")):
                    session.refresh()
                    volume = session.volume(way)
                    assert np.isfinite(session.settings.exposure)
                    light_sets = session.light_sets(volume) if mode == "fixed-function" else None
                    with drawer.renderer.current():
                        previous = gl_context.fbo
                        try:
                            fbo.use()
                            drawer.draw((0, 0) + size, session.camera, mode, session.settings.fudge, session.settings.exposure,
                                        volume, light_sets, walls=walls)
                            picture = np.frombuffer(fbo.read(components=3), np.uint8)
                        finally:
                            previous.use()
                        assert gl_context.error == "GL_NO_ERROR"
                    assert picture.size == size[0] * size[1] * 3
        finally:
            with drawer.renderer.current():
                fbo.release()
    finally:
        display.release()
        drawer.release()
        session.release()


def test_the_view_window_opens_on_an_open_box(display, tmp_path):
    """Item 6 in the window itself: the view on an open box (no wall faces) on the GL
    backend, vertex-coloured walls, runs its frames and exits 0 with its exit report."""
    import json
    import os
    import subprocess
    import sys

    from display import DEADLINE
    from flowlight.io.scenefiles import save_scene

    save_scene(tmp_path / "open.npz", walless_scene("open box"))
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(tmp_path / "state"))
    done = subprocess.run([sys.executable, "-m", "flowlight", "view", str(tmp_path / "open.npz"), "--backend", "gl", "--mode", "fixed-function",
                           "--frames", "4", "--fresh", "--size", "320x200", "--report"], env=env, capture_output=True, text=True, timeout=DEADLINE)
    assert done.returncode == 0, done.stderr[-2000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports[-1]["event"] == "exit" and reports[-1]["frames"] >= 4 and reports[-1]["backend"] == "gl"


# --------------------------------------------------------------------------- the view's memory check
def test_the_view_refuses_a_grid_too_large_from_its_headers(monkeypatch, tmp_path):
    """Item 13: the view refuses a grid over the memory limit from the scene's headers,
    before loading it, by ``flowlight run``'s own check: the same refusal, with little
    allocated (loading the 100^3 scene alone makes 4 MiB of transmittance)."""
    import tracemalloc

    from flowlight.apps.run import check_grid_fits
    from flowlight.apps.view import opening_scene
    from flowlight.io.scenefiles import save_scene
    from flowlight.model.errors import FlowlightError

    path = tmp_path / "big.npz"
    save_scene(path, Scene(transmittance=np.ones((100, 100, 100), np.float32), emission=np.zeros((100, 100, 100, 1), np.float32)).as_sparse())
    monkeypatch.setenv("FLOWLIGHT_MEMORY_LIMIT", "64M")
    with pytest.raises(FlowlightError) as by_run:
        check_grid_fits(str(path), None)
    tracemalloc.start()
    try:
        with pytest.raises(FlowlightError) as by_view:
            opening_scene(str(path))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert str(by_view.value) == str(by_run.value) and "100x100x100" in str(by_view.value)
    assert peak < 2 * 2**20, f"allocated {peak / 2**20:.1f} MiB before refusing"


# --------------------------------------------------------------------------- annotated pictures
@pytest.fixture(scope="module")
def run_preview(tmp_path_factory):
    """``flowlight run builtin:room --png`` (in-process, a few iterations): the preview's
    path and its light."""
    from flowlight.cli import main
    from flowlight.io.scenefiles import load_light

    folder = tmp_path_factory.mktemp("preview")
    assert main(["run", "builtin:room", "--iterations", "30", "--png", str(folder / "room.png"), "--out", str(folder / "room.npy")]) == 0
    return folder / "room.png", load_light(folder / "room.npy")


def test_a_run_preview_names_its_picture(run_preview):
    """Item 14: ``run --png`` stores the picture's box (``flowlight:picture``), so that
    ``read_picture`` gives the picture alone, as ``preview(annotate=False)`` makes it."""
    from flowlight.io.builtins import builtin_scene
    from flowlight.io.images import preview, read_image, read_picture

    path, light = run_preview
    scene = builtin_scene("room")
    plain = preview(light, scene.transmittance, scene.dense_emission(), annotate=False)
    picture = np.round(read_picture(path) * 255).astype(np.uint8)
    assert read_image(path).shape[:2] != plain.shape[:2], "the canvas is larger than the picture"
    np.testing.assert_array_equal(picture, plain)


BAD_BOXES = ["", "abc", "1 2 3", "0 0 4 4 5", "0 0 0 4", "-1 0 4 4", "0 0 4000 4", "1e3 0 4 4", "0.5 0 4 4", "\u0661 0 4 4"]
"""``flowlight:picture`` values that name no box inside a 32x24 image."""


@pytest.mark.parametrize("box", BAD_BOXES)
def test_a_bad_picture_attribute_is_one_line(tmp_path, box):
    """Item 14: a ``flowlight:picture`` value that is not four whole numbers naming a box
    of at least 1x1 inside the image is refused with one line that names the attribute
    (it was a ValueError, or a wrong or empty crop); a good one crops."""
    from flowlight.io.images import read_picture, write_image
    from flowlight.model.errors import FlowlightError

    path = tmp_path / "p.png"
    write_image(path, np.zeros((24, 32, 3), np.uint8), attributes={"flowlight:picture": box})
    with pytest.raises(FlowlightError) as caught:
        read_picture(path)
    message = str(caught.value)
    assert "\n" not in message and "flowlight:picture" in message and "32x24" in message, message
    write_image(path, np.zeros((24, 32, 3), np.uint8), attributes={"flowlight:picture": "2 3 30 21"})
    assert read_picture(path).shape == (21, 30, 3)


def test_a_preview_is_refused_as_a_painting(run_preview, tmp_path):
    """Item 14: a preview loaded as a scene (``load_scene``, ``run``'s header check, the
    paint demo) is refused in one line that says it is a flowlight picture, not a
    painting, and what to load instead (it ran as a painting of thousands of lamps)."""
    from flowlight.apps.paint.model import starting_painting
    from flowlight.io.scenefiles import load_scene, scene_header
    from flowlight.model.errors import FlowlightError

    path, _ = run_preview
    for load in (load_scene, scene_header, starting_painting):
        with pytest.raises(FlowlightError) as caught:
            load(str(path))
        message = str(caught.value)
        assert "\n" not in message and "is a flowlight picture" in message and "not a painting" in message, message
        assert "builtin:NAME it was made from instead" in message
