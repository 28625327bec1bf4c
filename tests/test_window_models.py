"""The model named in the windows (issue 25, item 7) and the windows explaining
themselves (item 6): ``--model flow|lpv`` in ``flowlight view`` and ``flowlight paint``,
P switching it, the model in each window's report and state, a status line for every
change of kernel, boundary, fudge, model or mode, the view's default light and sphere in
the scene's open space and its wall outlines (W).

The window tests run scripted windows under Xvfb (tests/display.py) and read what each
window reports at its exit: nothing waits a guessed time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from display import DEADLINE
from flowlight.apps import explain
from flowlight.apps.paint.model import Painting, starting_painting
from flowlight.apps.paint.session import PaintSession, Settings as PaintSettings
from flowlight.apps.view import Settings, ViewSession
from flowlight.apps.view.cli import add_arguments, _checked
from flowlight.apps.view.outline import crease_edges
from flowlight.apps.view.placement import default_light, default_sphere, open_region
from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene
from flowlight.render.surfaces import wall_surfaces

SCREEN = (1280, 800)


def _env(display, state: Path) -> dict:
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(state))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _reports(display, tmp: Path, app: str, script, *args, size="960x600") -> list:
    """Run ``app``'s window with ``script`` to its end on the GL backend; its reports
    (the ready line at the third frame, then the exit)."""
    path = tmp / f"{app}-script.json"
    path.write_text(json.dumps(script))
    done = subprocess.run([sys.executable, "-m", f"flowlight.apps.{app}", "--size", size, "--backend", "gl", "--report",
                           "--script", path, *map(str, args)], env=_env(display, tmp / "state"), capture_output=True, text=True,
                          timeout=DEADLINE, cwd=tmp)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert reports and reports[0]["event"] == "ready" and reports[-1]["event"] == "exit", done.stdout
    return reports


# --------------------------------------------------------------------------- the windows, under Xvfb
def test_the_view_runs_the_lpv_and_says_so(display, tmp_path):
    """``flowlight view --model lpv`` computes the lpv (its device frame on GL), draws
    it from its coefficients and reports the model with light in it; P goes back to
    the flow from dark, the status line saying so."""
    script = [{"wait": 4}, {"key": "w"}, {"key": "p"}, {"key": "f1"}, {"wait": 1}]
    ready, report = _reports(display, tmp_path, "view", script, "--fresh", "--model", "lpv", "--scheme", "accumulate", size="1280x800")
    _fits(ready, report)
    assert ready["model"] == "lpv" and ready["scheme"] == "accumulate" and ready["path"] == "device", ready
    assert ready["outline"] is True and report["outline"] is False, (ready["outline"], report["outline"])  # W: the wall outlines
    assert ready["light_mean"] > 0 and ready["iterations"] > 0, ready
    assert report["model"] == "flow" and report["status"].startswith("model flow:"), report["status"]


def _fits(folded: dict, unfolded: dict) -> None:
    """The view's window at its size (issue 25, item 5): the strip folded to one line
    (F1 first in it) until F1 unfolds it; the 3D view over 70% of the window folded."""
    w, h = folded["window"]
    x, y, vw, vh = folded["view"]
    assert folded["keys_folded"] and not unfolded["keys_folded"], (folded["keys_folded"], unfolded["keys_folded"])
    assert folded["strip_rows"][0] == "F1" and folded["keys_height"] < 0.07 * h < unfolded["keys_height"], (
        folded["keys_height"], unfolded["keys_height"])
    assert len(unfolded["strip_rows"]) > len(folded["strip_rows"]) and "Esc" in folded["strip_rows"], folded["strip_rows"]
    assert vw * vh >= 0.70 * w * h and x + vw <= w and y + vh + folded["keys_height"] <= h + 1, (folded["view"], w, h)


@pytest.mark.slow
def test_the_view_fits_a_projector(display, tmp_path):
    """At 1920 x 1080 (the screen of this module is 1280 x 800: full screen and
    larger windows are clipped to it, so this runs as a window of its own size)."""
    ready, report = _reports(display, tmp_path, "view", [{"wait": 4}, {"key": "f1"}, {"wait": 1}], "--fresh", size="1920x1080")
    _fits(ready, report)


def test_paint_runs_the_lpv_and_says_so(display, tmp_path):
    """``flowlight paint --model lpv`` runs the lpv's 2D engine on GL (the light read
    back: its textures are coefficients) and reports the model with light in it."""
    report = _reports(display, tmp_path, "paint", [{"wait": 4}], "room", "--model", "lpv")[-1]
    assert report["model"] == "lpv" and report["message"] == "", report
    assert report["light_mean"] > 0 and report["iterations"] > 0, report


# --------------------------------------------------------------------------- window-free
def test_the_scheme_is_the_lpvs_and_a_bad_one_is_one_line():
    import argparse

    p = argparse.ArgumentParser()
    add_arguments(p)
    with pytest.raises(FlowlightError, match="scheme: the flow model's frames take carry, not accumulate"):
        _checked(p.parse_args(["--scheme", "accumulate"]))
    with pytest.raises(FlowlightError, match="scheme"):
        Settings(scheme="sometimes")


def test_every_change_says_what_changed_and_what_to_look_for():
    """K, P, M and [ ] in the view, K, B and P in paint: each sets a status line naming
    the new setting and what it does; a new simulation says the count starts again."""
    view = ViewSession(builtin_scene("cornell"), "numpy")
    try:
        lines = {}
        for key in ("k", "m", "]", "p", "k", "]", "p"):
            view.press(key)
            lines.setdefault(key, []).append(view.status)
        assert lines["k"][0] == explain.kernel_line(18, light="the light from dark"), lines
        assert "diagonal gaps" in lines["k"][0] and explain.RESTARTS in lines["k"][0] and view.sim.iterations == 0
        assert lines["m"][0].startswith("objects fixed-function: eight directional lights"), lines
        assert lines["]"] == [explain.fudge_line(1.1), explain.fudge_line(1.2, "lpv")] and "no effect" in lines["]"][1]
        assert lines["p"][0].startswith("model lpv, carry frames") and lines["p"][1].startswith("model flow:"), lines
        assert lines["k"][1].startswith("kernel 26 kept for the flow") and view.settings.kernel == 26 and view.sim.model == "flow"
    finally:
        view.release()
    paint = PaintSession(starting_painting("room", None))
    try:
        said = []
        for key in ("k", "b", "p", "k"):
            paint.press(key)
            said.append(paint.status)
        assert said[0] == explain.kernel_line(8) and "diagonal gaps" in said[0], said
        assert said[1] == explain.boundary_line("clamp"), said
        assert said[2].startswith("model lpv:") and paint.sim.model == "lpv" and paint.sim.iterations == 0, said
        assert said[3].startswith("kernel 4 kept for the flow"), said
    finally:
        paint.release()


def test_paint_runs_the_lpv_and_its_steady_state():
    """The lpv in paint: its light flows (the light kept across P), and the steady
    state beside it is the lpv's own (not the flow's)."""
    session = PaintSession(starting_painting("room", None), settings=PaintSettings(model="lpv", iterations_per_frame=64))
    try:
        for _ in range(8):
            session.advance()
        light = session.light()
        assert session.sim.model == "lpv" and light.mean() > 0
        steady = session.steady_light()
        flow = PaintSession(starting_painting("room", None))
        try:
            assert steady is not None and not np.allclose(steady, flow.steady_light(), rtol=0.05)
        finally:
            flow.release()
    finally:
        session.release()


def test_the_lpv_view_is_drawn_from_its_coefficients():
    """The view's lpv volume: its coefficients (grid + (C, 4)) and their light, the
    state naming the model, its scheme and the light's mean."""
    session = ViewSession(builtin_scene("cornell"), "numpy", settings=Settings(model="lpv", scheme="accumulate"))
    try:
        session.advance()
        volume = session.volume()
        assert session.coefficients.shape == session.scene.shape + (3, 4) and volume.shape == session.scene.shape + (3,)
        state = session.state()
        assert (state["model"], state["scheme"]) == ("lpv", "accumulate") and state["light_mean"] > 0
    finally:
        session.release()


