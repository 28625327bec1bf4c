"""The renderer (flowlight.render) on Mesa llvmpipe through EGL: the GLSL sampler against
flowlight.light.sampling, rendered pixels against the numpy evaluation of the same surface
point, the fixed-function mode's limits, the command line.

Tolerances, float32 GPU against float64 numpy:

- sampler: |gpu - numpy| <= 1e-5 * max|V| + 1e-5 * |numpy|. The GPU forms the
  position, the fractions and the blends in float32 (relative rounding 6e-8 per
  operation on coordinates up to ~30 cells, so a fraction is off by up to ~2e-6 and a
  blend by that times the difference of neighbouring cells, never more than max|V|).
- rendered pixels: the same rule, evaluated on the host at the surface point the
  fragment wrote (float32), so only the sampler's rounding remains: 1e-5.
- Gouraud pixels (fixed-function): 2e-4 * max|colour|: the rasteriser's perspective-correct
  barycentrics are float32 and are recomputed on the host from the interpolated
  position, itself rounded; both carry ~1e-6-relative errors times the colour's change
  across a triangle.
- the fixed-function vertex shader against numpy's equation: 1e-5 relative (a sum of at
  most nine float32 products).
- the per-pixel fragment shader at the wall vertices against the host's fixed-function
  vertex colours: none, bit for bit (both float32, the same operations in the same order;
  the shader's blends are ``precise``).
"""

from __future__ import annotations

import re
import types

import moderngl
import numpy as np
import pytest

from flowlight import resources
from flowlight.light import fixedfunction
from flowlight.light.direct import PointLight
from flowlight.model.compare import compare
import flowlight.render as R
from flowlight.render import renderer as gl_renderer
from flowlight.render.eightlights import open_cell_centres
from flowlight.render.renderer import FIXED_FUNCTION, GLSL_VERSION
from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere
from flowlight.io.images import read_image, read_picture, tone_map
from flowlight.light.sampling import interpolate, sample
from flowlight.model.scene import Scene

from helpers import assert_close

SAMPLER_RTOL = 1e-5
SAMPLER_ATOL_SCALE = 1e-5
GOURAUD_ATOL_SCALE = 2e-4
EQUATION_RTOL = 1e-5


# ------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="session")
def renderer(gl_context):
    r = R.Renderer(gl_context)
    yield r
    r.release()


@pytest.fixture(autouse=True)
def gl_errors(gl_context):
    """Each test starts and ends with no GL error pending."""
    assert gl_context.error == "GL_NO_ERROR"
    yield
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def session_default(renderer, monkeypatch):
    """Calls without a renderer (the CLI) draw on the session's context too."""
    monkeypatch.setattr(gl_renderer, "_DEFAULT", renderer)
    return renderer


@pytest.fixture(scope="module")
def cornell():
    scene = builtin_scene("cornell")
    return scene, R.simulate(scene, tolerance=1e-3)


OBJECTS = [Sphere((8.0, 17.0, 10.0), 3.0), Box((13.0, 18.0, 6.0), (16.0, 22.5, 9.0))]
CAMERA = R.Camera(20.0, 15.0, 40.0)


# ------------------------------------------------------------------------- sampler
SAMPLER_GRIDS = {
    "2d-5x7": (5, 7),
    "2d-1x9": (1, 9),
    "2d-13x4": (13, 4),
    "3d-5x7x9": (5, 7, 9),  # 5 slices in 3 columns: the atlas's last row half empty
    "3d-7x3x4": (7, 3, 4),
    "3d-11x6x5": (11, 6, 5),
    "3d-1x4x6": (1, 4, 6),
    "3d-2x1x3": (2, 1, 3),
}


def _random_case(grid, seed, channels=3, points=1500):
    rng = np.random.default_rng(seed)
    light = (rng.random(grid + (channels,)) * 50.0).astype(np.float32)
    dims = len(grid)
    upper = np.array(grid[::-1], np.float64)  # (x, y[, z]) extents
    p = rng.uniform(-1.5, upper + 1.5, size=(points, dims))  # beyond the edges too: the clamp
    n = rng.normal(size=(points, dims))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return light, p, n


@pytest.mark.parametrize("grid", list(SAMPLER_GRIDS.values()), ids=list(SAMPLER_GRIDS))
def test_glsl_sampler_matches_numpy(renderer, grid):
    light, points, _ = _random_case(grid, seed=len(grid) * 100 + sum(grid))
    gpu = renderer.sample_points(light, points)
    expected = interpolate(light, points)
    assert_close(gpu, expected, atol=SAMPLER_ATOL_SCALE * light.max(), rtol=SAMPLER_RTOL, what="sample_volume", where=points)


@pytest.mark.parametrize("grid", [SAMPLER_GRIDS["2d-5x7"], SAMPLER_GRIDS["3d-5x7x9"], SAMPLER_GRIDS["3d-11x6x5"]], ids=["2d-5x7", "3d-5x7x9", "3d-11x6x5"])
@pytest.mark.parametrize("fudge", [1.0, 0.6, 2.5])
def test_glsl_normal_rule_matches_numpy(renderer, grid, fudge):
    light, points, normals = _random_case(grid, seed=7 + len(grid))
    gpu = renderer.sample_points(light, points, normals, fudge)
    expected = sample(light, points, normals, fudge)
    scale = SAMPLER_ATOL_SCALE * light.max() * (1 + 2 * abs(fudge))
    assert_close(gpu, expected, atol=scale, rtol=SAMPLER_RTOL, what="sample_normal_rule", where=points)


def test_glsl_sampler_is_exact_at_cell_centres(renderer):
    """At a centre every fraction is 0: the cell's own value, bit for bit (grey: one
    channel drawn as three)."""
    light = np.random.default_rng(3).random((5, 7, 9, 1)).astype(np.float32)
    from flowlight.light.sampling import cell_centres

    centres = cell_centres(light.shape[:3]).reshape(-1, 3)
    gpu = renderer.sample_points(light, centres)
    assert np.array_equal(gpu, np.repeat(light.reshape(-1, 1), 3, axis=1))


# ---------------------------------------------------------------- rendered pixels
def _expected_pixel_colours(result, light, fudge):
    """albedo * normal rule + emission at each drawn pixel's own surface point."""
    ids = result.position[..., 3].round().astype(int)
    mask = ids > 0
    p = result.position[mask][:, :3].astype(np.float64)
    n = result.normal[mask][:, :3].astype(np.float64)
    prim = result.normal[mask][:, 3].round().astype(int)
    surfaces = [result.walls] + result.objects
    albedo = np.empty((mask.sum(), 3))
    emission = np.empty((mask.sum(), 3))
    for object_id, surf in enumerate(surfaces, start=1):
        sel = ids[mask] == object_id
        first_vertex = surf.triangles[prim[sel], 0]
        albedo[sel] = surf.albedo[first_vertex]
        emission[sel] = surf.emission[first_vertex]
    expected = albedo * sample(light, p, n, fudge) + emission
    return mask, expected, p


