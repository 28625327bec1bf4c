"""Numerical extremes: every backend stays correct, or fails loudly and clearly."""

from __future__ import annotations

import os
import signal
import textwrap

import numpy as np
import pytest

import naive
from conftest import assert_same_light
from flowlight import FlowlightError, Scene, Simulation, steady_state
from flowlight.model.config import KERNELS
from flowlight.model.errors import LightOverflowError, NotConvergentError
from helpers import python_script

BACKENDS = ["numpy", "opencl", "gl"]
SLOW = os.environ.get("FLOWLIGHT_SLOW") == "1"


def two_lights(bright: float, faint: float, shape=(9, 17)):
    """A bright and a faint light in two rooms split by a wall."""
    t = np.ones(shape, np.float32)
    t[:, shape[1] // 2] = 0.0
    e = np.zeros(shape + (1,), np.float32)
    e[shape[0] // 2, 2] = bright
    e[shape[0] // 2, shape[1] - 3] = faint
    return Scene(transmittance=t, emission=e)


@pytest.mark.parametrize("backend", BACKENDS)
def test_emission_from_1e30_to_1e_30_in_one_scene(backend):
    scene = two_lights(1e30, 1e-30)
    sim = Simulation(scene, backend=backend)
    sim.step(300)
    light = sim.light
    exact = steady_state(scene, kernel=4)
    right = (slice(None), slice(scene.shape[1] // 2 + 1, None))
    left = (slice(None), slice(0, scene.shape[1] // 2))
    # both rooms carry their own light, 60 orders of magnitude apart, to float32 accuracy
    np.testing.assert_allclose(light[left], exact[left], rtol=1e-4, atol=0)
    near_faint = light[right][exact[right] > 1e-34]
    assert near_faint.size > 10 and (near_faint > 0).all()
    np.testing.assert_allclose(light[right][exact[right] > 1e-36], exact[right][exact[right] > 1e-36], rtol=1e-3)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("precision,bright", [("float32", 3e38), ("float16", 60000.0)])
def test_overflow_is_reported_with_iteration_and_cells(backend, precision, bright):
    scene = two_lights(bright, 1.0)
    sim = Simulation(scene, backend=backend, precision=precision)
    with pytest.raises(LightOverflowError, match=rf"light overflowed {precision} storage at iteration (\d+): 1 cell\(s\) became Inf, the first at cell \(y=4, x=2\)") as info:
        sim.run(50)
    assert info.value.iteration == 3  # E, then E + T * (E / 4) ... overflows at the third step
    assert info.value.cells.tolist() == [[4, 2]]
    # kept at the last finite iteration, never NaN
    assert sim.iterations == 2
    light = sim.light
    assert np.isfinite(light).all()


@pytest.mark.parametrize("backend", BACKENDS)
def test_float16_at_its_limits_matches_half_storage(backend):
    # a light near float16's largest value and a glow deep in its subnormals
    scene = two_lights(16000.0, 1e-6)
    sim = Simulation(scene, backend=backend, precision="float16")
    sim.step(40)
    expected = naive.run(scene.transmittance, scene.dense_emission(), 40, 4, "dark", store=np.float16)
    assert_same_light(sim.light, expected)
    assert (np.abs(sim.light[sim.light > 0]) < 6.1e-5).any()  # subnormal halves are kept


def fixed_point(scene, backend, **settings):
    """Iterate until the float32 light repeats itself bit for bit; from there on every
    iteration gives the same light, so this is the light after 10^6 iterations too."""
    sim = Simulation(scene, backend=backend, **settings)
    previous = sim.light
    while True:
        sim.step(64)
        light = sim.light
        if np.array_equal(light, previous):
            return sim, light
        previous = light
        assert sim.iterations < 200_000


@pytest.mark.parametrize("backend", ["numpy", "opencl", pytest.param("gl", marks=pytest.mark.slow)])  # gl: 8 CPU-s
def test_long_runs_reach_the_steady_state_and_stay(backend):
    t = np.ones((5, 6), np.float32)
    t[0, 0] = 0.5
    t[2, 3] = 0.0
    e = np.zeros((5, 6, 2 + 1), np.float32)
    e[1, 1] = (3.0, 1.0, 0.25)
    scene = Scene(transmittance=t, emission=e)
    sim, light = fixed_point(scene, "numpy")
    exact = steady_state(scene, kernel=4)
    assert np.abs(light - exact).max() / np.abs(exact).max() < 1e-6
    sim.step(1)
    assert_same_light(sim.light, light)  # the next iteration changes nothing: no drift, ever
    # The bitwise fixed point above (reached after about 200 iterations) already proves
    # every later iteration; the engines run past 2^16 by default (where a 16-bit count
    # or parity would have wrapped), the numpy reference 10^4; FLOWLIGHT_SLOW=1 runs 10^6
    # on every backend (llvmpipe's cost per pass makes that about a minute on GL).
    iterations = 10**6 if SLOW else {"numpy": 10**4, "opencl": 2**16 + 1000, "gl": 2**16 + 1000}[backend]
    other = Simulation(scene, backend=backend)
    other.step(iterations)
    assert_same_light(other.light, light)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (7, 1), (1, 1, 1), (1, 5, 4), (4, 1, 1), (2, 1, 3)], ids=lambda s: "x".join(map(str, s)))
def test_degenerate_grids(backend, shape):
    rng = np.random.default_rng(len(shape) * 100 + sum(shape))
    t = rng.choice(np.array([0.4, 0.9, 1.0], np.float32), shape)
    e = rng.uniform(0, 2, shape + (3,)).astype(np.float32)
    scene = Scene(transmittance=t, emission=e)
    kernel = KERNELS[len(shape)][-1]  # the fullest kernel of the dimension
    for boundary in ("dark", "clamp", (0.5, 0.25, 1.0)):
        sim = Simulation(scene, backend=backend, kernel=kernel, boundary=boundary, self_weight=0.1)
        sim.step(9)
        expected = naive.run(t, e, 9, kernel, boundary if isinstance(boundary, str) else boundary, self_weight=0.1)
        assert_same_light(sim.light, expected)


@pytest.mark.parametrize("backend", BACKENDS)
def test_non_converging_setups_are_refused(backend):
    box = Scene(transmittance=np.ones((4, 4, 4), np.float32), emission=np.ones((4, 4, 4, 1), np.float32))
    with pytest.raises(NotConvergentError, match="loses no light"):
        Simulation(box, backend=backend, boundary="clamp")
    with pytest.raises(FlowlightError, match="self_weight"):
        Simulation(box, backend=backend, self_weight=1.0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_grid_too_large_is_refused_before_allocating(backend, monkeypatch):
    monkeypatch.setenv("FLOWLIGHT_MEMORY_LIMIT", "64M")
    scene = Scene.empty((2048, 2048), channels=3)
    with pytest.raises(FlowlightError, match="needs about .* GiB, more than the 0.1 GiB of memory available"):
        Simulation(scene, backend=backend)


def test_an_interrupted_write_leaves_no_half_written_file(tmp_path):
    """Kill a process in the middle of writing a light file: the target is either the old
    file or absent, never a partial one. (The process kills itself there, forked from
    the session's fork server.)"""
    target = tmp_path / "light.npy"
    target.write_bytes(b"old contents")
    script = tmp_path / "killed.py"
    script.write_text(textwrap.dedent(
        f"""
        import os, signal, numpy as np
        import flowlight.io.scenefiles as io
        def killed_save(f, arr, **kw):
            f.write(b"partial" * 1000); f.flush()
            print("writing", flush=True)
            os.kill(os.getpid(), signal.SIGKILL)
        np.save = killed_save
        io.save_light({str(target)!r}, np.zeros((4, 4, 1), np.float32))
        """
    ))
    done = python_script(script, timeout=60)
    assert done.stdout.strip() == "writing" and done.returncode == -signal.SIGKILL, (done.returncode, done.stderr)
    assert target.read_bytes() == b"old contents"


@pytest.mark.parametrize("backend", [b for b in BACKENDS if b != "numpy"])
def test_subnormals_far_down_a_dim_corridor(backend):
    """A light at one end of a long corridor of low transmittance: far cells fall into
    float32's subnormals. A backend that flushes them may differ there by at most
    DESIGN.md's 2^-120; everywhere else it is bit-identical."""
    from flowlight.model.compare import SUBNORMAL_SLACK, compare

    t = np.full((3, 96), 0.25, np.float32)
    t[0] = t[2] = 0.0
    e = np.zeros((3, 96, 1), np.float32)
    e[1, 1] = 1.0
    scene = Scene(transmittance=t, emission=e)
    reference = Simulation(scene)
    reference.step(200)
    ref = reference.light
    tiny = np.finfo(np.float32).tiny
    assert ((ref > 0) & (ref < tiny)).any(), "the scene produces subnormals"
    other = Simulation(scene, backend=backend)
    other.step(200)
    result = compare(other.light, ref, atol=SUBNORMAL_SLACK)
    assert result.ok, str(result)
