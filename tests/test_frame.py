"""The resident frame (flowlight.light.dynamic, the backends' resident_frame): the
device's objects, direct light, bounce, further bounces and scratchpad against the host
reference (flowlight.model.objects, flowlight.light.direct), the flow bit for bit given
the device's emission, and what crosses to the device per frame.

Tolerances (float32 device against the float64 host, both from the same float32 scene):

- transmittance with objects: the coverage counts are exact (the objects' parameters
  are dyadic, so every sample's distance test is exact in float32 too); what differs
  is rounding: the host multiplies in float64 and rounds once, the device rounds after
  each object's factor, so |dT| <= (objects + 1) ulp of 1, ``TRANSMITTANCE_ATOL``.
- direct light, received light, emission: a value is a product of a handful of float32
  operations (spread, cone, cosine, colour: a few ulp, ~1e-6 relative) and of
  exp(-depth), depth summed along the path in float32 over at most nx + ny + nz cells;
  the absolute error of depth, which is the relative error of exp(-depth), stays below
  ~1e-5 for the optical depths of these scenes (< 30 behind the slabs, each step's
  segment rounded relative to 2^-24). ``LIGHT_RTOL = 1e-4`` of each value, plus
  ``LIGHT_ATOL = 1e-6`` of the largest value for light that thick occlusion makes tiny.
  Measured: worst 3.4e-6 relative on faces (OpenCL's traversal, which counts each axis's
  crossings and traces towards the light; 2.4e-6 when it summed them from the light), 7.4e-6
  on cells (values above 1e-3 of the largest).
- the flow: bit for bit (DESIGN.md's contract) given the device's emission and
  transmittance, read back and handed to the numpy reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Scene, Simulation
from flowlight.light.direct import DirectionalLight, PointLight, SpotLight, direct_light
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.traversal import exposed_faces
from flowlight.model.objects import Box, Sphere, with_objects

from conftest import assert_same_light
from helpers import assert_close

TRANSMITTANCE_ULPS = 2**-24
LIGHT_RTOL = 1e-4
LIGHT_ATOL = 1e-6


def room(dims: int, n: int = 14, channels: int = 3) -> Scene:
    """A room with a fractional slab (T = 0.5, a partial shadow), a fog corner
    (T = 0.8) and a solid pillar (penumbrae from the lights' positions), albedo on the
    walls, a little emission of its own."""
    shape = (n,) * dims
    t = np.zeros(shape, np.float32)
    inner = (slice(1, -1),) * dims
    t[inner] = 1.0
    t[(slice(3, n - 3),) * (dims - 1) + (slice(5, 6),)] = 0.5  # the half-transmitting slab
    t[(slice(1, 5),) * dims] = np.minimum(t[(slice(1, 5),) * dims], 0.8)  # fog
    t[(slice(n // 2, n - 1),) + (slice(n - 5, n - 4),) * (dims - 1)] = 0.0  # the pillar
    window = (slice(3, n - 4),) * (dims - 2) + (0, slice(3, n - 4))
    t[window] = 0.6  # a window of fog in the y = 0 wall: the sun comes in there
    rng = np.random.default_rng(7)
    albedo = np.where((t == 0)[..., None], rng.uniform(0.2, 0.9, shape + (channels,)), 0).astype(np.float32)
    e = np.zeros(shape + (channels,), np.float32)
    e[(2,) * dims] = 3.0
    return Scene(transmittance=t, emission=e, albedo=albedo)


def lights_for(dims: int, n: int = 14):
    c = n / 2
    if dims == 2:
        return [
            PointLight((c + 0.3, n - 2.6), colour=(1.0, 0.8, 0.6), intensity=40.0),
            SpotLight((2.4, 2.7), direction=(1.0, 0.6), angle=25.0, softness=10.0, intensity=30.0),
            DirectionalLight((0.3, 1.0), colour=(0.5, 0.6, 1.0), intensity=0.7),
        ]
    return [
        PointLight((c + 0.3, n - 2.6, c - 0.2), colour=(1.0, 0.8, 0.6), intensity=400.0),
        SpotLight((2.4, 2.7, 3.1), direction=(1.0, 0.6, 0.8), angle=25.0, softness=10.0, intensity=300.0),
        DirectionalLight((0.3, 1.0, 0.2), colour=(0.5, 0.6, 1.0), intensity=0.7),
    ]


def objects_for(dims: int):
    if dims == 2:
        return [Sphere((6.25, 8.5), 2.5, opacity=0.75), Box((8.0, 2.5), (10.5, 4.75), opacity=0.5)]
    return [Sphere((6.25, 8.5, 7.0), 2.5, opacity=0.75), Box((8.0, 2.5, 3.0), (10.5, 4.75, 6.5), opacity=0.5)]


@pytest.fixture(params=["opencl", "gl"])
def backend(request):
    """(name, options) of each device backend with a resident frame, on the session's
    context (GL: unpacked, the layout that has a resident frame)."""
    if request.param == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        return "opencl", OpenCLOptions(context=request.getfixturevalue("cl_context"))
    from flowlight.backends.gl import GLOptions

    ctx = request.getfixturevalue("gl_context")
    return "gl", GLOptions(context=ctx, pack="off")


# The resident frame beyond the fixture's two: float16 storage on both backends (the
# light stored as half, the frame's fields float32), and on GL the column phases the
# fixture does not use (four texels a fragment in 3D, two in 2D) and the emitters as
# points (which the backend itself would draw into the half storage's emission texture).
VARIANTS = {
    "opencl-float16": ("opencl", "float16", {}),
    "gl-float16-points": ("gl", "float16", {"emission": "points"}),
    "gl-other-phases": ("gl", "float32", {"texels": {2: 2, 3: 4}}),
}


@pytest.fixture(params=list(VARIANTS))
def variant(request):
    """(name, options of the dimensions, precision) of a configuration with a resident
    frame besides the ``backend`` fixture's float32 defaults."""
    name, precision, extra = VARIANTS[request.param]
    if name == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        options = OpenCLOptions(context=request.getfixturevalue("cl_context"))
        return name, lambda dims: options, precision
    from flowlight.backends.gl import GLOptions

    ctx = request.getfixturevalue("gl_context")
    chosen = lambda dims: {k: v[dims] if isinstance(v, dict) else v for k, v in extra.items()}  # noqa: E731
    return name, lambda dims: GLOptions(context=ctx, pack="off", **chosen(dims)), precision


def make(backend, scene, **kw):
    """A simulation on ``backend`` (the fixture's, or a variant's) and its device frame."""
    if len(backend) == 3:
        name, options_of, precision = backend
        sim = Simulation(scene, backend=name, options=options_of(scene.dims), precision=precision)
    else:
        name, options = backend
        sim = Simulation(scene, backend=name, options=options)
    return sim, DynamicSimulation(sim, path="device", **kw)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_objects_match_with_objects(backend, dims):
    scene = room(dims)
    sim, dyn = make(backend, scene)
    objects = objects_for(dims)
    dyn.move(objects=objects)
    expected = with_objects(scene, objects).transmittance
    assert_close(dyn.transmittance(), expected, rtol=0.0, atol=(len(objects) + 1) * TRANSMITTANCE_ULPS,
                 what="transmittance with objects")
    # moved away: the cells they left are the scene's own again, exactly
    dyn.move(objects=[])
    assert np.array_equal(dyn.transmittance(), scene.transmittance)
    dyn.release()
    sim.release()


def _host_faces_by_slot(scene, received):
    """The host's received light per face, in the device's (2 d, C) + grid layout."""
    faces = exposed_faces(scene.transmittance)
    out = np.zeros((2 * scene.dims, scene.channels) + scene.shape)
    nrm = faces.normals[:, ::-1]  # numpy axis order
    axis = np.argmax(np.abs(nrm), axis=1)
    side = nrm[np.arange(len(axis)), axis]
    slot = 2 * axis + (side > 0)
    cells = np.unravel_index(faces.open, scene.shape)
    for ch in range(scene.channels):
        out[(slot, np.full(len(slot), ch)) + cells] = received[:, ch]
    return out


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_received_light_matches_reference(backend, dims):
    scene = room(dims)
    lights, objects = lights_for(dims), objects_for(dims)
    record = backend[0] == "opencl"  # the GL frame's faces are checked through the emission
    sim, dyn = make(backend, scene, record_faces=record)
    dyn.frame(1, lights=lights, objects=objects)
    lit = with_objects(scene, objects)
    if record:
        _, received = direct_light(lit, lights, cells=False)
        expected = _host_faces_by_slot(lit, received)
        assert (expected > 0).sum() > 20  # lit faces, some in partial shadow
        assert_close(dyn.engine.read_faces(), expected, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * expected.max(),
                     what="received light of the faces")
    cells, _ = direct_light(lit, lights)
    actual = dyn.engine.direct_cells()
    assert_close(actual, cells, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * cells.max(), what="direct light of the cells")
    dyn.release()
    sim.release()


@pytest.mark.parametrize("further", [False, True], ids=["bounce", "further"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_emission_matches_host_path(backend, dims, further):
    """Two frames (the second with the light the first left, for further bounces), with
    a scratchpad, the device's emission against the host path's."""
    scene = room(dims)
    lights, objects = lights_for(dims), objects_for(dims)
    host_sim = Simulation(scene)
    host = DynamicSimulation(host_sim, lights, objects, further_bounces=further, path="host")
    sim, dyn = make(backend, scene, further_bounces=further)
    dyn.move(lights=lights, objects=objects)
    for step in range(2):
        for d in (host, dyn):
            d.scratchpad.add((3,) * dims, (1.0, 2.0, 0.5))
            d.scratchpad.add((3,) * dims, (0.5, 0.0, 0.5))
            d.scratchpad.add((4,) * dims, 2.0)
        dyn.frame(3)
        host.frame(3)
        # the frames iterate the same emission on both, so the light that feeds the
        # further bounces agrees within the same tolerance
        e = host.emission()
        assert_close(dyn.emission(), e, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * e.max(), what=f"emission, frame {step}")
        host_sim.set_light(sim.light)  # the next frame starts from the same light
    dyn.release()
    sim.release()


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_scratchpad_lasts_one_frame(backend, dims):
    """A scratchpad cell far from walls and objects adds light to its frame's emission
    only: the next frame's emission there is the scene's own again (the device writes
    such cells only when something changed there), against the host path's."""
    scene = room(dims)
    lights = lights_for(dims)
    host = DynamicSimulation(Simulation(scene), lights, path="host")
    sim, dyn = make(backend, scene)
    dyn.move(lights=lights)
    cell = (6,) * dims
    for k in range(3):
        for d in (host, dyn):
            if k < 2:
                d.scratchpad.add(tuple(i + k for i in cell), 2.0)
        dyn.frame(1)
        host.frame(1)
        e = host.emission()
        assert_close(dyn.emission(), e, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * e.max(), what=f"emission, frame {k}")
    for k in range(2):  # each restored after its frame: frame 1 restored the first, frame 2 the second
        at = tuple(i + k for i in cell)
        assert np.array_equal(dyn.emission()[at], scene.dense_emission()[at])
    dyn.release()
    sim.release()


def opaque_objects(dims: int, k: int):
    """Two solid boxes (opacity 1), moved by k: one in open space (new exposed faces
    around it), one against the y = 0 wall (covering cells in front of the wall's
    exposed faces, exposing its own)."""
    lows = [(6.0 + k, 5.0), (2.0 + k, 1.0)]
    highs = [(9.0 + k, 8.0), (4.0 + k, 2.0)]
    z = [(6.0, 9.0), (2.0, 4.0)]
    return [Box(lo + ((zl,) if dims == 3 else ()), hi + ((zh,) if dims == 3 else ()), opacity=1.0)
            for lo, hi, (zl, zh) in zip(lows, highs, z)]


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_opaque_objects_change_the_exposed_faces(backend, dims):
    """Solid objects make faces where the static scene had none and cover some it had:
    the device traces the static scene's exposed cells from a list made once, plus the
    cells around the objects. Albedo everywhere, so that the objects' own faces
    bounce; two frames, the objects moved between them (the cells they left are the
    list's again). The emission against the host path's, and on OpenCL each face's
    received light against the reference. The boxes stand where no ray grazes one of
    their edges exactly: there (a box at z 6..9 did, from the point light to a face at
    x = 13) the float32 traversal may step through the solid corner cell for a rounding's
    length, which blocks the light, where the float64 reference crosses it for none."""
    base = room(dims)
    albedo = np.random.default_rng(3).uniform(0.2, 0.9, base.shape + (base.channels,)).astype(np.float32)
    scene = base.replace(albedo=albedo)
    lights = lights_for(dims)
    record = backend[0] == "opencl"
    host_sim = Simulation(scene)
    host = DynamicSimulation(host_sim, lights, path="host")
    sim, dyn = make(backend, scene, record_faces=record)
    dyn.move(lights=lights)
    for k in range(2):
        objects = opaque_objects(dims, k)
        dyn.frame(2, objects=objects)
        host.frame(2, objects=objects)
        lit = with_objects(scene, objects)
        assert (lit.transmittance == 0).sum() > (scene.transmittance == 0).sum()  # the objects are solid
        e = host.emission()
        assert_close(dyn.emission(), e, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * e.max(), what=f"emission, frame {k}")
        if record:
            _, received = direct_light(lit, lights, cells=False)
            expected = _host_faces_by_slot(lit, received)
            assert_close(dyn.engine.read_faces(), expected, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * expected.max(),
                         what=f"received light of the faces, frame {k}")
        host_sim.set_light(sim.light)
    dyn.release()
    sim.release()


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_flow_bit_for_bit_given_the_emission(backend, dims, float_atol):
    scene = room(dims)
    sim, dyn = make(backend, scene, further_bounces=True)
    dyn.frame(5, lights=lights_for(dims), objects=objects_for(dims))
    start = sim.light
    dyn.frame(4)
    device_scene = scene.replace(transmittance=dyn.transmittance(), emission=dyn.emission())
    ref = Simulation(device_scene)
    ref.set_light(start)
    ref.step(4)
    assert_same_light(sim.light, ref.light, atol=float_atol, context=f"{dims}D resident frame")
    dyn.release()
    sim.release()


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_variant_frame_matches_host_and_flows_bit_for_bit(variant, dims, float_atol):
    """float16 storage and the other GL layouts: ``auto`` takes the device; two frames
    with further bounces and a scratchpad give the host path's emission and direct
    light (the tolerances above: the frame computes in float32 whatever the storage);
    and the flow is bit for bit with the reference in the same precision given the
    device's emission and transmittance (float16: both round to half, nearest even)."""
    scene = room(dims)
    lights, objects = lights_for(dims), objects_for(dims)
    name, options_of, precision = variant
    sim = Simulation(scene, backend=name, options=options_of(dims), precision=precision)
    dyn = DynamicSimulation(sim, lights, objects, further_bounces=True, path="auto")
    assert dyn.path == "device", sim.backend.describe()
    host_sim = Simulation(scene, precision=precision)
    host = DynamicSimulation(host_sim, lights, objects, further_bounces=True, path="host")
    for step in range(2):
        for d in (host, dyn):
            d.scratchpad.add((3,) * dims, (1.0, 2.0, 0.5))
        start = sim.light
        dyn.frame(3)
        host.frame(3)
        e = host.emission()
        assert_close(dyn.emission(), e, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * e.max(), what=f"emission, frame {step}")
        host_sim.set_light(sim.light)
    cells, _ = direct_light(with_objects(scene, objects), lights)
    assert_close(dyn.engine.direct_cells(), cells, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * cells.max(),
                 what="direct light of the cells")
    ref = Simulation(scene.replace(transmittance=dyn.transmittance(), emission=dyn.emission()), precision=precision)
    ref.set_light(start)
    ref.step(3)
    assert sim.light.dtype == ref.light.dtype == np.dtype(precision)
    assert_same_light(sim.light, ref.light, atol=float_atol, context=f"{dims}D {sim.backend.describe()}")
    dyn.release()
    sim.release()


def test_no_resident_frame_says_which_configuration_and_why(cl_context, gl_context):
    """OpenCL float64 and GL's packed layout keep the host frame: ``device`` refuses
    in one line that names the configuration, ``auto`` takes the host."""
    from flowlight.backends.gl import GLOptions
    from flowlight.backends.opencl import OpenCLOptions
    from flowlight.model.errors import FlowlightError

    cases = [
        (room(2), "opencl", OpenCLOptions(context=cl_context), "float64", "float64: the resident frame computes"),
        (room(2, channels=1), "gl", GLOptions(context=gl_context, pack="on"), "float32", "the packed GL layout"),
        (room(2), "numpy", None, "float32", "any configuration"),
    ]
    for scene, name, options, precision, why in cases:
        sim = Simulation(scene, backend=name, options=options, precision=precision)
        with pytest.raises(FlowlightError) as info:
            DynamicSimulation(sim, lights_for(2), path="device")
        message = str(info.value)
        assert why in message and "\n" not in message, message
        assert DynamicSimulation(sim, lights_for(2), path="auto").path == "host"
        sim.release()


def _bytes_per_frame(backend, n: int) -> list[int]:
    """Every array's bytes sent through the backend's one transfer function during
    three frames that move a light and an object and use the scratchpad."""
    scene = room(3, n=n)
    sim, dyn = make(backend, scene)
    sent = []
    upload = sim.backend._to_device

    def counting(array, *args, **kw):
        sent.append(np.asarray(array).nbytes)
        return upload(array, *args, **kw)

    sim.backend._to_device = counting
    for k in range(3):
        light = PointLight((n / 2 + 0.4 * k, n - 3.5, n / 2 + 0.2), intensity=100.0)
        dyn.scratchpad.add((4, 4, 4), 1.0)
        dyn.frame(2, lights=[light], objects=[Sphere((n / 2 - 2 + 0.5 * k, 7.0, n / 2), 2.0)])
    frames = list(sent)
    dyn.release()  # gives the backend its scene back: that upload is not a frame's
    sim.release()
    return frames


def test_per_frame_upload_does_not_grow_with_the_grid(backend):
    """After set-up a frame that moves a light and an object sends records only: the
    same bytes on a 12^3 and a 20^3 grid, a few KiB at most, never a grid."""
    small, large = _bytes_per_frame(backend, 12), _bytes_per_frame(backend, 20)
    assert large, "nothing was uploaded: the frame did not go through _to_device"
    assert small == large, f"bytes sent grow with the grid: {sum(small)} at 12^3, {sum(large)} at 20^3"
    assert max(large) < 12**3 * 4, f"a frame sent {max(large)} bytes at once"
    assert sum(large) / 3 < 4096, f"{sum(large) / 3:.0f} bytes per frame"


def test_release_gives_the_backend_its_scene_back(backend):
    scene = room(2)
    sim, dyn = make(backend, scene)
    dyn.frame(2, lights=lights_for(2), objects=objects_for(2))
    dyn.release()
    ref = Simulation(scene)
    ref.set_light(sim.light)
    sim.step(3)
    ref.step(3)
    assert_same_light(sim.light, ref.light, context="after release")
    sim.release()


def test_host_path_is_lit_simulation():
    """path='host' is today's frame: LitSimulation's emission on with_objects' scene."""
    from flowlight.light.frame import LitSimulation

    scene = room(2)
    lights, objects = lights_for(2), objects_for(2)
    dyn = DynamicSimulation(Simulation(scene), lights, objects, path="host")
    dyn.frame(2)
    lit = LitSimulation(Simulation(with_objects(scene, objects)), lights)
    lit.frame(2)
    assert np.array_equal(dyn.sim.light, lit.sim.light)
    assert dyn.path == "host"


@pytest.mark.parametrize("pack", ["off", "on"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_gl_light_view_draws_without_read_back(gl_context, dims, pack):
    """A display in the backend's context draws the light straight from its textures
    (GLBackend.light_view, shaders/flow/display_slice.frag): the same values as
    read_light, bit for bit, slice by slice."""
    import moderngl

    from flowlight import resources
    from flowlight.backends.gl import GLOptions
    from flowlight.backends.gl.context import glsl_prelude, null_framebuffer

    scene = room(dims, channels=1 if pack == "on" else 3)
    sim = Simulation(scene, backend="gl", options=GLOptions(context=gl_context, pack=pack))
    sim.step(6)
    view = sim.backend.light_view()
    assert view.layout.packed == (pack == "on")
    expected = sim.light  # the read back, to compare with (outside the drawing)
    with gl_context:
        ctx = gl_context
        program = resources.glsl_program(ctx, "flow/cover.vert", "flow/display_slice.frag",
                                          version=glsl_prelude(ctx.version_code), defines=view.defines)
        quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1], np.float32).tobytes())
        vao = ctx.vertex_array(program, [(quad, "2f", "in_position")])
        ny, nx = scene.shape[-2:]
        target = ctx.texture((nx, ny), 4, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[target])
        for k, texture in enumerate(view.textures):
            program[f"light_{k}"].value = k
            texture.use(location=k)
        for z in range(scene.shape[0] if dims == 3 else 1):
            if "z" in program:
                program["z"].value = z
            fbo.use()
            vao.render(moderngl.TRIANGLES)
            drawn = np.frombuffer(target.read(), np.float32).reshape(ny, nx, 4)[..., : scene.channels]
            assert np.array_equal(drawn, expected[z] if dims == 3 else expected), f"slice {z}"
        null_framebuffer(ctx).use()  # leave no released framebuffer bound
        for obj in (fbo, target, vao, quad):
            obj.release()
    sim.release()


@pytest.mark.parametrize("channels", [3, 1], ids=["rgb", "grey"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_gl_total_atlas_is_the_read_back_volume_on_the_device(gl_context, dims, channels):
    """GLFrame.total_atlas (shaders/flow/display_total.frag) draws, on the device, the
    texture that the renderer uploads of DynamicSimulation.total_light(): the same
    texels (DESIGN.md's tolerance: bit for bit, 2^-120 where subnormals flush); and
    again after the light and the object moved (the direct light's pass runs again
    only then) and after a frame in which nothing moved."""
    from flowlight.backends.gl import GLOptions
    from flowlight.model.compare import SUBNORMAL_SLACK
    from flowlight.render import Renderer

    scene = room(dims, channels=channels)
    sim = Simulation(scene, backend="gl", options=GLOptions(context=gl_context, pack="off"))
    objects = objects_for(dims)
    moved_lights = [PointLight((3.5, 9.2, 4.1)[:dims], intensity=300.0)]
    moved_objects = [Sphere((5.25, 7.5, 8.0)[:dims], 2.5, opacity=0.75)]
    renderer = Renderer(gl_context)
    with DynamicSimulation(sim, lights=lights_for(dims), objects=objects) as dyn:
        try:
            for step, moves in enumerate([{}, {"lights": moved_lights, "objects": moved_objects}, {}]):
                dyn.frame(5, **moves)
                texture, grid, columns = dyn.total_light_texture()
                expected, expected_grid, expected_columns = renderer.upload_volume(dyn.total_light().astype(np.float32))
                assert (grid, columns) == (expected_grid, expected_columns)
                assert texture.size == expected.size
                with gl_context:
                    drawn, wanted = (np.frombuffer(t.read(), np.float32).reshape(t.size[1], t.size[0], 4) for t in (texture, expected))
                    expected.release()
                assert wanted[..., :3].max() > 0, "the room is lit"
                assert_same_light(drawn, wanted, atol=SUBNORMAL_SLACK, context=f"frame {step}")
                # and the direct light in it is the host's for where things are now
                cells, _ = direct_light(with_objects(scene, dyn.objects), dyn.lights)
                assert_close(dyn.engine.direct_cells(), cells, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * cells.max(),
                             what=f"direct light of the cells, frame {step}")
        finally:
            renderer.release()


def test_the_simulation_owns_its_resident_frame(backend):
    """While a resident frame owns the device's transmittance and emission the
    simulation knows it: an edit is refused in one line; an overflow in the frame after
    the last checkpoint is replayed exactly (the device holds that frame's emission),
    one found later, after frames whose emission is not kept, is reported as such with
    the simulation back at its checkpoint; released, edits work again."""
    from flowlight.model.errors import FlowlightError, LightOverflowError

    scene = room(2)
    sim, dyn = make(backend, scene)
    assert sim.frame_resident and dyn.path == "device"
    with pytest.raises(FlowlightError, match="scene: a resident frame owns this simulation's transmittance") as info:
        sim.edit(emission=scene.dense_emission() * 2)
    assert "\n" not in str(info.value) and sim.scene is scene
    dyn.frame(3, lights=lights_for(2))
    sim.checkpoint()  # iteration 3, finite
    dyn.scratchpad.add((7, 7), [3e38] * 3)  # E, then E + T * (E / 4) ... overflows float32 at the third step
    dyn.frame(4)
    with pytest.raises(LightOverflowError, match="at iteration 6: 1 cell.s. became Inf, the first at cell .y=7, x=7.") as info:
        sim.checkpoint()  # one frame since the checkpoint: its emission is on the device, the replay is exact
    assert info.value.iteration == 6 and sim.iterations == 5
    kept = sim.checkpoint()  # iteration 5, finite
    dyn.frame(1)  # the scratchpad's light is gone again: this frame is kept from overflowing...
    dyn.scratchpad.add((7, 7), [3e38] * 3)
    dyn.frame(4)  # ... not this one, the second since the checkpoint
    with pytest.raises(LightOverflowError, match="between iterations 5 and 10 under a resident frame") as info:
        sim.checkpoint()
    assert info.value.iteration == 10 and sim.iterations == 5
    assert_same_light(sim.light, kept)
    dyn.release()
    assert not sim.frame_resident
    sim.edit(emission=scene.dense_emission() * 2)  # the backend has its own scene back
    sim.release()


def test_light_is_a_plain_read_and_checkpoint_keeps_the_state():
    """``Simulation.light`` reads and never moves the checkpoint or rewinds; the named
    method ``checkpoint`` does that work."""
    from flowlight.model.errors import LightOverflowError

    t = np.ones((9, 17), np.float32)
    e = np.zeros((9, 17, 1), np.float32)
    e[4, 2] = 3e38  # overflows float32 at the third step
    sim = Simulation(Scene(transmittance=t, emission=e))
    sim.step(1)
    before = sim._checkpoint[0]
    sim.light  # noqa: B018 - a read
    assert sim._checkpoint[0] == before == 0
    sim.step(9)
    with pytest.raises(LightOverflowError, match="not finite at iteration 10"):
        sim.light  # noqa: B018
    assert sim.iterations == 10  # not rewound by a read
    with pytest.raises(LightOverflowError, match="at iteration 3"):
        sim.checkpoint()
    assert sim.iterations == 2
