"""The classroom paint demo: the real window under Xvfb, driven by its scripted mode
and by real X input (xdotool), checked from its screenshots and saved paintings."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flowlight.io.images import read_image
from flowlight.apps.paint import Painting, PaintSession, lamp_colour, load_script, read_intensity
from flowlight.model.errors import FlowlightError

WINDOW = "960x600"
BLANK = (64, 96)  # the empty canvas, (ny, nx)


# --------------------------------------------------------------------------- fixtures
def _free_display() -> int:
    for n in range(90, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    raise RuntimeError("no free X display number between :90 and :199")


@pytest.fixture(scope="module")
def display():
    """A private Xvfb server for this module's windows."""
    n = _free_display()
    server = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    socket = Path(f"/tmp/.X11-unix/X{n}")
    deadline = time.monotonic() + 10
    while not socket.exists():
        if server.poll() is not None or time.monotonic() > deadline:
            server.kill()
            raise RuntimeError(f"Xvfb :{n} did not start")
        time.sleep(0.05)
    yield f":{n}"
    server.terminate()
    server.wait(timeout=10)


def _env(display, state: Path) -> dict:
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(state))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _command(*args) -> list[str]:
    return [sys.executable, "-m", "flowlight.apps.paint", "--size", WINDOW, "--backend", "numpy", "--report", *map(str, args)]


