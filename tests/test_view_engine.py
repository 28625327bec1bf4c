"""The view's engine chosen by a measured trial (issue 24, item 4): ``flowlight view
--backend auto`` times one frame's light on the GL engine (its device frame drawn from
its textures) and on OpenCL (the light read back and uploaded) as the window opens, runs
the faster and says why (flowlight.apps.view.engines, the trial of flowlight.apps.engines).

The window runs scripted under Xvfb (tests/display.py) and is read from what it reports
at its exit: nothing waits a guessed time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from display import DEADLINE
from flowlight.apps.engines import choose
from flowlight.model.errors import FlowlightError

SCREEN = (960, 600)


def test_auto_runs_the_faster_engine_of_its_trial_and_says_why(display, tmp_path):
    """``--backend auto``: both engines timed (``engine.ms``, each a frame's light), the
    one with the smaller median runs (the report's ``backend``, the panel's line with
    ``(auto)``, the display that engine gives: resident for GL, read back for OpenCL), the
    status line at the start says the choice with the times, and the light reaches the
    volume on it."""
    script = tmp_path / "script.json"
    script.write_text(json.dumps([{"wait": 2}, {"key": "tab"}, {"wait": 1}]))  # then the panel open: its lines in the report
    env = dict(os.environ, DISPLAY=display, FLOWLIGHT_STATE_DIR=str(tmp_path / "state"))
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    done = subprocess.run([sys.executable, "-m", "flowlight.apps.view", "--size", "640x400", "--backend", "auto", "--fresh",
                           "--iterations", "4", "--report", "--script", str(script)], env=env, capture_output=True, text=True,
                          timeout=DEADLINE, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    reports = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    ready, end = reports[0], reports[-1]
    assert ready["event"] == "ready" and end["event"] == "exit", done.stdout[-2000:]
    engine = end["engine"]
    assert engine["asked"] == "auto" and set(engine["ms"]) == {"gl", "opencl"} and not engine["left_out"], engine
    assert engine["iterations"] == 4, engine
    assert end["backend"] == engine["backend"] == min(engine["ms"], key=engine["ms"].get), engine
    other = next(name for name in engine["ms"] if name != end["backend"])
    assert engine["line"] == (f"engine {end['backend']} (auto: a frame's light {engine['ms'][end['backend']]:.1f} ms, "
                              f"{other} {engine['ms'][other]:.1f} ms)"), engine["line"]
    assert engine["line"] in ready["status"], (ready["status"], engine["line"])
    assert end["display"] == ("resident" if end["backend"] == "gl" else "readback"), end["display"]
    lines = [widget[0] for panel in end["panels"].values() for widget in panel.get("widgets", [])]
    assert any(line.startswith(f"{end['backend']} (auto), ") for line in lines), lines


class _Made:
    released = 0

    def release(self):
        _Made.released += 1


def test_an_engine_that_cannot_be_made_is_left_out_with_why():
    """Where only one engine builds (no OpenCL device, say), ``auto`` runs it without a
    trial and says why the other is left out; whatever was made for the trial is
    released; a named ``--backend`` makes nothing."""

    def make(name, options):
        if name == "opencl":
            raise FlowlightError("opencl: no device here")
        return _Made()

    choice = choose("auto", "gl", "window", 8, make, lambda name, made: pytest.fail("no trial with one engine"))
    assert (choice.backend, choice.options, choice.ms) == ("gl", "window", {}) and _Made.released == 1
    assert choice.line == "engine gl (auto: the only one that runs here; opencl: opencl: no device here)", choice.line
    choice = choose("opencl", "opencl", None, 8, lambda *a: pytest.fail("nothing made"), None)
    assert (choice.backend, choice.options, choice.line) == ("opencl", None, "engine opencl (--backend opencl)")