def _barycentric_colours(result, vertex_colours):
    """Gouraud on the host: each drawn pixel's colour from its triangle's vertex colours
    and the barycentric coordinates of its surface point."""
    ids = result.position[..., 3].round().astype(int)
    mask = ids > 0
    p = result.position[mask][:, :3].astype(np.float64)
    prim = result.normal[mask][:, 3].round().astype(int)
    out = np.empty((mask.sum(), 3))
    for object_id, (surf, colours) in enumerate(zip([result.walls] + result.objects, vertex_colours), start=1):
        sel = ids[mask] == object_id
        tri = surf.triangles[prim[sel]]
        a, b, c = (surf.positions[tri[:, k]].astype(np.float64) for k in range(3))
        e1, e2, d = b - a, c - a, p[sel] - a
        d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
        d20, d21 = (d * e1).sum(1), (d * e2).sum(1)
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        u = 1.0 - v - w
        out[sel] = u[:, None] * colours[tri[:, 0]] + v[:, None] * colours[tri[:, 1]] + w[:, None] * colours[tri[:, 2]]
    return mask, out, p


@pytest.mark.parametrize("fudge", [1.0, 0.5])
def test_pixel_mode_pixels_match_numpy(renderer, cornell, fudge):
    scene, light = cornell
    result = R.render(scene, light, mode="pixel", camera=CAMERA, fudge=fudge, size=(96, 80), objects=OBJECTS, renderer=renderer)
    mask, expected, points = _expected_pixel_colours(result, light, fudge)
    ids = result.position[..., 3].round().astype(int)
    assert mask.mean() > 0.5 and {1, 2, 3} <= set(np.unique(ids[mask]))  # walls and both objects in view
    assert_close(result.linear[mask], expected, atol=SAMPLER_ATOL_SCALE * light.max(), rtol=SAMPLER_RTOL, what="per-pixel colour", where=points)


def test_fixed_function_pixels_are_gouraud_of_host_vertex_colours(renderer, cornell):
    scene, light = cornell
    result = R.render(scene, light, mode="fixed-function", camera=CAMERA, size=(96, 80), objects=OBJECTS, strategy="nnls", renderer=renderer)
    colours = [R.static_vertex_colours(light, result.walls, 1.0)]
    colours += [R.object_vertex_colours(lights, surf) for lights, surf in zip(result.light_sets, result.objects)]
    mask, expected, points = _barycentric_colours(result, colours)
    assert_close(result.linear[mask], expected, atol=GOURAUD_ATOL_SCALE * expected.max(), rtol=GOURAUD_ATOL_SCALE, what="Gouraud colour", where=points)


def test_known_surface_point_in_the_middle_of_the_view(renderer, cornell):
    """Looking straight at the back wall's inner face (z = 23), the centre pixel sees
    (12, 12, 23) with the normal (0, 0, -1), to within a pixel's footprint."""
    scene, light = cornell
    camera = R.Camera(0.0, 0.0, 30.0, (12.0, 12.0, 12.0))
    result = R.render(scene, light, camera=camera, size=(33, 33), ctx=renderer.ctx)  # a context passed in
    x, y, z, object_id = result.position[16, 16]
    assert object_id == 1
    footprint = 2 * np.tan(np.radians(camera.fov / 2)) * (30.0 + 11.0) / 33
    assert abs(x - 12) < footprint and abs(y - 12) < footprint and z == pytest.approx(23.0, abs=1e-4)
    assert tuple(result.normal[16, 16, :3]) == (0.0, 0.0, -1.0)
    wall = 0.73 * sample(light, np.array([[x, y, z]]), np.array([[0.0, 0.0, -1.0]]), 1.0)[0]
    assert np.allclose(result.linear[16, 16], wall, rtol=1e-5, atol=1e-5 * light.max())
    # the red wall on the left of the view, the green on the right
    row = result.linear[16]
    assert row[2, 0] > row[2, 1] and row[-3, 1] > row[-3, 0]


def test_tone_map_in_the_shader_is_the_documented_one(renderer, cornell):
    scene, light = cornell
    result = R.render(scene, light, camera=CAMERA, size=(64, 64), exposure=-3.5, renderer=renderer)
    drawn = result.position[..., 3] > 0
    expected = np.round(tone_map(result.linear[drawn], -3.5) * 255.0)
    # 8-bit rounding of float32 against float64: at most one step, rarely
    diff = np.abs(result.display[drawn].astype(int) - expected)
    assert diff.max() <= 1 and (diff > 0).mean() < 0.01


def test_pixel_and_fixed_function_agree_at_every_vertex(renderer, cornell):
    """DESIGN: at every vertex the two modes agree exactly. The per-pixel fragment shader
    is run at each wall vertex (a one-pixel point each) and compared, bit for bit, with
    the host's float32 vertex colour that the fixed-function mode interpolates: both do
    the normal rule's float32 operations in the same order (the shader's ``precise``
    forbids fused multiply-adds and rewriting the blends into a lerp). The wall normals
    are axis-aligned, so ``normalize`` in the shader returns them unchanged."""
    scene, light = cornell
    walls = R.wall_surfaces(scene)
    for fudge in (1.0, 0.7):
        gpu = renderer.pixel_colours_at_vertices(light, walls, fudge)
        host = R.static_vertex_colours(light, walls, fudge)
        found = compare(gpu, host)
        where = "" if found.worst_index is None else f", vertex at {walls.positions[found.worst_index[0]]}"
        assert found.differing == 0, f"vertex colours (fudge {fudge}): {found}{where}"


def test_probes_on_a_device_volume_are_the_host_colours(renderer, cornell):
    """VolumeProbes (render/sample_colour.vert, render/sample_probe.vert by transform
    feedback) on a volume texture already on the device: the wall vertices' colours
    bit for bit the host's static_vertex_colours, written into a given vertex buffer
    the same; a few points' normal rule the host's float32 sample, bit for bit."""
    from flowlight.render.probes import VolumeProbes

    scene, light = cornell
    walls = R.wall_surfaces(scene)
    probes = VolumeProbes(renderer)
    volume = renderer.upload_volume(light)
    with renderer.current():
        into = renderer.ctx.buffer(reserve=len(walls.positions) * 12)
    try:
        for fudge in (1.0, 0.7):
            found = compare(probes.colours(volume, walls, fudge), R.static_vertex_colours(light, walls, fudge))
            assert found.differing == 0, f"vertex colours (fudge {fudge}): {found}"
        probes.write_colours(volume, walls, 0.7, into)
        with renderer.current():
            written = np.frombuffer(into.read(), np.float32).reshape(-1, 3)
        assert np.array_equal(written, R.static_vertex_colours(light, walls, 0.7))
        points = np.array([[4.2, 7.9, 10.1], [12.5, 3.3, 20.0], [0.1, 23.9, 5.5]])
        normals = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.6, 0.0, 0.8]])
        found = compare(probes.sample(volume, points, normals, 1.3), sample(light, points, normals, 1.3, dtype=np.float32))
        assert found.differing == 0, str(found)
    finally:
        probes.release()
        with renderer.current():
            into.release()
            volume[0].release()


