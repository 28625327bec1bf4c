"""Cascades (flowlight.light.cascades, DESIGN.md "Cascades"): placement, coarsening, the
ring's feed from the coarser level and the blended read-out, for both models.

The scene of the tests: a 2D box of 64 x 64 cells with walls 4 cells thick (so that
every level's blocks coarsen them exactly), albedo 0.6, and three levels of 16 x 16
cells (1, 2 and 4 scene cells wide): the coarsest covers the scene, the finest the
centre's 14 x 14 computed cells.
"""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Scene, Simulation
from flowlight.backends.models import LpvModel
from flowlight.light.cascades import Cascades, Level, level_lights, level_scene, placement
from flowlight.light.direct import DirectionalLight, PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.sampling import interpolate
from flowlight.model.errors import FlowlightError
from flowlight.study.motion import SteadyStates

N = 64
MODELS = ("flow", "lpv")


def box_scene(n: int = N, wall: int = 4) -> Scene:
    t = np.ones((n, n), np.float32)
    t[:wall], t[-wall:], t[:, :wall], t[:, -wall:] = 0, 0, 0, 0
    albedo = np.where(t == 0, 0.6, 0.0).astype(np.float32)[..., None]
    return Scene(transmittance=t, emission=np.zeros((n, n, 1), np.float32), albedo=albedo)


def settled(cascades: Cascades, frames: int = 12) -> Cascades:
    for _ in range(frames):
        cascades.frame()
    return cascades


def test_levels_nest_on_their_lattices():
    levels = placement((33.3, 30.9), 2, 16, 3)
    for level in levels:
        assert all(o % level.scale == 0 for o in level.origin), level
    for fine, coarse in zip(levels, levels[1:]):
        (flo, fhi), (clo, chi) = fine.extent(), coarse.box()
        assert (flo >= clo + 2 * coarse.scale).all() and (fhi <= chi - 2 * coarse.scale).all(), (fine, coarse)
    moved = placement((34.3, 30.9), 2, 16, 3)  # a centre moved by one cell moves whole cells
    assert [m.origin[0] - l.origin[0] for l, m in zip(levels, moved)] in ([1, 0, 0], [0, 0, 0], [1, 2, 0], [0, 2, 0], [1, 0, 4], [0, 0, 4])


def test_coarsening_rule():
    t = np.ones((8, 8), np.float32)
    t[0, 0] = 0.0  # one solid cell makes its block solid
    t[4:6, 4:6] = 0.5
    e = np.zeros((8, 8, 1), np.float32)
    e[2, 3] = 8.0
    albedo = np.where(t == 0, 0.5, 0.0).astype(np.float32)[..., None]
    coarse = level_scene(Scene(transmittance=t, emission=e, albedo=albedo), Level(1, 4, (0, 0), ring=False))
    assert coarse.transmittance[0, 0] == 0 and coarse.transmittance[2, 2] == 0.5 and coarse.transmittance[1, 1] == 1
    assert coarse.dense_emission()[1, 1, 0] == pytest.approx(4 * 8.0 / 4)  # scale^2 times the block's mean
    assert coarse.albedo[0, 0, 0] == pytest.approx(0.5)  # the mean over the block's solid cells
    ringed = level_scene(Scene(transmittance=t, emission=e), Level(0, 8, (0, 0), ring=True))
    assert (ringed.transmittance[0] == 0).all() and (ringed.transmittance[1:-1, 1:-1] == t[1:-1, 1:-1]).all()
    light = PointLight((30.0, 20.0), intensity=8.0)
    assert level_lights([light], Level(2, 16, (0, 0), ring=False))[0].position == (7.5, 5.0)
    assert level_lights([light], Level(2, 16, (0, 0), ring=False))[0].intensity == pytest.approx(2.0)  # 2D: 1 / scale
    assert level_lights([light], Level(0, 16, (0, 0), ring=True)) == []  # outside its computed cells


@pytest.mark.parametrize(
    "model, bound",
    [(m, 0.05) for m in MODELS + (LpvModel(faces="exact"),)] + [(LpvModel(occlusion="geometry"), 0.25)],
    ids=["flow", "lpv", "lpv-exact", "lpv-geometry"],
)
def test_far_light_lights_the_fine_grid_through_the_coarse_one(model, bound):
    scene = box_scene()
    far = [PointLight((8.5, 32.5), intensity=1e3)]  # 16 cells left of the finest level's box
    fed = settled(Cascades(scene, model=model, iterations=32, lights=far))
    dark = settled(Cascades(scene, model=model, iterations=32, lights=far, feed=False), frames=2)
    assert fed.frames[0].lights == [] and fed.frames[2].lights != []  # only the coarsest level injects it
    fine = fed.level_light(0)[1:-1, 1:-1, 0]
    assert (dark.level_light(0) == 0).all()
    # the fine level's cells hold the coarse level's light at the same points (within 5% of the largest)
    level = fed.levels[0]
    centres = (np.moveaxis(np.indices((14, 14))[::-1], 0, -1) + 1.5) * level.scale + np.asarray(level.origin)
    coarse = fed.frames[1].sim.light  # level 1 covers the fine level with room to spare
    expected = interpolate(coarse, fed.levels[1].to_level(centres))[..., 0]
    assert fine.min() > 0.01 * expected.max()
    worst = float(np.abs(fine - expected).max() / expected.max())
    # measured: 0.006 (flow), 0.017 (lpv); 0.19 under the geometry volume, whose faces at the
    # ring block part of the feed (DESIGN.md "Cascades": not corrected)
    assert worst < bound, worst


