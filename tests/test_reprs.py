"""Scenes, simulations and light volumes show themselves in a notebook
(flowlight.model.display): an annotated picture (the preview; a 3D grid as its atlas)
and a one-line summary, through IPython's rich display protocol, drawn only when asked
and never by running the simulation."""

from __future__ import annotations

import base64
import re
import struct
import zlib

import numpy as np
import pytest
from IPython.core.formatters import DisplayFormatter

import flowlight as fl
from flowlight.io import notebook
from flowlight.io.images import read_picture
from flowlight.model import display

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) of a PNG, from its header, after checking the header's CRC."""
    assert data[:8] == PNG_SIGNATURE, "not a PNG"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    header = data[16:29]
    assert struct.unpack(">I", data[29:33])[0] == zlib.crc32(b"IHDR" + header), "the PNG header is damaged"
    return struct.unpack(">II", header[:8])


def picture_of(data: bytes, tmp_path) -> np.ndarray:
    """The picture inside an annotated PNG (its flowlight:picture box), read by OpenImageIO."""
    path = tmp_path / "shown.png"
    path.write_bytes(data)
    return read_picture(path)


@pytest.fixture(scope="module")
def room():
    return fl.builtin_scene("room")  # 96 x 48 cells: previews at 6 pixels a cell, 576 x 288


def test_a_scene_shows_its_emission_and_walls_and_a_summary(room, tmp_path):
    assert repr(room) == room.summary() == "Scene('room', 2D, 96x48 cells (x by y), 3 channels, 4 sparse emitters, 7% solid)"
    png = room._repr_png_()
    width, height = png_size(png)
    picture = picture_of(png, tmp_path)
    assert picture.shape == (48 * 6, 96 * 6, 3)  # the preview's whole-pixel enlargement to about 512 wide
    assert width == 576 and height > picture.shape[0]  # a title above, the colour bar below
    e = room.dense_emission()
    expected = fl.io.images.preview(e, room.transmittance, e, annotate=False)  # the emission as light, the walls drawn
    assert np.array_equal(np.round(picture * 255).astype(np.uint8), expected)
    lamps = np.repeat(np.repeat(e.any(axis=-1), 6, axis=0), 6, axis=1)
    assert picture[lamps].sum(axis=-1).min() > picture[~lamps].sum(axis=-1).max()  # the emitters are the brightest


def test_a_simulation_shows_its_light_now_and_never_steps(room, tmp_path, monkeypatch):
    sim = fl.Simulation(room, kernel=8)
    sim.step(40)
    light = sim.light.copy()
    monkeypatch.setattr(sim.backend, "step", lambda n: pytest.fail(f"a repr stepped the simulation {n} iterations"))
    bundle = sim._repr_mimebundle_()
    assert sim.iterations == 40 and np.array_equal(sim.light, light)  # drawn from the light as it was
    assert set(bundle) == {"text/plain", "text/html", "image/png"}
    assert bundle["text/plain"] == repr(sim) == sim.summary()
    assert bundle["text/plain"] == "Simulation(flow on numpy, 2D, 96x48 cells (x by y), kernel 8, boundary dark, float32, 40 iterations)"
    picture = picture_of(bundle["image/png"], tmp_path)
    assert picture.shape == (288, 576, 3)
    expected = fl.io.images.preview(light, room.transmittance, room.dense_emission(), annotate=False)
    assert np.array_equal(np.round(picture * 255).astype(np.uint8), expected)  # the preview of that light, pixel for pixel
    assert png_size(sim._repr_png_()) == png_size(bundle["image/png"])


