"""Paintings as a teacher and a newcomer meet them: a lossy painting is refused with the
reason and the way out, lossless ones load, one default intensity for paintings and a
word where an option does nothing, and a painting keeps its intensity."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from flowlight.io.images import read_image, write_image
from flowlight.model.errors import FlowlightError
from helpers import flowlight

ROOT = Path(__file__).resolve().parent.parent


def one_line(done) -> str:
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    return lines[0]


def painted_room() -> np.ndarray:
    """Two rooms, a door, a warm and a cool lamp: 2 emitters, 142 wall cells."""
    px = np.full((24, 40, 3), 255, np.uint8)
    px[0] = px[-1] = 0
    px[:, 0] = px[:, -1] = 0
    px[:, 20] = 0
    px[10:14, 20] = 255
    px[5, 5] = (255, 200, 120)
    px[18, 30] = (120, 160, 255)
    return px


# --------------------------------------------------------------------------- lossy input
@pytest.fixture
def jpeg_painting(tmp_path):
    path = tmp_path / "room.jpg"
    write_image(path, painted_room())  # a real JPEG, through OpenImageIO
    assert not np.array_equal(np.round(read_image(path) * 255).astype(np.uint8), painted_room())  # it is lossy
    return path


def test_a_jpeg_painting_is_refused_with_the_reason_and_the_way_out(jpeg_painting, tmp_path):
    done = flowlight("run", jpeg_painting, "--iterations", 5, "--out", tmp_path / "light.npy")
    assert done.returncode == 2, done.stdout
    line = one_line(done)
    assert line.startswith(f"flowlight: error: {jpeg_painting}: ")
    assert "JPEG" in line and "lossy" in line  # what it is
    assert "exact colours" in line  # why: the legend
    assert "PNG" in line  # what to do
    assert not (tmp_path / "light.npy").exists()
    from flowlight import load_scene

    with pytest.raises(FlowlightError, match="lossy"):
        load_scene(jpeg_painting)


def test_a_jpeg_refused_whatever_its_name_and_as_a_slice(jpeg_painting, tmp_path):
    from flowlight import load_scene

    disguised = tmp_path / "disguised.png"
    shutil.copy(jpeg_painting, disguised)
    with pytest.raises(FlowlightError, match="lossy"):
        load_scene(disguised)
    slices = tmp_path / "slices"
    slices.mkdir()
    write_image(slices / "0.png", painted_room())
    shutil.copy(jpeg_painting, slices / "1.jpg")
    done = flowlight("run", slices, "--iterations", 5)
    assert done.returncode == 2
    assert "1.jpg" in one_line(done) and "lossy" in done.stderr


def test_lossless_paintings_still_load(tmp_path):
    from flowlight import load_scene

    for name in ("room.png", "room.tif"):
        write_image(tmp_path / name, painted_room())
        assert load_scene(tmp_path / name).emitter_count == 2


def test_the_scenes_page_does_not_offer_jpeg_as_a_painting():
    paragraphs = (ROOT / "docs" / "scenes.md").read_text().split("\n\n")
    inputs = [p for p in paragraphs if "is a 2D scene" in p]
    assert inputs and not any("JPEG" in p for p in inputs), inputs
    assert any("JPEG" in p and "refused" in p for p in paragraphs)


@pytest.mark.parametrize("kind", ["webp", "exr-dwaa"])
def test_other_lossy_files_are_named(tmp_path, kind):
    import OpenImageIO as oiio

    from flowlight.io.scenefiles import lossy_format

    pixels = painted_room().astype(np.float32) / 255
    buf = oiio.ImageBuf(pixels)
    path = tmp_path / ("room.webp" if kind == "webp" else "room.exr")
    if kind == "exr-dwaa":
        buf.specmod().attribute("compression", "dwaa")
    assert buf.write(str(path))
    assert lossy_format(path) == ("a lossy WebP" if kind == "webp" else "an OpenEXR file with DWAA compression")
    lossless = tmp_path / "lossless.exr"
    assert oiio.ImageBuf(pixels).write(str(lossless))
    assert lossy_format(lossless) == ""


# --------------------------------------------------------------------------- defaults and warnings
@pytest.fixture
def png_painting(tmp_path):
    path = tmp_path / "room.png"
    write_image(path, painted_room())
    return path


def test_run_and_paint_share_one_default_intensity(png_painting, tmp_path):
    from flowlight import load_scene
    from flowlight.apps.paint.model import DEFAULT_INTENSITY as PAINT_DEFAULT
    from flowlight.io.scenefiles import DEFAULT_INTENSITY

    assert DEFAULT_INTENSITY == PAINT_DEFAULT == 100.0
    done = flowlight("run", png_painting, "--iterations", 1, "--out", tmp_path / "light.npy")
    assert done.returncode == 0 and done.stderr == "", done.stderr
    light = np.load(tmp_path / "light.npy")  # one iteration from dark: the emission itself
    assert np.array_equal(light, load_scene(png_painting, intensity=100).dense_emission())
    assert np.array_equal(light, load_scene(png_painting).dense_emission())  # the API's default too
    helped = flowlight("run", "--help").stdout
    assert "default 100" in " ".join(helped.split())


@pytest.mark.parametrize("kind", ["builtin", "scene-file"])
def test_intensity_where_it_does_nothing_is_warned(tmp_path, kind):
    import flowlight as fl

    source = "builtin:maze"
    if kind == "scene-file":
        source = tmp_path / "maze.npz"
        fl.save_scene(source, fl.builtin_scene("maze"))
    done = flowlight("run", source, "--iterations", 3, "--intensity", 5)
    assert done.returncode == 0
    line = one_line(done)
    assert line.startswith("flowlight: warning: --intensity has no effect on ")
    assert "painted" in line
    quiet = flowlight("run", source, "--iterations", 3)
    assert quiet.stderr == ""


@pytest.mark.parametrize("how", ["intensity-0", "no-lamps"])
def test_a_scene_with_no_light_says_so(tmp_path, png_painting, how):
    source, extra = png_painting, ["--intensity", 0]
    if how == "no-lamps":
        px = painted_room()
        px[5, 5] = px[18, 30] = 255
        source, extra = tmp_path / "dark.png", []
        write_image(source, px)
    done = flowlight("run", source, "--tolerance", "1e-3", *extra)
    assert done.returncode == 0, done.stderr
    assert "this scene has no light" in done.stdout
    assert "fixed point" not in done.stdout



def test_run_takes_the_intensity_a_painting_keeps(tmp_path):
    # the paint demo saves its intensity in the PNG; run uses it unless --intensity is given
    from flowlight.apps.paint.model import Painting
    from flowlight.cli import main

    painting = Painting.blank((12, 16), intensity=7.0)
    painting.paint_segment((4, 6), (4, 6), 0.5, (255, 200, 120))
    painting.end_stroke()
    painting.save(tmp_path / "kept.png")
    for extra, scale in (([], 7.0), (["--intensity", "2"], 2.0)):
        assert main(["run", str(tmp_path / "kept.png"), "--iterations", "1", "--out", str(tmp_path / "l.npy"), *extra]) == 0
        assert np.load(tmp_path / "l.npy").max() == pytest.approx(scale * float(np.max(painting.scene().dense_emission() / painting.intensity)), rel=1e-6)
