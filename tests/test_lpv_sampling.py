"""The LPV's irradiance read-out against a numerical integral over directions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

import flowlight as fl
from flowlight import Scene
from flowlight.light.lpv_sampling import lpv_irradiance


def intensity(v, w):
    dims = len(w)
    y0, y1 = (1 / (2 * math.sqrt(math.pi)), math.sqrt(3) / (2 * math.sqrt(math.pi))) if dims == 3 else (1 / math.sqrt(2 * math.pi), 1 / math.sqrt(math.pi))
    return v[0] * y0 + y1 * np.dot(v[1:], w)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_irradiance_is_the_integral_over_the_hemisphere(dims):
    rng = np.random.default_rng(7)
    v = rng.normal(size=dims + 1)
    n = rng.normal(size=dims)
    n /= np.linalg.norm(n)
    grid = (3,) * dims
    coefficients = np.broadcast_to(v, grid + (1, dims + 1)).copy()
    got = lpv_irradiance(coefficients, np.full(dims, 1.5), n)[0]
    if dims == 2:
        f = lambda phi: intensity(v, [math.cos(phi), math.sin(phi)]) * max(0.0, -(n[0] * math.cos(phi) + n[1] * math.sin(phi)))
        expected, _ = integrate.quad(f, -math.pi, math.pi, limit=200)
    else:
        def f(th, ph):
            w = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])
            return intensity(v, w) * max(0.0, -(n @ w)) * math.sin(th)
        expected, _ = integrate.dblquad(f, 0, 2 * math.pi, 0, math.pi, epsabs=1e-9)
    assert got == pytest.approx(expected, rel=1e-6)


def test_isotropic_light_gives_pi_times_its_mean_intensity():
    scene = Scene(transmittance=np.full((4, 4, 4), 0.5, np.float32), emission=np.ones((4, 4, 4, 1), np.float32))
    sim = fl.Simulation(scene, model="lpv")
    sim.set_light(np.full((4, 4, 4, 1), 2.0, np.float32))
    e = lpv_irradiance(sim.coefficients, np.array([[1.5, 2.5, 2.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert e[0, 0] == pytest.approx(math.pi * 2.0, rel=1e-6)


def test_a_wall_facing_the_light_receives_more_than_one_facing_away():
    t = np.ones((9, 15), np.float32)
    e = np.zeros((9, 15, 1), np.float32)
    e[4, 2] = 1
    sim = fl.Simulation(Scene(transmittance=t, emission=e), model="lpv")
    sim.run_to(1e-4)
    p = np.array([[8.5, 4.5], [8.5, 4.5]])
    facing, away = lpv_irradiance(sim.coefficients, p, np.array([[-1.0, 0.0], [1.0, 0.0]]))[:, 0]
    # six cells from the light the direction is mostly forgotten (docs/lpv.md), but not all
    assert facing > 1.2 * away > 0