def test_the_html_figure_holds_the_png_and_the_summary(room):
    sim = fl.Simulation(room, model="lpv")
    sim.step(3)
    bundle = sim._repr_mimebundle_()
    found = re.search(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', bundle["text/html"])
    assert found and base64.b64decode(found.group(1)) == bundle["image/png"]
    assert f"<figcaption><code>{sim.summary()}</code></figcaption>" in bundle["text/html"]
    assert sim.summary().startswith("Simulation(lpv on numpy, 2D, 96x48 cells") and sim.summary().endswith(", 3 iterations)")
    assert re.search(r'<img src="data:image/png;base64,', sim._repr_html_())


def test_ipython_asks_once_and_gets_text_png_and_html(room):
    """What a notebook's kernel does with the value a cell ends with: one drawing, the
    text form from _repr_pretty_."""
    drawn = []
    real = display.drawer()
    display.register_drawer(lambda picture: drawn.append(picture.title) or real(picture))
    try:
        data, _ = DisplayFormatter().format(room)
    finally:
        display.register_drawer(real)
    assert {"text/plain", "text/html", "image/png"} <= set(data) and len(drawn) == 1
    assert data["text/plain"] == room.summary()


def test_a_3d_grid_shows_as_its_atlas(tmp_path):
    t = np.ones((8, 8, 8), np.float32)
    t[:, 0] = 0  # a wall along y = 0
    e = np.zeros((8, 8, 8, 1), np.float32)
    e[4, 4, 4] = 10
    sim = fl.Simulation(fl.Scene(transmittance=t, emission=e), kernel=6)
    sim.step(5)
    picture = picture_of(sim._repr_png_(), tmp_path)
    assert picture.shape == (3 * 8 * 16, 3 * 8 * 16, 3)  # 8 slices in 3 x 3 tiles of 8 x 8 cells, 16 pixels a cell
    assert "3D, 8x8x8 cells (x by y by z)" in sim.summary() and "kernel 6" in sim.summary()
    hatch = picture[-8 * 16 :, -8 * 16 :]  # the ninth tile has no slice: hatched
    assert len(np.unique(hatch.reshape(-1, 3), axis=0)) == 2


@pytest.mark.parametrize("shape, side", [((40, 2000), 667), ((50, 40, 200), 8 * 67)], ids=["2d-wide", "3d-atlas"])
def test_a_large_grid_shows_a_bounded_picture(shape, side, tmp_path):
    scene = fl.Scene.empty(shape)
    png = scene._repr_png_()
    picture = picture_of(png, tmp_path)
    width, height = png_size(png)
    assert picture.shape[1] == side <= notebook.MAX_SIDE and width == side and height < picture.shape[0] + 200


def test_blocks_average_the_light_and_keep_an_emitter(monkeypatch):
    values = np.arange(5 * 7, dtype=np.float32).reshape(5, 7, 1)
    t = np.ones((5, 7), np.float32)
    t[0] = 0
    e = np.zeros((5, 7, 1), np.float32)
    e[4, 6] = 1
    picture = display.Picture(values, t, e, "x")
    assert notebook.bounded(picture) is picture  # it fits: as it is
    monkeypatch.setattr(notebook, "MAX_SIDE", 3)
    small = notebook.bounded(picture)
    assert small.values.shape == (2, 3, 1) and small.title == "x (each pixel the mean of 3x3 cells)"
    assert small.values[0, 0, 0] == values[:3, :3].mean() and small.values[1, 2, 0] == values[3:, 6:].mean()  # a short block: its cells
    assert small.transmittance[0, 0] == pytest.approx(2 / 3) and small.emission[:, :, 0].tolist() == [[0, 0, 0], [0, 0, 1]]


def test_without_a_picture_the_summary_still_shows(room):
    t = np.ones((5, 5), np.float32)
    e = np.zeros((5, 5, 1), np.float32)
    e[2, 2] = 3e38
    sun = fl.Simulation(fl.Scene(transmittance=t, emission=e))
    sun.backend.step(10)  # past float32's range, unchecked
    bundle = sun._repr_mimebundle_()
    assert "image/png" not in bundle and "no picture (light: not finite at iteration 10" in bundle["text/html"]
    released = fl.Simulation(room)
    released.release()
    assert repr(released).endswith(", released)") and "no picture (light: this simulation was released" in released._repr_html_()
    real = display.drawer()
    display.register_drawer(None)
    try:
        assert room._repr_png_() is None and set(room._repr_mimebundle_()) == {"text/plain", "text/html"}
    finally:
        display.register_drawer(real)


def test_a_light_volume_is_its_array_with_its_origin(room, tmp_path):
    light = fl.steady_state(room, kernel=4)
    volume = fl.LightVolume(light, room, label="steady state")
    assert np.asarray(volume) is light and volume.shape == light.shape
    assert volume.summary() == f"LightVolume('steady state', 2D, 96x48 cells (x by y), 3 channels, max {light.max():.3g})"
    assert volume.picture().title == "room: steady state"
    assert picture_of(volume._repr_png_(), tmp_path).shape == (288, 576, 3)
    sim = fl.Simulation(room)
    sim.step(7)
    made = sim.light_volume()
    assert made.summary().startswith("LightVolume(flow on numpy, 7 iterations, 2D") and np.array_equal(made, sim.light)
    broken = light.copy()
    broken[3, 5, 1] = np.nan
    bad = fl.LightVolume(broken, room)
    assert bad.summary().endswith("3 channels, not finite)") and "image/png" not in bad._repr_mimebundle_()
    assert "no picture (values: not finite" in bad._repr_html_()
    with pytest.raises(fl.FlowlightError, match=r"^values: shape \(48, 96\) is not the light of the scene's grid"):
        fl.LightVolume(light[..., 0], room)


@pytest.mark.parametrize("engine", ["numpy", "gl"])
def test_a_released_simulation_refuses_its_light_in_one_line(engine):
    from flowlight.io.builtins import room

    sim = fl.Simulation(room(12, 24), backend=engine)
    sim.release()
    with pytest.raises(fl.FlowlightError, match="released"):
        sim.light
