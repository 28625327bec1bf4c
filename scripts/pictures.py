"""Every picture in the README and docs/ made again by the command its caption or text
gives (issue 25, item 2): the one way the committed images are made.

    .venv/bin/python scripts/pictures.py                  # every picture, into docs/images/
    .venv/bin/python scripts/pictures.py room.png view.png  # some of them
    .venv/bin/python scripts/pictures.py --list           # each picture and its command(s)

A picture is an image a Markdown file of README.md and docs/*.md shows
(``![...](path)``) from ``docs/images/``; its command is the command line in those
files (a code line, an indented line or inline code, starting with ``flowlight`` or
``python -m flowlight``) whose output (``--out``, ``--png`` or ``--screenshot``) is that
image. Every picture must have at least one, and every file in ``docs/images/`` must be
a picture: :func:`pictures` refuses either gap, naming it. Each command runs as written
in a scratch folder holding a copy of ``docs/`` (so a command that rewrites a doc's
section, as ``--doc`` does, rewrites the copy), with a private Xvfb for the windows when
there is no ``DISPLAY``; then the image it wrote replaces the committed one.

:func:`close` is what tests/test_captions.py holds each command's image to against the
committed one: the same size, and a mean absolute difference of at most
:data:`CLOSE_MEAN` levels (of 255) over every pixel and channel (a window's frame rate
and timings in its text are all that should differ).
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMAGES = "docs/images"
OUTPUTS = ("--out", "--png", "--screenshot")
FOLDERS = ("--atlas-dir",)
PROGRAMS = {"flowlight": ["-m", "flowlight"], ".venv/bin/flowlight": ["-m", "flowlight"]}
CLOSE_MEAN = 3.0
"""The most mean absolute difference, in 8-bit levels, of a close picture."""
SCREEN = (1920, 1080)
"""The private Xvfb's size for the windows' pictures (larger than any window's --size)."""
DEADLINE = 600


@dataclass(frozen=True)
class Picture:
    path: str
    """The image, relative to the repository's root (``docs/images/room.png``)."""
    commands: tuple
    """Each command that writes it, as ``(words, "file:line")``, words as shlex splits them."""

    @property
    def name(self) -> str:
        return Path(self.path).name


def markdown_files(root: Path = ROOT) -> list[Path]:
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def program_words(words: list[str]) -> list[str] | None:
    """The interpreter's arguments for a doc's command (``flowlight ...``, ``python -m
    flowlight...``), None for a line that is no flowlight command."""
    if not words:
        return None
    if words[0] in PROGRAMS:
        return PROGRAMS[words[0]] + words[1:]
    if words[0] in ("python", "python3", ".venv/bin/python") and len(words) > 2 and words[1] == "-m" and words[2].startswith("flowlight"):
        return words[1:]
    return None


def output_of(words: list[str]) -> str | None:
    for i, word in enumerate(words[:-1]):
        if word in OUTPUTS:
            return words[i + 1]
    return None


def shown_images(root: Path = ROOT) -> dict[str, str]:
    """{image path from the root: the first "file:line" that shows it} for every image
    the Markdown files show from docs/images."""
    shown = {}
    for path in markdown_files(root):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", line):
                image = os.path.normpath((path.parent / target).relative_to(root)) if not target.startswith("/") else target
                if image.startswith(IMAGES + "/"):
                    shown.setdefault(image, f"{path.relative_to(root)}:{number}")
    return shown


def pictures(root: Path = ROOT) -> list[Picture]:
    """Every picture with its commands, in the order the docs first show them; a
    picture without a command, or a file in docs/images that no doc shows, is refused."""
    from flowlight.io.markdown import code_lines

    commands: dict[str, list] = {}
    for path in markdown_files(root):
        for number, text in code_lines(path):
            try:
                words = shlex.split(text.removeprefix("$ "))
            except ValueError:
                continue
            out = output_of(words) if program_words(words) else None
            if out and out.startswith(IMAGES + "/"):
                entry = (tuple(words), f"{path.relative_to(root)}:{number}")
                if entry[0] not in [w for w, _ in commands.setdefault(out, [])]:
                    commands[out].append(entry)
    shown = shown_images(root)
    missing = [f"{image} (shown at {where})" for image, where in shown.items() if image not in commands]
    if missing:
        raise SystemExit(f"pictures: no command in the docs writes {', '.join(missing)}")
    unshown = sorted(f"{IMAGES}/{p.name}" for p in (root / IMAGES).iterdir() if f"{IMAGES}/{p.name}" not in shown)
    if unshown:
        raise SystemExit(f"pictures: no doc shows {', '.join(unshown)} (remove it, or show it with its command)")
    return [Picture(image, tuple(commands[image])) for image in shown]


def scratch_folder(root: Path = ROOT) -> Path:
    """A scratch folder with a copy of ``docs/`` (what the commands read and may rewrite)."""
    folder = Path(tempfile.mkdtemp(prefix="flowlight-pictures-"))
    shutil.copytree(root / "docs", folder / "docs")
    return folder


def windowed(words) -> bool:
    return any(w in ("paint", "view") or w.startswith("flowlight.apps.") for w in words[:3])


def run_command(words, folder: Path, env: dict | None = None) -> Path:
    """Run one doc command in ``folder`` (a :func:`scratch_folder`); the image it wrote."""
    words = list(words)
    out = folder / output_of(words)
    if out.exists():
        out.unlink()
    for i, word in enumerate(words[:-1]):
        if word in FOLDERS:  # a folder the command writes into, as make run leaves out/
            (folder / words[i + 1]).mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, FLOWLIGHT_STATE_DIR=str(folder / "state"), **(env or {}))  # a window's autosave: the scratch folder's
    done = subprocess.run([sys.executable, *program_words(words)], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=DEADLINE)
    if done.returncode != 0 or not out.is_file():
        raise SystemExit(f"pictures: {shlex.join(words)} failed ({done.returncode}): {done.stderr.strip()[-600:]}")
    return out


