"""Every command the README and docs/*.md give works as written, and writes what it says.

The commands are the lines (in code blocks, indented blocks or inline code) that start
with ``flowlight`` or ``.venv/bin/flowlight`` (docs/reliability.md's, bad input on
purpose, are tests/test_refusals.py's); a synopsis (``[options]``, ``SCENE``,
``FILE.png|FILE.exr``, ``...``) is not a command and is left out. Each runs in a
scratch folder holding copies of docs/ and benchmarks/ (so a command that rewrites a
doc's section or reads a committed JSON finds them, and the real ones are never
touched) and a small painting under the names the docs use, in its quick form
(:func:`quick_form`: the shortest form of each command, so that a long measurement or a
window still runs its real code path in seconds; the window scripts' copies there wait
at most :data:`QUICK_WAIT` frames, every action still played) and, for the windows, a
private Xvfb.
A command that fails, fails its test, named by file and line; so does one that does not
write each file it names (``--out``, ``--png``, ``--json``, ``--screenshot``, ``--doc``,
and the defaults of those it leaves out) as an image, array, JSON or page of its kind,
or that writes anything else in the folder.
"""

from __future__ import annotations

import json
import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import QUICK_STUDY, SLOW
from flowlight.io.markdown import code_lines
from helpers import flowlight

ROOT = Path(__file__).resolve().parents[1]
# docs/reliability.md gives bad input on purpose (tests/test_refusals.py runs it)
DOCS = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "reliability.md")]
PROGRAMS = ("flowlight", ".venv/bin/flowlight")
PAINTINGS = ("my-painting.png", "painting.png")
DEADLINE = 600
SCREEN = (1280, 800)
"""The private Xvfb's size for the windows among the commands (the ``display`` fixture,
tests/display.py)."""
QUICK_WAIT = 2
"""The longest ``wait`` (frames) of a window script in the scratch copy of docs/: the
docs' scripts (``docs/view-docshot.json`` ...) wait 25 to 40 frames for the light to
settle before their screenshot, about 5 CPU-s a window on llvmpipe, where the command
proves the same with 2; FLOWLIGHT_SLOW=1 plays them as written."""


def _is_synopsis(command: str) -> bool:
    if any(mark in command for mark in ("[", "|", "...", "…", "<", ">")):
        return True
    return any(re.search(r"[A-Z]{2,}", token) or re.fullmatch(r"[A-Z]", token) for token in command.split() if not token.startswith("--"))


def doc_commands() -> list:
    found = {}
    for path in DOCS:
        for number, text in code_lines(path, min_words=3):  # two words name a command in prose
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
def scratch(tmp_path_factory):
    from flowlight.io.images import write_image

    folder = tmp_path_factory.mktemp("docs-commands")
    for name in ("docs", "benchmarks"):
        shutil.copytree(ROOT / name, folder / name)
    if not SLOW:
        for path in (folder / "docs").glob("*.json"):
            quicken_script(path)
    painting = np.ones((24, 48, 3), np.float32)
    painting[:, 24] = 0.0  # a wall
    painting[4:20, 24] = 1.0  # with a door
    painting[12, 8] = (1.0, 0.6, 0.2)  # a warm lamp
    for name in PAINTINGS:
        write_image(folder / name, painting)
    return folder


def quicken_script(path: Path) -> bool:
    """Cap every ``wait`` of the window script at ``path`` at :data:`QUICK_WAIT` frames,
    in place; False (the file untouched) if it is not a script (a JSON list of actions
    with a wait among them)."""
    script = json.loads(path.read_text(encoding="utf-8"))
    if not (isinstance(script, list) and script and all(isinstance(a, dict) for a in script)
            and any("wait" in a for a in script)):
        return False
    quick = [dict(a, wait=min(a["wait"], QUICK_WAIT)) if "wait" in a else a for a in script]
    path.write_text(json.dumps(quick), encoding="utf-8")
    return True


def _option(words: list[str], name: str) -> str | None:
    """The value of ``--name VALUE`` or ``--name=VALUE`` in a command's words."""
    for i, word in enumerate(words):
        if word == name and i + 1 < len(words):
            return words[i + 1]
        if word.startswith(name + "="):
            return word.split("=", 1)[1]
    return None


