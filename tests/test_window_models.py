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

SCREEN = (1920, 1080)  # the view at 1920 x 1080 fits on it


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
TILES = ("flowlight view", "shortcuts", "view")
"""The view's parts side by side (its report's ``panels``): the controls, the shortcut
strip and the 3D view; every other panel lies over the 3D view."""


FULL_ROOM = {
    "format": "flowlight-view-state", "version": 1, "cells": [24, 24, 24], "light": [12.0, 4.32, 12.0], "selected": 7,
    "camera": {"yaw": 0.0, "pitch": 12.0, "distance": None, "target": None, "fov": 45.0},
    "objects": [{"kind": "sphere", "centre": [x, 17.3, z], "radius": 2.5, "opacity": 1.0} for x, z in ((5, 6), (12, 6), (19, 6), (5, 12))]
    + [{"kind": "box", "low": [x - 2, 15.0, z - 2], "high": [x + 2, 19.5, z + 2], "opacity": 1.0} for x, z in ((12, 12), (19, 12), (5, 18), (12, 18))],
    "settings": {"mode": "pixel", "walls": "pixel", "fudge": 1.0, "iterations_per_frame": 8, "kernel": 6, "exposure": 0.0, "auto_exposure": True},
}
"""A saved view state of the Cornell box with eight objects (the most a view holds), the last selected."""


def _view_at(display, tmp_path_factory, size: str, args=(), keys: str = "") -> tuple:
    """The view at a projector's window size, in one window (at the default font scale,
    the render scale held at 0.35: the layout's, not the picture's, test) restoring
    :data:`FULL_ROOM`: ] (the fudge's status line) and F1 (the strip unfolded), then its
    ready report (the third frame); then F1 again (the strip folded), W (the wall
    outlines off), the given keys, held, the view full (the selected object's arrows and
    error, the slice view, and D: the lag overlay and its status line) and N (a step: no
    line of its own): its exit report. The size, the folder and the two reports."""
    tmp = tmp_path_factory.mktemp(f"view-{size}")
    saved = tmp / "state" / "view" / "builtin-cornell-bounce.json"
    saved.parent.mkdir(parents=True)
    saved.write_text(json.dumps(FULL_ROOM))
    script = [{"key": "]"}, {"key": "f1"}, {"wait": 1}, {"key": "f1"}, {"key": "w"}, *({"key": k} for k in keys),
              {"set": {"paused": True, "arrows": True, "errors": True, "slices": True}}, {"key": "d"}, {"key": "n"}, {"wait": 2}]
    return (size, tmp, _reports(display, tmp, "view", script, "--render-scale", "0.35", *args, size=size))


@pytest.fixture(scope="module")
def view_1280(display, tmp_path_factory):
    """The view at 1280 x 800, starting with the lpv (accumulating frames); P switches to the flow."""
    return _view_at(display, tmp_path_factory, "1280x800", ("--model", "lpv", "--scheme", "accumulate"), "p")


@pytest.fixture(scope="module")
def view_1920(display, tmp_path_factory):
    """The view at 1920 x 1080, on the flow."""
    return _view_at(display, tmp_path_factory, "1920x1080")


def test_the_view_runs_the_lpv_and_says_so(view_1280):
    """``flowlight view --model lpv`` computes the lpv (its device frame on GL), draws
    it from its coefficients and reports the model with light in it; P goes back to
    the flow, W turned the wall outlines off."""
    _, _, (ready, report) = view_1280
    assert ready["model"] == "lpv" and ready["scheme"] == "accumulate" and ready["path"] == "device", ready
    assert ready["outline"] is True and report["outline"] is False, (ready["outline"], report["outline"])  # W: the wall outlines
    assert ready["light_mean"] > 0 and ready["iterations"] > 0, ready
    assert report["model"] == "flow", report["model"]


def _overlap(a, b) -> float:
    """How far two rectangles (x, y, w, h) overlap along the axis they overlap least on (<= 0: apart)."""
    return min(min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]), min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))


def _inside(inner, outer, slack: float = 0.5) -> bool:
    return (outer[0] - slack <= inner[0] and inner[0] + inner[2] <= outer[0] + outer[2] + slack
            and outer[1] - slack <= inner[1] and inner[1] + inner[3] <= outer[1] + outer[3] + slack)


