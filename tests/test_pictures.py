"""Pictures that explain themselves (issue 15, item 3): the PNGs people look at carry a
title, a colour bar with the exposure and the units, on a 3D atlas the z index of each
tile (empty tiles unlike walls); 2D renders keep the grid's aspect; render's default
exposure shows the scene; the 2D preview draws walls, grey partial walls included."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Scene
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import WALL_COLOUR, read_image, write_image

TEXT_LEVEL = 200  # 8-bit: text is drawn near white on the dark margin (its level is 13 to 30)


def margin_text_rows(canvas: np.ndarray, top: int, bottom: int) -> int:
    """How many rows of ``canvas[top:bottom]`` hold near-white text pixels."""
    band = canvas[top:bottom].min(axis=-1)  # white text: every channel high
    return int((band >= TEXT_LEVEL).any(axis=1).sum())


def picture_of(canvas: np.ndarray, picture: np.ndarray) -> np.ndarray:
    from flowlight.io.annotate import picture_box

    x, y, w, h = picture_box(picture.shape[1], picture.shape[0])
    return canvas[y : y + h, x : x + w]


def room_light():
    from flowlight.solve import Simulation

    scene = builtin_scene("room")
    with Simulation(scene) as sim:
        sim.run(200)
        return scene, sim.light


def test_preview_has_a_title_above_and_a_colour_bar_below():
    from flowlight.io.images import preview

    scene, light = room_light()
    plain = preview(light, scene.transmittance, scene.dense_emission(), exposure=-3.0, annotate=False)
    shown = preview(light, scene.transmittance, scene.dense_emission(), exposure=-3.0)
    assert shown.shape[0] > plain.shape[0] and shown.shape[1] >= plain.shape[1], (shown.shape, plain.shape)
    np.testing.assert_array_equal(picture_of(shown, plain), plain)  # the picture itself unchanged, addressable
    from flowlight.io.annotate import PAD, TITLE_HEIGHT

    assert margin_text_rows(shown, 0, TITLE_HEIGHT) >= 8, "no title text above the picture"
    below = shown[TITLE_HEIGHT + plain.shape[0] :]
    assert margin_text_rows(below, 0, len(below)) >= 20, "no tick labels and caption below the picture"
    # the bar: a row that rises from dark to light across the picture's width
    rows = below[..., 1].astype(int)
    ramps = [r for r in rows if r[PAD] < 10 and r[-PAD - 1] > 220 and (np.diff(r[PAD : -PAD]) >= 0).all()]
    assert ramps, "no colour bar (a monotone dark-to-light row) below the picture"


def test_preview_says_the_exposure_and_units():
    """The caption is drawn by OpenImageIO; two exposures give different captions."""
    from flowlight.io.annotate import TITLE_HEIGHT
    from flowlight.io.images import preview

    scene, light = room_light()
    a = preview(light, scene.transmittance, exposure=-3.0, title="t")
    b = preview(light, scene.transmittance, exposure=-2.0, title="t")
    assert a.shape == b.shape
    h = preview(light, scene.transmittance, exposure=-3.0, annotate=False).shape[0]
    assert (a[TITLE_HEIGHT + h :] != b[TITLE_HEIGHT + h :]).any()


def test_preview_draws_walls_and_grey_partial_walls():
    light = np.full((4, 6, 1), 1.0, np.float32)
    t = np.ones((4, 6), np.float32)
    t[:, 0] = 0.0  # a wall
    t[:, 1] = 0.5  # a grey partial wall
    from flowlight.io.images import preview, tone_map

    for tone in ("log", "linear"):  # the default curve, and the other
        shown = preview(light, t, exposure=0.0, scale=1, annotate=False, tone=tone).astype(int)
        lit = np.round(tone_map(np.ones(3), 0.0, tone) * 255).astype(int)
        wall = np.round(WALL_COLOUR * 255).astype(int)
        assert (np.abs(shown[:, 0] - wall) <= 1).all(), shown[:, 0]
        assert (np.abs(shown[:, 5] - lit) <= 1).all()
        half = np.round((WALL_COLOUR + tone_map(np.ones(3), 0.0, tone)) / 2 * 255).astype(int)
        assert (np.abs(shown[:, 1] - half) <= 1).all(), f"a T = 0.5 cell shows {shown[0, 1]}, not halfway between wall {wall} and light {lit}"
    assert (preview(light, t, exposure=0.0, scale=1, annotate=False) == preview(light, t, exposure=0.0, scale=1, annotate=False, tone="log")).all()


def test_atlas_tiles_carry_their_z_and_empty_tiles_are_not_walls():
    from flowlight.io.annotate import picture_box
    from flowlight.io.images import preview

    nz, ny, nx = 5, 12, 12  # 3 columns: tiles 5 to 8 are no slice... 3x2 atlas, one empty tile
    light = np.ones((nz, ny, nx, 1), np.float32)
    t = np.ones((nz, ny, nx), np.float32)
    plain = preview(light, t, exposure=-6.0, scale=8, annotate=False)  # dark light: labels stand out
    shown = preview(light, t, exposure=-6.0, scale=8)
    x0, y0, w, h = picture_box(plain.shape[1], plain.shape[0])
    picture = shown[y0 : y0 + h, x0 : x0 + w]
    tile = 12 * 8
    for z in range(nz):
        row, column = divmod(z, 3)
        corner = picture[row * tile : row * tile + 20, column * tile : column * tile + 40]
        assert (corner.min(axis=-1) >= TEXT_LEVEL).sum() >= 10, f"tile z={z} has no label"
    empty = plain[tile:, 2 * tile :].reshape(-1, 3).astype(int)
    wall = np.round(WALL_COLOUR * 255).astype(int)
    assert not (np.abs(empty - wall) <= 2).all(axis=1).any(), "the empty tile is drawn in the wall colour"
    assert len(np.unique(empty, axis=0)) >= 2  # hatched


def test_render_default_exposure_shows_the_cornell_box():
    """The median wall pixel of builtin:cornell at the default exposure is visible
    (between 25% and 85% of white), not a dark frame."""
    from flowlight.render import render

    result = render("builtin:cornell", size=(128, 128), tolerance=1e-2)
    walls = result.position[..., 3].round() == 1
    assert walls.sum() > 1000
    median = float(np.median(result.display[walls].max(axis=-1)))
    assert 64 <= median <= 216, f"median wall pixel {median} of 255 at exposure {result.exposure:+.2f}"


def test_render_default_exposure_shows_cornell_bounce():
    from flowlight.light.direct import PointLight
    from flowlight.render import render
    from flowlight.render.compose import lit_volume

    scene = builtin_scene("cornell-bounce")
    light = lit_volume(scene, [PointLight((12.0, 3.0, 12.0), 3000.0)], 1e-2)
    result = render(scene, light, size=(128, 128))
    walls = result.position[..., 3].round() == 1
    median = float(np.median(result.display[walls].max(axis=-1)))
    assert 64 <= median <= 216, f"median wall pixel {median} of 255 at exposure {result.exposure:+.2f}"


def painting_scene(width=80, height=48) -> Scene:
    t = np.ones((height, width), np.float32)
    t[[0, -1], :] = 0.0
    t[:, [0, -1]] = 0.0
    e = np.zeros((height, width, 1), np.float32)
    e[height // 2, width // 4] = 1.0
    return Scene(transmittance=t, emission=e)


def test_2d_render_keeps_the_grids_aspect(tmp_path):
    from flowlight.render import render

    result = render(painting_scene(), iterations=50)
    h, w = result.display.shape[:2]
    assert abs(w / h - 80 / 48) < 0.01, f"an 80x48 painting is drawn {w}x{h}"
    boxed = render(painting_scene(), iterations=50, size=(300, 300))
    assert boxed.display.shape[:2] == (180, 300)


@pytest.mark.parametrize("dims", [2, 3])
def test_render_png_is_annotated_and_its_picture_reads_back(tmp_path, dims):
    from flowlight.io.images import read_picture
    from flowlight.render import render

    out = tmp_path / "r.png"
    scene = painting_scene() if dims == 2 else "builtin:cornell"
    result = render(scene, iterations=40, size=(160, 120), exposure=-1.0, out=out)
    whole = np.round(read_image(out) * 255).astype(np.uint8)
    h, w = result.display.shape[:2]
    assert whole.shape[0] > h
    assert margin_text_rows(whole, 0, 26) >= 8, "no title"
    assert margin_text_rows(whole, whole.shape[0] - 60, whole.shape[0]) >= 10, "no bar labels"
    np.testing.assert_array_equal(np.round(read_picture(out) * 255).astype(np.uint8), result.display)
    plain = tmp_path / "plain.png"
    from flowlight.render.compose import write_rendering

    write_rendering(plain, result, annotate=False)
    assert read_image(plain).shape == result.display.shape


def test_run_png_is_annotated(tmp_path):
    from flowlight.cli import main

    png = tmp_path / "room.png"
    assert main(["run", "builtin:room", "--iterations", "50", "--png", str(png)]) == 0
    shown = np.round(read_image(png) * 255).astype(np.uint8)
    assert shown.shape[0] > 48 * 6 and margin_text_rows(shown, 0, 26) >= 8


def test_lesson_figures_are_titled(tmp_path, monkeypatch):
    from flowlight.apps import teach

    monkeypatch.setenv("FLOWLIGHT_LESSON_OUT", str(tmp_path))
    scene, light = room_light()
    teach.show("02_room", light, scene.transmittance, scene.dense_emission())
    path = tmp_path / "02_room.png"
    shown = np.round(read_image(path) * 255).astype(np.uint8)
    assert margin_text_rows(shown, 0, 26) >= 8
    assert teach.figure_title("02_room_after_2000") == "lesson 02: room after 2000"
    rendered = np.zeros((64, 48, 3), np.uint8)
    rendered[5:9, 7:30] = (200, 40, 90)
    teach.show("11_render", rendered)
    eight_bit = tmp_path / "11_render.png"
    assert margin_text_rows(np.round(read_image(eight_bit) * 255).astype(np.uint8), 0, 26) >= 8
    # both carry flowlight:picture, so read_picture crops the figure back to its picture
    from flowlight.io.images import read_picture

    assert np.array_equal(np.round(read_picture(eight_bit) * 255).astype(np.uint8), rendered)
    assert read_picture(path).shape[:2] != shown.shape[:2]


def test_raw_outputs_stay_unannotated(tmp_path):
    from flowlight.cli import main

    exr, npy = tmp_path / "c.exr", tmp_path / "c.npy"
    assert main(["render", "builtin:cornell", "--iterations", "20", "--size", "32x24", "--out", str(exr)]) == 0
    assert read_image(exr).shape == (24, 32, 3)
    assert main(["run", "builtin:room", "--iterations", "5", "--out", str(npy)]) == 0
    assert np.load(npy).shape == (48, 96, 3)
    write_image(tmp_path / "x.png", np.zeros((2, 2, 3), np.uint8))  # plain write_image stays plain
    assert read_image(tmp_path / "x.png").shape == (2, 2, 3)
