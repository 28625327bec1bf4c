"""The LPV on OpenCL (PoCL's CPU device in CI) against the numpy reference, bit for bit in
float32 (DESIGN.md's tolerance: 2^-120 where the device flushes subnormals); its
conformance vectors are tests/test_conformance.py's."""

from __future__ import annotations

import numpy as np
import pyopencl  # noqa: F401  a hard dependency: a broken install fails here, never skips
import pytest

import flowlight as fl
from flowlight import Scene
from flowlight.backends.opencl import OpenCLOptions
from flowlight.model.errors import FlowlightError

from conftest import assert_same_light
from test_lpv_reference import shadow_scene


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_opencl_matches_the_reference_on_a_run(dims, cl_context, float_atol):
    scene = shadow_scene(dims, 16 if dims == 2 else 8)
    ref = fl.Simulation(scene, model="lpv").step(37)
    sim = fl.Simulation(scene, model="lpv", backend="opencl", options=OpenCLOptions(context=cl_context)).step(37)
    assert_same_light(sim.coefficients, ref.coefficients, atol=float_atol)
    assert_same_light(sim.light, ref.light, atol=float_atol)
    # an edit keeps the light and uploads what changed
    edited = scene.replace(emission=scene.dense_emission() * 2)
    ref.set_scene(edited)
    sim.set_scene(edited)
    ref.step(5)
    sim.step(5)
    assert_same_light(sim.coefficients, ref.coefficients, atol=float_atol)
    sim.release()


def test_opencl_float64_agrees_with_the_reference(cl_context):
    import pyopencl as cl

    if not cl_context.devices[0].double_fp_config:
        pytest.skip("the OpenCL device has no float64")
    scene = shadow_scene(2, 12)
    ref = fl.Simulation(scene, model="lpv", precision="float64").step(20)
    sim = fl.Simulation(scene, model="lpv", precision="float64", backend="opencl", options=OpenCLOptions(context=cl_context)).step(20)
    assert_same_light(sim.coefficients, ref.coefficients)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_opencl_exact_faces_float64_agrees_with_the_reference(dims, cl_context):
    """faces="exact" in float64 (the conformance vectors hold float32): the same bits as numpy."""
    from flowlight.backends.lpv import get_lpv_backend
    from flowlight.model.lpv import LpvConfig

    if not cl_context.devices[0].double_fp_config:
        pytest.skip("the OpenCL device has no float64")
    scene = shadow_scene(dims, 12 if dims == 2 else 8)
    config = LpvConfig(dims, scene.channels, boundary=(0.25,), precision="float64", faces="exact")
    ref = get_lpv_backend("numpy")(scene, config)
    sim = get_lpv_backend("opencl")(scene, config, OpenCLOptions(context=cl_context))
    ref.step(15)
    sim.step(15)
    np.testing.assert_array_equal(sim.read_coefficients(), ref.read_coefficients())
    centre = get_lpv_backend("numpy")(scene, LpvConfig(dims, scene.channels, boundary=(0.25,), precision="float64"))
    centre.step(15)
    assert not np.array_equal(centre.read_coefficients(), ref.read_coefficients())
    sim.release()


# ---------------------------------------------------------------- the geometry volume

def geometry_scene(dims: int, channels: int = 1):
    """shadow_scene's wall, a one-cell wall of transmittance 0.5 and a fog cell (0.25), the
    light on the border too (the faces there are computed from their corners)."""
    scene = shadow_scene(dims, 10 if dims == 2 else 7)
    t = scene.transmittance.copy()
    t[(slice(None),) * (dims - 1) + (1,)] = 0.5
    t[(4,) * dims] = 0.25
    e = np.zeros(t.shape + (channels,), np.float32)
    e[(3,) * dims] = np.arange(1, channels + 1)
    e[(0,) * dims] = 0.5  # a lamp in a corner cell: J at the grid's edge
    return Scene(transmittance=t, emission=e)


