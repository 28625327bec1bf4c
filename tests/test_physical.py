"""The physical reference against closed forms, and the error measures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flowlight import Scene
from flowlight.study.measures import best_scale, convergence_error, fit_power, model_error, radial_profile
from flowlight.light.physical import convergence_check, fluence


def open_scene(shape, light_cell, transmittance=None):
    t = np.ones(shape, np.float32) if transmittance is None else transmittance
    e = np.zeros(shape + (1,), np.float32)
    e[light_cell] = 1.0
    return Scene(transmittance=t, emission=e)


def distances(shape, light_cell):
    coords = np.indices(shape).astype(np.float64)
    return np.sqrt(sum((c - p) ** 2 for c, p in zip(coords, light_cell)))


@pytest.mark.parametrize("dims", [2, 3])
def test_unoccluded_point_light_falls_off_as_1_over_r_in_2d_and_r2_in_3d(dims):
    shape = (21,) * dims
    light = (10,) * dims
    f = fluence(open_scene(shape, light), source_samples=1)[..., 0]
    r = distances(shape, light)
    far = r > 0
    expected = 1 / (2 * math.pi * r[far]) if dims == 2 else 1 / (4 * math.pi * r[far] ** 2)
    np.testing.assert_allclose(f[far], expected, rtol=1e-12)


def test_area_source_approaches_the_point_formula_far_away():
    shape = (31, 31)
    f = fluence(open_scene(shape, (15, 15)), source_samples=4)[..., 0]
    r = distances(shape, (15, 15))
    far = r >= 6
    np.testing.assert_allclose(f[far], 1 / (2 * math.pi * r[far]), rtol=2e-3)


def test_a_wall_casts_a_hard_shadow():
    shape = (31, 31)
    t = np.ones(shape, np.float32)
    t[10:21, 12] = 0.0  # a wall, cells y 10..20 of column x = 12
    f = fluence(open_scene(shape, (15, 5), t), source_samples=1)[..., 0]
    # Classify the cells behind the wall by geometry: the segment from the light's
    # centre (y 15.5, x 5.5) to a cell centre meets the wall column x in [12, 13)
    # within y in [10, 21) (shadow) or entirely outside it (lit).
    y, x = np.indices(shape) + 0.5
    behind = x > 13
    with np.errstate(divide="ignore", invalid="ignore"):  # the light's own column
        slope = (y - 15.5) / (x - 5.5)
    y_in, y_out = 15.5 + slope * (12 - 5.5), 15.5 + slope * (13 - 5.5)
    shadow = behind & (np.minimum(y_in, y_out) > 10) & (np.maximum(y_in, y_out) < 21)
    lit = behind & ((np.maximum(y_in, y_out) < 10) | (np.minimum(y_in, y_out) > 21))
    assert shadow.sum() > 100 and lit.sum() > 50
    assert (f[shadow] == 0).all()
    assert (f[lit] > 0).all() and (f[10:21, 6:12] > 0).all()


def test_a_half_transmitting_slab_halves_the_light_behind_it():
    shape = (31, 31)
    t = np.ones(shape, np.float32)
    t[:, 12] = 0.5
    with_slab = fluence(open_scene(shape, (15, 5), t), source_samples=1)[..., 0]
    without = fluence(open_scene(shape, (15, 5)), source_samples=1)[..., 0]
    # along the row of the light, rays cross the slab at normal incidence: length 1
    np.testing.assert_allclose(with_slab[15, 13:] / without[15, 13:], 0.5, rtol=1e-6)
    assert (with_slab[15, 6:12] == without[15, 6:12]).all()  # in front of it: unchanged


def test_the_reference_is_converged():
    # halving the step and doubling the source samples changes the fluence by < 1%
    # (a small room: a wall with a door, a 2x2 light, a half-transmitting block)
    t = np.ones((24, 24), np.float32)
    t[:, 12] = 0.0
    t[14:18, 12] = 1.0
    t[4:8, 16:20] = 0.5
    e = np.zeros((24, 24, 1), np.float32)
    e[5:7, 4:6] = 10.0
    assert convergence_check(Scene(transmittance=t, emission=e)) < 1e-2


def test_error_measures():
    rng = np.random.default_rng(0)
    p = rng.random((8, 9, 1)) + 0.1
    mask = np.ones((8, 9), bool)
    err, scale = model_error(p / 7.0, p, mask)
    assert scale == pytest.approx(7.0) and err.l2 < 1e-12 and err.max < 1e-12
    assert best_scale(np.zeros(4), np.ones(4)) == 0.0
    e = convergence_error(p * 1.01, p)
    assert e.l2 == pytest.approx(0.01) and e.max == pytest.approx(0.01 * p.max() / p.max())
    shape = (41, 41)
    r = distances(shape, (20, 20)) + 1e-9
    radii, values = radial_profile((3.0 / np.maximum(r, 0.5) ** 2)[..., None], (20.5, 20.5), max_radius=15)
    power, _ = fit_power(radii[3:], values[3:])
    assert power == pytest.approx(-2.0, abs=0.1)  # ring means of 1/r^2 over whole cells: a slight bias
    x = np.array([1.0, 2.0, 4.0, 8.0])
    assert fit_power(x, 5 * x**1.5) == pytest.approx((1.5, 5.0))
