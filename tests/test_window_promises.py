"""The windows' promises (issue 26, docs/reliability.md "The windows"): the view on 3D
scenes without wall faces, the paint autosave that never loses work silently, the view's
memory check from the headers, and the annotated pictures' attribute.

In-process wherever a window is not needed: the view's drawer on the test session's
headless GL context, the paint session, the command's own checks."""

from __future__ import annotations

from pathlib import Path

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


# --------------------------------------------------------------------------- the paint autosave
def _paint_args(*argv):
    import argparse

    from flowlight.apps.paint.cli import add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def test_two_paint_sessions_on_one_autosave_keep_both(tmp_path, monkeypatch):
    """Item 9: a second session on the same autosave (another window, here in the same
    process: the lock is the same between processes) says so and autosaves to a file
    of its own; the first keeps the autosave; neither painting is lost. Once the first
    gives the lock back, a new session has the autosave again."""
    from flowlight.apps.paint.model import Painting
    from flowlight.apps.paint.session import PaintSession, autosave_path

    monkeypatch.setenv("FLOWLIGHT_STATE_DIR", str(tmp_path / "state"))
    first, second = PaintSession(Painting.blank((16, 24))), PaintSession(Painting.blank((16, 24)))
    try:
        first.stroke([(2, 2), (20, 2)])
        second.stroke([(2, 10), (20, 10)])
        assert "is in use by another paint window" in second.status and str(autosave_path()) in second.status, second.status
        own = second.autosaves.path
        assert own != autosave_path() and own.parent == autosave_path().parent and str(own) in second.status
        assert (Painting.from_image(autosave_path()).pixels == first.painting.pixels).all(), "the first window's work was overwritten"
        assert (Painting.from_image(own).pixels == second.painting.pixels).all(), "the second window's work was not kept"
        assert second.failed_writes == [] and first.status == ""
    finally:
        first.release()
        second.release()
    third = PaintSession(Painting.blank((8, 8)))
    try:
        assert third.claim_autosave() == "" and third.autosaves.path == autosave_path()
    finally:
        third.release()


@pytest.mark.parametrize("trouble", ["read-only", "full"])
def test_a_failed_autosave_is_said_and_fails_the_window(tmp_path, monkeypatch, capsys, trouble):
    """Item 9: an autosave into a read-only or full folder is a failed write of the
    window (``write_failed``: the status line, one warning on stderr, exit status 2),
    at a stroke and at the exit's autosave alike; a full disk says so (it was "does not
    verify (Not a PNG file)"). The painting on disk is the one before."""
    from smallfs import SmallFS

    from flowlight.apps.paint.model import Painting
    from flowlight.apps.paint.session import PaintSession, autosave_path
    from flowlight.apps.paint.window import PaintWindow

    fs, session = SmallFS(tmp_path / "fs", 2 * 2**20), None
    try:
        monkeypatch.setenv("FLOWLIGHT_STATE_DIR", str(fs.root))
        window = PaintWindow(None, _paint_args())
        window.session = session = PaintSession(Painting.blank((24, 48)))
        session.stroke([(2, 2), (40, 2)])
        good = autosave_path().read_bytes()
        fs.read_only() if trouble == "read-only" else fs.fill(leave=0)
        with fs.limited():
            session.stroke([(2, 10), (40, 10)])
            for message in window.session_failures():  # what the window's end of a frame does
                window.write_failed(message)
            session.stroke([(2, 14), (40, 14)])
            window.save_on_exit()
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"flowlight: warning: autosave failed: {autosave_path()}: "), lines
        assert window.failed_writes and session.status.startswith("autosave failed"), session.status
        if trouble == "full":
            assert "the file system is full" in lines[0], lines[0]
        assert autosave_path().read_bytes() == good
    finally:
        if session is not None:
            session.release()
        fs.close()


def test_a_second_paint_window_says_so_and_keeps_its_own_work(display, tmp_path, monkeypatch):
    """Item 9 across processes: while this test holds the autosave (as a first window
    would), a paint window says on stderr that the autosave is in use, paints, and
    exits 0 with its work in a file of its own (its report names it); the held
    autosave is left byte for byte."""
    import json
    import os
    import subprocess
    import sys

    from display import DEADLINE
    from flowlight.apps.paint.autosave import Autosave, autosave_path
    from flowlight.apps.paint.model import Painting

    state = tmp_path / "state"
    monkeypatch.setenv("FLOWLIGHT_STATE_DIR", str(state))
    held = Autosave()
    assert held.claim() == "" and held.held
    try:
        Painting.blank((16, 24)).save(autosave_path())
        before = autosave_path().read_bytes()
        script = tmp_path / "script.json"
        script.write_text(json.dumps([{"stroke": [[2, 2], [20, 2]], "tool": "wall"}]))
        env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(state))
        done = subprocess.run([sys.executable, "-m", "flowlight", "paint", "empty", "--size", "640x400", "--backend", "numpy", "--report",
                               "--script", str(script)], env=env, capture_output=True, text=True, timeout=DEADLINE, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
        assert autosave_path().read_bytes() == before, "the held autosave was overwritten"
        report = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")][-1]
        own = Path(report["autosave"])
        assert own != autosave_path() and own.parent == state
        assert f"flowlight: warning: the autosave {autosave_path()} is in use by another paint window; this window autosaves to {own}" in done.stderr
        assert (Painting.from_image(own).pixels[2, 4:18] == 0).all(), "the second window's stroke is not in its own autosave"
    finally:
        held.release()
