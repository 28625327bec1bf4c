"""The classroom paint demo: the real window under Xvfb, driven by its scripted mode
and by real X input (xdotool), checked from its screenshots and saved paintings.

Nothing here waits a guessed time: a test that must know what the window has done reads
the state the window writes at every frame (``--state``) and waits, with a generous
deadline, until the window reports it. So a slow machine makes these tests slower,
never red."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from display import DEADLINE, wait_for
from helpers import flowlight
from flowlight.apps.paint import Painting, PaintSession, PaintWindow, Settings, add_arguments, lamp_colour, load_script, read_intensity
from flowlight.apps.paint.session import SHORTCUTS
from flowlight.backends.gl.context import null_framebuffer
from flowlight.io.images import read_image
from flowlight.io.tone import TONE_CODES
from flowlight.model.errors import FlowlightError

WINDOW = "960x600"
BLANK = (64, 96)  # the empty canvas, (ny, nx)
SCREEN = (1920, 1080)  # the private display's size (tests/display.py)


# --------------------------------------------------------------------------- helpers (the display fixture and wait_for: tests/display.py)
def _env(display, state: Path) -> dict:
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(state))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _command(*args) -> list[str]:
    return [sys.executable, "-m", "flowlight.apps.paint", "--size", WINDOW, "--backend", "numpy", "--report", *map(str, args)]


def run_paint(display, tmp_path, *args, script=None, timeout=DEADLINE, every=False, status=0, stderr=None):
    """Run the window to its end (exit ``status``; its stderr's lines appended to the
    list ``stderr`` where given); its exit report (the last --report line), or with
    ``every`` all its reports (the ready line at the third frame, then the exit)."""
    if script is not None:
        path = tmp_path / f"script-{time.monotonic_ns()}.json"
        path.write_text(json.dumps(script))
        args = (*args, "--script", path)
    command = _command(*args)
    for option in ("--size", "--backend"):  # a later one given in args wins
        if args.count(option) and command.count(option) > 1:
            i = command.index(option)
            del command[i:i + 2]
    done = subprocess.run(command, env=_env(display, tmp_path / "state"), capture_output=True, text=True,
                          timeout=timeout, cwd=tmp_path)
    assert done.returncode == status, done.stderr[-3000:]
    if stderr is not None:
        stderr.extend(done.stderr.splitlines())
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports and reports[-1]["event"] == "exit", done.stdout
    return reports if every else reports[-1]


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


@pytest.mark.parametrize("pick", [(1, 1, 1), (0, 0, 0), (0.5, 0.5, 0.5), (1, 0.8, 0.4)], ids=["white", "black", "grey", "warm"])
def test_lamp_colour_is_read_as_a_lamp(pick):
    # the legend itself decides: the picked colour, painted, must be an emitter
    painting = Painting(np.full((1, 1, 3), lamp_colour(pick), np.uint8), intensity=1.0)
    assert painting.scene().dense_emission().max() > 0, f"{pick} -> {lamp_colour(pick)} reads as open space"


def test_clamp_on_an_open_canvas_says_why():
    session = PaintSession(Painting.blank((16, 16)), settings=Settings(boundary="clamp"))
    assert session.sim is None and "cannot converge" in session.message
    session.advance()  # no crash, nothing to step
    session.stroke([(0, 0), (15, 0), (15, 15), (0, 15), (0, 0)])  # walls all round: now it converges
    assert session.message == "" and session.sim is not None


def test_paint_intensity_is_checked_as_run_checks_it(tmp_path):
    env = {"DISPLAY": "", "WAYLAND_DISPLAY": "", "FLOWLIGHT_STATE_DIR": str(tmp_path)}  # no display (an empty name is none)
    for bad in ("nan", "inf", "-1", "1e39"):
        paint = flowlight("paint", "room", "--intensity", bad, env=env)
        run = flowlight("run", "builtin:room", "--intensity", bad, "--iterations", "1", env=env)
        assert paint.returncode == run.returncode == 2, (bad, paint.stderr, run.stderr)
        message = paint.stderr.strip().splitlines()
        assert len(message) == 1 and message[0].startswith("flowlight: error: intensity: "), message
        assert message == run.stderr.strip().splitlines(), (message, run.stderr)


def _garbage(path: Path) -> bytes:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = b"\x89PNG\r\n\x1a\n not really a png"
    path.write_bytes(data)
    return data


def test_an_unreadable_autosave_is_kept_until_the_first_stroke(tmp_path, monkeypatch):
    from flowlight.apps.paint.session import autosave_path, opening_painting

    monkeypatch.setenv("FLOWLIGHT_STATE_DIR", str(tmp_path))
    data = _garbage(autosave_path())
    painting, restored, note = opening_painting()
    assert restored is None and "could not be read" in note
    session = PaintSession(painting)
    for _ in range(3):
        session.advance()
    session.press("ctrl+z")  # nothing to undo: no write
    assert autosave_path().read_bytes() == data, "the unreadable autosave was overwritten without a stroke"
    session.stroke([(2, 2), (20, 2)])
    assert (Painting.from_image(autosave_path()).pixels[2, 5:15] == 0).all()  # the first stroke saves a good one


def test_a_full_disk_keeps_the_previous_good_autosave(tmp_path, monkeypatch):
    from smallfs import SmallFS

    from flowlight.apps.paint.session import autosave_path

    fs = SmallFS(tmp_path / "fs", 2 * 2**20)
    try:
        monkeypatch.setenv("FLOWLIGHT_STATE_DIR", str(fs.root))
        session = PaintSession(Painting.blank((24, 48)))
        session.stroke([(2, 2), (40, 2)])
        good = autosave_path().read_bytes()
        fs.fill(leave=0)
        with fs.limited():
            session.stroke([(2, 10), (40, 10)])
        assert session.status.startswith("autosave failed"), session.status
        assert autosave_path().read_bytes() == good
        assert (Painting.from_image(autosave_path()).pixels[2, 5:35] == 0).all() and (Painting.from_image(autosave_path()).pixels[10, 5:35] == 255).all()
        assert fs.names() == ["autosave.png"], fs.names()  # no temporary file left behind
    finally:
        fs.close()


def test_fullscreen_option_is_the_windows_starting_state():
    """``--fullscreen`` starts the window full screen, as it says (the window reports
    it, and F11 goes back from there); without it the window starts as a window."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    for argv, full in ((["--fullscreen"], True), ([], False)):
        assert PaintWindow(None, parser.parse_args(argv)).fullscreen is full, argv


