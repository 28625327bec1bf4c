"""The resident frame's traversal jumps across clear cells (flowlight.backends.clear,
kernels/frame.cl, shaders/flow/frame.glsl's CLEAR): the same float32 values as stepping
cell by cell, bit for bit. The distance field against a brute-force count, and each
device frame's emission, direct light of the cells and light against the same frame
made with a field of zeros (no jump: the step-by-step traversal), in the fog, slab,
pillar, window and objects of tests/test_frame.py's room, under a point light, a spot
and a sun, in 2D and 3D.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from flowlight import Simulation
from flowlight.backends import clear as clear_module
from flowlight.backends.clear import clear_distance
from flowlight.light.direct import PointLight, direct_light
from flowlight.light.dynamic import DynamicSimulation

from helpers import assert_close
from test_frame import LIGHT_ATOL, LIGHT_RTOL, backend, lights_for, objects_for, room  # noqa: F401 - backend is a fixture


def _brute(t: np.ndarray, cap: int) -> np.ndarray:
    """clear_distance by counting: for each octant and cell the largest k <= cap with
    every cell c + offset (0 <= offset * sign < k per axis, inside the grid) at T == 1."""
    dims = t.ndim
    out = np.zeros((2**dims, t.size), np.uint8)
    for octant in range(2**dims):
        signs = [1 if octant >> (dims - 1 - axis) & 1 else -1 for axis in range(dims)]
        for flat, cell in enumerate(itertools.product(*(range(n) for n in t.shape))):
            k = 0
            while k < cap:
                ring = [c + s * np.arange(k + 1) for c, s in zip(cell, signs)]
                block = t[np.ix_(*[r[(r >= 0) & (r < n)] for r, n in zip(ring, t.shape)])]
                if (block != 1.0).any():
                    break
                k += 1
            out[octant, flat] = k
    return out


@pytest.mark.parametrize("shape", [(9, 11), (6, 7, 5)], ids=["2d", "3d"])
def test_clear_distance_counts_the_clear_cells_ahead(shape):
    rng = np.random.default_rng(len(shape))
    t = np.where(rng.random(shape) < 0.08, rng.choice([0.0, 0.5], size=shape), 1.0).astype(np.float32)
    np.testing.assert_array_equal(clear_distance(t, cap=4), _brute(t, 4))


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_jumps_change_no_value(backend, dims, monkeypatch):  # noqa: F811 - the fixture
    name, options = backend
    scene, lights, objects = room(dims), lights_for(dims), objects_for(dims)

    def run():
        sim = Simulation(scene, backend=name, options=options)
        dyn = DynamicSimulation(sim, lights, objects, path="device")
        got = []
        for step, objs in enumerate((objects, objects[:1], [])):
            dyn.frame(2, lights=lights[step:] + lights[:step], objects=objs)
            got += [dyn.emission(), dyn.engine.direct_cells(), sim.light]
        dyn.release()
        sim.release()
        return got

    jumped = run()
    monkeypatch.setattr(f"flowlight.backends.{name}.frame.clear_distance",
                        lambda t, cap=None: clear_module.clear_distance(t, cap=0))
    stepped = run()
    for k, (a, b) in enumerate(zip(jumped, stepped)):
        np.testing.assert_array_equal(a, b, err_msg=f"{name} {dims}D, value {k}")


def _boundary_lamps() -> tuple:
    """A 2D 32^2 room of fog (T 0.9) in solid walls, lit by a lamp on a cell boundary
    over the floor (y = 1: the lamp's cell is not clear, so no path ends among clear
    cells) and one on the left wall's face (x = 0), long open paths between: the
    traversal's path ends on a crossing, where float32 rounds the last crossing's t a
    hair below 1 (a path traced towards the light must not step past it)."""
    from flowlight import Scene

    n = 32
    t = np.zeros((n, n), np.float32)
    t[1:-1, 1:-1] = 0.9
    albedo = np.where((t == 0)[..., None], 0.5, 0.0).astype(np.float32)
    scene = Scene(transmittance=t, emission=np.zeros((n, n, 1), np.float32), albedo=albedo)
    return scene, [PointLight((15.5, 1.0), intensity=40.0), PointLight((0.0, 15.5), intensity=40.0)]


def test_a_lamp_on_a_cell_boundary_lights_what_the_host_lights(backend, monkeypatch):  # noqa: F811 - the fixture
    name, options = backend
    scene, lamps = _boundary_lamps()

    def cells():
        sim = Simulation(scene, backend=name, options=options)
        dyn = DynamicSimulation(sim, lamps, [], path="device")
        dyn.frame(1, lights=lamps, objects=[])
        got = dyn.engine.direct_cells()
        dyn.release()
        sim.release()
        return got

    host, _ = direct_light(scene, lamps)
    jumped = cells()
    assert_close(jumped, host, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * host.max(), what=f"{name}: direct light of the cells")
    monkeypatch.setattr(f"flowlight.backends.{name}.frame.clear_distance",
                        lambda t, cap=None: clear_module.clear_distance(t, cap=0))
    np.testing.assert_array_equal(jumped, cells(), err_msg=f"{name}: jumped against stepped")