def one_grid_steady(scene, model, lights):
    sim = Simulation(scene, model=model)
    dyn = DynamicSimulation(sim, lights=lights)
    dyn.frame(0)
    directional = dyn.directional() if sim.variant.directional else None
    return SteadyStates().of(sim, scene.replace(emission=dyn.emission()), directional)


@pytest.mark.parametrize("model", MODELS)
def test_still_light_at_the_centre_matches_one_grid(model):
    """A light at the centre: in the finest level's computed cells the blended light is
    within 3% (L2, relative) of one 64 x 64 grid's steady state; with dark rings it is not."""
    scene = box_scene()
    lights = [PointLight((30.5, 31.5), intensity=1e3)]
    exact = one_grid_steady(scene, model, lights)[..., 0]
    low, high = placement((32, 32), 2, 16, 3)[0].box()
    inside = (slice(int(low[1]), int(high[1])), slice(int(low[0]), int(high[0])))

    def error(cascades):
        got = cascades.light()[..., 0]
        return float(np.linalg.norm(got[inside] - exact[inside]) / np.linalg.norm(exact[inside]))

    fed = error(settled(Cascades(scene, model=model, iterations=32, lights=lights)))
    dark = error(settled(Cascades(scene, model=model, iterations=32, lights=lights, feed=False)))
    assert fed < 0.03, fed  # measured: 0.010 (flow), 0.0094 (lpv)
    assert dark > 0.3, dark


def test_refusals():
    scene = box_scene()
    with pytest.raises(FlowlightError, match="^lights: a DirectionalLight"):
        Cascades(scene, lights=[DirectionalLight((0, -1))])
    with pytest.raises(FlowlightError, match="^cells: 15 "):
        Cascades(scene, cells=15)
    with pytest.raises(FlowlightError, match="^iterations: "):
        Cascades(scene, levels=2, iterations=(1, 2, 3))
    with pytest.raises(FlowlightError, match="^centre: "):
        Cascades(scene, centre=(1, 2, 3))
    with pytest.raises(FlowlightError, match="^margin: "):
        Cascades(scene, margin="wide")


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("engine", ("opencl", "gl"))
def test_engines_match_the_reference(engine, model):
    """Every level on an engine (its resident frame where it has one): the blended light
    within float32 rounding of numpy's (the frames' tolerance of tests/test_frame.py)."""
    scene = box_scene()
    lights = [PointLight((30.5, 31.5), intensity=1e3), PointLight((8.5, 32.5), intensity=1e3)]
    expected = settled(Cascades(scene, model=model, iterations=8, lights=lights), 6).light()
    with Cascades(scene, model=model, iterations=8, lights=lights, backend=engine) as cascades:
        got = settled(cascades, 6).light()
    worst = float(np.abs(got - expected).max() / expected.max())
    assert worst < 1e-5, worst  # measured: 6e-8 (flow), 1.6e-7 (lpv) on PoCL and llvmpipe


def test_the_study_section_on_the_quick_profile():
    """The section's figures for both models, and its Markdown from them alone."""
    import json

    from flowlight.study.cascades import markdown_cascades, measure_cascades
    from flowlight.study.scenes import QUICK

    data = json.loads(json.dumps(measure_cascades(QUICK)))
    assert [r["model"] for r in data["rows"]] == ["flow", "lpv"]
    for row in data["rows"]:
        assert 0 < row["cascade_bytes"] < row["one_bytes"] < row["reach_bytes"], row
        assert row["engines"]["numpy"]["cascades_ms"] > 0 and row["errors"]["settled"]["l2"] < 1
    text = markdown_cascades(data, QUICK)
    assert text.startswith("## Cascades against one grid") and text.count("| two rooms 32x32, ") == 4, text


def test_recentre_moves_whole_cells_and_carries_the_light():
    """A centre moved by 1 cell: the levels whose origin moved are made again, the
    light carried over (the blended light close to before at once), and settled again
    it is a fresh cascade's at the new centre."""
    scene = box_scene()
    lights = [PointLight((30.5, 31.5), intensity=1e3)]
    cascades = settled(Cascades(scene, iterations=128, lights=lights), frames=6)
    before, fine = cascades.light(), cascades.level_light(0)
    assert cascades.recentre((33, 32)) == [0, 1]  # the finest moves 1 cell, level 1 one of its cells (a tie goes up), the coarsest not
    assert [level.origin for level in cascades.levels] == [(25, 24), (18, 16), (0, 0)]
    assert (cascades.level_light(0)[:, :-1] == fine[:, 1:]).all()  # the finest level's light moved one cell, as it was
    after = cascades.light()
    assert np.linalg.norm(after - before) < 0.05 * np.linalg.norm(before)
    fresh = settled(Cascades(scene, iterations=128, lights=lights, centre=(33, 32)), frames=6).light()
    assert np.abs(settled(cascades, frames=6).light() - fresh).max() < 1e-4 * fresh.max()