def _without(words: list[str], name: str) -> list[str]:
    """The words less ``--name VALUE`` (or ``--name=VALUE``)."""
    out, skip = [], False
    for i, word in enumerate(words):
        if skip:
            skip = False
        elif word == name:
            skip = True
        elif not word.startswith(name + "="):
            out.append(word)
    return out


BENCH_CELLS = (("--kernels", "4,6"), ("--channels", "1"))
"""A benchmark's cells in the quick form (unless the command names its own): a kernel
of each dimension in grey at both storages, tests/test_bench.py's selection, so that
PoCL has compiled their kernels already; ``bench --quick`` as written compiles 16 (12
CPU-s cold) for cells that time the same code path. FLOWLIGHT_SLOW=1 runs every cell."""


def quick_form(words: list[str], slow: bool = SLOW) -> list[str]:
    """The command's shortest form, which runs the same code path in seconds: a study on
    its tiny grids; a benchmark (not one that renders a JSON already written) at its quick
    sizes, once, on :data:`BENCH_CELLS` (every cell where ``slow``); a window for 3 frames
    (unless the command says how many); a render of at most 64 pixels a side."""
    command, words = words[1], list(words)
    if command == "study" and "--quick" not in words:
        words.append("--quick")
    if command == "bench" and _option(words, "--from-json") is None:
        words = _without(_without(words, "--sizes"), "--rounds")
        words += [] if "--quick" in words else ["--quick"]
        for name, value in () if slow else BENCH_CELLS:
            words += [] if _option(words, name) is not None else [name, value]
    if command in ("paint", "view") and _option(words, "--frames") is None:
        words += ["--frames", "3"]
    if command == "render":
        size = _option(words, "--size")
        small = "64x64" if size is None else "x".join(str(min(int(v), 64)) for v in size.split("x"))
        words = _without(words, "--size") + ["--size", small]
    return words


DEFAULT_OUTPUTS = {"render": "render.png", "study": "study-report", "bench": "flowlight-bench.json"}
"""What a command writes where it names no file (its --help says so)."""


def outputs(words: list[str]) -> list[str]:
    """The files (or folders) a command says it writes: each output option's, else the
    command's default; ``--doc`` rewrites a section of a page that is there already."""
    command = words[1]
    named = [v for v in map(lambda o: _option(words, o), ("--out", "--png", "--json", "--screenshot", "--doc")) if v]
    if command == "bench" and _option(words, "--from-json") is not None:
        return named  # renders the JSON it is given, writes no new one
    if command in DEFAULT_OUTPUTS and not {"render": "--out", "study": "--out", "bench": "--json"}[command] in words:
        named.append(DEFAULT_OUTPUTS[command])
    return named


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """(size, modification time) of every file under ``folder``, by relative path."""
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()}


def check_kind(path: Path) -> None:
    """A written file holds what its name says: a readable image, a finite array, JSON,
    a page of text; a folder holds such files."""
    from flowlight.io.images import read_image

    if path.is_dir():
        files = [p for p in path.rglob("*") if p.is_file()]
        assert files, f"{path.name}: an empty folder"
        for file in files:
            check_kind(file)
        return
    assert path.stat().st_size > 0, f"{path.name}: empty"
    suffix = path.suffix.lower()
    if suffix in (".png", ".exr", ".gif", ".jpg", ".tif"):
        pixels = read_image(path)
        assert pixels.ndim == 3 and pixels.shape[0] > 0 and pixels.shape[1] > 0 and pixels.shape[2] in (1, 3, 4), (path.name, pixels.shape)
        assert np.isfinite(pixels).all(), f"{path.name}: non-finite pixels"
    elif suffix == ".npy":
        assert np.isfinite(np.load(path, allow_pickle=False)).all(), f"{path.name}: non-finite values"
    elif suffix == ".json":
        assert json.loads(path.read_text(encoding="utf-8")), f"{path.name}: empty JSON"
    elif suffix in (".md", ".html", ".txt", ".csv", ".svg"):
        assert path.read_text(encoding="utf-8").strip(), f"{path.name}: no text"


