"""The numpy reference against DESIGN.md: hand-computed grids, an independent
cell-by-cell implementation, and the laws the iteration obeys."""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive
from conftest import assert_same_light
from flowlight import FlowConfig, Scene, neighbourhood
from flowlight.backends import get_backend
from flowlight.model.config import KERNELS
from scenes_for_tests import config_for, random_scene, scene_strategy

NumpyBackend = get_backend("numpy")


def run_reference(scene, config, iterations):
    backend = NumpyBackend(scene, config)
    backend.step(iterations)
    return backend.read_light()


def test_neighbourhood_order_is_lexicographic():
    assert neighbourhood(2, 4) == ((-1, 0), (0, -1), (0, 1), (1, 0))
    assert len(neighbourhood(2, 8)) == 8 and neighbourhood(2, 8)[0] == (-1, -1)
    assert all(len(neighbourhood(d, k)) == k for d, ks in KERNELS.items() for k in ks)
    assert neighbourhood(3, 26) == tuple(sorted(neighbourhood(3, 26)))


def test_hand_computed_line_k4_dark():
    # 1 x 3 open line, emitter 4 in the middle, k4, dark: wn = 1/4.
    t = np.ones((1, 3), np.float32)
    e = np.zeros((1, 3, 1), np.float32)
    e[0, 1] = 4.0
    scene = Scene(transmittance=t, emission=e)
    cfg = FlowConfig(dims=2, channels=1, kernel=4)
    assert run_reference(scene, cfg, 1)[0, :, 0].tolist() == [0.0, 4.0, 0.0]
    assert run_reference(scene, cfg, 2)[0, :, 0].tolist() == [1.0, 4.0, 1.0]
    # third: ends get (4)/4 = 1, middle gets (1 + 1)/4 + 4 = 4.5
    assert run_reference(scene, cfg, 3)[0, :, 0].tolist() == [1.0, 4.5, 1.0]


def test_hand_computed_clamp_and_sky():
    # A single open cell: under clamp all four neighbours are itself.
    t = np.full((1, 1), 0.5, np.float32)
    e = np.full((1, 1, 1), 1.0, np.float32)
    scene = Scene(transmittance=t, emission=e)
    clamp = FlowConfig(dims=2, channels=1, kernel=4, boundary="clamp")
    # L1 = 1, L2 = 0.5 * 1 + 1 = 1.5, L3 = 0.5 * 1.5 + 1 = 1.75
    assert run_reference(scene, clamp, 3)[0, 0, 0] == 1.75
    sky = FlowConfig(dims=2, channels=1, kernel=4, boundary="sky:2")
    # every neighbour is the sky (2): L = 0.5 * 2 + 1 = 2 from the first step on
    assert run_reference(scene, sky, 1)[0, 0, 0] == 2.0
    assert run_reference(scene, sky, 5)[0, 0, 0] == 2.0


def test_hand_computed_self_weight_and_solid_emitter():
    t = np.array([[0.0, 1.0]], np.float32)
    e = np.array([[[8.0], [0.0]]], np.float32)  # a lamp set in a wall, beside an open cell
    scene = Scene(transmittance=t, emission=e)
    cfg = FlowConfig(dims=2, channels=1, kernel=4, self_weight=0.5)
    # wn = 0.125, wc = 0.5. L1 = [8, 0]; L2 = [8, 8 * 0.125] = [8, 1]; L3 = [8, 1 + 0.5] = [8, 1.5]
    assert run_reference(scene, cfg, 3)[0, :, 0].tolist() == [8.0, 1.5]


def test_axis_transmittance_blocks_one_axis():
    # A thin wall across x at the middle column: x-flow into it blocked, y-flow passes.
    t = np.ones((3, 3), np.float32)
    a = np.ones((3, 3, 2), np.float32)
    a[:, 1, 1] = 0.0
    e = np.zeros((3, 3, 1), np.float32)
    e[1, 0] = 4.0
    scene = Scene(transmittance=t, emission=e, axis_transmittance=a)
    light = run_reference(scene, FlowConfig(dims=2, channels=1, kernel=4), 2)
    assert light[1, 1, 0] == 0.0  # reached only along x: blocked
    assert light[0, 0, 0] == 1.0 and light[2, 0, 0] == 1.0  # along y: passes


CASES = [
    (dims, kernel, boundary, sw, axis, channels)
    for dims in (2, 3)
    for kernel in KERNELS[dims]
    for boundary in ("dark", "clamp", "sky")
    for sw, axis in ((0.0, False), (0.25, True))
    for channels in (1, 3)
]


def case_id(case):
    dims, kernel, boundary, sw, axis, channels = case
    return f"{dims}d-k{kernel}-{boundary}-{'axis-sw' if axis else 'plain'}-{'rgb' if channels == 3 else 'grey'}"


def case_seed(case) -> int:
    """The random scene's seed: a stable hash of the case id (``hash(str)`` changes
    from process to process with PYTHONHASHSEED, so a failure could not be replayed)."""
    return zlib.crc32(case_id(case).encode())