def test_every_shortcut_is_one_row_a_key_and_an_action():
    """Each window's shortcut table is all there is of a key: every name a row lists
    has a physical key, and a session method or the window's own action (Esc, F11,
    F12); the modifiers pick the name as the windows always did."""
    from imgui_bundle import imgui

    from flowlight.apps import shortcuts
    from flowlight.apps.view.session import SHORTCUTS as VIEW_SHORTCUTS, ViewSession

    for table, session in ((SHORTCUTS, PaintSession), (VIEW_SHORTCUTS, ViewSession)):
        names = [name for row in table for name in row.names]
        assert len(names) == len(set(names)), names
        for row in table:
            for name in row.names:
                assert shortcuts.physical_key(imgui.Key, shortcuts.base_name(name)), name
                assert callable(getattr(session, row.do, None)) if row.do else name in ("esc", "f11", "f12", "tab"), (row, name)
    paint = {n for row in SHORTCUTS for n in row.names}
    assert [shortcuts.resolve(paint, "z", ctrl, shift) for ctrl, shift in ((1, 1), (1, 0), (0, 0))] == ["ctrl+shift+z", "ctrl+z", ""]
    assert (shortcuts.resolve(paint, "s", True, True), shortcuts.resolve(paint, "w", True, False), shortcuts.resolve(paint, "w", False, True)) == ("ctrl+s", "", "w")
    session = PaintSession(Painting.blank((8, 8)))
    assert session.press("k") == "k" and session.settings.kernel == 8 and session.press("z") == ""