@pytest.mark.parametrize("dims,channels", [(2, 1), (3, 3)], ids=["2d", "3d-rgb"])
def test_opencl_geometry_volume_is_the_reference(dims, channels, cl_context, float_atol):
    """occlusion="geometry": the engine's iterations from dark are the numpy reference's (Phi
    the host builder's, J read at the source, 0 outside the grid), bit for bit, and so after
    the transmittance is edited (Phi goes up with it); the cell rule's light differs. (The
    geometry vectors, tests/test_lpv_geometry.py, hold float64 and axis cases too.)"""
    from flowlight.backends.lpv import get_lpv_backend
    from flowlight.model.lpv import LpvConfig

    scene = geometry_scene(dims, channels)
    config = LpvConfig(dims, channels, occlusion="geometry")
    sim = get_lpv_backend("opencl")(scene, config, OpenCLOptions(context=cl_context))
    ref = get_lpv_backend("numpy")(scene, config)
    for edit in range(2):
        if edit:  # the wall opens by a quarter
            scene = scene.replace(transmittance=np.where(scene.transmittance == 0.5, 0.75, scene.transmittance).astype(np.float32))
            sim.update_scene(scene)
            ref.update_scene(scene)
        sim.step(6)
        ref.step(6)
        assert_same_light(sim.read_coefficients(), ref.read_coefficients(), atol=float_atol,
                          context=f"{dims}D after {6 * (edit + 1)} iterations")
    cell = get_lpv_backend("opencl")(scene, LpvConfig(dims, channels), OpenCLOptions(context=cl_context))
    cell.write_coefficients(sim.read_coefficients())
    sim.step(1)
    cell.step(1)
    assert not np.array_equal(cell.read_coefficients(), sim.read_coefficients())
    sim.release()
    cell.release()


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_opencl_geometry_builder_is_the_host_builder(dims, cl_context):
    """kernels/lpv_geometry.cl (the resident frame's Phi, built on the device from its T):
    bit for bit flowlight.model.geometry's transmission_for, on a grid whose every axis has
    its own length (an axis mixed up cannot pass) with walls, fractional cells and
    transmittance on the border; float32 only, refused in one line in float64."""
    import pyopencl as cl

    from flowlight.backends.lpv.opencl_geometry import OpenCLGeometry
    from flowlight.model.geometry import transmission_for

    dtype = np.dtype(np.float32)
    shape = (5, 7) if dims == 2 else (4, 5, 6)
    t = np.random.default_rng(dims).choice(np.array([0.0, 0.25, 0.5, 0.9, 1.0], dtype), size=shape)
    queue = cl.CommandQueue(cl_context)
    builder = OpenCLGeometry(cl_context, queue, shape)
    mf = cl.mem_flags
    transmittance = cl.Buffer(cl_context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=t)
    phi = np.full((2 * dims,) + shape, np.nan, dtype)
    device = cl.Buffer(cl_context, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=phi)
    builder.build(transmittance, device)
    cl.enqueue_copy(queue, phi, device)
    expected = transmission_for(t, dtype)
    assert (expected < 1).mean() > 0.3  # the walls are seen
    assert_same_light(phi, expected, context=f"{dims}D Phi")
    builder.release()
    for buf in (transmittance, device):
        buf.release()
    if dims == 2 and cl_context.devices[0].double_fp_config:
        from flowlight.backends.lpv import get_lpv_backend
        from flowlight.model.lpv import LpvConfig

        scene = Scene(transmittance=t, emission=np.ones(shape + (1,), np.float32))
        engine = get_lpv_backend("opencl")(scene, LpvConfig(2, 1, precision="float64", occlusion="geometry"),
                                           OpenCLOptions(context=cl_context))
        with pytest.raises(FlowlightError, match="^build_geometry: the device builds Phi in float32") as info:
            engine.build_geometry()
        assert "\n" not in str(info.value)
        engine.release()