def _two_rooms(door: bool = True, right_wall: int = 31) -> Scene:
    """Two rooms side by side along x, a wall between them at the grid's middle with
    a small door (or none): the grid's centre is in the wall. The right room ends at
    x = ``right_wall``."""
    t = np.ones((16, 16, 32), np.float32)
    t[0, :, :] = t[-1, :, :] = t[:, 0, :] = t[:, -1, :] = t[:, :, 0] = 0.0
    t[:, :, right_wall:] = 0.0
    t[:, :, 15:17] = 0.0
    if door:
        t[10:14, 12:15, 15:17] = 1.0  # the door, low and to the back
    return Scene(t, np.zeros(t.shape + (3,), np.float32), name="two rooms")


def test_the_default_light_and_sphere_are_in_the_open_space():
    """In two rooms the light is not against the dividing wall (today's grid centre)
    but in a room's middle, far from the walls; in a box (the Cornell box) where it was;
    the sphere inside the open space clear of the walls."""
    scene = _two_rooms()
    x, y, z = default_light(scene).position
    assert abs(x - 16) >= 6 and abs(z - 8) <= 1.0 and 1 <= y <= 4, (x, y, z)
    region = open_region(scene)
    sphere = default_sphere(scene)
    cx, cy, cz = (int(v) for v in sphere.centre)
    assert region[cz, cy, cx] and region.sum() == (scene.transmittance > 0).sum()
    cornell = builtin_scene("cornell")
    assert default_light(cornell).position == (12.0, 4.32, 12.0)
    closed = _two_rooms(door=False, right_wall=25)  # no door: two regions, the larger (left) one chosen
    x, _, _ = default_light(closed).position
    assert x < 15, x


def test_the_wall_outline_is_the_rooms_edges():
    """The outline of a closed box of 4 x 4 x 4 open cells is its 12 edges, each in
    4 cell-long segments along an axis: no quad diagonals, no seams between coplanar faces."""
    t = np.zeros((6, 6, 6), np.float32)
    t[1:5, 1:5, 1:5] = 1.0
    edges = crease_edges(wall_surfaces(Scene(t, np.zeros(t.shape + (3,), np.float32))))
    steps = np.abs(edges[:, 1] - edges[:, 0])
    assert len(edges) == 48 and np.array_equal(np.sort(steps, axis=1), np.tile([0.0, 0.0, 1.0], (48, 1))), edges
    corners = np.unique(edges.reshape(-1, 3), axis=0)
    assert ((corners == 1) | (corners == 5)).sum(axis=1).min() >= 2  # every point on a box edge
