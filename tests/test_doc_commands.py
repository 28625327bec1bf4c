"""Every command the README and docs/*.md give works as written.

The commands are the lines (in code blocks, indented blocks or inline code) that start
with ``flowlight`` or ``.venv/bin/flowlight`` (docs/reliability.md's, bad input on
purpose, are tests/test_refusals.py's); a synopsis (``[options]``, ``SCENE``,
``FILE.png|FILE.exr``, ``...``) is not a command and is left out. Each runs in a
scratch folder holding copies of docs/ and benchmarks/ (so a command that rewrites a
doc's section or reads a committed JSON finds them, and the real ones are never
touched) and a small painting under the names the docs use, with FLOWLIGHT_QUICK=1
(flowlight.cli: the shortest form of each command) and, for the windows, a private
Xvfb. A command that fails, fails its test, named by file and line.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# docs/reliability.md gives bad input on purpose (tests/test_refusals.py runs it)
DOCS = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "reliability.md")]
PROGRAMS = ("flowlight", ".venv/bin/flowlight")
PAINTINGS = ("my-painting.png", "painting.png")
DEADLINE = 600


def _candidates(path: Path):
    """(line number, text) of every code line or inline code span in a Markdown file. An
    inline span of two words (`flowlight render`) names a command in prose; it is not
    one to run."""
    fenced = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced or line.startswith("    "):
            yield number, line.strip()
        for span in re.findall(r"`([^`]+)`", line):
            if len(span.split()) > 2:
                yield number, span.strip()


def _is_synopsis(command: str) -> bool:
    if any(mark in command for mark in ("[", "|", "...", "…", "<", ">")):
        return True
    return any(re.search(r"[A-Z]{2,}", token) or re.fullmatch(r"[A-Z]", token) for token in command.split() if not token.startswith("--"))


def doc_commands() -> list:
    found = {}
    for path in DOCS:
        for number, text in _candidates(path):
            text = text.removeprefix("$ ")
            if not text.startswith(tuple(p + " " for p in PROGRAMS)):
                continue
            command = re.split(r"\s{2,}#|\s#\s", text)[0].strip()  # a trailing comment
            if _is_synopsis(command):
                continue
            found.setdefault(_same_run(command), (command, f"{path.relative_to(ROOT)}:{number}"))
    return [pytest.param(command, id=where) for command, where in found.values()]


def _same_run(command: str) -> str:
    """What makes two commands the same run: the words, with the program's path
    (``flowlight`` or ``.venv/bin/flowlight``) and the folder ``--out`` names left out.
    The README, the teachers' guide and study.md each give ``flowlight study --out DIR``
    with their own DIR, the longest command here: it runs once."""
    words = shlex.split(command)
    words[0] = "flowlight"
    for i, word in enumerate(words[:-1]):
        if word == "--out" and not Path(words[i + 1]).suffix:  # a folder, not a file
            words[i + 1] = "DIR"
    return " ".join(words)


COMMANDS = doc_commands()


def test_the_docs_give_commands():
    # the extraction itself: the README's own commands are among them
    commands = [p.values[0] for p in COMMANDS]
    assert len(commands) >= 10
    assert any(c.startswith(".venv/bin/flowlight run builtin:room") for c in commands)
    assert ".venv/bin/flowlight paint room" in commands


def test_the_teachers_guide_never_overwrites_the_projects_report():
    text = (ROOT / "docs" / "teachers.md").read_text(encoding="utf-8")
    assert not re.search(r"flowlight study[^`\n]*--out docs\b", text)


@pytest.fixture(scope="module")
def display():
    proc = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "1280x800x24", "-nolisten", "tcp"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    number = proc.stdout.readline().decode().strip()
    assert number.isdigit(), "Xvfb did not start"
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=30)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    from flowlight.io.images import write_image

    folder = tmp_path_factory.mktemp("docs-commands")
    for name in ("docs", "benchmarks"):
        shutil.copytree(ROOT / name, folder / name)
    painting = np.ones((24, 48, 3), np.float32)
    painting[:, 24] = 0.0  # a wall
    painting[4:20, 24] = 1.0  # with a door
    painting[12, 8] = (1.0, 0.6, 0.2)  # a warm lamp
    for name in PAINTINGS:
        write_image(folder / name, painting)
    return folder


@pytest.mark.parametrize("command", COMMANDS)
def test_doc_command_runs_as_written(command, scratch, display, tmp_path):
    words = shlex.split(command)
    env = dict(os.environ, FLOWLIGHT_QUICK="1", FLOWLIGHT_STATE_DIR=str(tmp_path), DISPLAY=display)
    done = subprocess.run([sys.executable, "-m", "flowlight", *words[1:]], cwd=scratch, env=env, capture_output=True, text=True, timeout=DEADLINE)
    assert done.returncode == 0, f"{command}\nexit {done.returncode}\n{done.stderr[-3000:]}"
