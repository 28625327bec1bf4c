"""The view's cascades (issue 23 item 3, the view's part): ``flowlight view --cascades L``
computes the light with :class:`flowlight.light.cascades.Cascades` and X outlines each
level's box (:mod:`flowlight.apps.view.cascades`).

The window runs a script under Xvfb (tests/display.py) and is read from the reports it
prints (the ready line at the third frame, the exit line at the script's end): nothing
waits a guessed time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from display import DEADLINE
from flowlight.apps.view import Settings, ViewSession
from flowlight.apps.view import cascades as view_cascades
from flowlight.apps.view.cli import _checked, add_arguments
from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError


def test_the_view_computes_cascades_and_x_outlines_their_boxes(display, tmp_path):
    """``--cascades 2`` on the 24-cell Cornell box: two levels of 14 cells, the finest's
    computed box 12 cells wide (smaller than the scene), the coarsest's grid covering
    it; the light is there; X turns the boxes' outline on (the status line says so)."""
    script = tmp_path / "script.json"
    script.write_text(json.dumps([{"wait": 3}, {"key": "x"}, {"wait": 2}]))
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(tmp_path / "state"))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    done = subprocess.run([sys.executable, "-m", "flowlight.apps.view", "--size", "960x600", "--backend", "gl", "--fresh",
                           "--render-scale", "0.35", "--report", "--script", script, "--cascades", "2"],
                          env=env, capture_output=True, text=True, timeout=DEADLINE, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    ready, report = reports[0], reports[-1]
    assert ready["event"] == "ready" and report["event"] == "exit", done.stdout
    cells = ready["cells"]
    levels = ready["cascades"]
    assert levels["levels"] == 2 and levels["extents"] is False and ready["extents_drawn"] == 0, levels
    fine, coarse = levels["boxes"]
    assert [fine["scale"], coarse["scale"], fine["cells"]] == [1, 2, 14], levels
    assert fine["box"] == [[6.0] * 3, [18.0] * 3], fine  # 12 cells wide, inside the 24-cell scene
    assert all(lo <= 0 and hi >= n for lo, hi, n in zip(*coarse["grid"], cells[::-1])), coarse  # the coarsest covers it
    assert ready["display"] == "readback" and ready["light_mean"] > 0, ready
    assert report["cascades"]["extents"] is True and report["extents_drawn"] == 2, report["cascades"]
    assert report["status"].startswith("cascades' extents: each level's computed box outlined"), report["status"]


def test_cascades_refuse_the_lpv_in_one_line():
    """``--cascades`` with ``--model lpv`` is refused before a window opens, in one line;
    X without cascades says how to get them; D (the lag) and P (the lpv) are refused with
    them; a pan moves the levels with the camera's target."""
    import argparse

    p = argparse.ArgumentParser()
    add_arguments(p)
    with pytest.raises(FlowlightError, match=r"^cascades: the view draws the flow's cascades") as info:
        _checked(p.parse_args(["--cascades", "2", "--model", "lpv"]))
    assert "\n" not in str(info.value)
    session = ViewSession(builtin_scene("cornell-bounce"), "numpy", settings=Settings(cascades=2, iterations_per_frame=1))
    try:
        session.press("d")
        assert session.settings.lag is False and session.status.startswith("lag: not with cascades"), session.status
        session.press("p")  # the lpv: refused, the cascades kept
        assert session.sim.model == "flow" and session.status.startswith("model not changed: cascades:"), session.status
        session.advance()
        session.dyn.total_light()
        traced = session.dyn._direct
        session.advance()  # the same light and objects again: the direct light is not traced again
        session.dyn.total_light()
        assert session.dyn._direct is traced
        session.orbit_camera(pan=(4.0, 0.0, 0.0))  # the levels follow the camera's target, by whole cells of their own
        session.advance()
        boxes = [b["box"][0] for b in view_cascades.state(session)["boxes"]]
        assert boxes == [[10.0, 6.0, 6.0], [2.0, -2.0, -2.0]], boxes
    finally:
        session.release()
    one = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    try:
        one.press("x")
        assert one.settings.extents is False and "--cascades" in one.status, one.status
    finally:
        one.release()