def assert_laid_out(report, size: str) -> None:
    """Every panel the view drew (its report's ``panels``) inside the window, none
    scrolling; every control wholly inside its panel, no two overlapping; the controls,
    the strip and the 3D view side by side; every other panel (the slice view, the lag
    overlay) over the 3D view, below its mode line, none over another."""
    window = [int(v) for v in size.split("x")]
    assert report["window"] == window, report["window"]
    panels = report["panels"]
    assert set(TILES) <= set(panels), sorted(panels)
    for name, panel in panels.items():
        rect, widgets = panel["rect"], panel["widgets"]
        assert _inside(rect, (0, 0, *window)), f"{size}: the panel {name!r} {rect} leaves the window"
        assert panel["scroll_max_y"] == 0 and panel["content_height"] <= rect[3] + 0.5, (
            f"{size}: the panel {name!r} scrolls: its content needs {panel['content_height']:.0f} px of {rect[3]:.0f}")
        assert widgets, name
        for label, *where in widgets:
            assert _inside(where, rect), f"{size}: {label!r} at {where} leaves the panel {name!r} {rect}"
        for i, (a, *ra) in enumerate(widgets):
            for b, *rb in widgets[i + 1:]:
                assert _overlap(ra, rb) <= 0.5, f"{size}: in {name!r}, {a!r} {ra} overlaps {b!r} {rb}"
    for i, a in enumerate(TILES):
        for b in TILES[i + 1:]:
            assert _overlap(panels[a]["rect"], panels[b]["rect"]) <= 0.5, (a, panels[a]["rect"], b, panels[b]["rect"])
    view, mode_line = panels["view"]["rect"], panels["view"]["widgets"][0][1:]
    over = [name for name in panels if name not in TILES]
    for i, name in enumerate(over):
        rect = panels[name]["rect"]
        assert _inside(rect, view) and _overlap(rect, mode_line) <= 0.5, f"{size}: {name!r} {rect} is not in the 3D view {view} below its mode line"
        for other in over[i + 1:]:
            assert _overlap(rect, panels[other]["rect"]) <= 0.5, (name, rect, other, panels[other]["rect"])


@pytest.mark.parametrize("at", ["view_1280", "view_1920"], ids=["1280x800", "1920x1080"])
def test_the_view_fits_a_projector(at, request):
    """Item 5, at 1280 x 800 and 1920 x 1080: the 3D view takes at least 70% of the
    window with the strip folded to one line (F1 first in it, Esc in it), F1 unfolding
    it; every control lies in its panel, none over another, no panel scrolls: with the
    strip unfolded, and folded with the view full (eight objects, every overlay on)."""
    size, _, (unfolded, full) = request.getfixturevalue(at)
    w, h = full["window"]
    x, y, vw, vh = full["view"]
    assert full["view_share"] == pytest.approx(vw * vh / (w * h), rel=1e-9), full["view_share"]
    assert full["view_share"] >= 0.70, f"{size}: the 3D view takes {full['view_share']:.1%} of the window: {full['view']}"
    assert full["keys_folded"] and not unfolded["keys_folded"] and full["keys_height"] < 0.07 * h < unfolded["keys_height"], (
        full["keys_height"], unfolded["keys_height"])
    assert full["strip_rows"][0] == "F1" and "Esc" in full["strip_rows"] and len(unfolded["strip_rows"]) > len(full["strip_rows"]), full["strip_rows"]
    assert len(full["objects"]) == 8 and full["selected"] == 7, full["objects"]  # FULL_ROOM restored
    assert (full["arrows"], full["errors"], full["slices"], full["lag"]["on"]) == (True,) * 4, full
    for report in (unfolded, full):
        assert_laid_out(report, size)


@pytest.mark.parametrize("at", ["view_1280", "view_1920"], ids=["1280x800", "1920x1080"])
def test_a_scripted_key_clears_the_status_line(at, request):
    """Item 5: a status line stays until the next action. ] says what the fudge does
    (the ready report); at the end D's line (the lag overlay) is cleared by N, a step,
    which has no line of its own."""
    size, _, (ready, full) = request.getfixturevalue(at)
    assert ready["status"] == explain.fudge_line(1.1, ready["model"]), ready["status"]
    assert full["status"] == "", full["status"]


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
