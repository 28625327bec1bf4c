"""The lpv's resident frame (flowlight.backends.lpv.opencl_frame, gl_frame;
DynamicSimulation(path="device") on Simulation(model="lpv")): the device's
transmittance, emission and injection J (the directional part of the lit faces
included, the further bounces too) against the host path within the flow's device
tolerances (tests/test_frame.py says why they hold), and the propagation bit for bit
(DESIGN.md's tolerance) given the device's own injection, by tests/naive_lpv.py's rule,
for both schemes (carry, accumulate)."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import LpvModel, Scene, Simulation
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import transmission_for
from flowlight.model.objects import Box, Sphere

from conftest import assert_same_light
from helpers import assert_close
from test_frame import LIGHT_ATOL, LIGHT_RTOL, TRANSMITTANCE_ULPS, lights_for, room
from test_lpv_frame import lpv_engine_options

import naive_lpv

SIZE = {2: 12, 3: 8}  # small rooms whose lights trace no exact corner ties (host and device agree there)


def scene_for(dims: int, channels: int = 3):
    n = SIZE[dims]
    lights = lights_for(dims, n=n)
    if channels == 1:
        lights = [PointLight(light.position, colour=(1.0,), intensity=light.intensity) for light in lights[:1]]
    return room(dims, n=n, channels=channels), lights


def objects(dims: int, k: int):
    """The objects of frame k: none, then a fog sphere moving a half cell a frame and an
    opaque box (whole cells: new exposed faces, lit and cast)."""
    if not k:
        return []
    sphere = Sphere((3.5 + 0.5 * k, 4.5, 4.0)[:dims], 1.5, opacity=0.75)
    box = Box((5.0, 1.0, 5.0)[:dims], (7.0, 3.0, 7.0)[:dims], opacity=1.0)
    return [sphere, box] if k > 1 else [sphere]


@pytest.mark.parametrize("engine", ["opencl", "gl"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("further", [False, True], ids=["bounce", "further"])
def test_device_frame_matches_the_host_path(request, engine, dims, further):
    """Frame by frame, objects moving and a scratchpad cell: T, E and J (J0 = K0 E and
    the directional K1 D) of the device within the flow's device tolerances of the host
    path's, and the light the device iterates from them as close as J."""
    _device_against_host(request, engine, dims, further, "lpv")


@pytest.mark.parametrize("engine", ["opencl", "gl"])
def test_device_frame_matches_the_host_path_with_exact_faces(request, engine):
    """The same with the exact face rule (``LpvModel(faces="exact")``): the further
    bounce the host and the device carry into the walls takes that rule's weights."""
    _device_against_host(request, engine, 3, True, LpvModel(faces="exact"))


def _device_against_host(request, engine, dims, further, model):
    options, _ = lpv_engine_options(request, engine)
    scene, lights = scene_for(dims)
    dev = DynamicSimulation(Simulation(scene, model=model, backend=engine, options=options), lights, path="device",
                            further_bounces=further)
    host = DynamicSimulation(Simulation(scene, model=model), lights, further_bounces=further)
    assert dev.path == "device"
    for k in range(3):
        for dyn in (dev, host):
            dyn.scratchpad.add((2,) * dims, (0.5,) * scene.channels)
            dyn.frame(3, objects=objects(dims, k))
        assert_close(dev.transmittance(), host.transmittance(), rtol=0.0, atol=2 * TRANSMITTANCE_ULPS, what=f"T, frame {k}")
        for what, a, b in (("emission", dev.emission(), host.emission()), ("injection", dev.injection(), host.injection())):
            assert_close(a, b, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * np.abs(b).max(), what=f"{what}, frame {k}")
        assert np.abs(host.directional()).max() > 0.1 * np.abs(host.emission()).max()  # the lobes are there
    ref = host.sim.coefficients
    assert_close(dev.sim.coefficients, ref, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * np.abs(ref).max(), what="coefficients")
    for what, a, b in (("total light", dev.total_light(), host.total_light()),
                       ("total coefficients", dev.total_coefficients(), host.total_coefficients())):
        assert_close(a, b, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * np.abs(b).max(), what=what)  # the direct light at the cells too
    dev.release()