@pytest.mark.parametrize("strategy", fixedfunction.STRATEGIES)
@pytest.mark.parametrize("count", [1, 3, 8])
def test_fixed_function_vertex_shader_matches_numpy_equation(renderer, cornell, strategy, count):
    scene, light = cornell
    for obj in OBJECTS:
        surf = R.object_surfaces(obj, albedo=(0.9, 0.5, 0.3))
        lights = R.object_lights(light, obj, strategy, count)
        assert len(lights.directions) <= count
        gpu = renderer.ff_object_colours(lights, surf)
        host = R.object_vertex_colours(lights, surf)
        assert_close(gpu, host, atol=EQUATION_RTOL * max(host.max(), 1e-30), rtol=EQUATION_RTOL, what=f"fixed-function equation {strategy}/{count}", where=surf.positions)


def test_fixed_function_vertex_shader_random_lights(renderer):
    rng = np.random.default_rng(11)
    surf = R.object_surfaces(Sphere((0.0, 0.0, 0.0), 1.0), albedo=(0.5, 1.0, 0.25))
    for k in range(0, 9):
        d = rng.normal(size=(k, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        lights = fixedfunction.LightSet(d, rng.random((k, 3)) * 5, rng.random(3))
        host = R.object_vertex_colours(lights, surf)
        assert_close(renderer.ff_object_colours(lights, surf), host, atol=EQUATION_RTOL * host.max(), rtol=EQUATION_RTOL, what=f"{k} random lights")


# ----------------------------------------------------------- fixed-function limits
# Every GL type through which a shader reads memory other than its attributes and plain
# uniforms (the GL type tokens of glcorearb.h, GL 4.6 core table 7.3): the samplers
# (float, int, unsigned: 1D to cube-map arrays, shadow, rectangle, buffer, multisample),
# the images (image*, iimage*, uimage*) and the atomic counter.
SAMPLER_TYPES = {*range(0x8B5D, 0x8B65), *range(0x8DC0, 0x8DC6), *range(0x8DC9, 0x8DD9), *range(0x900C, 0x9010), *range(0x9108, 0x910E)}
IMAGE_TYPES = set(range(0x904C, 0x906D))
OPAQUE_TYPES = SAMPLER_TYPES | IMAGE_TYPES | {0x92DB}  # GL_UNSIGNED_INT_ATOMIC_COUNTER
# ... and the GLSL words for them: every sampler type (sampler*, isampler*, usampler*),
# image type and function (image*, iimage*, uimage*, imageLoad, imageSize...), texture
# function (texture*, texelFetch*), buffer block and atomic counter; the volume's names.
READ_WORDS = ("sampler", "image", "texture", "texel", "buffer", "atomic", "u_volume", "sample_volume", "volume_cell")
UNIFORM_BLOCK = re.compile(r"\buniform\s+\w+\s*\{")


def driver_reads(program) -> list[str]:
    """What the driver reports ``program`` could read the volume through: an opaque
    uniform (sampler, image, atomic counter), a uniform or storage block, or a plain
    uniform array longer than the eight lights'."""
    found = []
    for name in program:
        member = program[name]
        if isinstance(member, (moderngl.UniformBlock, moderngl.StorageBlock)):
            found.append(f"{type(member).__name__} {name}")
        elif isinstance(member, moderngl.Uniform) and member.gl_type in OPAQUE_TYPES:
            found.append(f"{name} (GL type {member.gl_type:#x})")
        elif isinstance(member, moderngl.Uniform) and member.array_length > fixedfunction.MAX_LIGHTS:
            found.append(f"{name}[{member.array_length}]")
    return found


def source_reads(source: str) -> list[str]:
    """The words above, and uniform blocks, in GLSL ``source`` (comments left out)."""
    code = re.sub(r"/\*.*?\*/", " ", source, flags=re.S)
    code = "\n".join(line.split("//")[0] for line in code.splitlines())
    return [word for word in READ_WORDS if word in code] + (["uniform block"] if UNIFORM_BLOCK.search(code) else [])


def program_source(vertex: str, fragment: str, defines: dict) -> str:
    return "\n".join(resources.glsl(name, version=GLSL_VERSION, defines=defines) for name in (vertex, fragment))


@pytest.mark.parametrize("kind", list(FIXED_FUNCTION))
def test_fixed_function_programs_read_no_volume(renderer, kind):
    """The programs the fixed-function mode draws with: no way to the volume among their
    active resources, none in their sources."""
    assert driver_reads(renderer.fixed_function_program(kind)) == []
    assert source_reads(program_source(*FIXED_FUNCTION[kind])) == []


def test_the_per_pixel_program_reads_the_volume(renderer):
    """The control: the check sees the per-pixel program's sampler."""
    defines = {"DIMS": 3}
    pixel = renderer.program("render/pixel.vert", "render/pixel.frag", defines=defines)
    assert driver_reads(pixel) == [f"u_volume (GL type {0x8B5E:#x})"]  # GL_SAMPLER_2D
    assert {"sampler", "texel", "u_volume", "sample_volume"} <= set(source_reads(program_source("render/pixel.vert", "render/pixel.frag", defines)))


# Fragment shaders that read a volume in ways the fixed-function check must catch:
# (declaration, an expression that reads it, whether GLSL words give it away).
OFFENDERS = {
    "imageLoad": ("layout(rgba32f, binding = 0) uniform readonly image2D u_cells;", "imageLoad(u_cells, ivec2(v_position.xy)).rgb", True),
    "isampler2D": ("uniform isampler2D u_cells;", "vec3(texelFetch(u_cells, ivec2(v_position.xy), 0).rgb)", True),
    "usamplerBuffer": ("uniform usamplerBuffer u_cells;", "vec3(texelFetch(u_cells, int(v_position.x)).rgb)", True),
    "storage-buffer": ("layout(std430, binding = 0) buffer Cells { vec4 cells[]; };", "cells[int(v_position.x)].rgb", True),
    "uniform-block": ("layout(std140) uniform Cells { vec4 cells[256]; };", "cells[int(v_position.x)].rgb", True),
    "uniform-array": ("uniform vec3 u_cells[64];", "u_cells[int(v_position.x)]", False),
}


@pytest.mark.parametrize("case", list(OFFENDERS.values()), ids=list(OFFENDERS))
def test_the_fixed_function_check_catches_a_volume_read(renderer, case):
    declaration, read, has_words = case
    fragment = f"""{GLSL_VERSION}
in vec3 v_colour;
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 out_display;
{declaration}
void main() {{
    out_display = vec4(v_colour + {read}, 1.0);
}}
"""
    vertex = resources.glsl(FIXED_FUNCTION["static"][0], version=GLSL_VERSION)
    with renderer.ctx:  # the renderer leaves no context current between its calls
        program = renderer.ctx.program(vertex_shader=vertex, fragment_shader=fragment)
        try:
            assert driver_reads(program), "the driver check missed it"
        finally:
            program.release()
    assert bool(source_reads(fragment)) == has_words


def test_the_object_program_holds_eight_lights(renderer):
    """The limit as the GL driver reports it for the renderer's own fixed-function object
    program (drawn, and its vertex stage read back by transform feedback): light arrays of
    eight."""
    for program in (renderer.fixed_function_program("object"), renderer.fixed_function_program("object", varyings=("v_colour",))):
        lengths = {name: program[name].array_length for name in ("u_light_directions", "u_light_colours")}
        assert lengths == {"u_light_directions": 8, "u_light_colours": 8}, lengths


def test_at_most_eight_lights_a_ninth_refused(renderer, cornell):
    scene, light = cornell
    nine = np.tile(np.array([[0.0, 0.0, 1.0]]), (9, 1))
    with pytest.raises(FlowlightError, match="at most 8"):
        fixedfunction.LightSet(nine, np.ones((9, 3)), np.zeros(3))
    with pytest.raises(FlowlightError, match="at most 8"):  # the GL upload checks too
        renderer.ff_object_colours(types.SimpleNamespace(directions=nine, colours=np.ones((9, 3)), ambient=np.zeros(3)), R.object_surfaces(OBJECTS[0]))
    with pytest.raises(FlowlightError, match="1 to 8"):
        R.render(scene, light, mode="fixed-function", objects=OBJECTS[:1], lights_per_object=9, size=(8, 8), renderer=renderer)
    result = R.render(scene, light, mode="fixed-function", objects=OBJECTS, lights_per_object=8, size=(16, 16), renderer=renderer)
    assert all(len(ls.directions) <= 8 for ls in result.light_sets) and len(result.light_sets) == 2


def test_corner_errors_in_bulk_are_those_of_each_reconstruction(cornell):
    """reconstruction_error's corners, many cells at a time, against reconstruct and
    evaluate at one cell at a time: the same lights, so the same error up to the order
    in which the equation's sums are taken (einsum against matmul: 1e-16 relative)."""
    scene, light = cornell
    _, centres = open_cell_centres(scene.transmittance, stride=5)
    normals = fixedfunction.sphere_normals(3, 96)
    for count in (8, 3):
        worst, mean = fixedfunction.reconstruction_error(light, centres, "corners", count)
        expected = []
        for p in centres:
            truth = fixedfunction.normal_rule(light, p, normals, 1.0)
            diff = np.abs(fixedfunction.evaluate(fixedfunction.reconstruct(light, p, "corners", count), normals) - truth)
            expected.append((diff.max() / np.abs(truth).max(), diff.mean() / np.abs(truth).max()))
        assert_close(np.stack([worst, mean], axis=1), np.array(expected), atol=1e-15, rtol=1e-12, what=f"corner errors, {count} lights", where=centres)


def test_ff_errors_command_writes_atlases_picture_and_tables(tmp_path):
    from flowlight.io.builtins import cornell as small_cornell
    from flowlight.io.scenefiles import save_scene

    save_scene(tmp_path / "small.npz", small_cornell(12))
    doc = tmp_path / "render.md"
    doc.write_text("before\n<!-- begin: ff-errors (generated by X from Y; do not edit) -->\nold\n<!-- end: ff-errors -->\nafter\n")
    text = R.ff_errors_command(str(tmp_path / "small.npz"), tmp_path, doc, nnls_stride=4, png=tmp_path / "errors.png")
    body = doc.read_text()
    assert "old" not in body and body.startswith("before") and body.rstrip().endswith("after") and text in body
    assert "**corners**" in text and "**nnls**" in text and text.count("| 8 |") == 2
    for strategy in fixedfunction.STRATEGIES:
        atlas = read_image(tmp_path / f"cornell-ff-errors-{strategy}.exr")
        assert atlas.shape == (36, 48, 2) and atlas.max() > 0 and np.isfinite(atlas).all()  # 12 slices in 4 columns
    assert read_image(tmp_path / "errors.png").shape == (36 * 4, 2 * (48 + 2) * 4, 3)


# ------------------------------------------------------------------------------- 2D
def test_2d_view_draws_the_field_walls_and_objects(renderer):
    scene = builtin_scene("room")
    light = R.simulate(scene, iterations=300)
    ball = Sphere((30.0, 20.0), 4.0)
    result = R.render(scene, light, size=(192, 96), objects=[ball], exposure=-4.0, renderer=renderer)
    ids = result.position[..., 3].round().astype(int)
    assert (ids == 2).any() and (ids == 3).any()  # wall outlines and the object's outline
    field = ids == 1
    p = result.position[field][:, :2].astype(np.float64)
    cell = np.floor(p).astype(int)
    open_ = scene.transmittance[cell[:, 1], cell[:, 0]] > 0
    expected = np.repeat(interpolate(light, p), 3, axis=1) if light.shape[-1] == 1 else interpolate(light, p)
    assert_close(result.linear[field][open_], expected[open_], atol=SAMPLER_ATOL_SCALE * light.max(), rtol=SAMPLER_RTOL, what="2D field", where=p[open_])
    # every field pixel samples at its centre: (column + 0.5, row + 0.5) pixels, 2 pixels a cell
    rows, columns = np.nonzero(field)
    centres = np.stack([columns + 0.5, rows + 0.5], axis=1) * (np.array(scene.shape[::-1]) / (192, 96))
    uncovered = ~np.isin(ids, (1, 2, 3))  # the field fills the image, the outlines over it
    assert not uncovered.any(), f"{uncovered.sum()} pixels show neither the field nor an outline, the first at {np.argwhere(uncovered)[0]}"
    assert_close(p, centres, atol=1e-5, rtol=0.0, what="2D sample points", where=centres)


# ----------------------------------------------------------------- command line
@pytest.mark.parametrize("mode", R.MODES)
def test_render_cornell_writes_images(tmp_path, mode, capsys, session_default):
    png, exr = tmp_path / f"{mode}.png", tmp_path / f"{mode}.exr"
    args = ["builtin:cornell", "--mode", mode, "--size", "64x48", "--sphere", "8,17,10,3", "--camera", "20,15,40", "--exposure", "-3"]
    assert R.main(args + ["--out", str(png)]) == 0
    assert R.main(args + ["--out", str(exr)]) == 0
    assert "builtin:cornell" in capsys.readouterr().out
    shown, linear = read_picture(png), read_image(exr)  # the PNG's picture, without its title and colour bar
    assert shown.shape == (48, 64, 3) and linear.shape == (48, 64, 3)
    assert shown.max() > 0.2
    assert np.abs(tone_map(linear, -3.0) - shown).max() <= 1.0 / 255 + 1e-6  # the PNG is the EXR tone mapped


def test_cli_wiring_through_a_subparser(tmp_path, session_default):
    import argparse

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    R.add_arguments(sub.add_parser("render"))
    args = parser.parse_args(["render", "builtin:cornell", "--iterations", "50", "--size", "16x16", "--out", str(tmp_path / "x.png")])
    assert R.run(args) == 0 and (tmp_path / "x.png").is_file()


BAD = {
    "mode": (dict(mode="gouraud"), "mode"),
    "camera-parts": (dict(camera="1,2"), "camera"),
    "camera-text": (dict(camera="a,b,c"), "camera"),
    "camera-pitch": (dict(camera="0,95,10"), "pitch"),
    "camera-distance": (dict(camera="0,10,-3"), "distance"),
    "out-suffix": (dict(out="picture.jpg"), "png or .exr"),
    "out-folder": (dict(out="/no/such/folder/x.png"), "does not exist"),
    "size": (dict(size=(0, 10)), "size"),
    "lights": (dict(lights_per_object=0), "1 to 8"),
    "lights-text": (dict(lights_per_object="eight"), "1 to 8"),
    "exposure": (dict(exposure="bright"), "exposure"),
    "strategy": (dict(strategy="best"), "strategy"),
    "fudge": (dict(fudge=float("nan")), "fudge"),
    "light-shape": (dict(light=np.zeros((4, 4, 4, 3), np.float32)), "does not fit"),
    "light-nan": (dict(light=np.full((24, 24, 24, 3), np.nan, np.float32)), "Inf or NaN"),
    "sphere-2d": (dict(objects=[Sphere((1.0, 2.0), 1.0)]), "sphere"),
    "box-empty": (dict(objects=[Box((3.0, 3.0, 3.0), (3.0, 5.0, 5.0))]), "box"),
}


@pytest.mark.parametrize("case", list(BAD.values()), ids=list(BAD))
def test_bad_input_is_one_clear_error(renderer, cornell, case):
    kwargs, words = case
    scene, light = cornell
    kwargs = dict(kwargs)
    kwargs.setdefault("light", light)
    with pytest.raises(FlowlightError, match=words) as info:
        R.render(scene, size=kwargs.pop("size", (8, 8)), renderer=renderer, **kwargs)
    assert "\n" not in str(info.value)


def test_bad_scene_and_cli_errors(capsys, session_default):
    with pytest.raises(FlowlightError, match="no built-in scene"):
        R.render("builtin:nowhere")
    assert R.main(["builtin:cornell", "--camera", "1,2", "--out", "x.png"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("flowlight: error: camera") and "\n" not in err
    with pytest.raises(FlowlightError, match="not a Sphere or a Box"):
        R.object_surfaces("ball")
    with pytest.raises(FlowlightError, match="light"):
        R.render(Scene.empty((4, 4, 4), channels=1), np.zeros((4, 4, 4, 2), np.float32), size=(8, 8))
    assert gl_renderer._DEFAULT is session_default


def test_grey_scene_and_one_without_walls(renderer):
    corridor = builtin_scene("corridor")
    light = R.simulate(corridor, iterations=100)
    for mode in R.MODES:
        result = R.render(corridor, light, mode=mode, size=(32, 24), renderer=renderer)
        assert (result.position[..., 3] > 0).any() and np.isfinite(result.linear).all()
    empty = Scene.empty((4, 4, 4), channels=3)
    result = R.render(empty, np.ones((4, 4, 4, 3), np.float32), size=(8, 8), renderer=renderer)
    assert (result.position[..., 3] == 0).all()


def test_camera_syntax():
    c = R.Camera.parse("30, -10, 50")
    assert (c.yaw, c.pitch, c.distance, c.target) == (30.0, -10.0, 50.0, None)
    c = R.Camera.parse("0,0,10,1,2,3")
    eye, target = c.eye_and_target((8, 8, 8))
    assert tuple(target) == (1.0, 2.0, 3.0) and np.allclose(eye, (1.0, 2.0, -7.0))
    eye, _ = R.Camera(0.0, 30.0, 10.0, (0.0, 0.0, 0.0)).eye_and_target((8, 8, 8))
    assert eye[1] < 0  # pitch up: towards y = 0, the ceiling


@pytest.mark.parametrize("model", ["flow", "lpv"])
def test_cli_renders_direct_light_and_bounce(tmp_path, session_default, model):
    """flowlight render builtin:cornell-bounce --point-light ...: a white light, red and
    green walls; the floor beside the red wall comes out redder than beside the green
    (either model: the lpv's lit faces inject their lobes, flowlight.light.lpv_frame)."""
    from flowlight.cli import main

    out = tmp_path / "bounce.exr"
    assert main(["render", "builtin:cornell-bounce", "--model", model, "--point-light", "12,3,12,3000", "--tolerance", "1e-2", "--size", "96x96", "--out", str(out)]) == 0
    from flowlight.io.images import read_image

    hdr = read_image(out)
    assert np.isfinite(hdr).all() and hdr.max() > 0
    floor = hdr[int(96 * 0.85) : int(96 * 0.9)]
    left, right = floor[:, 20:35].reshape(-1, hdr.shape[2]).mean(axis=0), floor[:, 60:75].reshape(-1, hdr.shape[2]).mean(axis=0)
    assert left[0] / left[1] > right[0] / right[1]
    assert right[1] / right[0] > left[1] / left[0]


def test_lit_volume_with_bounces_reaches_its_tolerance_or_says_not():
    """With further bounces the light runs frame by frame to the estimated distance to the
    steady state (DESIGN.md); a frame budget that ends first is an error that gives the
    estimate, not a light."""
    from flowlight.io.builtins import cornell

    scene = cornell(12, lamps=False)
    lights = [PointLight((6.0, 2.0, 6.0), intensity=500.0)]
    with pytest.raises(FlowlightError, match=r"did not settle to tolerance 0\.001 in 3 frames .*estimated error \d"):
        R.lit_volume(scene, lights, 1e-3, further_bounces=True, max_frames=3)
    light = R.lit_volume(scene, lights, 1e-3, further_bounces=True)
    settled = R.lit_volume(scene, lights, 1e-6, further_bounces=True, max_frames=5000)
    error = np.abs(light - settled).max() / np.abs(settled).max()
    assert error <= 1e-3, f"{error:.2e} from the light run to 1e-6"


def test_render_without_out_writes_render_png_here_and_says_so(tmp_path, monkeypatch, capsys):
    from flowlight.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["render", "builtin:cornell", "--iterations", "20", "--size", "16x16"]) == 0
    assert read_picture(tmp_path / "render.png").shape == (16, 16, 3)
    assert capsys.readouterr().out.rstrip().endswith("-> render.png")


# ------------------------------------------------------------ the lpv model drawn
# Light propagation volumes (DESIGN.md, docs/lpv.md): each surface shows
# albedo * E(n) / pi + emission from the coefficients, no fudge factor. The tolerances are
# the sampler's: the coefficients are interpolated by the same float32 code, and the
# shading r0 v0 - r1 (v . n) adds at most four float32 products and sums of interpolated
# values, each no larger than max|v| (r0, r1 < 1): so 2e-5 * max|v| absolute.
LPV_ATOL_SCALE = 2e-5


@pytest.fixture(scope="module")
def cornell_lpv():
    scene = builtin_scene("cornell")
    return scene, R.simulate(scene, tolerance=1e-3, model="lpv")


def _lpv_expected(result, coefficients):
    """albedo * lpv shading (float64) + emission at each drawn pixel's surface point."""
    from flowlight.light.lpv_sampling import lpv_shading

    ids = result.position[..., 3].round().astype(int)
    mask = ids > 0
    p = result.position[mask][:, :3].astype(np.float64)
    n = result.normal[mask][:, :3].astype(np.float64)
    prim = result.normal[mask][:, 3].round().astype(int)
    albedo = np.empty((mask.sum(), 3))
    emission = np.empty((mask.sum(), 3))
    for object_id, surf in enumerate([result.walls] + result.objects, start=1):
        sel = ids[mask] == object_id
        first_vertex = surf.triangles[prim[sel], 0]
        albedo[sel] = surf.albedo[first_vertex]
        emission[sel] = surf.emission[first_vertex]
    return mask, albedo * lpv_shading(coefficients, p, n) + emission, p


def test_lpv_shading_is_the_irradiance_over_pi_and_isotropic_light_shows_its_mean():
    from flowlight.light.lpv_sampling import lpv_irradiance, lpv_shading

    rng = np.random.default_rng(3)
    for dims, lambert in ((2, 2.0), (3, np.pi)):
        grid = (5,) * dims
        v = rng.normal(size=grid + (3, dims + 1))
        p = rng.uniform(0, 5, size=(40, dims))
        n = rng.normal(size=(40, dims))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        exact = lpv_shading(v, p, n)
        assert np.allclose(exact, lpv_irradiance(v, p, n) / lambert, rtol=1e-13, atol=1e-13)
        single = lpv_shading(v.astype(np.float32), p, n, np.float32)
        assert single.dtype == np.float32
        assert_close(single, exact, atol=1e-5 * np.abs(v).max(), rtol=0.0, what=f"{dims}D float32 shading")
    sim = fl_simulation_lpv_isotropic()
    from flowlight import sample_simulation

    got = sample_simulation(sim, np.array([[1.5, 2.5, 2.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert got[0, 0] == pytest.approx(2.0, rel=1e-6)


def fl_simulation_lpv_isotropic():
    import flowlight as fl

    scene = Scene(transmittance=np.full((4, 4, 4), 0.5, np.float32), emission=np.ones((4, 4, 4, 1), np.float32))
    sim = fl.Simulation(scene, model="lpv")
    sim.set_light(np.full((4, 4, 4, 1), 2.0, np.float32))
    return sim


def test_sample_simulation_dispatches_on_the_model():
    import flowlight as fl
    from flowlight.light.lpv_sampling import lpv_irradiance

    scene = builtin_scene("cornell")
    p = np.array([[12.0, 12.0, 22.5], [3.0, 20.0, 9.0]])
    n = np.array([[0.0, 0.0, -1.0], [0.6, -0.8, 0.0]])
    with fl.Simulation(scene) as flow:
        flow.run(40)
        assert np.array_equal(fl.sample_simulation(flow, p, n, fudge=0.5), sample(flow.light, p, n, 0.5))
        assert np.array_equal(fl.sample_simulation(flow, p), sample(flow.light, p))
    with fl.Simulation(scene, model="lpv") as lpv:
        lpv.run(40)
        assert np.allclose(fl.sample_simulation(lpv, p, n), lpv_irradiance(lpv.coefficients, p, n) / np.pi, rtol=1e-12, atol=0)
        assert np.array_equal(fl.sample_simulation(lpv, p), sample(lpv.light, p))
        with pytest.raises(FlowlightError, match="no fudge factor"):
            fl.sample_simulation(lpv, p, n, fudge=1.0)


def test_lpv_pixel_mode_pixels_match_numpy(renderer, cornell_lpv):
    scene, coefficients = cornell_lpv
    result = R.render(scene, coefficients, model="lpv", mode="pixel", camera=CAMERA, size=(96, 80), objects=OBJECTS, renderer=renderer)
    assert result.model == "lpv"
    mask, expected, points = _lpv_expected(result, coefficients)
    ids = result.position[..., 3].round().astype(int)
    assert mask.mean() > 0.5 and {1, 2, 3} <= set(np.unique(ids[mask]))
    assert_close(result.linear[mask], expected, atol=LPV_ATOL_SCALE * np.abs(coefficients).max(), rtol=SAMPLER_RTOL, what="lpv per-pixel colour", where=points)


def test_lpv_pixel_and_fixed_function_agree_at_every_vertex(renderer, cornell_lpv):
    """As for the flow: the lpv fragment shader at each wall vertex and the host's float32
    vertex colour (:func:`lpv_vertex_colours`) agree bit for bit."""
    from flowlight.light.lpv_sampling import lpv_vertex_colours

    scene, coefficients = cornell_lpv
    walls = R.wall_surfaces(scene)
    gpu = renderer.pixel_colours_at_vertices(None, walls, coefficients=coefficients)
    found = compare(gpu, lpv_vertex_colours(coefficients, walls))
    assert found.differing == 0, f"lpv vertex colours: {found}"


@pytest.mark.parametrize("count", [1, 8])
def test_lpv_fixed_function_is_gouraud_and_eight_fitted_lights(renderer, cornell_lpv, count):
    from flowlight.light.lpv_sampling import lpv_lights, lpv_shading, lpv_vertex_colours
    from flowlight.render.surfaces import object_centre

    scene, coefficients = cornell_lpv
    result = R.render(scene, coefficients, model="lpv", mode="fixed-function", camera=CAMERA, size=(96, 80), objects=OBJECTS, lights_per_object=count, renderer=renderer)
    colours = [lpv_vertex_colours(coefficients, result.walls)]
    colours += [R.object_vertex_colours(lights, surf) for lights, surf in zip(result.light_sets, result.objects)]
    mask, expected, points = _barycentric_colours(result, colours)
    assert_close(result.linear[mask], expected, atol=GOURAUD_ATOL_SCALE * expected.max(), rtol=GOURAUD_ATOL_SCALE, what="lpv Gouraud colour", where=points)
    for obj, lights in zip(OBJECTS, result.light_sets):
        assert len(lights.directions) <= count
        surf = R.object_surfaces(obj, albedo=(0.9, 0.5, 0.3))
        host = R.object_vertex_colours(lights, surf)
        assert_close(renderer.ff_object_colours(lights, surf), host, atol=EQUATION_RTOL * host.max(), rtol=EQUATION_RTOL, what="lpv object lights")
        # the fit beats the best ambient alone on the shading it was fitted to
        normals = fixedfunction.sphere_normals(3, 96)
        truth = lpv_shading(coefficients, np.broadcast_to(object_centre(obj), normals.shape), normals)
        fitted = fixedfunction.evaluate(lights, normals)
        assert np.abs(fitted - truth).mean() <= np.abs(truth.mean(axis=0) - truth).mean() + 1e-12
        assert lpv_lights(coefficients, object_centre(obj), count).directions.shape == lights.directions.shape


def test_lpv_2d_view_draws_its_mean_intensity(renderer):
    from flowlight.model.lpv import constants

    scene = builtin_scene("room")
    coefficients = R.simulate(scene, iterations=200, model="lpv")
    result = R.render(scene, coefficients, model="lpv", size=(192, 96), exposure=-4.0, renderer=renderer)
    field = result.position[..., 3].round().astype(int) == 1
    p = result.position[field][:, :2].astype(np.float64)
    cell = np.floor(p).astype(int)
    open_ = scene.transmittance[cell[:, 1], cell[:, 0]] > 0
    light = np.float32(constants(2)["Y0"]) * coefficients[..., 0]
    expected = R.surfaces.as_rgb(interpolate(light, p))
    assert_close(result.linear[field][open_], expected[open_], atol=SAMPLER_ATOL_SCALE * light.max(), rtol=SAMPLER_RTOL, what="2D lpv field", where=p[open_])


LPV_BAD = {
    "fudge": (dict(fudge=0.5), "no fudge factor"),
    "strategy": (dict(strategy="corners"), "fitted"),
    "model": (dict(model="radiosity"), "model"),
    "flow-light": (dict(light=np.zeros((24, 24, 24, 3), np.float32)), "coefficients"),
}


@pytest.mark.parametrize("case", list(LPV_BAD.values()), ids=list(LPV_BAD))
def test_lpv_bad_input_is_one_clear_error(renderer, cornell_lpv, case):
    kwargs, words = dict(case[0]), case[1]
    scene, coefficients = cornell_lpv
    kwargs.setdefault("light", coefficients)
    kwargs.setdefault("model", "lpv")
    with pytest.raises(FlowlightError, match=words):
        R.render(scene, size=(8, 8), renderer=renderer, **kwargs)


def test_cli_renders_the_lpv_model_and_refuses_what_it_lacks(tmp_path, capsys, session_default):
    out = tmp_path / "lpv.png"
    assert R.main(["builtin:cornell", "--model", "lpv", "--iterations", "60", "--size", "32x24", "--out", str(out)]) == 0
    assert "lpv pixel 32x24" in capsys.readouterr().out and read_picture(out).shape == (24, 32, 3)
    for extra, words in ((["--fudge", "0.5"], "fudge"), (["--fudge", "0.5", "--point-light", "12,3,12,3000"], "fudge")):
        assert R.main(["builtin:cornell", "--model", "lpv", "--size", "8x8", "--out", str(out)] + extra) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"flowlight: error: {words}") and "\n" not in err


# ------------------------------------------------- the one 3D draw and program cache
def _drawn_by_the_views_drawer(drawer, size, camera, mode, exposure, light_sets):
    """One frame of ``drawer`` (a MeshDrawer, the view's SceneDrawer) into a framebuffer
    like the renderer's, read back as the renderer reads its own: four (h, w, 4) arrays,
    row 0 at the top. Entered through the drawer's renderer (a nested ``with ctx`` would
    leave no context current)."""
    renderer = drawer.renderer
    with renderer.current():
        textures = [renderer.ctx.texture(size, 4, dtype="f4") for _ in range(4)]
        depth = renderer.ctx.depth_renderbuffer(size)
        fbo = renderer.ctx.framebuffer(color_attachments=textures, depth_attachment=depth)
        previous = renderer.ctx.fbo
        try:
            fbo.use()
            drawer.draw((0, 0) + size, camera, mode, 1.0, exposure, light_sets=light_sets, alpha=0.0)
            return [np.flipud(np.frombuffer(fbo.read(attachment=k, components=4, dtype="f4"), np.float32).reshape(size[1], size[0], 4))
                    for k in range(4)]
        finally:
            renderer.restore(previous)  # the scratch framebuffer where none was bound (a fresh context)
            for obj in [fbo, depth, *textures]:
                obj.release()


@pytest.mark.parametrize("mode", ["pixel", "fixed-function"])
def test_the_views_drawer_draws_the_lpv_volume(renderer, cornell_lpv, mode):
    """The view's drawer (apps.view.draw.SceneDrawer, meshes made from the objects
    themselves) given the lpv model's coefficients draws the lpv shading: per pixel the
    host's float64 shading at each pixel's surface point, fixed-function the Gouraud of
    the host's lpv vertex colours; and it is ``flowlight render``'s picture bit for bit
    (one 3D draw: the linear colour, the surface points, the normals and the ids)."""
    from flowlight.apps.view.draw import SceneDrawer
    from flowlight.light.lpv_sampling import lpv_vertex_colours

    scene, coefficients = cornell_lpv
    size = (96, 80)
    rendered = R.render(scene, coefficients, model="lpv", mode=mode, camera=CAMERA, size=size, objects=OBJECTS, exposure=-1.0, renderer=renderer)
    drawer = SceneDrawer(renderer.ctx, R.wall_surfaces(scene), renderer=R.Renderer(renderer.ctx))
    try:
        drawer.set_volume(coefficients=coefficients)
        drawer.set_objects(OBJECTS, R.surfaces.OBJECT_ALBEDO)
        display, linear, position, normal = _drawn_by_the_views_drawer(drawer, size, CAMERA, mode, -1.0, rendered.light_sets)
    finally:
        drawer.release()
    drawn = types.SimpleNamespace(position=position, normal=normal, walls=rendered.walls, objects=rendered.objects)
    if mode == "pixel":
        mask, expected, points = _lpv_expected(drawn, coefficients)
        atol, rtol = LPV_ATOL_SCALE * np.abs(coefficients).max(), SAMPLER_RTOL
    else:
        colours = [lpv_vertex_colours(coefficients, rendered.walls)]
        colours += [R.object_vertex_colours(lights, surf) for lights, surf in zip(rendered.light_sets, rendered.objects)]
        mask, expected, points = _barycentric_colours(drawn, colours)
        atol, rtol = GOURAUD_ATOL_SCALE * expected.max(), GOURAUD_ATOL_SCALE
    ids = position[..., 3].round().astype(int)
    assert mask.mean() > 0.5 and {1, 2, 3} <= set(np.unique(ids[mask])), "the walls and both objects in view"
    assert_close(linear[mask][:, :3], expected, atol=atol, rtol=rtol, what=f"lpv {mode} colour through the view's drawer", where=points)
    for name, mine, theirs in (("linear", linear[..., :3], rendered.linear), ("position", position, rendered.position), ("normal", normal, rendered.normal)):
        found = compare(mine, theirs)
        assert found.differing == 0, f"{name}: the view's drawer and flowlight render differ: {found}"


def test_the_drawer_keeps_its_meshes_across_frames(renderer, cornell):
    """An object that stays keeps its mesh (vertex buffers and vertex arrays) frame after
    frame; one that moves gets a new one, one that goes has its mesh released; the
    picture of the same frame drawn again is the same."""
    from flowlight.render.drawer import MeshDrawer
    from flowlight.render.surfaces import OBJECT_ALBEDO

    scene, light = cornell
    drawer = MeshDrawer(renderer, R.wall_surfaces(scene))
    try:
        drawer.set_volume(light)
        drawer.set_objects(OBJECTS, OBJECT_ALBEDO)
        meshes = [drawer.object_mesh(i) for i in range(2)]
        first = _drawn_by_the_views_drawer(drawer, (48, 40), CAMERA, "pixel", 0.0, None)
        vaos = [mesh.programs for mesh in meshes]
        drawer.set_objects(OBJECTS, OBJECT_ALBEDO)
        again = _drawn_by_the_views_drawer(drawer, (48, 40), CAMERA, "pixel", 0.0, None)
        assert [drawer.object_mesh(i) for i in range(2)] == meshes and [mesh.programs for mesh in meshes] == vaos == [1, 1]
        assert all(np.array_equal(a, b) for a, b in zip(first, again)), "the same frame, drawn again"
        moved = Sphere((9.0, 17.0, 10.0), 3.0)
        drawer.set_objects([moved, OBJECTS[1]], OBJECT_ALBEDO)
        assert drawer.object_mesh(0) is not meshes[0] and drawer.object_mesh(1) is meshes[1]
        assert meshes[0].index is None and not meshes[0].parts, "the moved sphere's old mesh is released"
        drawer.set_objects([moved], OBJECT_ALBEDO)
        assert meshes[1].index is None and drawer.object_mesh(1) is None
    finally:
        drawer.release()


def test_the_drawer_writes_each_new_light_into_the_texture_it_holds(renderer, cornell, monkeypatch):
    """A light array after one of the same grid is written into the texture the drawer
    holds (the same texture object frame after frame, not released): each frame's picture
    is the one drawn from that light alone, the same light again the same picture; an
    array of another grid gets a new texture and the old one is released."""
    from flowlight.render.drawer import MeshDrawer
    from flowlight.render.surfaces import OBJECT_ALBEDO

    scene, light = cornell
    uploaded = []  # (into, the texture returned), upload by upload
    upload = renderer.upload_volume

    def spy(*args, into=None, **kw):
        out = upload(*args, into=into, **kw)
        uploaded.append((into, out[0]))
        return out

    def picture(drawer):
        return _drawn_by_the_views_drawer(drawer, (48, 40), CAMERA, "pixel", 0.0, None)

    dimmer = light * 0.25
    alone = MeshDrawer(renderer, R.wall_surfaces(scene))
    try:
        alone.set_objects(OBJECTS, OBJECT_ALBEDO)
        expected = []
        for frame in (light, dimmer):
            alone.set_volume(frame)
            expected.append(picture(alone))
    finally:
        alone.release()
    assert not np.array_equal(expected[0][0], expected[1][0]), "the two lights draw apart"
    monkeypatch.setattr(renderer, "upload_volume", spy)
    drawer = MeshDrawer(renderer, R.wall_surfaces(scene))
    try:
        drawer.set_objects(OBJECTS, OBJECT_ALBEDO)
        drawn = []
        for frame in (light, dimmer, light.copy()):
            drawer.set_volume(frame)
            drawn.append(picture(drawer))
        kept = uploaded[0][1]
        assert [into for into, _ in uploaded] == [None, kept, kept] and all(texture is kept for _, texture in uploaded)
        assert not isinstance(kept.mglo, moderngl.InvalidObject), "the kept texture is not released"
        for k, want in enumerate([expected[0], expected[1], expected[0]]):
            assert all(np.array_equal(a, b) for a, b in zip(drawn[k], want)), f"frame {k}: not the picture of its light alone"
        drawer.set_volume(light[:, :-1, :-1])  # another atlas size
        assert uploaded[-1][0] is kept and uploaded[-1][1] is not kept
        assert isinstance(kept.mglo, moderngl.InvalidObject), "the texture of the other grid's size is released"
    finally:
        drawer.release()

def test_one_program_cache_per_context(renderer):
    """The renderer's programs are the context's one cache's (backends.gl.context
    .program), keyed on the stages, the #version, the defines and the varyings; a
    renderer on a context passed in leaves them to the context when released; a context
    released takes its entry with it."""
    from flowlight.backends.gl import context

    ctx = renderer.ctx
    vertex, fragment, defines = FIXED_FUNCTION["object"]
    with renderer.current():
        pixel = renderer.program("render/pixel.vert", "render/pixel.frag", defines={"DIMS": 3})
        assert pixel is context.program(ctx, "render/pixel.vert", "render/pixel.frag", {"DIMS": 3}, version=GLSL_VERSION)
        assert pixel is renderer.program("render/pixel.vert", "render/pixel.frag", defines={"DIMS": 3})
        drawn = renderer.program(vertex, fragment, defines)
        assert renderer.program(vertex, fragment, defines, varyings=("v_colour",)) is not drawn
        assert context.program(ctx, vertex, fragment, defines, version="#version 450") is not drawn
    held = context.cached_programs(ctx)
    other = R.Renderer(ctx)
    assert other.program(vertex, fragment, defines) is drawn
    other.release()
    assert context.cached_programs(ctx) == held and renderer.program(vertex, fragment, defines) is drawn
    own = R.Renderer()  # its own headless context
    try:
        own.program("render/lines.vert", "render/lines.frag")
        assert context.cached_programs(own.ctx) == 1
    finally:
        own.release()
    assert context.cached_programs(own.ctx) == 0
    bare = context.create_context()
    with bare:
        context.program(bare, "render/lines.vert", "render/lines.frag")
    bare.release()  # released by hand: the entry goes at the next call
    assert context.cached_programs(bare) == 1
    assert renderer.program(vertex, fragment, defines) is drawn
    assert context.cached_programs(bare) == 0