def run_paint(display, tmp_path, *args, script=None, timeout=60):
    """Run the window to its end; (exit report, stdout lines)."""
    if script is not None:
        path = tmp_path / f"script-{time.monotonic_ns()}.json"
        path.write_text(json.dumps(script))
        args = (*args, "--script", path)
    done = subprocess.run(_command(*args), env=_env(display, tmp_path / "state"), capture_output=True, text=True,
                          timeout=timeout, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports and reports[-1]["event"] == "exit", done.stdout
    return reports[-1]


def pixel_of(shot: np.ndarray, rect, shape, x: float, y: float) -> np.ndarray:
    """The screenshot's colour at the centre of cell (x, y) of a canvas rectangle."""
    rx, ry, rw, rh = rect
    ny, nx = shape
    return shot[int(ry + (y + 0.5) * rh / ny), int(rx + (x + 0.5) * rw / nx)]


def legend(path) -> np.ndarray:
    return np.round(read_image(path)[..., :3] * 255).astype(np.uint8)


# --------------------------------------------------------------------------- window-free
def test_stroke_has_no_gaps_and_undo_redo():
    painting = Painting.blank((20, 40))
    painting.paint_segment((2.5, 10.5), (37.5, 10.5), 0.5, (0, 0, 0))  # one fast mouse move
    assert painting.end_stroke()
    assert (painting.pixels[10, 2:38] == 0).all() and (painting.pixels[9] == 255).all()
    before = painting.pixels.copy()
    painting.paint_segment((5, 2), (5, 18), 1.0, (128, 128, 128))
    painting.end_stroke()
    assert painting.undo() and np.array_equal(painting.pixels, before)
    assert painting.redo() and painting.pixels[5, 4, 0] == 128


def test_lamp_colour_is_never_read_as_grey():
    for pick in ((1, 1, 1), (0, 0, 0), (0.5, 0.5, 0.5), (1, 0.8, 0.4)):
        c = lamp_colour(pick).astype(int)
        assert c.max() - c.min() > 2


def test_clamp_on_an_open_canvas_says_why(tmp_path):
    from flowlight.apps.paint import Settings

    session = PaintSession(Painting.blank((16, 16)), settings=Settings(boundary="clamp"))
    assert session.sim is None and "cannot converge" in session.message
    session.advance()  # no crash, nothing to step
    session.stroke([(0, 0), (15, 0), (15, 15), (0, 15), (0, 0)])  # walls all round: now it converges
    assert session.message == "" and session.sim is not None


def test_bad_script_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('[{"strok": [[1, 2]]}]')
    with pytest.raises(FlowlightError, match="unknown field"):
        load_script(bad)


# --------------------------------------------------------------------------- the window
@pytest.fixture(scope="module")
def two_rooms(display, tmp_path_factory):
    """One run: a closed wall splits the empty canvas, a lamp is painted left of it,
    the light flows, then the steady state is shown beside it."""
    tmp = tmp_path_factory.mktemp("rooms")
    script = [
        {"set": {"iterations_per_frame": 128}},
        {"stroke": [[48, -2], [48, 66]], "tool": "wall", "size": 1.5},
        {"stroke": [[20, 30], [22, 32]], "tool": "light", "size": 1.5, "colour": [1.0, 0.8, 0.4]},
        {"wait": 12},
        {"save": str(tmp / "painting.png")},
        {"screenshot": str(tmp / "live.png")},
        {"key": "c"},
        {"wait": 2},
    ]
    report = run_paint(display, tmp, "empty", "--screenshot", tmp / "compare.png", script=script)
    return tmp, report


def test_painted_wall_blocks_light(two_rooms):
    tmp, report = two_rooms
    painting = legend(tmp / "painting.png")
    assert (painting[:, 47:49] == 0).all()  # the wall is closed, top to bottom
    shot = read_image(tmp / "live.png")
    rect = report["screenshots"][str(tmp / "live.png")][0]
    near = pixel_of(shot, rect, BLANK, 44, 31)
    far = pixel_of(shot, rect, BLANK, 52, 31)
    assert near.max() > 0.2, f"near side of the wall is dark: {near}"
    assert far.max() == 0.0, f"light crossed the closed wall: {far}"


def test_painted_light_lights_its_room(two_rooms):
    tmp, report = two_rooms
    assert report["iterations"] >= 12 * 128
    shot = read_image(tmp / "live.png")
    rect = report["screenshots"][str(tmp / "live.png")][0]
    room = np.array([pixel_of(shot, rect, BLANK, x, y).max() for x in (5, 20, 40) for y in (5, 30, 60)])
    assert (room > 0.05).all(), room
    other = np.array([pixel_of(shot, rect, BLANK, x, y).max() for x in (55, 75, 94) for y in (5, 30, 60)])
    assert (other == 0).all(), other


def test_steady_state_shown_beside(two_rooms):
    tmp, report = two_rooms
    rects = report["screenshots"][str(tmp / "compare.png")]
    assert len(rects) == 2
    shot = read_image(tmp / "compare.png")
    steady = rects[1]
    assert pixel_of(shot, steady, BLANK, 40, 31).max() > 0.2
    assert pixel_of(shot, steady, BLANK, 60, 31).max() == 0.0


def test_undo_removes_the_last_stroke(display, tmp_path):
    script = [
        {"stroke": [[10, 10], [80, 10]], "tool": "wall", "size": 1},
        {"stroke": [[10, 40], [80, 40]], "tool": "wall", "size": 1},
        {"key": "ctrl+z"},
        {"save": str(tmp_path / "undone.png")},
        {"key": "ctrl+y"},
        {"save": str(tmp_path / "redone.png")},
        {"key": "u"},
        {"key": "u"},
        {"save": str(tmp_path / "blank.png")},
    ]
    run_paint(display, tmp_path, "empty", script=script)
    undone, redone, blank = (legend(tmp_path / f) for f in ("undone.png", "redone.png", "blank.png"))
    assert (undone[10, 10:80] == 0).all() and (undone[40] == 255).all()
    assert (redone[40, 10:80] == 0).all()
    assert (blank == 255).all()


def test_save_and_load_round_trip_exactly(display, tmp_path):
    first = tmp_path / "first.png"
    script = [
        {"set": {"intensity": 37.5}},
        {"stroke": [[5, 5], [60, 50]], "tool": "wall", "size": 2.5},
        {"stroke": [[70, 5], [70, 60]], "tool": "wall", "size": 3, "occlusion": 0.6},
        {"stroke": [[30, 40]], "tool": "light", "size": 2, "colour": [0.2, 0.5, 1.0]},
        {"save": str(first)},
    ]
    run_paint(display, tmp_path, "empty", script=script)
    second = tmp_path / "second.png"
    run_paint(display, tmp_path, first, script=[{"save": str(second)}])
    a, b = legend(first), legend(second)
    assert a.shape == BLANK + (3,) and np.array_equal(a, b)
    assert len(np.unique(a.reshape(-1, 3), axis=0)) == 4  # white, black, 40% grey, the lamp
    assert read_intensity(first) == read_intensity(second) == 37.5
    # the saved file is the painted-image legend: it loads as the same scene anywhere
    from flowlight import load_scene

    scene = load_scene(str(second), intensity=37.5, channels=3)
    assert np.array_equal(scene.transmittance, Painting.from_image(first).scene().transmittance)


def test_killed_session_restores_the_autosave(display, tmp_path):
    state = tmp_path / "state"
    script = [{"stroke": [[5, 20], [90, 20]], "tool": "wall", "size": 1.5}, {"wait": 100000}]
    path = tmp_path / "long.json"
    path.write_text(json.dumps(script))
    proc = subprocess.Popen(_command("empty", "--script", path), env=_env(display, state), cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    autosave = state / "autosave.png"
    try:
        deadline = time.monotonic() + 30
        while not autosave.exists():
            assert proc.poll() is None and time.monotonic() < deadline, "no autosave appeared"
            time.sleep(0.1)
        time.sleep(0.5)  # mid-run: the window keeps stepping the light
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    saved = legend(autosave)
    assert (saved[20, 6:90] == 0).all()
    restored = tmp_path / "restored.png"
    report = run_paint(display, tmp_path, script=[{"save": str(restored)}])  # no scene: the autosave
    assert np.array_equal(legend(restored), saved)
    assert "restored" in report["status"] or report["status"].startswith("saved")


def test_real_mouse_and_keys(display, tmp_path):
    """A drag with the real X mouse paints a wall; the real Ctrl+Z takes it away again,
    and Escape quits, keeping the painting."""
    state = tmp_path / "state"
    proc = subprocess.Popen(_command("empty"), env=_env(display, state), cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    env = _env(display, state)

    def xdo(*args):
        return subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True, timeout=20).stdout

    try:
        ready = json.loads(proc.stdout.readline())
        x, y, w, h = ready["canvas"][0]
        window = xdo("search", "--sync", "--name", "flowlight paint").split()[0]
        xdo("windowfocus", "--sync", window)
        row = y + (32 + 0.5) * h / BLANK[0]
        xdo("mousemove", "--window", window, int(x + 0.1 * w), int(row))
        time.sleep(0.3)  # let a frame see the pointer over the canvas, not over the controls
        xdo("mousedown", "1")
        for f in (0.3, 0.5, 0.7, 0.9):  # few samples: the stroke is joined between them
            time.sleep(0.15)
            xdo("mousemove", "--window", window, int(x + f * w), int(row))
        time.sleep(0.2)
        xdo("mouseup", "1")
        autosave = state / "autosave.png"
        deadline = time.monotonic() + 20
        while not autosave.exists():
            assert time.monotonic() < deadline, "the drag did not paint"
            time.sleep(0.1)
        painted = legend(autosave)
        walls = painted[32] == 0
        assert walls[:, 0][int(0.12 * BLANK[1]):int(0.88 * BLANK[1])].all(), "gaps in the dragged wall"
        stamp = autosave.stat().st_mtime_ns
        xdo("key", "--window", window, "ctrl+z")
        deadline = time.monotonic() + 20
        while autosave.stat().st_mtime_ns == stamp:
            assert time.monotonic() < deadline, "Ctrl+Z did nothing"
            time.sleep(0.1)
        assert (legend(autosave) == 255).all()
        xdo("key", "--window", window, "Escape")
        proc.wait(timeout=20)
        assert proc.returncode == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_gl_backend_on_the_window_context(display, tmp_path):
    """The same single code path with the light computed on the window's own context."""
    script = [
        {"set": {"iterations_per_frame": 128}},
        {"stroke": [[48, -2], [48, 66]], "tool": "wall", "size": 1.5},
        {"stroke": [[20, 30]], "tool": "light", "size": 1.5},
        {"wait": 10},
        {"screenshot": str(tmp_path / "gl.png")},
    ]
    path = tmp_path / "gl.json"
    path.write_text(json.dumps(script))
    cmd = [a if a != "numpy" else "gl" for a in _command("empty", "--script", path)]
    done = subprocess.run(cmd, env=_env(display, tmp_path / "state"), capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.splitlines()[-1])
    assert report["backend"] == "gl" and report["message"] == ""
    shot = read_image(tmp_path / "gl.png")
    rect = report["screenshots"][str(tmp_path / "gl.png")][0]
    assert pixel_of(shot, rect, BLANK, 30, 31).max() > 0.2
    assert pixel_of(shot, rect, BLANK, 60, 31).max() == 0.0


def test_no_display_is_one_clear_line(tmp_path):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["FLOWLIGHT_STATE_DIR"] = str(tmp_path)
    done = subprocess.run([sys.executable, "-m", "flowlight", "paint", "room", "--frames", "1"], capture_output=True, text=True, env=env)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: paint: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight paint"]
