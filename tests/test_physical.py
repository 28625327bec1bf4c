"""The physical reference against closed forms, and the error measures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flowlight import Scene
from flowlight.study.measures import best_scale, convergence_error, fit_power, model_error, radial_profile
from flowlight.light.direct import DirectionalLight, direct_light
from flowlight.light.physical import bounce_fluence, convergence_check, fluence
from flowlight.light.traversal import exposed_faces
from flowlight.model.errors import FlowlightError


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


# ------------------------------------------------------------------ one diffuse bounce
# bounce_fluence's model (its docstring): each exposed face re-emits P = albedo *
# received per unit area as a Lambertian point source at the face's centre, intensity
# P cos(theta) / pi (3D) or P cos(theta) / 2 (2D), fluence I / r^2 (3D) or I / r (2D),
# theta from the face's normal. (These conserve power: the intensity integrated over
# the half-space in front is P.) Fluence has no receiver cosine: it is the radiance
# integrated over every direction, not the irradiance on a surface.
ALBEDO = (0.5, 0.25, 0.125)
SUN_COLOUR = (1.0, 0.5, 0.25)


def walled_scene(shape, solid, transmittance=1.0):
    """Open space of transmittance ``transmittance``, the cells ``solid`` (a mask) solid,
    with albedo ALBEDO, no emission (RGB)."""
    t = np.full(shape, transmittance, np.float32)
    t[solid] = 0.0
    albedo = np.zeros(shape + (3,), np.float32)
    albedo[solid] = ALBEDO
    return Scene(transmittance=t, emission=np.zeros(shape + (3,), np.float32), albedo=albedo)


def sun_towards_minus_x(dims, intensity=2.0):
    """A sun travelling along -x: it lights the +x faces of solid cells at normal
    incidence and no other face (n . l is 0 or negative there)."""
    return DirectionalLight(direction=(-1.0,) + (0.0,) * (dims - 1), colour=SUN_COLOUR, intensity=intensity)


def lit_faces(scene, sun):
    faces = exposed_faces(scene.transmittance)
    _, received = direct_light(scene, [sun], faces, cells=False)
    return faces, received


def one_face_fluence(shape, centre, normal, power, transmittance=1.0):
    """The closed form of one lit face at every cell centre: P cos(theta) / (pi r^2) in
    3D, P cos(theta) / (2 r) in 2D, times T^r in a uniform medium of transmittance T
    (the whole path lies in open cells), 0 behind the face's plane (numpy axis order)."""
    dims = len(shape)
    delta = np.moveaxis(np.indices(shape) + 0.5, 0, -1) - np.asarray(centre)
    r = np.linalg.norm(delta, axis=-1)
    cos = np.maximum(0.0, delta @ np.asarray(normal, np.float64)) / r
    spread = cos / (math.pi * r**2) if dims == 3 else cos / (2 * r)
    return (spread * transmittance**r)[..., None] * np.asarray(power)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_a_face_split_into_samples_is_their_sum(dims):
    """face_samples=3: the face is 3^(d-1) Lambertian points at its parts' centres, each
    with P / 3^(d-1): the closed form summed over them (float64 rounding only)."""
    shape, cell = ((7, 9), (3, 2)) if dims == 2 else ((7, 7, 9), (3, 3, 2))
    solid = np.zeros(shape, bool)
    solid[cell] = True
    scene = walled_scene(shape, solid)
    sun = sun_towards_minus_x(dims)
    faces, received = lit_faces(scene, sun)
    lit = received.any(axis=1)
    power = np.array(ALBEDO) * received[lit][0]
    centre = faces.centres[lit][0][::-1]
    offsets = (np.arange(3) + 0.5) / 3 - 0.5
    expected = 0.0
    for shift in np.array(np.meshgrid(*[offsets] * (dims - 1), indexing="ij")).reshape(dims - 1, -1).T:
        point = centre.astype(np.float64).copy()
        point[:-1] += shift  # the tangent axes: every numpy axis but x
        expected = expected + one_face_fluence(shape, point, (0.0,) * (dims - 1) + (1.0,), power / 3 ** (dims - 1))
    expected[solid] = 0.0
    np.testing.assert_allclose(bounce_fluence(scene, [sun], face_samples=3), expected, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(bounce_fluence(scene, [sun], face_samples=1), bounce_fluence(scene, [sun]))
    with pytest.raises(FlowlightError, match="face_samples"):
        bounce_fluence(scene, [sun], face_samples=0)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_one_lit_face_is_a_lambertian_point_source(dims):
    shape, cell = ((7, 9), (3, 2)) if dims == 2 else ((7, 7, 9), (3, 3, 2))
    solid = np.zeros(shape, bool)
    solid[cell] = True
    scene = walled_scene(shape, solid)
    sun = sun_towards_minus_x(dims)
    faces, received = lit_faces(scene, sun)
    # the received light first: only the +x face is lit, with the sun's full light (the
    # path runs through open cells of T = 1, the cosine is 1)
    lit = received.any(axis=1)
    assert lit.sum() == 1 and faces.normals[lit].tolist() == [[1.0] + [0.0] * (dims - 1)]
    np.testing.assert_allclose(received[lit][0], 2.0 * np.array(SUN_COLOUR), rtol=1e-15)  # float64 rounding only
    power = np.array(ALBEDO) * received[lit][0]
    centre = faces.centres[lit][0][::-1]  # (x, y[, z]) -> numpy order
    expected = one_face_fluence(shape, centre, (0.0,) * (dims - 1) + (1.0,), power)
    expected[solid] = 0.0
    actual = bounce_fluence(scene, [sun])
    # the closed form is the model itself, for one face: float64 rounding only
    np.testing.assert_allclose(actual, expected, rtol=1e-12, atol=0)
    # on the normal at distance r: P / (pi r^2) in 3D, P / (2 r) in 2D
    row = actual[cell[:-1] + (slice(cell[-1] + 1, None),)]
    r = np.arange(row.shape[0]) + 0.5
    on_normal = power / (math.pi * r[:, None] ** 2) if dims == 3 else power / (2 * r[:, None])
    np.testing.assert_allclose(row, on_normal, rtol=1e-12, atol=0)
    assert not actual[..., : cell[-1] + 1, :].any()  # behind the face's plane: nothing


@pytest.mark.parametrize(
    "side",
    [
        "plus-x",  # the face's centre lies in the open cell: its start cell must count
        "minus-x",
    ],
)
def test_one_lit_face_in_a_uniform_medium(side):
    """In a medium of transmittance T everywhere, the face's light is attenuated by
    T^r over the whole path (it starts on the face, inside no wall)."""
    shape, cell = (7, 7, 9), (3, 3, 4)
    solid = np.zeros(shape, bool)
    solid[cell] = True
    scene = walled_scene(shape, solid, transmittance=0.5)
    direction = (-1.0, 0.0, 0.0) if side == "plus-x" else (1.0, 0.0, 0.0)
    sun = DirectionalLight(direction=direction, colour=SUN_COLOUR, intensity=2.0)
    faces, received = lit_faces(scene, sun)
    lit = received.any(axis=1)
    assert lit.sum() == 1
    power = np.array(ALBEDO) * received[lit][0]  # the received light is direct_light's, checked elsewhere
    normal = faces.normals[lit][0][::-1]
    expected = one_face_fluence(shape, faces.centres[lit][0][::-1], normal, power, transmittance=0.5)
    expected[solid] = 0.0
    # optical depths are held in float32 (-ln 0.5 rounded): a relative error of about
    # depth * 2^-24 < 1e-6 over these paths
    np.testing.assert_allclose(bounce_fluence(scene, [sun]), expected, rtol=1e-6, atol=0)


def rectangle_solid_angle(y0, z0, h, ny, nz):
    """The solid angle of the rectangle [0, ny] x [0, nz] seen from the point at
    height h above (y0, z0): the integral of h / r^3 over it. Over [0, a] x [0, b] from
    above a corner it is arctan(a b / (h sqrt(a^2 + b^2 + h^2))) (odd in a and b), so a
    rectangle is the signed sum over its corners."""

    def corner(a, b):
        return math.atan(a * b / (h * math.sqrt(a * a + b * b + h * h)))

    return corner(ny - y0, nz - z0) - corner(-y0, nz - z0) - corner(ny - y0, -z0) + corner(-y0, -z0)


def lattice_excess_3d(h, reach=6):
    """How much the sum of h / r^3 over point sources on the unit lattice (the face
    centres, the target opposite one of them) exceeds the integral over the plane,
    for an infinite wall: by Poisson summation, with the plane's 2D Fourier transform
    2 pi exp(-2 pi h |k|) of h / r^3, the sum is 2 pi * sum over k in Z^2 of
    exp(-2 pi h |k|), the integral its k = 0 term."""
    k = np.indices((2 * reach + 1,) * 2).reshape(2, -1).T - reach
    norm = np.hypot(k[:, 0], k[:, 1])
    return float(2 * math.pi * np.exp(-2 * math.pi * h * norm[norm > 0]).sum())


def test_a_uniformly_lit_wall_3d_closed_form():
    """A wall of 16 x 16 faces, each receiving the same light: the fluence in front of
    it is the continuous Lambertian wall's closed form, plus the known error of
    holding the wall as point sources at the face centres.

    A Lambertian wall of uniform exitance M (here M = albedo * received) gives, by the
    model above, fluence = integral of M cos(theta) / (pi r^2) dA = (M / pi) * integral
    of h / r^3 dA = M * Omega / pi at height h, Omega the solid angle the wall fills.
    An infinite wall fills 2 pi: fluence 2 M (the irradiance on a surface facing the
    wall would be M; fluence counts light from every direction with no cosine).
    """
    n, nx = 16, 4
    solid = np.zeros((n, n, nx), bool)
    solid[:, :, 0] = True  # the wall; its +x faces lie in the plane x = 1
    scene = walled_scene(solid.shape, solid)
    sun = sun_towards_minus_x(3)
    faces, received = lit_faces(scene, sun)
    assert np.array_equal(received, np.broadcast_to(2.0 * np.array(SUN_COLOUR), received.shape))  # uniform
    exitance = np.array(ALBEDO) * 2.0 * np.array(SUN_COLOUR)
    actual = bounce_fluence(scene, [sun])
    z = y = n // 2  # the cell nearest the middle, centre (8.5, 8.5)
    for x in (1, 2, 3):
        h = x + 0.5 - 1.0
        omega = rectangle_solid_angle(y + 0.5, z + 0.5, h, n, n)
        measured = actual[z, y, x]
        # Point sources at the face centres: the sum exceeds the integral by the
        # lattice term (Poisson summation; 25% at h = 0.5, 4.0e-4 at 1.5, 8e-7 at 2.5)
        # and by the midpoint rule's edge term, (1/24) of the flux of grad(h / r^3)
        # through the wall's edges, about sum over edges at distance d of
        # h d / (6 (d^2 + h^2)^2), relative to Omega: 1.1e-4, 3.6e-4 and 6.0e-4 at
        # h = 0.5, 1.5, 2.5 for this wall. The edge term is the tolerance.
        discrete = exitance * (omega + lattice_excess_3d(h)) / math.pi
        np.testing.assert_allclose(measured, discrete, rtol=1e-3, err_msg=f"h = {h}")
        if h >= 1.5:  # far enough for the point sources to stand for the continuous wall
            np.testing.assert_allclose(measured, exitance * omega / math.pi, rtol=1e-3, err_msg=f"h = {h}")
    # already well above M at h = 1.5 (Omega / pi = 1.67 for this wall), towards 2 M
    assert (actual[z, y, 2] > 1.6 * exitance).all()


def test_a_uniformly_lit_wall_2d_closed_form():
    """The 2D wall, 64 faces long: fluence = integral of M cos(theta) / (2 r) dy =
    (M / 2) * (arctan(a1 / h) + arctan(a2 / h)) at height h, a1 and a2 the distances to
    the wall's ends (M pi / 2 for an infinite wall)."""
    length, nx = 64, 4
    solid = np.zeros((length, nx), bool)
    solid[:, 0] = True
    scene = walled_scene(solid.shape, solid)
    sun = sun_towards_minus_x(2)
    faces, received = lit_faces(scene, sun)
    assert np.array_equal(received, np.broadcast_to(2.0 * np.array(SUN_COLOUR), received.shape))
    exitance = np.array(ALBEDO) * 2.0 * np.array(SUN_COLOUR)
    actual = bounce_fluence(scene, [sun])
    y = length // 2
    a1, a2 = y + 0.5, length - (y + 0.5)
    for x in (1, 2, 3):
        h = x + 0.5 - 1.0
        continuous = exitance / 2 * (math.atan(a1 / h) + math.atan(a2 / h))
        # Point sources at the face centres, the target opposite one: for an infinite
        # wall the sum of h / (m^2 + h^2) over the integers m is pi coth(pi h) exactly,
        # the integral pi; the wall's ends add the midpoint rule's edge term, (1/24)
        # (g'(a1) + g'(a2)) with g' = 2 h a / (a^2 + h^2)^2, at most 4.2e-6 of the
        # total here (h = 2.5). That is the tolerance.
        discrete = continuous + exitance / 2 * math.pi * (1 / math.tanh(math.pi * h) - 1)
        np.testing.assert_allclose(actual[y, x], discrete, rtol=1e-5, err_msg=f"h = {h}")
        if h >= 1.5:  # the lattice term is 1.6e-4 at h = 1.5, 3e-7 at 2.5
            np.testing.assert_allclose(actual[y, x], continuous, rtol=2e-4, err_msg=f"h = {h}")
