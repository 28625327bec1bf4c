"""Sampling, the normal rule, geometry from the grid, dynamic objects and the
fixed-function equation (numpy)."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import FlowlightError, Scene
from flowlight.light.fixedfunction import LightSet, evaluate, reconstruct, reconstruction_error, sphere_normals
from flowlight.model.objects import Box, Sphere, coverage, with_objects
from flowlight.render.meshes import wall_mesh, wall_outlines
from flowlight.light.sampling import cell_centres, interpolate, sample


def grid2():
    # light[j, i]: row y = 0 is [0, 1], row y = 1 is [2, 3]
    return np.array([[0.0, 1.0], [2.0, 3.0]])[..., None]


@pytest.mark.parametrize(
    "point,expected",
    [
        ((0.5, 0.5), 0.0),  # the centre of cell [0, 0]
        ((1.5, 0.5), 1.0),  # cell [0, 1]: x is the last axis
        ((0.5, 1.5), 2.0),
        ((1.0, 1.0), 1.5),  # halfway between all four centres
        ((1.0, 0.5), 0.5),  # on an edge between two centres
        ((1.25, 0.75), 0.25 * 0.75 * 0 + 0.75 * 0.75 * 1 + 0.25 * 0.25 * 2 + 0.75 * 0.25 * 3),  # fx 0.75, fy 0.25
        ((-7.0, 0.5), 0.0),  # beyond the outermost centre: clamped
        ((9.0, 9.0), 3.0),
        ((0.0, 0.0), 0.0),
    ],
)
def test_bilinear_by_hand(point, expected):
    assert interpolate(grid2(), np.array(point))[0] == pytest.approx(expected, abs=1e-15)


def test_trilinear_by_hand_and_degenerate_axes():
    v = np.arange(8, dtype=np.float64).reshape(2, 2, 2, 1)  # v[z, y, x] = 4z + 2y + x
    assert interpolate(v, (1.0, 1.0, 1.0))[0] == pytest.approx(3.5)
    assert interpolate(v, (1.5, 0.5, 1.0))[0] == pytest.approx(1 + 2)  # x=1, y=0, halfway in z: 1 + 4 / 2
    # a linear field is reproduced exactly inside the centres
    rng = np.random.default_rng(0)
    z, y, x = np.indices((4, 5, 6)) + 0.5
    field = (2 * x - 3 * y + 0.5 * z + 7)[..., None]
    pts = rng.uniform(0.5, [5.5, 4.5, 3.5], (200, 3))
    np.testing.assert_allclose(interpolate(field, pts)[:, 0], 2 * pts[:, 0] - 3 * pts[:, 1] + 0.5 * pts[:, 2] + 7, rtol=1e-12)
    # one-cell axes sample the only cell
    one = np.full((1, 3, 1, 2), 5.0)
    np.testing.assert_allclose(interpolate(one, rng.uniform(-2, 4, (10, 3))), 5.0)


def test_normal_rule():
    z, y, x = np.indices((4, 5, 6)) + 0.5
    field = (x + 10)[..., None]  # brighter towards +x
    p = np.array([[2.0, 2.0, 2.0]])
    n = np.array([[1.0, 0.0, 0.0]])
    assert sample(field, p)[0, 0] == pytest.approx(12.0)
    assert sample(field, p, n, fudge=0.5)[0, 0] == pytest.approx(12.0 + 0.5 * 1.0)
    assert sample(field, p, -n, fudge=2.0)[0, 0] == pytest.approx(12.0 - 2.0)
    with pytest.raises(FlowlightError, match="normals: shape"):
        sample(field, p, np.zeros((2, 3)))
    with pytest.raises(FlowlightError, match=r"points: expected \(\.\.\., 3\)"):
        sample(field, np.zeros((1, 2)))
    assert cell_centres((2, 3))[1, 2].tolist() == [2.5, 1.5]


# ----------------------------------------------------------------------------- geometry
def test_single_solid_cell_has_six_outward_faces():
    t = np.ones((3, 3, 3), np.float32)
    t[1, 1, 1] = 0
    mesh = wall_mesh(t)
    assert mesh.quads == 6 and len(mesh.positions) == 24
    assert mesh.positions.min() == 1.0 and mesh.positions.max() == 2.0
    centre = np.array([1.5, 1.5, 1.5])
    for tri in mesh.triangles:
        p = mesh.positions[tri]
        face_centre = p.mean(axis=0)
        n = mesh.normals[tri[0]]
        assert np.dot(face_centre - centre, n) > 0  # points out of the wall, into the open cell
        assert np.dot(np.cross(p[1] - p[0], p[2] - p[0]), n) > 0  # counter-clockwise from outside


def test_merging_keeps_the_surface_and_uses_fewer_quads():
    t = np.ones((4, 6, 6), np.float32)
    t[1:3, 1:5, 1:5] = 0  # a 4 x 4 x 2 block
    merged, single = wall_mesh(t, merge=True), wall_mesh(t, merge=False)
    assert merged.quads == 6 and single.quads == 2 * 16 + 4 * 8

    def area(mesh):
        p = mesh.positions[mesh.triangles]
        return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()

    assert area(merged) == pytest.approx(area(single)) == pytest.approx(2 * 16 + 4 * 8)


def test_wall_outlines_in_2d():
    t = np.ones((4, 5), np.float32)
    t[1:3, 2] = 0  # a two-cell wall
    segments = wall_outlines(t)
    assert sorted(map(tuple, segments.reshape(-1, 4).tolist())) == sorted(
        [(2, 1, 3, 1), (2, 3, 3, 3), (2, 1, 2, 3), (3, 1, 3, 3)]
    )


def test_objects_occlude_by_their_coverage():
    scene = Scene.empty((16, 16, 16))
    ball = Sphere(centre=(8.0, 8.0, 8.0), radius=4.0)
    cover = coverage(scene.shape, ball, samples=8)
    assert cover.sum() == pytest.approx(4 / 3 * np.pi * 4**3, rel=0.02)
    glass = Box(low=(2.0, 2.0, 2.0), high=(4.0, 4.0, 4.0), opacity=0.5)
    edited = with_objects(scene, [ball, glass])
    assert edited.transmittance[8, 8, 8] == 0.0 and edited.transmittance[3, 3, 3] == 0.5
    assert edited.transmittance[0, 0, 0] == 1.0
    assert 0 < edited.transmittance[8, 8, 4] < 1  # a cell the sphere's surface cuts


# ----------------------------------------------------------------------------- fixed function
def test_fixed_function_equation_and_the_light_limit():
    lights = LightSet(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), np.array([[1.0, 0.5, 0.0], [0.0, 0.0, 2.0]]), np.array([0.1, 0.1, 0.1]))
    n = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [np.sqrt(0.5), 0, np.sqrt(0.5)]])
    out = evaluate(lights, n, albedo=np.array([1.0, 1.0, 0.5]))
    np.testing.assert_allclose(out[0], [1.1, 0.6, 0.05])
    np.testing.assert_allclose(out[1], [0.1, 0.1, 0.05])
    np.testing.assert_allclose(out[2], [0.1 + np.sqrt(0.5), 0.1 + 0.5 * np.sqrt(0.5), 0.5 * (0.1 + 2 * np.sqrt(0.5))])
    with pytest.raises(FlowlightError, match="9 directional lights; fixed-function hardware has at most 8"):
        LightSet(np.ones((9, 3)), np.ones((9, 3)), np.zeros(3))
    with pytest.raises(FlowlightError, match="count: 9 lights"):
        reconstruct(np.ones((3, 3, 3, 1)), (1.5, 1.5, 1.5), count=9)


@pytest.mark.parametrize("strategy", ["corners", "nnls"])
def test_uniform_light_is_reconstructed_exactly(strategy):
    light = np.full((5, 5, 5, 3), 2.0)
    lights = reconstruct(light, (2.5, 2.5, 2.5), strategy)
    assert len(lights.directions) <= 8
    np.testing.assert_allclose(evaluate(lights, sphere_normals(3)), 2.0, atol=1e-9)


def test_nnls_fits_a_gradient_better_than_the_corners():
    z, y, x = np.indices((9, 9, 9)) + 0.5
    light = np.stack([x + 5, y + 5, 20 - z], axis=-1)
    p = np.array([[4.5, 4.5, 4.5]])
    worst = {s: reconstruction_error(light, p, s, fudge=2.0)[0][0] for s in ("corners", "nnls")}
    assert worst["nnls"] < worst["corners"]
    assert worst["nnls"] < 0.1
    one = reconstruction_error(light, p, "nnls", count=1, fudge=2.0)[0][0]
    assert one > worst["nnls"]  # more lights, less error
