"""The steady state, the convergence check, and the simulation's stop rule."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flowlight import FlowConfig, NotConvergentError, Scene, Simulation, builtin_scene, steady_state
from flowlight.backends import get_backend
from flowlight.model.errors import FlowlightError
from flowlight.model.steady import check_convergent, flow_matrix, lossless_regions, slowest_contraction
from scenes_for_tests import config_for, random_scene


def relative_max_error(light, exact):
    return float(np.abs(light.astype(np.float64) - exact).max() / np.abs(exact).max())


@pytest.mark.parametrize(
    "kernel,boundary,sw,axis",
    [(4, "dark", 0.0, False), (8, "clamp", 0.2, True), (4, "sky", 0.1, False)],
    ids=["k4-dark", "k8-clamp-axis-sw", "k4-sky-sw"],
)
def test_steady_state_agrees_with_20000_float64_iterations(kernel, boundary, sw, axis):
    scene = random_scene(np.random.default_rng(2), (12, 10), channels=3, axis=axis)
    cfg = config_for(scene, kernel, boundary, self_weight=sw, precision="float64")
    backend = get_backend("numpy")(scene, cfg)
    backend.step(20_000)
    exact = steady_state(scene, cfg)
    assert relative_max_error(backend.read_light(), exact) < 1e-9


def test_steady_state_3d_is_a_fixed_point():
    scene = random_scene(np.random.default_rng(4), (5, 6, 7), channels=1, axis=True)
    cfg = config_for(scene, 26, "sky", self_weight=0.1, precision="float64")
    exact = steady_state(scene, cfg)
    backend = get_backend("numpy")(scene, cfg)
    backend.write_light(exact)
    backend.step(1)
    assert relative_max_error(backend.read_light(), exact) < 1e-13


def test_lossless_clamp_box_is_refused_with_its_region():
    scene = Scene(transmittance=np.ones((8, 9), np.float32), emission=np.ones((8, 9, 1), np.float32))
    with pytest.raises(NotConvergentError, match=r"region of 72 open cell\(s\) \(y 0..7, x 0..8\) loses no light"):
        Simulation(scene, boundary="clamp")
    with pytest.raises(NotConvergentError):
        steady_state(scene, boundary="clamp")
    # The same box converges with any loss: a dark boundary, one wall, one dim cell.
    Simulation(scene, boundary="dark")
    t = np.ones((8, 9), np.float32)
    t[3, 3] = 0.999
    Simulation(scene.replace(transmittance=t), boundary="clamp")


def test_lossless_3d_box_with_axis_transmittance_is_refused():
    shape = (3, 4, 5)
    scene = Scene(
        transmittance=np.ones(shape, np.float32),
        emission=np.zeros(shape + (1,), np.float32),
        axis_transmittance=np.ones(shape + (3,), np.float32),
    )
    with pytest.raises(NotConvergentError, match="60 open cell"):
        Simulation(scene, boundary="clamp", kernel=18)
    a = np.ones(shape + (3,), np.float32)
    a[1, 1, 1, 2] = 0.5
    Simulation(scene.replace(axis_transmittance=a), boundary="clamp", kernel=18)


def test_self_weight_at_its_bound_is_refused():
    with pytest.raises(FlowlightError, match=r"self_weight: 1.0 is outside \[0, 1\)"):
        Simulation(builtin_scene("room"), self_weight=1.0)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    dims=st.sampled_from([2, 3]),
    axis=st.booleans(),
    boundary=st.sampled_from(["dark", "clamp", "sky"]),
    open_fraction=st.sampled_from([0.0, 0.9, 1.0]),
)
def test_convergence_check_agrees_with_spectral_radius(seed, dims, axis, boundary, open_fraction):
    """The check refuses exactly the scenes whose iteration matrix has spectral radius 1."""
    rng = np.random.default_rng(seed)
    shape = tuple(int(n) for n in rng.integers(1, 5, dims))
    t = np.where(rng.random(shape) < open_fraction, 1.0, rng.choice([0.0, 0.5, 1.0], shape)).astype(np.float32)
    a = None
    if axis:
        a = np.where(rng.random(shape + (dims,)) < 0.9, 1.0, rng.choice([0.0, 0.5], shape + (dims,))).astype(np.float32)
    scene = Scene(transmittance=t, emission=np.zeros(shape + (1,), np.float32), axis_transmittance=a)
    cfg = config_for(scene, 4 if dims == 2 else 18, boundary)
    m, _ = flow_matrix(scene, cfg)
    radius = max(abs(np.linalg.eigvals(m.toarray()))) if scene.cells else 0.0
    assert bool(lossless_regions(scene, cfg)) == (radius > 1 - 1e-9)


# ----------------------------------------------------------------------------- stop rule
def test_run_to_stops_on_the_estimated_error_and_tells_the_truth():
    scene = builtin_scene("room")
    exact = steady_state(scene, kernel=4)
    sim = Simulation(scene)
    result = sim.run_to(tolerance=1e-3, max_iterations=100_000)
    assert result.stopped_by == "tolerance"
    true_error = relative_max_error(sim.light, exact)
    assert true_error <= 1e-3
    assert result.estimated_error <= 1e-3
    # the estimate is a good one, not wildly pessimistic
    assert true_error > 0.2 * result.estimated_error


def test_the_raw_residual_would_stop_too_early():
    """DESIGN.md: near the lights the residual falls early while far cells are still dark."""
    scene = builtin_scene("room")
    exact = steady_state(scene, kernel=4)
    sim = Simulation(scene)
    while sim.residual >= 1e-3 or sim.iterations == 0:
        sim.step(16)
    assert relative_max_error(sim.light, exact) > 0.02  # the residual says 1e-3, the truth is far worse
    assert sim.estimated_error > 1e-3 or np.isinf(sim.estimated_error)


def test_float16_storage_stalls_and_says_so():
    scene = builtin_scene("room")
    sim = Simulation(scene, precision="float16")
    result = sim.run_to(tolerance=1e-6, max_iterations=100_000)
    assert result.stopped_by == "stalled"
    assert "float16" in result.note
    assert result.iterations < 100_000
    exact = steady_state(scene, kernel=4)
    assert relative_max_error(sim.light, exact) > 1e-3  # it really did stop short


def test_fixed_iterations_and_summary():
    sim = Simulation(builtin_scene("cornell"))
    result = sim.run(40)
    assert result.iterations == 40 and sim.iterations == 40 and result.stopped_by == "iterations"
    line = result.summary("cornell")
    assert line.startswith("cornell: 40 iterations, residual ") and "M cells/s" in line


def _reaching_config(dims: int, channels: int, boundary: str) -> FlowConfig:
    """A kernel no engine has: k8 and the four cells two away along an axis (a 12-cell
    2D kernel reaching past the one-cell halo), for the host checks alone, which must
    not assume a reach of one."""
    config = FlowConfig(dims, channels, kernel=8, boundary=boundary)
    far = ((-2, 0), (0, -2), (0, 2), (2, 0))
    object.__setattr__(config, "offsets", tuple(sorted(config.offsets + far)))
    return config


def test_convergence_check_follows_a_kernel_reaching_two_cells():
    """A room open everywhere is refused under clamp, and converges under dark, for a
    kernel that reads two cells away too. With a 3-wide labelling structure this raised
    a raw scipy/numpy error (a traceback through `flowlight run`), not the one line."""
    scene = Scene(transmittance=np.ones((6, 9), np.float32), emission=np.zeros((6, 9, 1), np.float32))
    far = _reaching_config(2, 1, "clamp")
    assert [len(r) for r in lossless_regions(scene, far)] == [54]
    with pytest.raises(NotConvergentError, match="54 open cell"):
        check_convergent(scene, far)
    t = scene.transmittance.copy()
    t[:, 4] = 0.0  # a wall: k8 sees two rooms, the far kernel one (it reads across)
    walled = scene.replace(transmittance=t)
    dark = _reaching_config(2, 1, "dark")
    check_convergent(walled, dark)
    rho = slowest_contraction(walled, dark)
    assert 0.0 < rho < 1.0
