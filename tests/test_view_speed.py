"""The view's frame made cheaper (issue 24), window-free: the walls drawn per pixel as
merged faces (:func:`flowlight.apps.view.walls.merged_walls`): the same surface as the
cell faces, watertight, far fewer triangles, and the same picture within float32
rounding (the surface point is interpolated over a larger triangle), but for pixels on
an edge between two faces, which either face may own; and the auto exposure's sample
of wall vertices, kept to at most a few thousand on a large grid."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight.apps.view.walls import EXPOSURE_VERTICES, exposure_sample, exposure_stride, merged_walls, scene_walls
from flowlight.io.builtins import builtin_scene, cornell
from flowlight.io.images import auto_exposure
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Sphere
from flowlight.render.camera import Camera
from flowlight.render.surfaces import OBJECT_ALBEDO, Surfaces, static_vertex_colours, wall_surfaces

LINEAR_RTOL = 5e-5
"""The linear colour per pixel, merged against cell faces, relative to the picture's
largest colour: the surface point is interpolated over another triangle (llvmpipe's
float32 plane equations: a few ulps of coordinates up to 24, some 1e-5 cells) and the
light sampled there trilinearly, which changes here by up to about the largest colour
per cell (measured: 1.7e-5 at worst, 4e-6 at the 99th percentile)."""
EDGE_SHARE = 0.005
"""At most this share of the drawn pixels may be owned by another face (on an edge
between two, where the two meshes' edges run between other vertices)."""


def _area_by_face(surfaces: Surfaces) -> dict:
    """Twice the area of the triangles, signed along their normal, by (normal, albedo,
    emission)."""
    p = surfaces.positions[surfaces.triangles].astype(np.float64)
    n = surfaces.normals[surfaces.triangles[:, 0]].astype(np.float64)
    signed = (np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) * n).sum(axis=1)
    assert (signed > 0).all(), "a triangle faces away from the open side"
    out: dict = {}
    for k, value in enumerate(signed):
        t = surfaces.triangles[k, 0]
        key = (tuple(surfaces.normals[t]), tuple(surfaces.albedo[t]), tuple(surfaces.emission[t]))
        out[key] = out.get(key, 0.0) + value
    return out


@pytest.mark.parametrize("name", ["cornell", "corridor"])  # the lamps (emission) apart; many walls in many planes
def test_merged_walls_are_the_same_surface_watertight(name):
    walls = wall_surfaces(builtin_scene(name))
    merged = merged_walls(walls)
    assert len(merged.triangles) * 20 < len(walls.triangles), (len(merged.triangles), len(walls.triangles))
    assert 2 * len(merged.triangles) > len(merged.positions), "no rectangle's edge was split: the T-junctions untried"
    assert _area_by_face(merged) == pytest.approx(_area_by_face(walls), rel=0.0, abs=1e-9)
    # no T-junction: no vertex lies inside another triangle's edge
    points = np.unique(merged.positions.astype(np.float64), axis=0)
    tri = merged.positions[merged.triangles].astype(np.float64)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        p, q = tri[:, a][:, None], tri[:, b][:, None]  # (m, 1, 3)
        d = q - p
        t = ((points[None] - p) * d).sum(axis=-1) / (d * d).sum(axis=-1)
        near = np.linalg.norm(points[None] - (p + t[..., None] * d), axis=-1) < 1e-9
        inside = near & (t > 1e-9) & (t < 1 - 1e-9)
        assert not inside.any(), f"{int(inside.sum())} vertices lie inside an edge, the first {points[np.argwhere(inside)[0][1]]}"


def test_merged_walls_never_have_more_triangles_than_the_cell_faces():
    # scattered walls of many albedos: the fans round small neighbours outnumber what merging saves
    from scenes_for_tests import random_scene

    walls = wall_surfaces(random_scene(np.random.default_rng(0), (10, 12, 14)))
    merged = merged_walls(walls)
    assert len(merged.triangles) <= len(walls.triangles), (len(merged.triangles), len(walls.triangles))