def read8(path) -> "np.ndarray":
    import numpy as np

    from flowlight.io.images import read_image

    return np.round(read_image(path)[..., :3] * 255).astype(np.int16)


def difference(made, committed) -> tuple[bool, float]:
    """(same size, mean absolute difference in 8-bit levels) of two images' pixels."""
    a, b = read8(made), read8(committed)
    if a.shape != b.shape:
        return False, float("inf")
    return True, float(abs(a - b).mean())


def close(made, committed) -> bool:
    same, mean = difference(made, committed)
    return same and mean <= CLOSE_MEAN


def _display_env(needed: bool):
    if not needed or os.environ.get("DISPLAY"):
        return nullcontext(None)
    from flowlight.apps.desktop import private_display

    return private_display(SCREEN, deadline=180.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help="pictures to make (file names in docs/images; default all)")
    parser.add_argument("--list", action="store_true", help="list each picture and its commands")
    args = parser.parse_args(argv)
    found = pictures()
    if args.names:
        unknown = sorted(set(args.names) - {p.name for p in found})
        if unknown:
            raise SystemExit(f"pictures: no picture {', '.join(unknown)} (pictures: {', '.join(p.name for p in found)})")
        found = [p for p in found if p.name in args.names]
    if args.list:
        for picture in found:
            print(picture.path)
            for words, where in picture.commands:
                print(f"    {shlex.join(words)}    ({where})")
        return 0
    folder = scratch_folder()
    try:
        with _display_env(any(windowed(w) for p in found for w, _ in p.commands)) as display:
            env = {"DISPLAY": display} if display else {}
            for picture in found:
                words, where = picture.commands[0]
                made = run_command(words, folder, env)
                same, mean = difference(made, ROOT / picture.path) if (ROOT / picture.path).exists() else (False, float("inf"))
                shutil.copyfile(made, ROOT / picture.path)
                print(f"{picture.path}: {shlex.join(words)} ({where}); against the one before: "
                      + (f"mean difference {mean:.2f} levels" if same else "a new size"), flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
