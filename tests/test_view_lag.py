"""The view's lag overlay (D, ``flowlight.apps.view.lag``): the frame's light against the
steady state for the same lights and objects. Window free on numpy (what it measures,
against the exact steady state; that it follows the iterations a frame), then the real
window on GL under Xvfb: while a scripted light moves, the overlay shows a lag (its
picture's pixels and its reported max); once the light has stopped and settled, none.

Nothing waits a guessed time: the scripted run ends by itself (tests/display.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from display import DEADLINE
from flowlight.apps.view import Settings, ViewSession
from flowlight.apps.view.colours import false_colour
from flowlight.apps.view.lag import STATUS_OFF, STATUS_ON, SteadySolver, lag_picture, measure_lag
from flowlight.io.builtins import cornell
from flowlight.io.images import WALL_COLOUR, read_image
from flowlight.io.scenefiles import save_scene
from flowlight.model.steady import steady_state

SCREEN = (1024, 640)  # the private display's size (tests/display.py)
GRID = 16
"""A small Cornell box: the steady state solves in milliseconds, 2048 iterations settle it."""
ZERO = np.round(false_colour(0.0, 1.0) * 255)
"""The false colour of no lag, 8-bit."""
WALL = np.round(WALL_COLOUR * 255)


def _moved(session: ViewSession, frames: int) -> list:
    """Run ``frames`` frames, the light a cell further along x before each; the lag after each."""
    solver, lags = SteadySolver(), []
    for _ in range(frames):
        session.move_light([1.0, 0.0, 0.0])
        session.advance()
        lags.append(measure_lag(session, solver))
    return lags


def test_the_lag_is_the_distance_to_the_exact_steady_state_and_follows_the_iterations_a_frame():
    """Against the exact steady state of the frame's emission and transmittance
    (model.steady's direct solve) to 1e-6; more iterations a frame, less lag while the
    light moves; a still light settles to none, solved once. D toggles it, the status
    line saying what it shows."""
    scene = cornell(12, lamps=False)
    session = ViewSession(scene, "numpy")
    assert session.press("d") and session.settings.lag and session.status == STATUS_ON
    assert session.press("d") and not session.settings.lag and session.status == STATUS_OFF
    few = ViewSession(scene, "numpy", settings=Settings(iterations_per_frame=1, lag=True))
    many = ViewSession(scene, "numpy", settings=Settings(iterations_per_frame=16, lag=True))
    lags_few, lags_many = _moved(few, 3), _moved(many, 3)
    assert lags_many[-1].relative < 0.5 * lags_few[-1].relative, (lags_few[-1].relative, lags_many[-1].relative)
    assert lags_few[-1].relative > 0.2 and lags_few[-1].max > 0
    dyn = few.dyn
    frame_scene = dyn.base.replace(transmittance=dyn.transmittance(), emission=dyn.emission())
    exact = steady_state(frame_scene, few.sim.config)
    shown = np.abs(few.sim.light.astype(np.float64) - exact).max(axis=-1)
    worst = np.abs(shown - lags_few[-1].per_cell).max()
    assert worst <= 1e-6 * np.abs(exact).max(), f"lag per cell off the exact by {worst} (light max {np.abs(exact).max()})"
    picture = lag_picture(lags_few[-1])
    assert (np.abs(picture - ZERO).max(axis=-1) > 30).sum() > 10, "the picture of a lagging frame shows no lag"
    still, solver = [], SteadySolver()
    many.settings.iterations_per_frame = 512
    for _ in range(3):
        many.advance()
        still.append(measure_lag(many, solver))
    assert [lag.solved for lag in still] == [True, False, False], "solved again while nothing moved"
    assert still[-1].relative < 1e-5, still[-1].relative
    assert (np.abs(lag_picture(still[-1]) - ZERO).max(axis=-1) > 2).sum() == (lag_picture(still[-1]) == np.round(WALL).astype(np.uint8)).all(axis=-1).sum()


def _hot_pixels(shot: np.ndarray, rect) -> int:
    """Pixels of the lag picture at ``rect`` (x, y, w, h, window pixels) that show a
    lag: off every blend of the colour of no lag and the walls' (imgui samples the
    picture linearly, so a tile's edge blends the two)."""
    x, y, w, h = (int(round(v)) for v in rect)
    inside = np.round(shot[y + 2 : y + h - 2, x + 2 : x + w - 2, :3] * 255).reshape(-1, 3)
    along = WALL - ZERO
    t = np.clip((inside - ZERO) @ along / (along @ along), 0.0, 1.0)
    off = np.linalg.norm(inside - (ZERO + t[:, None] * along), axis=1)
    return int((off > 16).sum())


def test_the_window_shows_the_lag_while_the_light_moves_and_none_once_settled(display, tmp_path):
    """GL on the window's context: D on, 2 iterations a frame, the light moved a cell a
    frame: the shot mid-motion shows lag (the picture's pixels off the colour of no lag,
    the reported max a good part of the steady light); then 512 iterations a frame with
    the light still: the shot shows none (every pixel the colour of no lag or a wall)
    and the reported lag is float32 rounding."""
    scene_file = tmp_path / "cornell16.npz"
    save_scene(scene_file, cornell(GRID, lamps=False))
    moving, settled = tmp_path / "moving.png", tmp_path / "settled.png"
    script = [
        {"set": {"iterations_per_frame": 2}},
        {"key": "d"},
        *({"light": [4.0 + step, 3.0, 8.0]} for step in range(6)),
        {"screenshot": str(moving)},
        {"set": {"iterations_per_frame": 512}},
        {"wait": 4},
        {"screenshot": str(settled)},
    ]
    (tmp_path / "lag.json").write_text(json.dumps(script))
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(tmp_path / "state"))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    done = subprocess.run([sys.executable, "-m", "flowlight.apps.view", str(scene_file), "--backend", "gl", "--fresh", "--size", "800x500",
                           "--font-scale", "1.0", "--report", "--script", str(tmp_path / "lag.json")],
                          env=env, capture_output=True, text=True, timeout=DEADLINE, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])
    (tmp_path / "report.json").write_text(json.dumps(report))
    during, after = report["screenshots"][str(moving)]["lag"], report["screenshots"][str(settled)]["lag"]
    assert during["on"] and after["on"], report["screenshots"]
    assert during["relative"] > 0.05 and during["max"] > 0, during
    hot = _hot_pixels(read_image(moving), during["rect"])
    assert hot > 50, f"the lag picture shows {hot} lagging pixels while the light moves ({during})"
    assert after["relative"] < 1e-4, after
    hot = _hot_pixels(read_image(settled), after["rect"])
    assert hot == 0, f"the lag picture shows {hot} lagging pixels once settled ({after})"
    assert after["measures"] >= 7 and after["ms_mean"] > 0, after
