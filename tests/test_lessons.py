"""Every lesson runs top to bottom through a real Jupyter kernel (quick setting), and
as a plain script; each ends with assertions of what it teaches."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from flowlight.apps.lessons import execute, lesson_files

LESSONS = lesson_files(Path(__file__).resolve().parents[1] / "lessons")


def test_there_are_lessons():
    assert len(LESSONS) >= 5


@pytest.mark.parametrize("path", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_runs_in_a_jupyter_kernel(path, tmp_path, monkeypatch):
    monkeypatch.setenv("FLOWLIGHT_LESSON_OUT", str(tmp_path))
    notebook = execute(path, quick=True, timeout=300)
    outputs = "".join(o.get("text", "") for cell in notebook.cells if cell.cell_type == "code" for o in cell.get("outputs", []))
    assert "all claims hold" in outputs
    assert any(p.suffix in (".png", ".gif") for p in tmp_path.iterdir())  # it made its figures


@pytest.mark.parametrize("path", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_runs_as_a_plain_script(path, tmp_path):
    env = dict(os.environ, FLOWLIGHT_LESSON_QUICK="1", FLOWLIGHT_LESSON_OUT=str(tmp_path))
    done = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, env=env, cwd=path.parent.parent, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "all claims hold" in done.stdout


def test_jupyterlab_opens_the_lessons_as_notebooks():
    """make lessons opens lessons/*.py in JupyterLab: jupytext's server extension is on."""
    done = subprocess.run([str(Path(sys.executable).with_name("jupyter")), "server", "extension", "list"], capture_output=True, text=True)
    assert "jupytext" in (done.stdout + done.stderr) and "enabled" in (done.stdout + done.stderr)
