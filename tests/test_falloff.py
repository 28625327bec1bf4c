"""The fall-off section's local slopes (flowlight.study.falloff) and the lpv's energy at the walls
(flowlight.study.lpv_walls). Physical light is a power
law (1/r^2 in 3D, 1/r in 2D) at every radius away from the source; the lpv's 2D steady
state is not (a log(R/r) field steepens with r)."""

import numpy as np

from flowlight.backends.models import get_model
from flowlight.light.physical import fluence
from flowlight.study.falloff import field_slopes, local_slopes
from flowlight.study.lpv_walls import wall_step
from flowlight.study.scenes import open_field


def slopes_of(field: str, n: int, dims: int, at) -> list:
    scene = open_field(n, dims)
    light = fluence(scene, source_samples=1) if field == "physical" else get_model(field).steady_light(scene)
    return field_slopes(scene, light, at)


def test_physical_local_slopes_are_the_inverse_square_and_inverse_distance_laws():
    assert np.allclose(slopes_of("physical", 25, 3, (4, 6, 8)), -2.0, atol=0.06)
    assert np.allclose(slopes_of("physical", 65, 2, (4, 8, 16, 28)), -1.0, atol=0.03)


def test_lpv_2d_slope_steepens_with_r():
    slopes = slopes_of("lpv", 65, 2, (4, 8, 16, 28))
    assert all(b < a - 0.05 for a, b in zip(slopes, slopes[1:])), slopes
    assert slopes[0] > -0.6 and slopes[-1] < -2.0, slopes  # far from a power law


def test_local_slopes_of_a_power_law_and_missing_rings():
    radii = np.arange(10) + 0.5
    assert np.allclose(local_slopes(radii, radii ** -1.5, (2, 5)), -1.5)
    assert local_slopes(radii, radii ** -1.5, (10,)) == [None]  # no ring at 10.5


def test_a_lit_faces_lobe_makes_light_at_the_wall_and_an_isotropic_face_loses_its_share():
    """One step from one lit face (docs/lpv.md, "Energy at the walls"): an isotropic face
    sends 1/(2d) of its power into the wall; the two-band lobe sends negative light there,
    and the wall's discarding it leaves more than the face's power in the room (an
    independent implementation of the rule found 1.118x (2D) and 1.138x (3D))."""
    for dims, iso, lobe in ((2, 0.75, 1.1182), (3, 5 / 6, 1.1382)):
        i, w = wall_step(dims, lobe=False), wall_step(dims, lobe=True, b=2.0, steps=3)
        assert np.isclose(i["room"], iso) and np.isclose(i["wall"], 1 - iso)
        assert abs(w["room"] - lobe) < 1e-3 and w["wall"] < 0
        assert np.isclose(w["room"] + w["wall"], 1.0)  # one open-space step keeps the power
        assert np.isclose(w["kept"][0], w["room"]) and all(k < 1 for k in w["kept"][1:])  # light made at the first step only
