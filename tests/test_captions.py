"""Every picture made by its caption (issue 25, item 2): each image the README and docs/
show has a command in the docs that writes it (scripts/pictures.py, which made them
all), and that command, run as written, writes an image of the committed one's size and
a close picture (:func:`pictures.close`: a mean absolute difference of at most
``CLOSE_MEAN`` levels of 255). By default two pictures are made again (the room and the
fixed-function Cornell box, the two captions the issue found wrong); every other
command of every picture under ``FLOWLIGHT_SLOW=1``. And the README's words of the room
picture, "the far room is dim, not black", hold of the committed picture, measured."""

from __future__ import annotations

import importlib.util
import json
import shlex
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import flowlight

ROOT = Path(__file__).resolve().parents[1]
SCREEN = (1920, 1080)
"""The private Xvfb's size for the windows' pictures (tests/display.py)."""
QUICK = ("room.png", "cornell-fixed-function.png")
"""The pictures made again by default; the rest are slow."""


def _pictures_module():
    spec = importlib.util.spec_from_file_location("pictures", ROOT / "scripts" / "pictures.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["pictures"] = module  # its dataclass looks its module up
    spec.loader.exec_module(module)
    return module


pictures = _pictures_module()
PICTURES = pictures.pictures()
CASES = [pytest.param(words, picture.path, id=f"{picture.name}:{where}",
                      marks=() if picture.name in QUICK and k == 0 else pytest.mark.slow)
         for picture in PICTURES for k, (words, where) in enumerate(picture.commands)]


def test_every_picture_has_its_command():
    names = {p.name for p in PICTURES}
    assert names == {p.name for p in (ROOT / pictures.IMAGES).iterdir()}, "an image in docs/images that no doc shows"
    assert {"room.png", "paint.png", "view.png", "cornell-fixed-function.png", "cornell-bounce.png"} <= names
    for picture in PICTURES:
        for words, where in picture.commands:
            assert pictures.output_of(list(words)) == picture.path, (where, words)
    fixed = next(p for p in PICTURES if p.name == "cornell-fixed-function.png")
    assert all("--sphere" in words for words, _ in fixed.commands), "a fixed-function caption that draws no sphere"


def test_a_picture_without_a_command_is_refused(tmp_path):
    (tmp_path / "docs" / "images").mkdir(parents=True)
    (tmp_path / "docs" / "images" / "a.png").write_bytes(b"")
    (tmp_path / "README.md").write_text("![a](docs/images/a.png)\n\n    flowlight run builtin:room --png docs/images/b.png\n")
    with pytest.raises(SystemExit, match=r"no command in the docs writes docs/images/a.png \(shown at README.md:1\)"):
        pictures.pictures(tmp_path)
    (tmp_path / "README.md").write_text("no pictures\n")
    with pytest.raises(SystemExit, match="no doc shows docs/images/a.png"):
        pictures.pictures(tmp_path)


def test_the_paint_pictures_script_is_the_docs():
    """docs/paint.md gives the script behind its picture in full; the file the command
    names holds the same actions."""
    text = (ROOT / "docs" / "paint.md").read_text(encoding="utf-8")
    block = text[text.index("The script behind the picture above") :].split("```json\n", 1)[1].split("```", 1)[0]
    assert json.loads(block) == json.loads((ROOT / "docs" / "paint-docshot.json").read_text(encoding="utf-8"))


def test_the_room_picture_shows_the_far_room():
    """README: "The far room is dim, not black" (tests/test_tone.py's target, of the
    committed picture)."""
    from test_tone import FAR_MEDIAN, NEAR_SATURATED, cells_of, room_reading
    from flowlight.io.builtins import builtin_scene
    from flowlight.io.images import read_picture

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "The far room is dim, not black" in readme
    scene = builtin_scene("room")
    picture = np.round(read_picture(ROOT / "docs" / "images" / "room.png") * 255).astype(np.uint8)
    far, near = room_reading(cells_of(picture, scene.shape), scene)
    assert far >= FAR_MEDIAN and near <= NEAR_SATURATED, (far, near)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    folder = tmp_path_factory.mktemp("captions")
    shutil.copytree(ROOT / "docs", folder / "docs")
    return folder


@pytest.mark.parametrize("words, path", CASES)
def test_each_caption_makes_its_picture(request, scratch, words, path):
    words = list(words)
    made = scratch / path
    made.unlink(missing_ok=True)
    if pictures.windowed(words) or words[0] not in pictures.PROGRAMS:
        env = {"DISPLAY": request.getfixturevalue("display")} if pictures.windowed(words) else {}
        pictures.run_command(words, scratch, env)
    else:
        done = flowlight(*words[1:], cwd=scratch, env={"FLOWLIGHT_STATE_DIR": str(scratch / "state")})
        assert done.returncode == 0, f"{shlex.join(words)}: {done.stderr[-2000:]}"
    same, mean = pictures.difference(made, ROOT / path)
    assert same, f"{shlex.join(words)} writes a picture of another size than {path}'s"
    assert mean <= pictures.CLOSE_MEAN, f"{shlex.join(words)}: {mean:.2f} levels from {path} on average (at most {pictures.CLOSE_MEAN:g})"