@pytest.mark.parametrize("command", COMMANDS)
def test_doc_command_runs_as_written(command, scratch, display, tmp_path, request):
    words = quick_form(shlex.split(command))
    said = outputs(words)
    if tuple(words[1:]) == QUICK_STUDY[1:]:  # the session's quick study (conftest.py), run once
        scratch, done = request.getfixturevalue("quick_study_run")
        before = {}
    else:
        for name in said:  # a file left by an earlier command must not pass for this one's
            target = scratch / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists() and _option(words, "--doc") != name:
                target.unlink()
        before = snapshot(scratch)
        done = flowlight(*words[1:], cwd=scratch, env={"FLOWLIGHT_STATE_DIR": str(tmp_path), "DISPLAY": display}, timeout=DEADLINE)
    assert done.returncode == 0, f"{shlex.join(words)}\nexit {done.returncode}\n{done.stderr[-3000:]}"
    after = snapshot(scratch)
    written = {name for name, stat in after.items() if before.get(name) != stat}
    for name in said:
        target = scratch / name
        assert target.exists(), f"{command}: wrote no {name}"
        if name == _option(words, "--doc"):  # a page's section, rewritten only where it changes, as the command says
            assert (name in written and f"rendered {name} " in done.stdout) or (
                name not in written and f"unchanged: {name} " in done.stdout), f"{command}: {name}\n{done.stdout[-2000:]}"
        elif target.is_file():
            assert name in written, f"{command}: left {name} as it was"
        check_kind(target)
    unasked = {name for name in written if not any(name == s or name.startswith(s.rstrip("/") + "/") for s in said)}
    assert not unasked, f"{command}: wrote {sorted(unasked)} as well"


def test_quick_forms():
    quick = lambda line: shlex.join(quick_form(shlex.split(line)))  # noqa: E731
    assert quick("flowlight study --out report") == "flowlight study --out report --quick" == shlex.join(QUICK_STUDY)
    assert quick("flowlight bench --sizes 2d-1024,3d-128 --rounds 3 --json b.json") == (
        "flowlight bench --json b.json --quick" + ("" if SLOW else " --kernels 4,6 --channels 1"))
    whole = lambda line: shlex.join(quick_form(shlex.split(line), slow=True))  # noqa: E731
    assert whole("flowlight bench --sizes 2d-1024,3d-128 --rounds 3 --json b.json") == "flowlight bench --json b.json --quick"
    assert quick_form(shlex.split("flowlight bench --quick --channels 3"), slow=False) == shlex.split(
        "flowlight bench --quick --channels 3 --kernels 4,6")  # a command's own cells are kept
    assert quick("flowlight bench --from-json b.json --doc d.md") == "flowlight bench --from-json b.json --doc d.md"
    assert quick("flowlight paint room") == "flowlight paint room --frames 3"
    assert quick("flowlight view --frames 9") == "flowlight view --frames 9"
    assert quick("flowlight render builtin:cornell --size 512x40") == "flowlight render builtin:cornell --size 64x40"
    assert quick("flowlight render builtin:cornell") == "flowlight render builtin:cornell --size 64x64"
    assert quick("flowlight run builtin:room --png r.png") == "flowlight run builtin:room --png r.png"
    assert outputs(shlex.split("flowlight render builtin:cornell --mode pixel")) == ["render.png"]
    assert outputs(shlex.split("flowlight run x.png --out l.exr --png l.png")) == ["l.exr", "l.png"]
    assert outputs(shlex.split("flowlight bench --quick")) == ["flowlight-bench.json"]


def test_quick_scripts_play_every_action_with_short_waits(tmp_path):
    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"set": {"paused": False}}, {"wait": 40}, {"key": "m"}, {"wait": 1}]))
    assert quicken_script(script)
    assert json.loads(script.read_text()) == [{"set": {"paused": False}}, {"wait": QUICK_WAIT}, {"key": "m"}, {"wait": 1}]
    results = tmp_path / "results.json"
    results.write_text(json.dumps({"rows": [{"wait": 40}]}))
    assert not quicken_script(results) and json.loads(results.read_text()) == {"rows": [{"wait": 40}]}
    used = {_option(shlex.split(p.values[0]), "--script") for p in COMMANDS} - {None}
    assert used
    for name in used:  # every script the docs' commands play is one the scratch copy quickens
        assert name.startswith("docs/") and name.count("/") == 1, name
        copy = tmp_path / Path(name).name
        shutil.copy(ROOT / name, copy)
        assert quicken_script(copy), name
