"""The LPV on OpenCL (PoCL's CPU device in CI) against the numpy reference, bit for bit in
float32 (DESIGN.md's tolerance: 2^-120 where the device flushes subnormals); its
conformance vectors are tests/test_conformance.py's."""

from __future__ import annotations

import numpy as np
import pyopencl  # noqa: F401  a hard dependency: a broken install fails here, never skips
import pytest

import flowlight as fl
from flowlight.backends.opencl import OpenCLOptions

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