def test_merged_walls_refuse_what_is_not_cell_faces():
    """Faces that are not one cell each are refused in one line; faces each of its own
    albedo (no two alike in a plane) are kept as they are."""
    walls = wall_surfaces(builtin_scene("cornell-bounce"))
    speckled = np.repeat(np.random.default_rng(1).random((len(walls.positions) // 4, 3)), 4, axis=0).astype(np.float32)
    alone = Surfaces(walls.positions, walls.normals, walls.triangles, speckled, walls.emission)
    assert merged_walls(alone) is alone
    stretched = Surfaces(walls.positions * 1.5, walls.normals, walls.triangles, walls.albedo, walls.emission)
    with pytest.raises(FlowlightError, match="a quad is not one cell face"):
        merged_walls(stretched)
    with pytest.raises(FlowlightError, match="not quads of four vertices"):
        merged_walls(Surfaces(walls.positions[:6], walls.normals[:6], walls.triangles[:1], walls.albedo[:6], walls.emission[:6]))


def _drawn(gl_context, pixel_walls, light, model, size=(320, 200)):
    """cornell-bounce with a sphere drawn per pixel (the renderer's four outputs, float)
    with ``pixel_walls`` (None: the cell faces), lit by ``light`` (the flow's) or, for
    the ``lpv`` model, its coefficients: the linear colour, and each pixel's normal and
    object id + 1 (0: nothing drawn) as one (h, w, 4) array."""
    from flowlight.apps.view.draw import SceneDrawer
    from flowlight.backends.gl.context import null_framebuffer

    scene = builtin_scene("cornell-bounce")
    drawer = SceneDrawer(gl_context, wall_surfaces(scene), pixel_walls=pixel_walls)
    made = []
    try:
        if model == "flow":
            drawer.set_volume(light)
        else:
            drawer.set_volume(coefficients=light)
        drawer.set_objects([Sphere((8.0, 17.0, 10.0), 3.5)], OBJECT_ALBEDO)
        with drawer.renderer.current():
            textures = [gl_context.texture(size, 4, dtype="f4") for _ in range(4)]
            depth = gl_context.depth_renderbuffer(size)
            fbo = gl_context.framebuffer(color_attachments=textures, depth_attachment=depth)
            made = [fbo, depth, *textures]
            try:
                fbo.use()
                drawer.draw((0, 0, *size), Camera(yaw=25.0, pitch=15.0, distance=30.0), "pixel", 1.0, -1.0, tone="log", alpha=0.0)
                linear, position, normal = (np.frombuffer(fbo.read(attachment=k, components=4, dtype="f4"), np.float32)
                                            .reshape(size[1], size[0], 4) for k in (1, 2, 3))
                out = linear, np.concatenate([normal[..., :3], position[..., 3:]], axis=-1)  # the primitive ids differ: left out
            finally:
                null_framebuffer(gl_context).use()  # never leave a released framebuffer bound
            assert gl_context.error == "GL_NO_ERROR"
    finally:
        with drawer.renderer.current():
            for obj in made:
                obj.release()
        drawer.release()
    return out


@pytest.mark.parametrize("model", ["flow", "lpv"])
def test_merged_walls_draw_the_cell_faces_picture(gl_context, model):
    """Per pixel (the flow's normal rule, the lpv's shading from its coefficients), the
    merged walls' picture is the cell faces' within float32 rounding wherever both drew
    the same face (the same normal); the few pixels another face owns lie on an edge
    between two faces of the cell faces' picture."""
    scene = builtin_scene("cornell-bounce")
    channels = (3,) if model == "flow" else (3, 4)  # the lpv: (v0, vx, vy, vz) a channel, v0 above the rest
    smooth = np.random.default_rng(7).random((6, 6, 6, *channels))
    if model == "lpv":
        smooth[..., 0] += 2.0
    light = np.kron(smooth, np.ones((4, 4, 4, *(1,) * len(channels)))).astype(np.float32) + 0.1  # smooth: rounding stays small
    assert light.shape[:3] == scene.shape
    (cells, cell_faces), (merged, merged_faces) = (_drawn(gl_context, walls, light, model) for walls in
                                                  (None, merged_walls(wall_surfaces(scene))))
    drawn = cell_faces[..., 3] > 0
    assert drawn.mean() > 0.5 and {1.0, 2.0} <= set(np.unique(cell_faces[..., 3])), "the walls and the sphere in view"
    same = (cell_faces == merged_faces).all(axis=-1) & drawn
    owned = (drawn | (merged_faces[..., 3] > 0)) & ~same
    assert owned.sum() <= EDGE_SHARE * drawn.sum(), f"{int(owned.sum())} of {int(drawn.sum())} pixels drawn by another face"
    scale = np.abs(cells[drawn][:, :3]).max()
    excess = np.abs(merged[same][:, :3] - cells[same][:, :3]).max(axis=-1) - LINEAR_RTOL * scale
    assert (excess <= 0).all(), f"{int((excess > 0).sum())} pixels beyond rel {LINEAR_RTOL:g}, by up to {excess.max() + LINEAR_RTOL * scale:.3g}"
    # each pixel another face owns has a neighbour of that face in the cell faces' picture: an edge
    for y, x in np.argwhere(owned):
        around = cell_faces[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2].reshape(-1, 4)
        assert (around != cell_faces[y, x]).any(axis=-1).any(), f"pixel {(y, x)} is owned by another face off any edge"


def test_the_exposure_samples_at_most_a_few_thousand_wall_vertices():
    """Every fourth wall vertex (lamps left out) where that is at most
    EXPOSURE_VERTICES (cornell-bounce: as before), a coarser stride on a larger grid,
    whose exposure is within a few hundredths of a stop of every fourth's (a point
    light's falloff on the Cornell box at 32^3)."""
    small = exposure_sample(wall_surfaces(builtin_scene("cornell-bounce")))
    assert len(small.positions) == 3102 and exposure_stride(12408) == 4
    assert exposure_stride(97960) == 24 and exposure_stride(EXPOSURE_VERTICES * 4) == 4 and exposure_stride(EXPOSURE_VERTICES * 4 + 1) == 5
    scene = cornell(32, lamps=False)
    walls = wall_surfaces(scene)
    sample = exposure_sample(walls)
    open_walls = np.flatnonzero(~walls.emission.any(axis=1))
    assert EXPOSURE_VERTICES // 2 < len(sample.positions) <= EXPOSURE_VERTICES < len(open_walls) // 4
    z, y, x = np.indices(scene.shape) + 0.5
    light = (300.0 / (1.0 + (x - 12.0) ** 2 + (y - 6.0) ** 2 + (z - 20.0) ** 2))[..., None] * np.array([1.0, 0.9, 0.8])
    light = light.astype(np.float32)
    every_fourth = open_walls[::4]
    fourth = Surfaces(walls.positions[every_fourth], walls.normals[every_fourth], np.zeros((0, 3), np.int32), walls.albedo[every_fourth],
                      walls.emission[every_fourth])
    stops = [auto_exposure(static_vertex_colours(light, s, 1.0), tone="log") for s in (fourth, sample)]
    assert abs(stops[0] - stops[1]) < 0.05, stops


def test_a_scenes_walls_are_made_once_and_read_only():
    """Sessions on the same scene (``--backend auto``'s trial opens one per engine)
    share its walls, made once and read-only; another scene's are its own."""
    walls, pixel_walls = scene_walls(builtin_scene("cornell-bounce"))
    again = scene_walls(builtin_scene("cornell-bounce"))
    assert again[0] is walls and again[1] is pixel_walls and len(pixel_walls.triangles) < len(walls.triangles)
    assert not walls.positions.flags.writeable and not pixel_walls.albedo.flags.writeable
    other = scene_walls(builtin_scene("cornell"))[0]
    assert other is not walls and len(other.positions) == len(wall_surfaces(builtin_scene("cornell")).positions)