def test_the_state_file_never_follows_a_link_nor_leaves_a_part(tmp_path, monkeypatch):
    """``--state``'s writer makes its temporary file exclusively under a name of its
    own (a link at ``FILE.part``, in a shared folder, is never written through) and
    removes it where the write fails (a full disk leaves nothing behind)."""
    import errno

    from flowlight.apps import scripts

    victim, state = tmp_path / "victim.txt", tmp_path / "window.json"
    victim.write_text("keep me")
    (tmp_path / "window.json.part").symlink_to(victim)
    assert scripts.write_state(state, {"frame": 1}) is None
    assert victim.read_text() == "keep me" and json.loads(state.read_text()) == {"frame": 1}

    def full(*_):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(scripts.os, "replace", full)
    assert scripts.write_state(state, {"frame": 2}) == f"{state}: No space left on device"
    assert json.loads(state.read_text()) == {"frame": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["victim.txt", "window.json", "window.json.part"]


def test_bad_script_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('[{"strok": [[1, 2]]}]')
    with pytest.raises(FlowlightError, match="unknown field"):
        load_script(bad)


# --------------------------------------------------------------------------- the window
@pytest.fixture(scope="module")
def empty_canvas(display, tmp_path_factory):
    """One window on the empty canvas (a start costs more CPU than its frames), its
    script in three parts: strokes undone and redone (each state saved), which leaves
    the canvas blank; walls, a grey wall and a lamp painted at another intensity, then
    saved; the empty canvas started again and the light reset to dark (R),
    a closed wall splitting it, a lamp painted left of it, the light flowing, then the
    steady state shown beside it."""
    tmp = tmp_path_factory.mktemp("empty")
    undo = [
        {"stroke": [[10, 10], [80, 10]], "tool": "wall", "size": 1},
        {"stroke": [[10, 40], [80, 40]], "tool": "wall", "size": 1},
        {"key": "ctrl+z"},
        {"save": str(tmp / "undone.png")},
        {"key": "ctrl+y"},
        {"save": str(tmp / "redone.png")},
        {"key": "u"},
        {"key": "u"},
        {"save": str(tmp / "blank.png")},
    ]
    rooms = [
        {"load": "empty"},
        {"key": "r"},  # the light to dark: none left of the part before
        {"set": {"iterations_per_frame": 128}},
        {"stroke": [[48, -2], [48, 66]], "tool": "wall", "size": 1.5, "occlusion": 1.0},  # solid (the part before left 0.6)
        {"stroke": [[20, 30], [22, 32]], "tool": "light", "size": 1.5, "colour": [1.0, 0.8, 0.4]},
        {"wait": 12},
        {"save": str(tmp / "painting.png")},
        {"screenshot": str(tmp / "live.png")},
        {"key": "c"},
        {"wait": 2},
        {"screenshot": str(tmp / "compare.png")},
    ]
    saved = [
        {"set": {"intensity": 37.5}},
        {"stroke": [[5, 5], [60, 50]], "tool": "wall", "size": 2.5},
        {"stroke": [[70, 5], [70, 60]], "tool": "wall", "size": 3, "occlusion": 0.6},
        {"stroke": [[30, 40]], "tool": "light", "size": 2, "colour": [0.2, 0.5, 1.0]},
        {"save": str(tmp / "first.png")},
    ]
    report = run_paint(display, tmp, "empty", script=undo + saved + rooms)
    return tmp, report


def test_painted_wall_blocks_light(empty_canvas):
    tmp, report = empty_canvas
    painting = legend(tmp / "painting.png")
    assert (painting[:, 47:49] == 0).all()  # the wall is closed, top to bottom
    shot = read_image(tmp / "live.png")
    rect = report["screenshots"][str(tmp / "live.png")][0]
    near = pixel_of(shot, rect, BLANK, 44, 31)
    far = pixel_of(shot, rect, BLANK, 52, 31)
    assert near.max() > 0.2, f"near side of the wall is dark: {near}"
    assert far.max() == 0.0, f"light crossed the closed wall: {far}"


def test_painted_light_lights_its_room(empty_canvas):
    tmp, report = empty_canvas
    assert report["iterations"] >= 12 * 128
    shot = read_image(tmp / "live.png")
    rect = report["screenshots"][str(tmp / "live.png")][0]
    room = np.array([pixel_of(shot, rect, BLANK, x, y).max() for x in (5, 20, 40) for y in (5, 30, 60)])
    assert (room > 0.05).all(), room
    other = np.array([pixel_of(shot, rect, BLANK, x, y).max() for x in (55, 75, 94) for y in (5, 30, 60)])
    assert (other == 0).all(), other


def test_steady_state_shown_beside(empty_canvas):
    tmp, report = empty_canvas
    rects = report["screenshots"][str(tmp / "compare.png")]
    assert len(rects) == 2
    shot = read_image(tmp / "compare.png")
    steady = rects[1]
    assert pixel_of(shot, steady, BLANK, 40, 31).max() > 0.2
    assert pixel_of(shot, steady, BLANK, 60, 31).max() == 0.0


def test_undo_removes_the_last_stroke(empty_canvas):
    tmp, _ = empty_canvas
    undone, redone, blank = (legend(tmp / f) for f in ("undone.png", "redone.png", "blank.png"))
    assert (undone[10, 10:80] == 0).all() and (undone[40] == 255).all()
    assert (redone[40, 10:80] == 0).all()
    assert (blank == 255).all()


def test_save_and_load_round_trip_exactly(empty_canvas, display, tmp_path):
    first = empty_canvas[0] / "first.png"  # the shared window's last part: painted at intensity 37.5, saved
    second, missing = tmp_path / "second.png", tmp_path / "no-such-folder"
    # the writes asked for that fail (a save, a screenshot, the state file into a missing
    # folder): each says so on stderr, once, and the window ends with status 2
    script = [{"save": str(second)}, {"save": str(missing / "a.png")}, {"screenshot": str(missing / "b.png")}, {"wait": 2}]
    lines = []
    report = run_paint(display, tmp_path, first, "--state", missing / "state.json", script=script, status=2, stderr=lines)
    assert [line.split(":")[2].strip() for line in lines[:-1]] == ["state file failed", "save failed", "screenshot failed"], lines
    assert all(line.startswith("flowlight: warning: ") for line in lines[:-1]), lines
    assert lines[-1] == f"flowlight paint: error: paint: 3 writes failed, the first: state file failed: {missing / 'state.json'}: No such file or directory", lines
    assert not list(tmp_path.glob("*.part")) and not list(tmp_path.glob(".*.part"))
    assert report["restored"] is None  # a scene was named: the first run's autosave is not restored
    a, b = legend(first), legend(second)
    assert a.shape == BLANK + (3,) and np.array_equal(a, b)
    assert len(np.unique(a.reshape(-1, 3), axis=0)) == 4  # white, black, 40% grey, the lamp
    assert read_intensity(first) == read_intensity(second) == 37.5
    # the saved file is the painted-image legend: it loads as the same scene anywhere
    from flowlight import load_scene

    scene = load_scene(str(second), intensity=37.5, channels=3)
    assert np.array_equal(scene.transmittance, Painting.from_image(first).scene().transmittance)


def test_killed_session_restores_the_autosave(display, tmp_path):
    state, state_file = tmp_path / "state", tmp_path / "window.json"
    script = [{"stroke": [[5, 20], [90, 20]], "tool": "wall", "size": 1.5}, {"wait": 100000}]
    path = tmp_path / "long.json"
    path.write_text(json.dumps(script))
    proc = subprocess.Popen(_command("empty", "--script", path, "--state", state_file), env=_env(display, state),
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        stroked = wait_for(proc, state_file, "closed stroke", lambda s: s["undo"] == 1 and not s["stroke_open"])
        # killed mid-run: frames go on after the stroke (the light keeps stepping)
        wait_for(proc, state_file, "frame after the stroke", lambda s: s["frame"] >= stroked["frame"] + 2)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    autosave = state / "autosave.png"
    saved = legend(autosave)
    assert Painting(saved).checksum() == stroked["checksum"], "the autosave is not the painting the window held"
    assert (saved[20, 6:90] == 0).all()
    restored = tmp_path / "restored.png"
    report = run_paint(display, tmp_path, script=[{"save": str(restored)}])  # no scene: the autosave
    assert report["restored"] == str(autosave), f"the window did not restore the autosave: {report}"
    differ = (legend(restored) != saved).any(axis=-1)
    assert not differ.any(), f"{differ.sum()} cells differ from the autosave, the first at (y, x) {np.argwhere(differ)[0]}"


def test_real_mouse_and_keys(display, tmp_path):
    """A drag with the real X mouse paints a wall; the real Ctrl+Z takes it away again;
    the real F11 fills the screen, the canvas drawn where it is laid out at that size;
    and Escape quits, keeping the painting. Every step waits until the window reports
    that a frame has seen it."""
    state, state_file, shot = tmp_path / "state", tmp_path / "window.json", tmp_path / "full.png"
    env = _env(display, state)
    proc = subprocess.Popen(_command("empty", "--state", state_file, "--screenshot", shot), env=env, cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def xdo(*args):
        done = subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True, timeout=DEADLINE)
        assert done.returncode == 0, f"xdotool {' '.join(map(str, args))}: {done.stderr}"
        return done.stdout

    def report(what, holds):
        return wait_for(proc, state_file, what, holds)

    try:
        # frame 3: the layout has settled (the shortcut strip under the grid is measured)
        x, y, w, h = report("laid-out frame", lambda s: s["frame"] >= 3)["canvas"][0]
        window = xdo("search", "--sync", "--onlyvisible", "--name", "flowlight paint").split()[0]
        xdo("windowfocus", "--sync", window)
        row = int(y + (32 + 0.5) * h / BLANK[0])

        def move(f):  # the pointer to fraction f of the canvas width, seen by a frame
            px = int(x + f * w)
            xdo("mousemove", "--window", window, px, row)
            return report(f"frame with the pointer at {px},{row}", lambda s: s["pointer"] == [px, row])

        move(0.1)
        xdo("mousedown", "1")
        report("stroke opened by the button", lambda s: s["button"] and s["stroke_open"])
        for f in (0.3, 0.5, 0.7, 0.9):  # few samples: the stroke is joined between them
            move(f)
        xdo("mouseup", "1")
        drawn = report("stroke closed by the button", lambda s: not s["button"] and not s["stroke_open"])
        assert (drawn["undo"], drawn["redo"]) == (1, 0), f"the drag did not make one stroke: {drawn}"
        autosave = state / "autosave.png"
        painted = legend(autosave)
        assert Painting(painted).checksum() == drawn["checksum"], "the autosave is not the painting the window holds"
        walls = painted[32] == 0
        assert walls[:, 0][int(0.12 * BLANK[1]):int(0.88 * BLANK[1])].all(), "gaps in the dragged wall"

        # Ctrl+Z as a hand types it: Ctrl held until the window has acted on the Z (a 12 ms
        # xdotool chord often reaches imgui as Z after Ctrl's release: a plain Z)
        xdo("keydown", "ctrl")
        report("frame with Ctrl held", lambda s: s["ctrl"])
        keys = drawn["keys_pressed"]
        xdo("key", "z")
        undone = report("frame that saw a shortcut", lambda s: s["keys_pressed"] > keys)
        xdo("keyup", "ctrl")
        assert undone["last_key"] == "ctrl+z", undone
        assert (undone["undo"], undone["redo"]) == (0, 1), f"Ctrl+Z did nothing: {undone}"
        assert undone["checksum"] == Painting.blank(BLANK).checksum()
        assert (legend(autosave) == 255).all()
        assert not undone["fullscreen"] and undone["window"] == [960.0, 600.0], undone
        xdo("key", "F11")
        full = report("the screen filled", lambda s: s["fullscreen"] and s["window"] == [float(v) for v in SCREEN])
        xdo("key", "Escape")
        assert proc.wait(timeout=DEADLINE) == 0
        assert (legend(autosave) == 255).all()  # the exit's autosave keeps the painting as shown
        picture = read_image(shot)
        assert picture.shape[:2] == SCREEN[::-1], f"the screenshot is {picture.shape[1]}x{picture.shape[0]}, not the screen"
        x, y, w, h = full["canvas"][0]
        assert w > 1.5 * undone["canvas"][0][2] and (picture[int(y + h / 2), int(x + w / 2)] == 0).all()  # the dark canvas, at its place
        assert np.abs(picture[int(y + h / 2), int(x + w) + 8] - CLEAR).max() < 2 / 255  # beside it, the background
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_no_display_is_one_clear_line(tmp_path):
    env = {"DISPLAY": "", "WAYLAND_DISPLAY": "", "FLOWLIGHT_STATE_DIR": str(tmp_path)}  # no display (an empty name is none)
    done = flowlight("paint", "room", "--frames", "1", env=env)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["flowlight: error: paint: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight paint"]


# --------------------------------------------------------------------------- on a projector
ROOM = (48, 96)  # the room scene, (ny, nx)
CLEAR = np.array([0.08, 0.08, 0.1])  # the window's background behind the canvases


def coverage(report) -> float:
    """The share of the free area (the window less the panel and the shortcut strip)
    that the canvases cover."""
    fx, fy, fw, fh = report["free"]
    return sum(w * h for _, _, w, h in report["canvas"]) / (fw * fh)


@pytest.mark.parametrize("views", [1, 2], ids=["live", "beside-steady"])
@pytest.mark.parametrize("free", [(420, 0, 860, 590), (567, 0, 1353, 860), (300, 0, 500, 900)], ids=["1280x800", "1920x1080", "tall"])
def test_canvas_layout_fills_the_free_area(free, views):
    from flowlight.apps.paint.layout import canvas_layout

    rects = canvas_layout(free, ROOM, views)
    fx, fy, fw, fh = free
    for x, y, w, h in rects:
        assert fx <= x and x + w <= fx + fw and fy <= y and y + h <= fy + fh, (rects, free)
        assert abs(w / h - ROOM[1] / ROOM[0]) <= 2 / h, f"cells are not square: {w}x{h}"
    # no two views overlap, and they share the free area's larger side
    (a, b) = rects if views == 2 else (rects[0], None)
    if b is not None:
        assert a[0] + a[2] <= b[0] or a[1] + a[3] <= b[1], rects
    # as large as fits: the block of views reaches across the free area one way (less
    # the gaps and part of a cell)
    gap, cell = 12, rects[0][2] / ROOM[1]
    left, top = min(r[0] for r in rects), min(r[1] for r in rects)
    block_w, block_h = max(r[0] + r[2] for r in rects) - left, max(r[1] + r[3] for r in rects) - top
    assert block_w >= fw - 2 * gap - 2 * cell or block_h >= fh - 2 * gap - 2 * cell, (rects, free)
    if fw > fh:  # a landscape free area, as a projector's: most of it is canvas
        share = sum(w * h for _, _, w, h in rects) / (fw * fh)
        assert share > 0.55, f"the canvases cover {share:.0%} of the free area {free}: {rects}"


@pytest.fixture(scope="module", params=["1280x800", "1920x1080"])
def projector(request, display, tmp_path_factory):
    """The room at a projector's window size, in one window: alone with the controls
    folded (the ready report, at the third frame, and a screenshot later) and then with
    the steady state beside it, the controls open over the canvas (Tab) and a status
    line (T twice: the exit report and its screenshot)."""
    size = request.param
    tmp = tmp_path_factory.mktemp(f"projector-{size}")
    live = tmp / "live.png"
    script = [{"set": {"iterations_per_frame": 64}}, {"wait": 6}, {"screenshot": str(live)}, {"key": "c"}, {"key": "tab"}, {"key": "t"}, {"key": "t"}, {"wait": 6}]
    ready, beside = run_paint(display, tmp, "room", "--size", size, "--screenshot", tmp / "beside.png", script=script, every=True)
    assert ready["event"] == "ready" and beside["screenshots"][str(live)] == ready["canvas"], (ready, beside["screenshots"])
    return size, tmp, {"live": ready, "beside": beside}


def test_canvas_fills_the_space_it_has(projector):
    size, tmp, runs = projector
    for name, report in runs.items():
        assert report["window"] == [int(v) for v in size.split("x")], report["window"]
        share = coverage(report)
        # the cells as large as the free area allows: the canvases' block reaches across it along its limiting side
        # (with the strip folded, F1, a 2:1 room is as wide as the free area and shorter than it)
        fx, fy, fw, fh = report["free"]
        left, top = min(r[0] for r in report["canvas"]), min(r[1] for r in report["canvas"])
        reach = max((max(r[0] + r[2] for r in report["canvas"]) - left) / fw, (max(r[1] + r[3] for r in report["canvas"]) - top) / fh)
        # of the whole window: the canvas alone at least 60% (issue 25); the 2:1 pair side by side
        # (or stacked) cannot reach that on a 16:10 or 16:9 window, but is as large as fits
        taken = sum(w * h for _, _, w, h in report["canvas"]) / (report["window"][0] * report["window"][1])
        least = 0.60 if name == "live" else 0.40
        assert taken >= least and reach > 0.95, (f"{size} {name}: the canvases take {taken:.1%} of the window "
                                                 f"({share:.0%} of the free area {report['free']}), {reach:.0%} across: {report['canvas']}")
        shot = read_image(tmp / f"{name}.png")[..., :3]
        assert shot.shape[:2] == tuple(report["window"][::-1])
        fx, fy, fw, fh = (int(v) for v in report["free"])
        # where the report puts the canvases is where they are: cells inside, the bare
        # background around them in the free area
        background = (np.abs(shot - CLEAR) < 1.5 / 255).all(axis=-1)
        inside = np.zeros(shot.shape[:2], bool)
        for x, y, w, h in report["canvas"]:
            inside[y:y + h, x:x + w] = True
            assert background[y:y + h, x:x + w].mean() < 0.01, f"{name}: canvas {x, y, w, h} shows the background"
        if report["panel"]["open"]:  # the controls over the canvas: what is under them is not the canvas's
            px, py, pw, ph = (int(round(v)) for v in report["panel"]["rect"])
            inside[py:py + ph, px:px + pw] = True
        around = ~inside[fy:fy + fh, fx:fx + fw]
        assert background[fy:fy + fh, fx:fx + fw][around].mean() > 0.97, f"{name}: something else drawn in the free area"


def test_panel_fits_and_text_is_readable(projector):
    size, tmp, runs = projector
    for name, report in runs.items():
        panel = report["panel"]
        # readable from the back of a room: text at least 1/36 of the window's height
        height = report["window"][1]
        assert report["font_px"] >= height / 36, f"{size}: {report['font_px']} px text on a {height} px window"
        if name == "live":  # folded to its title bar, above the canvas
            px, py, pw, ph = panel["rect"]
            assert not panel["open"] and not panel["widgets"] and py + ph <= report["free"][1] + 1, panel
            continue
        assert panel["scroll_max_y"] == 0 and panel["content_height"] <= panel["window_height"], (
            f"{size} {name}: the control panel needs {panel['content_height']:.0f} px of {panel['window_height']:.0f}: {panel}")
        assert panel["open"] and panel["open_sections"] == ["paint", "light flow"], panel
        # every control wholly inside the panel, no two overlapping (no text clipped or drawn over)
        px, py, pw, ph = panel["rect"]
        widgets = panel["widgets"]
        assert len(widgets) >= 20, widgets
        for label, x, y, w, h in widgets:
            assert px <= x and x + w <= px + pw + 0.5 and py <= y and y + h <= py + ph + 0.5, (
                f"{size}: {label!r} at {x, y, w, h} leaves the panel {panel['rect']}")
        for i, (a, ax, ay, aw, ah) in enumerate(widgets):
            for b, bx, by, bw, bh in widgets[i + 1:]:
                overlap = min(ax + aw, bx + bw) - max(ax, bx), min(ay + ah, by + bh) - max(ay, by)
                assert min(overlap) <= 0.5, f"{size}: {a!r} {ax, ay, aw, ah} overlaps {b!r} {bx, by, bw, bh}"
        # the status line: wrapped inside its strip, right of the panel, above the canvases
        line = report["status_line"]
        assert report["status"] and line, (report["status"], line)  # T's line, or the exit screenshot's
        (sx, sy, sw, sh), (tx, ty, tw, th) = line["rect"], line["text"]
        assert sx <= tx and tx + tw <= sx + sw + 0.5 and sy <= ty and ty + th <= sy + sh + 0.5, line
        assert sx >= px + pw and sy + sh <= report["free"][1] + 0.5 and sx + sw <= report["window"][0], (line, panel["rect"], report["free"])


# --------------------------------------------------------------------------- the GL display
CLOSED_BOX = ([[4, 4], [16, 4]], [[16, 4], [16, 16]], [[16, 16], [4, 16]], [[4, 16], [4, 4]])
"""Solid walls round cells 6 to 14 by 6 to 14, in the lamp's room: no light gets in."""


@pytest.fixture(scope="module")
def engine_runs(display, tmp_path_factory):
    """One script on the empty canvas, run by the engines the tests compare, each window
    started once (a start costs more CPU than its frames): a lamp left of a wall that
    lets 30% through and a closed box of solid walls beside it, the light flowing; the
    status line cleared (a shortcut), the screenshot, then the panel opened (its lines
    in the report). Runs, each made when first asked: ``gl`` (the GL backend on the
    window's own context, drawn from its textures), ``readback`` (the same, its light
    read back and drawn), ``auto`` (the faster engine by the window's trial) and
    ``opencl``; each the ready and exit reports and the screenshot."""
    tmp = tmp_path_factory.mktemp("engines")
    runs = {}

    def run(name):
        if name not in runs:
            shot = tmp / f"{name}.png"
            options = {"gl": ("--backend", "gl"), "readback": ("--backend", "gl", "--display", "readback")}.get(name, ("--backend", name))
            script = [
                {"set": {"iterations_per_frame": 128, "auto_exposure": False, "exposure": -1.0}},
                {"stroke": [[48, -2], [48, 66]], "tool": "wall", "size": 1.5, "occlusion": 0.7},
                {"stroke": [[20, 30]], "tool": "light", "size": 1.5},
                *({"stroke": side, "tool": "wall", "size": 1.5, "occlusion": 1.0} for side in CLOSED_BOX),
                {"wait": 12},  # 1536 iterations in 12 frames (few frames drawn: llvmpipe's cost), 3 residual reads
                {"key": "w"}, {"wait": 1},  # a shortcut clears the status line: every canvas in one place
                {"screenshot": str(shot)}, {"key": "tab"}, {"wait": 1},
            ]
            ready, done = run_paint(display, tmp, "empty", *options, script=script, every=True)
            assert done["message"] == "", done
            runs[name] = ready, done, read_image(shot)[..., :3], str(shot)
        return runs[name]

    return run


def test_gl_display_reads_nothing_back_per_frame(engine_runs):
    """With the GL backend on the window's context, every frame draws the light straight
    from the backend's textures: after the edits, the light is read back only for the
    residual plot (every RESIDUAL_EVERY frames), never to draw it; the picture is the one
    the read-back path draws, pixel for pixel: lit beside the lamp, through the wall
    that lets light through, and dark in the closed box (the light computed on the
    window's own context, as the numpy path computes it on the host)."""
    from flowlight.apps.paint.session import RESIDUAL_EVERY

    ready, done, direct, shot = engine_runs("gl")
    assert done["backend"] == "gl" and done["display"] == "backend" and done["direct_frames"] >= done["frames"], done
    frames = done["frames"] - ready["frames"]
    for name in ("read_light", "read_previous"):
        reads = done["reads"].get(name, 0) - ready["reads"].get(name, 0)
        assert reads <= frames / RESIDUAL_EVERY + 1, f"{reads} {name} calls in {frames} frames: {done['reads']}"
    # the read-back path, as a control that the count sees reads, and its picture
    ready_rb, done_rb, read_back, shot_rb = engine_runs("readback")
    assert done_rb["backend"] == "gl" and done_rb["display"] == "readback", done_rb
    reads = done_rb["reads"]["read_light"] - ready_rb["reads"]["read_light"]
    assert reads >= done_rb["frames"] - ready_rb["frames"] - 1, done_rb["reads"]
    rect = done["screenshots"][shot][0]
    assert rect == done_rb["screenshots"][shot_rb][0]
    x, y, w, h = rect
    a, b = direct[y:y + h, x:x + w], read_back[y:y + h, x:x + w]
    differ = (a != b).any(axis=-1)
    assert not differ.any(), (f"{differ.sum()} of {differ.size} canvas pixels differ, the first at (y, x) "
                              f"{np.argwhere(differ)[0]}: {a[differ][0]} drawn direct, {b[differ][0]} read back")
    lit = pixel_of(direct, rect, BLANK, 30, 31)
    assert lit.max() > 0.2 and pixel_of(direct, rect, BLANK, 60, 31).max() > 0, "the light did not reach the picture"
    assert pixel_of(direct, rect, BLANK, 10, 10).max() == 0.0, "light inside the closed box of solid walls"


def test_the_canvas_drawn_once_per_cell_is_the_one_pass_picture(gl_context):
    """The window's canvas, each cell's colour drawn once (``paint/cells.frag``) and
    then each pixel its cell's with the grid lines (``paint/canvas.frag``), is pixel for
    pixel the picture of the one-pass program that tone-maps every pixel
    (``paint/display.frag``): the room with a light from dark to far past white, on a
    canvas of 13 pixels a cell (grid lines) and of 3 (none), with either curve."""
    with gl_context:  # current: another test's context may have been made current since
        _check_canvas(gl_context)


def _check_canvas(ctx):
    from flowlight.apps.paint.model import starting_painting
    from flowlight.backends.gl.context import program

    painting = starting_painting("room")
    ny, nx = painting.shape
    rng = np.random.default_rng(24)
    light = (10.0 ** rng.uniform(-4, 3, (ny, nx, 3))).astype(np.float32)
    outer = null_framebuffer(ctx)  # bound again before this test's own framebuffers are released
    one, cells, canvas = (program(ctx, "paint/display.vert", f"paint/{name}.frag") for name in ("display", "cells", "canvas"))
    arrays = {p: ctx.vertex_array(p, []) for p in (one, cells, canvas)}
    textures = [ctx.texture((nx, ny), 3, light.tobytes(), dtype="f4"), ctx.texture((nx, ny), 3, painting.pixels.tobytes()),
                ctx.texture((nx, ny), 4, dtype="f4")]
    for t in textures:
        t.filter = (ctx.NEAREST, ctx.NEAREST)
    cell_fbo = ctx.framebuffer([textures[2]])
    try:
        for size, curve in (((nx * 13, ny * 13), "log"), ((nx * 3, ny * 3), "linear")):
            screens = [ctx.simple_framebuffer(size) for _ in range(2)]
            textures[0].use(0)
            textures[1].use(1)
            for p in (one, cells):
                p["light"], p["painting"], p["exposure_scale"], p["tone"], p["tone_stops"] = 0, 1, 2.0 ** -2.5, TONE_CODES[curve], 9.0
                p["wall_colour"] = (0.16, 0.18, 0.24)
            grid = size[0] / nx >= 8
            one["grid_lines"] = canvas["grid_lines"] = grid
            screens[0].use()
            ctx.viewport = (0, 0, *size)
            arrays[one].render(mode=ctx.TRIANGLE_STRIP, vertices=4)
            cell_fbo.use()
            ctx.viewport = (0, 0, nx, ny)
            arrays[cells].render(mode=ctx.TRIANGLE_STRIP, vertices=4)
            textures[2].use(2)
            canvas["cells"] = 2
            screens[1].use()
            ctx.viewport = (0, 0, *size)
            arrays[canvas].render(mode=ctx.TRIANGLE_STRIP, vertices=4)
            a, b = (np.frombuffer(f.read(components=3), np.uint8).reshape(size[1], size[0], 3) for f in screens)
            differ = (a != b).any(axis=-1)
            assert not differ.any(), f"{differ.sum()} of {differ.size} pixels differ ({size}, {curve}), the first at {np.argwhere(differ)[0]}"
            assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50, "the light's range is not on the canvas"
            k = size[0] // nx
            blocks = a.reshape(ny, k, nx, k, 3)  # each cell's pixels: one colour, but for the grid lines
            assert (blocks != blocks[:, k // 2:k // 2 + 1, :, k // 2:k // 2 + 1]).any() == grid, (size, grid)
            outer.use()
            for f in screens:
                f.release()
    finally:
        outer.use()
        cell_fbo.release()
        for obj in (*arrays.values(), *textures):
            obj.release()


# --------------------------------------------------------------------------- the engine (issue 24, item 4)
def test_auto_runs_the_faster_engine_and_both_draw_one_picture(engine_runs):
    """``--backend auto`` times a frame's light on the GL engine and on OpenCL as the
    window opens (flowlight.apps.paint.engines) and runs the faster, and says so: the
    status line at the start with why, the panel's first line (``gl (auto)``) and the
    report's ``engine`` (the trial's times; the one running has the smaller). The other engine, asked for by
    name, draws the same picture pixel for pixel, one drawn from the GL engine's
    textures, the other from OpenCL's light read back and uploaded: the engines' light
    is DESIGN.md's bit for bit (a flushed subnormal's 2^-120 is far below a pixel's 1/255)."""
    ready, done, auto_shot, shot = engine_runs("auto")
    engine = done["engine"]
    assert engine["asked"] == "auto" and set(engine["ms"]) == {"gl", "opencl"} and not engine["left_out"], engine
    assert done["backend"] == engine["backend"] == min(engine["ms"], key=engine["ms"].get), engine
    assert engine["line"].startswith(f"engine {done['backend']} (auto: a frame's light "), engine["line"]
    assert engine["line"] in ready["status"], (ready["status"], engine["line"])
    assert any(widget[0].endswith(f"(P), {done['backend']} (auto)") for widget in done["panel"]["widgets"]), done["panel"]["widgets"]
    other = next(name for name in ("gl", "opencl") if name != done["backend"])  # by name: gl's run is the GL display test's
    _, done_other, other_shot, other_path = engine_runs(other)
    assert done_other["backend"] == other and done_other["engine"]["ms"] == {}, done_other["engine"]
    assert {done["display"], done_other["display"]} == {"backend", "readback"}, (done["display"], done_other["display"])
    assert done["iterations"] == done_other["iterations"] > 0, (done["iterations"], done_other["iterations"])
    x, y, w, h = done["screenshots"][shot][0]
    assert [x, y, w, h] == done_other["screenshots"][other_path][0]
    a, b = auto_shot[y:y + h, x:x + w], other_shot[y:y + h, x:x + w]
    differ = (a != b).any(axis=-1)
    assert not differ.any(), f"{differ.sum()} of {differ.size} canvas pixels differ between {done['backend']} and {other}"
    assert pixel_of(auto_shot, (x, y, w, h), BLANK, 30, 31).max() > 0.2, "the light did not reach the picture"


def test_a_window_backend_that_is_none_is_one_line():
    """A window's ``--backend`` names auto, gl, opencl or numpy; another is refused in
    one line before any window opens (no display needed)."""
    from flowlight.apps.desktop import run_window_command

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    for name in ("cuda", "OpenCL"):
        with pytest.raises(FlowlightError, match=f"^backend: '{name}' is not auto, gl, opencl or numpy$"):
            run_window_command(parser.parse_args(["--backend", name]), "paint", load_script, lambda args: None)
    assert parser.parse_args(["--backend", "opencl"]).backend == "opencl"


# --------------------------------------------------------------------------- tone (issue 25, item 1)
def test_first_frames_show_the_far_room(display, tmp_path):
    """The room as the demo opens it (its default settings and tone curve, 16 iterations
    a frame): once the light has had the frames to reach the far room (64 and 128 frames,
    a second or two), the far room reads at least 20/255 at its median and at most 2% of
    the near room is saturated (tests/test_tone.py's target); T switches to the linear
    curve, under which the far room is black (today's picture)."""
    from test_tone import FAR_MEDIAN, NEAR_SATURATED, cells_of, room_reading
    from flowlight.io.builtins import builtin_scene

    shots = {name: tmp_path / f"{name}.png" for name in ("frame64", "linear")}
    script = [{"wait": 63}, {"screenshot": str(shots["frame64"])}, {"key": "t"}, {"wait": 2}, {"screenshot": str(shots["linear"])}]
    report = run_paint(display, tmp_path, "room", script=script)
    assert report["tone"] == "linear" and report["iterations"] >= 64 * 16, report
    scene = builtin_scene("room")
    for name, path in shots.items():
        x, y, w, h = report["screenshots"][str(path)][0]
        canvas = np.round(read_image(path)[y : y + h, x : x + w, :3] * 255).astype(np.uint8)
        far, near = room_reading(cells_of(canvas, scene.shape), scene)
        if name == "linear":
            assert far < 5, f"T did not switch to the linear curve: the far room reads {far}"
        else:
            assert far >= FAR_MEDIAN and near <= NEAR_SATURATED, (name, far, near)
        print(f"paint room, {name}: far room median {far:g}/255, near room saturated {near:.2%}")
