"""Scenes: validation, built-ins, painted legend, slices, scene files and light files."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from flowlight import FlowlightError, Scene, builtin_scene, load_light, load_scene, save_light, save_scene
from flowlight.model.atlas import from_atlas, to_atlas
from flowlight.io.builtins import BUILTINS
from flowlight.io.images import read_image, srgb_decode, write_image
from flowlight.io.scenefiles import read_scene_file
from scenes_for_tests import random_scene


# ----------------------------------------------------------------------------- validation
def grid(shape=(3, 4), value=1.0):
    return np.full(shape, value, np.float32)


@pytest.mark.parametrize(
    "fields,message",
    [
        (dict(transmittance=grid(), emission=np.zeros((3, 5, 1))), r"emission: shape \(3, 5, 1\) does not match the grid"),
        (dict(transmittance=np.ones(5), emission=np.zeros((5, 1))), "transmittance: a scene's grid is 2D"),
        (dict(transmittance=grid().copy(), emission=np.zeros((3, 4, 1))), None),
    ],
    ids=["emission-shape", "1d-grid", "valid"],
)
def test_shapes(fields, message):
    if message is None:
        Scene(**fields)
    else:
        with pytest.raises(FlowlightError, match=message):
            Scene(**fields)


def with_bad(value, where=(1, 2)):
    arr = grid()
    arr[where] = value
    return arr


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda: Scene(transmittance=with_bad(np.nan), emission=np.zeros((3, 4, 1))), r"transmittance: NaN at cell \(y=1, x=2\)"),
        (lambda: Scene(transmittance=with_bad(np.inf), emission=np.zeros((3, 4, 1))), r"transmittance: Inf at cell \(y=1, x=2\)"),
        (lambda: Scene(transmittance=with_bad(1.5), emission=np.zeros((3, 4, 1))), r"transmittance: 1.5 at cell \(y=1, x=2\) is not in \[0, 1\]"),
        (lambda: Scene(transmittance=with_bad(-0.1), emission=np.zeros((3, 4, 1))), r"transmittance: -0.1 at cell \(y=1, x=2\)"),
        (lambda: Scene(transmittance=grid(), emission=-np.ones((3, 4, 1))), r"emission: -1 at cell \(y=0, x=0\) component 0 is not >= 0"),
        (lambda: Scene(transmittance=grid(), emission=np.full((3, 4, 1), np.nan)), r"emission: NaN at cell \(y=0, x=0\)"),
        (lambda: Scene(transmittance=grid(), emission=np.full((3, 4, 1), 1e300)), "beyond float32's range"),
        (lambda: Scene(transmittance=grid(), emission=np.zeros((3, 4, 1)), axis_transmittance=np.full((3, 4, 2), 2.0)), "axis_transmittance: 2 at cell"),
        (lambda: Scene(transmittance=grid().astype(bool), emission=np.zeros((3, 4, 1))), "transmittance: dtype bool"),
        (lambda: Scene(transmittance=grid(), emitter_cells=[[0, 9]], emitter_colours=[[1.0]]), r"emitter_cells: emitter 0 at \(0, 9\) is outside the grid"),
        (lambda: Scene(transmittance=grid(), emitter_cells=[[0, 1], [0, 1]], emitter_colours=[[1.0], [2.0]]), "listed twice"),
        (lambda: Scene(transmittance=grid(), emitter_cells=[[0, 1]], emitter_colours=[[-1.0]]), "emitter 0 channel 0 is -1"),
        (lambda: Scene(transmittance=grid()), "emission: missing"),
    ],
    ids=["nan", "inf", "above-1", "below-0", "negative-emission", "nan-emission", "huge", "axis", "bool", "outside", "twice", "negative-sparse", "missing"],
)
def test_bad_values_name_the_field_and_cell(make, message):
    with pytest.raises(FlowlightError, match=message):
        make()


def test_scene_arrays_are_read_only_copies():
    t = grid()
    scene = Scene(transmittance=t, emission=np.zeros((3, 4, 1)))
    t[0, 0] = 0.0
    assert scene.transmittance[0, 0] == 1.0
    with pytest.raises(ValueError):
        scene.transmittance[0, 0] = 0.5


@pytest.mark.parametrize("name", list(BUILTINS))
def test_builtins(name):
    scene = builtin_scene(name)
    assert scene.name == name
    assert (scene.emitter_count > 0) == (name != "cornell-bounce")  # that one is lit by direct lights
    assert scene.dims == (2 if name in ("room", "maze") else 3)


def test_cornell_has_red_and_green_lights_in_opposite_walls_and_a_white_one():
    scene = builtin_scene("cornell")
    e = scene.dense_emission()
    t = scene.transmittance
    red = (e[..., 0] > 10 * e[..., 1])
    green = (e[..., 1] > 10 * e[..., 0])
    white = (e[..., 0] > 0) & (e[..., 0] == e[..., 1]) & (e[..., 1] == e[..., 2])
    assert red.any() and green.any() and white.any()
    assert (t[red] == 0).all() and (t[green] == 0).all()  # set in the walls
    assert set(np.nonzero(red)[2]) == {0} and set(np.nonzero(green)[2]) == {scene.shape[2] - 1}
    assert (t[white] == 1).all()


# ----------------------------------------------------------------------------- painted
def paint(path, pixels):
    write_image(path, np.asarray(pixels, np.uint8))


def test_painted_legend(tmp_path):
    px = np.zeros((2, 3, 4), np.uint8)
    px[0, 0] = (0, 0, 0, 255)  # black: solid
    px[0, 1] = (128, 128, 128, 255)  # grey: half-open, as stored
    px[0, 2] = (255, 255, 255, 255)  # white: open
    px[1, 0] = (255, 0, 0, 255)  # red: an emitter
    px[1, 1] = (0, 0, 0, 0)  # transparent: open
    px[1, 2] = (129, 128, 127, 255)  # within the grey tolerance
    paint(tmp_path / "p.png", px)
    scene = load_scene(tmp_path / "p.png", intensity=10.0)
    t = scene.transmittance
    assert t.tolist() == [[0.0, np.float32(128 / 255), 1.0], [1.0, 1.0, np.float32(128 / 255)]]
    e = scene.dense_emission()
    assert scene.channels == 3
    np.testing.assert_allclose(e[1, 0], [10.0, 0.0, 0.0], rtol=1e-6)
    assert e[0].max() == 0 and e[1, 1:].max() == 0
    orange = np.array([255, 128, 0]) / 255.0
    paint(tmp_path / "o.png", np.array([[[255, 128, 0]]], np.uint8))
    # without an intensity, the one default (flowlight run's and flowlight paint's)
    np.testing.assert_allclose(load_scene(tmp_path / "o.png").dense_emission()[0, 0], srgb_decode(orange) * 100, rtol=1e-6)


def test_grey_painting_has_one_channel(tmp_path):
    paint(tmp_path / "g.png", np.array([[0, 255, 64]], np.uint8)[..., None])
    scene = load_scene(tmp_path / "g.png")
    assert scene.channels == 1 and scene.transmittance.tolist() == [[0.0, 1.0, np.float32(64 / 255)]]


def test_slices_from_a_folder_and_a_multipage_tiff(tmp_path):
    import OpenImageIO as oiio

    folder = tmp_path / "slices"
    folder.mkdir()
    pages = []
    for z in range(3):
        px = np.full((4, 5, 3), 255, np.uint8)
        px[z, :] = 0
        if z == 1:
            px[2, 2] = (0, 255, 0)
        paint(folder / f"slice{z:02d}.png", px)
        pages.append(px)
    scene = load_scene(folder, intensity=2.0)
    assert scene.shape == (3, 4, 5) and scene.channels == 3
    assert (scene.transmittance[1, 1] == 0).all() and scene.dense_emission()[1, 2, 2, 1] == 2.0
    tiff = tmp_path / "stack.tif"
    out = oiio.ImageOutput.create(str(tiff))
    specs = [oiio.ImageSpec(5, 4, 3, "uint8") for _ in pages]
    assert out.open(str(tiff), specs)
    for i, px in enumerate(pages):
        if i:
            assert out.open(str(tiff), specs[i], "AppendSubimage")
        assert out.write_image(px)
    out.close()
    assert load_scene(tiff, intensity=2.0).same_as(scene)


# ----------------------------------------------------------------------------- files
@pytest.mark.parametrize("shape", [(7, 9), (3, 4, 5)], ids=["2d", "3d"])
@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
@pytest.mark.parametrize("axis", [False, True], ids=["plain", "axis"])
def test_scene_file_round_trip(tmp_path, shape, sparse, axis):
    scene = random_scene(np.random.default_rng(1), shape, channels=3, axis=axis, sparse=sparse)
    scene = scene.replace(name="round trip")
    save_scene(tmp_path / "s.npz", scene)
    back = load_scene(tmp_path / "s.npz")
    assert back.same_as(scene) and back.is_sparse == scene.is_sparse and back.name == "round trip"
    for field in ("transmittance", "emission", "axis_transmittance", "emitter_cells", "emitter_colours"):
        a, b = getattr(scene, field), getattr(back, field)
        assert (a is None and b is None) or (a.dtype == b.dtype and np.array_equal(a, b))


def test_scene_file_with_nan_is_refused_naming_the_cell(tmp_path):
    t = np.ones((3, 3), np.float32)
    t[2, 1] = np.nan
    np.savez(tmp_path / "nan.npz", format=np.array("flowlight-scene"), version=np.array(1), transmittance=t, emission=np.zeros((3, 3, 1), np.float32))
    with pytest.raises(FlowlightError, match=r"nan.npz: transmittance: NaN at cell \(y=2, x=1\)"):
        read_scene_file(tmp_path / "nan.npz")


def test_scene_file_with_objects_is_refused_without_unpickling(tmp_path):
    np.savez(tmp_path / "obj.npz", format=np.array("flowlight-scene"), transmittance=np.array([object()], dtype=object))
    with pytest.raises(FlowlightError, match="Python objects"):
        read_scene_file(tmp_path / "obj.npz")


def test_light_files_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    for shape in ((6, 8, 3), (5, 4, 3, 1), (7, 2, 3, 3)):
        light = (rng.random(shape) * 1e4).astype(np.float32)
        save_light(tmp_path / "l.exr", light)
        assert np.array_equal(load_light(tmp_path / "l.exr"), light)
        save_light(tmp_path / "l.npy", light)
        back = np.load(tmp_path / "l.npy")
        assert back.dtype == light.dtype and np.array_equal(back, light)


def test_exr_of_a_volume_is_the_atlas(tmp_path):
    volume = np.arange(5 * 2 * 3, dtype=np.float32).reshape(5, 2, 3, 1)
    save_light(tmp_path / "v.exr", volume)
    atlas = read_image(tmp_path / "v.exr")
    assert atlas.shape == (2 * 2, 3 * 3, 1)  # 5 slices in 3 columns: 2 tile rows of height 2
    for z in range(5):
        r, c = divmod(z, 3)
        assert np.array_equal(atlas[r * 2 : r * 2 + 2, c * 3 : c * 3 + 3], volume[z])
    assert np.array_equal(from_atlas(to_atlas(volume), volume.shape[:3]), volume)


def png_header_only(path, width, height):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))


def test_absurd_image_size_is_refused_before_reading(tmp_path, monkeypatch):
    import flowlight.io.images

    paint(tmp_path / "big.png", np.full((600, 600, 3), 255, np.uint8))
    monkeypatch.setattr(flowlight.io.images, "available_memory", lambda: 2**20)  # a 1 MiB machine
    with pytest.raises(FlowlightError, match="600x600 image with 3 channels is too large for this machine's memory"):
        load_scene(tmp_path / "big.png")
    monkeypatch.undo()
    png_header_only(tmp_path / "huge.png", 200_000, 200_000)  # OpenImageIO's limit refuses it
    with pytest.raises(FlowlightError, match="huge.png: cannot read as an image .*exceeds"):
        load_scene(tmp_path / "huge.png")


def test_truncated_image_is_refused(tmp_path):
    paint(tmp_path / "ok.png", np.full((64, 64, 3), 200, np.uint8))
    data = (tmp_path / "ok.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(FlowlightError, match="cut.png"):
        load_scene(tmp_path / "cut.png")


def test_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "light.npy"
    target.write_bytes(b"old")

    def broken_save(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "save", broken_save)
    with pytest.raises(FlowlightError, match="light.npy: disk full"):
        save_light(target, np.zeros((2, 2, 1), np.float32))
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["light.npy"]