@pytest.mark.parametrize("engine", ["opencl", "gl"])
def test_device_frame_injects_every_slice_of_a_tall_grid(request, engine):
    """12 slices of 5 x 5 cells: the flow's layout has 4 x 4 tiles with 14 in use, the
    lpv's atlas 4 x 3, so the flow's cover of its tiles in use leaves out the corner of
    the lpv's atlas where slices 10 and 11 lie (GL drew its injection with that cover,
    and those cells stayed dark). Every cell's T, E, D and J are the host path's."""
    options, _ = lpv_engine_options(request, engine)
    t = np.zeros((12, 5, 5), np.float32)
    t[1:-1, 1:-1, 1:-1] = 1.0
    albedo = np.where((t == 0)[..., None], 0.6, 0.0).astype(np.float32)
    scene = Scene(transmittance=t, emission=np.zeros(t.shape + (1,), np.float32), albedo=albedo)
    lights = [PointLight((2.5, 2.5, 9.5), colour=(1.0,), intensity=50.0)]  # by the last slices
    dev = DynamicSimulation(Simulation(scene, model="lpv", backend=engine, options=options), lights, path="device")
    host = DynamicSimulation(Simulation(scene, model="lpv"), lights, path="host")
    for dyn in (dev, host):
        dyn.frame(1)
    assert_close(dev.transmittance(), host.transmittance(), rtol=0.0, atol=2 * TRANSMITTANCE_ULPS, what="T")
    for what in ("emission", "directional", "injection"):
        a, b = getattr(dev, what)(), getattr(host, what)()
        assert np.abs(b[10]).max() > 0.1 * np.abs(b).max()  # slice 10 is lit
        assert_close(a, b, rtol=LIGHT_RTOL, atol=LIGHT_ATOL * np.abs(b).max(), what=what)
    dev.release()