@pytest.mark.parametrize("case", CASES, ids=[f"{case_id(c)}-seed{case_seed(c)}" for c in CASES])
def test_matches_independent_implementation(case):
    dims, kernel, boundary, sw, axis, channels = case
    seed = case_seed(case)
    rng = np.random.default_rng(seed)
    shape = (5, 6) if dims == 2 else (3, 4, 5)
    scene = random_scene(rng, shape, channels=channels, axis=axis)
    cfg = config_for(scene, kernel, boundary, self_weight=sw)
    expected = naive.run(
        scene.transmittance, scene.dense_emission(), 7, kernel, cfg.boundary if boundary != "sky" else cfg.sky,
        self_weight=sw, a=scene.axis_transmittance,
    )
    assert_same_light(run_reference(scene, cfg, 7), expected, context=f"random_scene(np.random.default_rng({seed}), {shape})")


@pytest.mark.parametrize("precision", ["float64", "float16"])
def test_precisions_match_independent_implementation(precision):
    rng = np.random.default_rng(3)
    scene = random_scene(rng, (6, 7), channels=3, axis=True)
    cfg = config_for(scene, 8, "clamp", self_weight=0.1, precision=precision)
    dtype = np.float64 if precision == "float64" else np.float32
    store = np.float16 if precision == "float16" else None
    expected = naive.run(scene.transmittance, scene.dense_emission(), 9, 8, "clamp", 0.1, scene.axis_transmittance, dtype, store)
    actual = run_reference(scene, cfg, 9)
    assert actual.dtype == np.dtype(precision)
    assert_same_light(actual, expected.astype(precision))


# ----------------------------------------------------------------------------- laws
@settings(max_examples=25, deadline=None)
@given(scene=scene_strategy(2), kernel=st.sampled_from(KERNELS[2]), boundary=st.sampled_from(["dark", "clamp"]))
def test_linearity_powers_of_two_are_exact(scene, kernel, boundary):
    """Scaling the emission by 4 scales the light by 4, bit for bit (no rounding)."""
    cfg = config_for(scene, kernel, boundary)
    base = run_reference(scene, cfg, 12)
    scaled = scene.replace(emission=scene.dense_emission() * np.float32(4.0))
    assert_same_light(run_reference(scaled, cfg, 12), base * np.float32(4.0))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), dims=st.sampled_from([2, 3]))
def test_superposition(seed, dims):
    """The light of two scenes' emitters together is the sum of their lights (float64)."""
    rng = np.random.default_rng(seed)
    shape = (6, 7) if dims == 2 else (4, 4, 5)
    one = random_scene(rng, shape, channels=3, axis=True)
    # Emitters on other cells, so that the summed emission is exact in float32.
    extra = random_scene(rng, shape, channels=3).dense_emission().copy()
    extra[one.dense_emission().any(axis=-1)] = 0
    other = one.replace(emission=extra)
    both = one.replace(emission=one.dense_emission() + other.dense_emission())
    cfg = config_for(one, 8 if dims == 2 else 26, "sky", self_weight=0.2, precision="float64")
    total = run_reference(one, cfg, 15) + run_reference(other, cfg, 15)
    # The sky enters both runs, so subtract the sky-only light once.
    dark = one.replace(emission=np.zeros(shape + (3,), np.float32))
    total -= run_reference(dark, cfg, 15)
    np.testing.assert_allclose(run_reference(both, cfg, 15), total, rtol=1e-12, atol=1e-12)


MIRRORS = [(dims, kernel, axis) for dims, kernels in KERNELS.items() for kernel in kernels for axis in range(dims)]


@pytest.mark.parametrize("dims,kernel,axis", MIRRORS, ids=[f"{d}d-k{k}-axis{a}" for d, k, a in MIRRORS])
def test_mirror_symmetry(dims, kernel, axis):
    """A mirrored scene gives the mirrored light (to float64 rounding: the sum's order changes)."""
    rng = np.random.default_rng(11)
    scene = random_scene(rng, (6, 7, 5)[:dims], channels=1)
    flipped = Scene(transmittance=np.flip(scene.transmittance, axis), emission=np.flip(scene.dense_emission(), axis))
    cfg = config_for(scene, kernel, "clamp", self_weight=0.1, precision="float64")
    np.testing.assert_allclose(
        run_reference(flipped, cfg, 20), np.flip(run_reference(scene, cfg, 20), axis), rtol=1e-13, atol=0
    )


@settings(max_examples=25, deadline=None)
@given(scene=scene_strategy(3), kernel=st.sampled_from(KERNELS[3]), boundary=st.sampled_from(["dark", "clamp", "sky"]))
def test_solid_cells_hold_only_their_emission(scene, kernel, boundary):
    light = run_reference(scene, config_for(scene, kernel, boundary), 6)
    solid = scene.transmittance == 0
    assert np.array_equal(light[solid], scene.dense_emission()[solid])


@settings(max_examples=25, deadline=None)
@given(scene=scene_strategy(2), kernel=st.sampled_from(KERNELS[2]), boundary=st.sampled_from(["dark", "clamp", "sky"]))
def test_monotone_growth_from_dark(scene, kernel, boundary):
    """From a dark start, every cell's light never decreases (rounding is monotone too)."""
    backend = NumpyBackend(scene, config_for(scene, kernel, boundary, self_weight=0.2))
    previous = backend.read_light()
    for _ in range(10):
        backend.step(1)
        light = backend.read_light()
        assert (light >= previous).all()
        previous = light


def test_sparse_and_dense_emission_agree():
    rng = np.random.default_rng(5)
    scene = random_scene(rng, (9, 8), channels=3, axis=True)
    cfg = config_for(scene, 8, "sky")
    assert_same_light(run_reference(scene.as_sparse(), cfg, 30), run_reference(scene.as_dense(), cfg, 30))
