"""The LPV model's numpy reference: the exact steady state, the laws the rule obeys, and
its selection by Simulation(model="lpv") (its conformance vectors: tests/test_conformance.py)."""

from __future__ import annotations

import numpy as np
import pytest

import flowlight as fl
from flowlight import Scene
from flowlight.model.errors import FlowlightError, NotConvergentError
from flowlight.model.lpv import LpvConfig, directional_from_faces, lpv_steady_state

from conftest import assert_same_light

def shadow_scene(dims=2, n=12):
    t = np.ones((n,) * dims, np.float32)
    e = np.zeros((n,) * dims + (1,), np.float32)
    if dims == 2:
        t[3:9, 6] = 0
        e[6, 3] = 1
    else:
        t[2:8, 2:8, 6] = 0
        e[5, 5, 3] = 1
    t[0, 0] = 0.5
    return Scene(transmittance=t, emission=e)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_converges_to_the_exact_steady_state(dims, precision):
    scene = shadow_scene(dims, 12 if dims == 2 else 9)
    sim = fl.Simulation(scene, model="lpv", precision=precision)
    sim.run_to(1e-6 if precision == "float32" else 1e-9, max_iterations=5000)
    exact = np.moveaxis(lpv_steady_state(scene, sim.config), (0, 1), (-2, -1))
    error = np.abs(sim.coefficients - exact).max() / np.abs(exact).max()
    # the stop rule's estimate is about the truth; allow it a factor 10 (float32: rounding)
    assert error < (1e-5 if precision == "float32" else 1e-8)


def test_solid_cells_without_emission_stay_dark_and_light_is_linear():
    scene = shadow_scene(2)
    a = fl.Simulation(scene, model="lpv").step(40)
    solid = scene.transmittance == 0
    assert np.all(a.coefficients[solid] == 0)
    b = fl.Simulation(scene.replace(emission=scene.dense_emission() * 4), model="lpv").step(40)
    # times 4 is exact in binary floating point: the whole rule scales bit for bit
    assert_same_light(b.coefficients, a.coefficients * 4)


def test_mirrored_scene_mirrors_the_light():
    scene = shadow_scene(2)
    mirrored = Scene(transmittance=scene.transmittance[:, ::-1].copy(), emission=scene.dense_emission()[:, ::-1].copy())
    a = fl.Simulation(scene, model="lpv").step(30).coefficients
    b = fl.Simulation(mirrored, model="lpv").step(30).coefficients[:, ::-1]
    b[..., 1] *= -1  # x flips: so does vx
    # the sum runs over the offsets in another order in the mirror: rounding differs
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * np.abs(a).max())


def test_a_lamp_in_a_wall_shines():
    t = np.ones((7, 7), np.float32)
    t[:, 3] = 0
    e = np.zeros((7, 7, 1), np.float32)
    e[3, 3] = 1  # a lamp set in the wall
    sim = fl.Simulation(Scene(transmittance=t, emission=e), model="lpv").step(10)
    light = sim.light[..., 0]
    assert light[3, 2] > 0 and light[3, 4] > 0
    assert light[3, 2] == pytest.approx(light[3, 4], rel=1e-6)  # the wall's two sides alike
    assert light[0, 3] == 0 and light[3, 3] == 1


def test_directional_injection_points_the_light():
    t = np.ones((9, 9), np.float32)
    t[:, 0] = 0
    scene = Scene(transmittance=t, emission=np.zeros((9, 9, 1), np.float32))
    cells = np.ravel_multi_index((np.arange(9), np.ones(9, int)), (9, 9))
    d = directional_from_faces((9, 9), 1, cells, np.tile([1.0, 0.0], (9, 1)), np.ones((9, 1)))
    sim = fl.Simulation(scene.replace(emission=np.abs(d[..., 0, :]).sum(-1, keepdims=True).astype(np.float32)), model="lpv")
    sim.set_directional(d)
    sim.step(12)
    v = sim.coefficients
    assert (v[:, 1:, 0, 1] > 0).all()  # light travels +x away from the lit wall
    # the middle row, mirrored about y: no y direction there
    assert np.abs(v[4, 1:, 0, 2]).max() < 1e-6 * v[4, 1:, 0, 0].max()


def test_model_selection_and_refusals():
    scene = shadow_scene(2)
    assert fl.Simulation(scene).model == "flow"
    assert isinstance(fl.Simulation(scene, model="lpv").config, LpvConfig)
    with pytest.raises(FlowlightError, match="model"):
        fl.Simulation(scene, model="radiosity")
    with pytest.raises(FlowlightError, match="kernel"):
        fl.Simulation(scene, model="lpv", kernel=8)
    with pytest.raises(FlowlightError, match="self_weight"):
        fl.Simulation(scene, model="lpv", self_weight=0.2)
    with pytest.raises(FlowlightError, match="precision"):
        fl.Simulation(scene, model="lpv", precision="float16")
    closed = Scene(transmittance=np.ones((6, 6), np.float32), emission=np.ones((6, 6, 1), np.float32))
    with pytest.raises(NotConvergentError):
        fl.Simulation(closed, model="lpv", boundary="clamp")
    with pytest.raises(FlowlightError, match="coefficients"):
        fl.Simulation(scene).coefficients


def test_reset_and_set_light_write_isotropic_light():
    scene = shadow_scene(2)
    sim = fl.Simulation(scene, model="lpv").step(5)
    sim.reset()
    assert not sim.coefficients.any() and sim.iterations == 0
    sim.set_light(np.full(scene.shape + (1,), 0.5, np.float32))
    assert np.all(sim.coefficients[..., 1:] == 0)
    np.testing.assert_allclose(sim.light, 0.5, rtol=1e-6)
    assert sim.residual == 0.0


def test_cli_runs_the_lpv_model(tmp_path, capsys):
    from flowlight.cli import main

    out = tmp_path / "light.npy"
    assert main(["run", "builtin:room", "--model", "lpv", "--iterations", "20", "--out", str(out)]) == 0
    assert "20 iterations" in capsys.readouterr().out
    expected = fl.Simulation(fl.builtin_scene("room"), model="lpv").step(20).light
    assert_same_light(np.load(out), expected)
    flow = tmp_path / "flow.npy"
    assert main(["run", "builtin:room", "--iterations", "20", "--out", str(flow)]) == 0
    assert not np.array_equal(np.load(flow), expected)  # the flow stays the default


def test_the_iterative_steady_state_of_large_3d_systems_is_the_direct_one(monkeypatch):
    """3D systems above DIRECT_3D_UNKNOWNS are solved by BiCGSTAB (a sparse LU fills in
    badly there); forced onto a small scene, it agrees with the direct solve."""
    import flowlight.model.lpv as lpv

    rng = np.random.default_rng(5)
    t = np.where(rng.random((7, 6, 8)) < 0.15, 0.0, 0.9).astype(np.float32)
    e = np.zeros((7, 6, 8, 3), np.float32)
    e[3, 2, 4] = (1.0, 0.5, 0.25)
    scene = Scene(transmittance=t, emission=e)
    config = LpvConfig(3, 3)
    direct = lpv_steady_state(scene, config)
    monkeypatch.setattr(lpv, "DIRECT_3D_UNKNOWNS", 100)
    iterative = lpv_steady_state(scene, config)
    assert np.abs(iterative - direct).max() <= 1e-9 * np.abs(direct).max()