@pytest.mark.parametrize("engine", ["opencl", "gl"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_device_propagation_is_the_rule_given_its_injection(request, engine, dims):
    """Both schemes on the device: after a frame of N steps the coefficients are N steps
    of naive_lpv's rule from the frame's start (carry: the last frame's volume; accumulate:
    the frame's own injection J) under the device's own J and T, bit for bit."""
    options, atol = lpv_engine_options(request, engine)
    scene, lights = scene_for(dims, channels=3 if dims == 2 else 1)
    steps = 2
    for scheme in ("carry", "accumulate"):
        sim = Simulation(scene, model="lpv", backend=engine, options=options)
        dyn = DynamicSimulation(sim, lights, path="device", scheme=scheme)
        dyn.frame(steps)
        before = sim.coefficients
        dyn.frame(steps, objects=objects(dims, 1))
        j, t = dyn.injection(), dyn.transmittance()
        v = j.copy() if scheme == "accumulate" else before
        for _ in range(steps):
            v = naive_lpv.iterate(t, j, v, "dark")
        assert_same_light(sim.coefficients, v, atol=atol, context=f"{dims}D {engine} {scheme}")
        assert sim.iterations == (2 * (steps + 1) if scheme == "accumulate" else 2 * steps)
        dyn.release()
        sim.release()


@pytest.mark.parametrize("engine", ["opencl", "gl"])
def test_accumulated_frame_under_a_sky_starts_dark(request, engine):
    """With a sky the accumulated frame is N + 1 iterations of naive_lpv's rule from dark
    (DESIGN.md "The accumulated frame": the first is J and the sky's first step), the
    boundary's sky kept while the device clears the volume."""
    options, atol = lpv_engine_options(request, engine)
    scene, lights = scene_for(2)
    sky = (0.5, 0.25, 1.0)
    sim = Simulation(scene, model="lpv", backend=engine, options=options, boundary=sky)
    dyn = DynamicSimulation(sim, lights, path="device", scheme="accumulate")
    steps = 2
    dyn.frame(steps)
    dyn.frame(steps)
    j, t = dyn.injection(), dyn.transmittance()
    v = np.zeros_like(j)
    for _ in range(steps + 1):
        v = naive_lpv.iterate(t, j, v, sky)
    assert_same_light(sim.coefficients, v, atol=atol, context=f"{engine} accumulated under a sky")
    dyn.release()
    sim.release()


def test_which_lpv_configurations_have_a_resident_frame(request, cl_context):
    """``auto`` picks the device on OpenCL and GL in float32; OpenCL float64 and numpy keep
    the host's frame, ``device`` refusing in one line that says why; while the frame lives
    the directional injection is the device's (set_directional refused), and released
    the simulation runs its own scene again."""
    from flowlight.backends.opencl import OpenCLOptions

    scene, lights = scene_for(2)
    for engine in ("opencl", "gl"):
        options, _ = lpv_engine_options(request, engine)
        sim = Simulation(scene, model="lpv", backend=engine, options=options)
        with DynamicSimulation(sim, lights) as dyn:
            assert dyn.path == "device"
            dyn.frame(2)
            with pytest.raises(FlowlightError, match="^directional: a resident frame owns"):
                sim.set_directional(None)
        sim.reset()
        sim.step(3)
        assert_same_light(sim.coefficients, Simulation(scene, model="lpv").step(3).coefficients,
                          atol=LIGHT_ATOL, context=f"{engine} after the frame's release")
        sim.release()
    cases = [("opencl", OpenCLOptions(context=cl_context), "float64", "float64: the resident frame computes"),
             ("numpy", None, "float32", "any configuration")]
    for engine, options, precision, why in cases:
        sim = Simulation(scene, model="lpv", backend=engine, options=options, precision=precision)
        with pytest.raises(FlowlightError) as info:
            DynamicSimulation(sim, lights, path="device")
        assert why in str(info.value) and "\n" not in str(info.value), info.value
        assert DynamicSimulation(sim, lights).path == "host"
        sim.release()


# ---------------------------------------------------------------- the geometry volume, OpenCL
@pytest.mark.parametrize("dims,boundary", [(2, (0.5, 0.25, 1.0)), (3, "dark")], ids=["2d-sky", "3d"])
def test_opencl_frame_builds_the_geometry_volume_on_the_device(request, dims, boundary):
    """Under occlusion="geometry" the OpenCL frame rebuilds Phi on the device from its own T
    each time the objects move, bit for bit the host builder's given that T; a carried
    frame propagates by naive_lpv's rule; the accumulated frame starts from V = J and runs
    N iterations (N a frame, not N + 1) by the rule, the sky kept in the halo."""
    from flowlight.model.geometry import transmission_for

    options, atol = lpv_engine_options(request, "opencl")
    scene, lights = scene_for(dims, channels=3 if dims == 2 else 1)
    sky = boundary if isinstance(boundary, str) else list(boundary)
    model = LpvModel(occlusion="geometry")
    steps = 2
    for scheme in ("carry", "accumulate"):
        sim = Simulation(scene, model=model, backend="opencl", options=options, boundary=boundary)
        dyn = DynamicSimulation(sim, lights, path="device", scheme=scheme)
        assert dyn.path == "device"
        previous = None
        for k in range(3):
            before = sim.coefficients
            dyn.frame(steps, objects=objects(dims, k))
            t, j = dyn.transmittance(), dyn.injection()
            phi = transmission_for(t, np.float32)
            assert_same_light(dyn.engine.read_geometry(), phi, context=f"{dims}D {scheme} Phi, frame {k}")
            assert previous is None or not np.array_equal(phi, previous), f"Phi did not move with the objects, frame {k}"
            previous = phi
        v = j if scheme == "accumulate" else before  # the last frame: its N steps from its start
        for _ in range(steps):
            v = naive_lpv.iterate(t, j, v, sky, phi=phi)
        assert_same_light(sim.coefficients, v, atol=atol, context=f"{dims}D {scheme} frame")
        assert sim.iterations == 3 * steps
        dyn.release()
        sim.release()


def test_opencl_frame_under_the_cell_rule_holds_no_geometry_volume(request):
    """The cell rule's frame builds no Phi (its read refused in one line) and its
    accumulated start is dark, owing the one iteration that makes J."""
    options, _ = lpv_engine_options(request, "opencl")
    scene, lights = scene_for(2)
    sim = Simulation(scene, model="lpv", backend="opencl", options=options)
    dyn = DynamicSimulation(sim, lights, path="device")
    with pytest.raises(FlowlightError, match="^read_face_transmission: .*cell rule") as info:
        dyn.engine.read_geometry()
    assert "\n" not in str(info.value)
    dyn.frame(1)
    assert dyn.engine.start() == 1
    assert not sim.coefficients.any()
    dyn.release()
    sim.release()


def test_opencl_device_frame_matches_the_host_path_under_the_geometry_volume(request):
    """The device's frame under occlusion="geometry" (its Phi from its own T) against the
    host path's (Phi from the host's T by the host builder), objects moving, within the
    flow's device tolerances: the two T differ by rounding only, and Phi with them."""
    _device_against_host(request, "opencl", 3, True, LpvModel(occlusion="geometry"))


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["carry", "accumulate"])
def test_longer_device_frames_propagate_as_the_reference(request, scheme):
    """The long form, on OpenCL: a larger room, further bounces, objects moving, five
    frames; each frame's coefficients are the numpy reference's N steps from the frame's
    start under the device's own E and D (which give the device's J bit for bit)."""
    options, atol = lpv_engine_options(request, "opencl")
    scene, lights = room(3, n=16), lights_for(3, n=16)
    sim = Simulation(scene, model="lpv", backend="opencl", options=options)
    dyn = DynamicSimulation(sim, lights, path="device", further_bounces=True, scheme=scheme)
    steps = 8
    for k in range(5):
        before = sim.coefficients
        dyn.frame(steps, objects=objects(3, k))
        ref = Simulation(scene.replace(transmittance=dyn.transmittance(), emission=dyn.emission(), albedo=None),
                         model="lpv")
        ref.set_directional(dyn.directional().astype(np.float64))
        assert np.array_equal(np.moveaxis(ref.backend.injection(), (0, 1), (-2, -1)), dyn.injection())
        if scheme == "accumulate":
            ref.step(steps + 1)
        else:
            ref.backend.write_coefficients(before)
            ref.step(steps)
        assert_same_light(sim.coefficients, ref.coefficients, atol=atol, context=f"frame {k}, {scheme}")
    dyn.release()
    sim.release()



@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_gl_frame_builds_the_geometry_volume_on_the_device(request, dims):
    """Under occlusion="geometry" the GL frame rebuilds Phi on the device from its own T
    as the objects move, bit for bit the host's builder given that T; carried frames
    propagate by the rule; the accumulated frame's start is V = J (then N iterations)."""
    options, atol = lpv_engine_options(request, "gl")
    scene, lights = scene_for(dims, channels=3 if dims == 2 else 1)
    model = LpvModel(occlusion="geometry")
    steps = 2
    for scheme in ("carry", "accumulate"):
        sim = Simulation(scene, model=model, backend="gl", options=options)
        dyn = DynamicSimulation(sim, lights, path="device", scheme=scheme)
        for k in range(3):
            before = sim.coefficients
            dyn.frame(steps, objects=objects(dims, k))
            t, j = dyn.transmittance(), dyn.injection()
            phi = transmission_for(t, np.float32)
            assert np.array_equal(dyn.engine.read_geometry(), phi), f"Phi, frame {k}"
            assert (phi < 1).any() and (t < 1).any()
            v = j if scheme == "accumulate" else before  # the accumulated frame: from V = J, N iterations
            for _ in range(steps):
                v = naive_lpv.iterate(t, j, v, "dark", phi=phi)
            assert_same_light(sim.coefficients, v, atol=atol, context=f"{dims}D {scheme} frame {k}")
        assert sim.iterations == 3 * steps
        dyn.release()
        sim.release()
