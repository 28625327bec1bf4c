"""The lit frame of the lpv model (flowlight.light.lpv_frame, LitSimulation and the host
path of DynamicSimulation on ``Simulation(model="lpv")``; DESIGN.md "The lit frame"):
the lit faces' injection as the contract writes it, bit for bit; the further bounce's
share; the direct light as beams; the frame on OpenCL bit for bit against numpy (the
injection is host work, the iteration the contract's); the accumulated frame
(``DynamicSimulation(scheme="accumulate")``) against tests/naive_lpv.py on every engine's
host path (the device frames: test_lpv_device_frame.py). ``flowlight render --model lpv
--point-light`` is tested in test_render.py beside the flow's."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Scene, Simulation
from flowlight.io.builtins import cornell
from flowlight.light import lpv_frame
from flowlight.light.direct import PointLight, bounce_emission, direct_light, feedback_emission
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.frame import LitSimulation
from flowlight.light.lpv_sampling import lpv_shading
from flowlight.light.traversal import exposed_faces
from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError
from flowlight.model.lpv import LpvConfig, constants, directional_from_faces, isotropic

from conftest import assert_same_light
from test_frame import lights_for, room

import naive_lpv


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_lit_frame_injects_the_contracts_lobes(dims):
    """LitSimulation on an lpv simulation: the faces' b = albedo * received in the emission
    and D = sum of +-b along each axis (DESIGN.md "Injection"), bit for bit against the
    simulation given them by hand; and not the flow's isotropic emission alone."""
    scene, lights = room(dims, n=10), lights_for(dims, n=10)
    lit = LitSimulation(Simulation(scene, model="lpv"), lights)
    lit.frame(9)
    faces = exposed_faces(scene.transmittance)
    _, received = direct_light(scene, lights, faces, cells=False)
    emission = (scene.dense_emission().astype(np.float64) + bounce_emission(scene, faces, received)).astype(np.float32)
    b = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)[faces.solid] * received
    by_hand = Simulation(scene.replace(emission=emission), model="lpv")
    by_hand.set_directional(directional_from_faces(scene.shape, scene.channels, faces.open, faces.normals, b))
    by_hand.step(9)
    assert_same_light(lit.sim.coefficients, by_hand.coefficients, context="lit frame against the contract's injection")
    isotropic_only = Simulation(scene.replace(emission=emission), model="lpv").step(9)
    assert not np.array_equal(lit.sim.coefficients, isotropic_only.coefficients)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_further_bounce_of_isotropic_light_is_the_flows_share(dims):
    """A face in front of isotropic light of mean intensity L casts back L / |K| (the
    flow's wn * L); light travelling into the wall casts back more, away from it less."""
    scene = room(dims, n=8)
    faces = exposed_faces(scene.transmittance)
    rng = np.random.default_rng(3)
    light = rng.uniform(0.5, 2.0, scene.shape + (scene.channels,))
    config = LpvConfig(dims, scene.channels, precision="float64")
    v = np.moveaxis(isotropic(light, config), (0, 1), (-2, -1))
    albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)[faces.solid]
    flow = feedback_emission(scene, faces, light, FlowConfig(dims, scene.channels, kernel=2 * dims))
    lpv_emission, _ = lpv_frame.frame_injection(scene, faces, albedo * lpv_frame.feedback(scene, faces, v))
    assert np.allclose(lpv_emission, flow, rtol=1e-14, atol=0)
    # one face, light travelling into it along its normal's axis: more than isotropic
    toward = v.copy().reshape(scene.cells, scene.channels, dims + 1)
    axis = int(np.argmax(np.abs(faces.normals[0])))
    toward[faces.open[0], :, 1 + axis] = -np.sign(faces.normals[0][axis]) * toward[faces.open[0], :, 0] * 0.3
    more = lpv_frame.feedback(scene, faces, toward.reshape(v.shape))[0]
    assert (more > lpv_frame.feedback(scene, faces, v)[0]).all()


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_direct_light_as_beams(dims):
    """total_coefficients: the mean intensity Y0 v0 is total_light; a wall facing the point
    light shades brighter than one facing away; the light falls on the light's side."""
    n = 12
    scene = Scene.empty((n,) * dims, channels=1)
    light = PointLight((n - 2.5,) + (n / 2,) * (dims - 1), colour=(1.0,), intensity=50.0)
    lit = LitSimulation(Simulation(scene, model="lpv"), [light])
    lit.frame(5)
    coefficients = lit.total_coefficients()
    y0 = constants(dims)["Y0"]
    assert np.allclose(y0 * coefficients[..., 0], lit.total_light(), rtol=1e-12, atol=0)
    p = np.array([[n / 2] * dims])
    towards = np.zeros((1, dims))
    towards[0, 0] = 1.0  # a wall at the middle whose normal points at the light (+x)
    facing, away = lpv_shading(coefficients, p, towards)[0, 0], lpv_shading(coefficients, p, -towards)[0, 0]
    assert facing > 2 * away, (facing, away)
    total = lit.total_light()[..., 0]
    assert total[..., n // 2 :].sum() > 2 * total[..., : n // 2].sum()


def test_dynamic_simulation_host_path_for_lpv_is_lit_simulation():
    """DynamicSimulation on an lpv simulation on numpy: ``auto`` takes the host path, which
    is LitSimulation's frame bit for bit; ``device`` is refused (the device frames:
    test_lpv_device_frame.py)."""
    scene, lights = room(3, n=10), lights_for(3, n=10)
    with pytest.raises(FlowlightError, match="the numpy backend has no resident frame for any configuration"):
        DynamicSimulation(Simulation(scene, model="lpv"), lights, path="device")
    dyn = DynamicSimulation(Simulation(scene, model="lpv"), lights)
    assert dyn.path == "host"
    dyn.frame(4)
    lit = LitSimulation(Simulation(scene, model="lpv"), lights)
    lit.frame(4)
    assert_same_light(dyn.sim.coefficients, lit.sim.coefficients, context="dynamic host path against LitSimulation")
    assert np.array_equal(dyn.total_coefficients(), lit.total_coefficients())


@pytest.mark.parametrize("further", [False, True], ids=["bounce", "further"])
def test_lit_frame_on_opencl_matches_numpy(further, cl_context, float_atol):
    """The lit lpv frame on OpenCL against the numpy reference, bit for bit (DESIGN.md's
    tolerance): the injection is the host's, the iterations the contract's."""
    from flowlight.backends.opencl import OpenCLOptions

    scene, lights = room(3, n=10), lights_for(3, n=10)
    ref = LitSimulation(Simulation(scene, model="lpv"), lights, further_bounces=further)
    dev = LitSimulation(Simulation(scene, model="lpv", backend="opencl", options=OpenCLOptions(context=cl_context)), lights, further_bounces=further)
    for _ in range(3):
        ref.frame(5)
        dev.frame(5)
    assert_same_light(dev.sim.coefficients, ref.sim.coefficients, atol=float_atol, context="lit lpv frame, opencl")
    dev.sim.release()


def test_lit_volume_lpv_with_further_bounces_settles_brighter():
    """lit_volume(model="lpv"): coefficients; the further bounces add light everywhere open."""
    from flowlight.render.compose import lit_volume

    scene = cornell(12, lamps=False)
    lights = [PointLight((6.0, 2.0, 6.0), intensity=500.0)]
    once = lit_volume(scene, lights, 1e-3, model="lpv")
    again = lit_volume(scene, lights, 1e-3, further_bounces=True, model="lpv")
    assert once.shape == scene.shape + (3, 4)
    open_ = scene.transmittance > 0
    assert (again[open_][..., 0] >= once[open_][..., 0]).all() and again[open_][..., 0].sum() > 1.01 * once[open_][..., 0].sum()



def lpv_engine_options(request, engine):
    """(options, DESIGN.md's tolerance) of an lpv engine on the session's contexts."""
    from flowlight.model.compare import SUBNORMAL_SLACK

    if engine == "numpy":
        return None, 0.0
    if engine == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        return OpenCLOptions(context=request.getfixturevalue("cl_context")), request.getfixturevalue("float_atol")
    from flowlight.backends.lpv.gl import GLLpvOptions

    return GLLpvOptions(context=request.getfixturevalue("gl_context")), SUBNORMAL_SLACK


def naive_accumulated(dyn, steps: int) -> np.ndarray:
    """tests/naive_lpv.py's rule run ``steps`` times from the frame's own injection J
    (naive_lpv's J of the frame's emission and directional part, checked against the
    frame's): the paper's accumulation of N propagation steps, injection included."""
    j = naive_lpv.injection(dyn.emission(), dyn.directional())
    assert np.array_equal(j, dyn.injection()), "the frame's injection is not naive_lpv's"
    v = j.copy()
    for _ in range(steps):
        v = naive_lpv.iterate(dyn.transmittance(), j, v, "dark")
    return v


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_accumulated_frame_is_n_reference_steps_from_its_injection(request, dims):
    """scheme="accumulate" on the host path of every engine: after a frame of N steps the
    volume is N steps of the independent rule (naive_lpv) from that frame's injection,
    bit for bit (DESIGN.md's tolerance), the second frame (the light moved) from its own
    injection; a carried frame is not; the flow refuses the scheme in one line."""
    n, steps = (7, 3) if dims == 2 else (6, 2)
    scene = room(dims, n=n, channels=3 if dims == 2 else 1)
    colour = (1.0, 0.8, 0.6)[: scene.channels]
    lights = [PointLight((3.3, 3.6, 2.8)[:dims], colour=colour, intensity=40.0 * n ** (dims - 2))]
    moved = [PointLight((2.3, 2.6, 3.8)[:dims], colour=colour, intensity=40.0 * n ** (dims - 2))]
    expected = None
    for engine in ("numpy", "opencl", "gl"):
        options, atol = lpv_engine_options(request, engine)
        sim = Simulation(scene, model="lpv", backend=engine, options=options)
        dyn = DynamicSimulation(sim, lights, scheme="accumulate", path="host")
        assert dyn.path == "host"
        dyn.frame(steps + 1)
        dyn.frame(steps, lights=moved)
        assert sim.iterations == steps + 2 + steps + 1  # each frame: dark, one iteration to J, then N
        if expected is None:
            expected = naive_accumulated(dyn, steps)
        assert_same_light(sim.coefficients, expected, atol=atol, context=f"{dims}D {engine}: accumulated frame")
        carried = DynamicSimulation(Simulation(scene, model="lpv", backend=engine, options=options), lights, path="host")
        carried.frame(steps + 1)
        carried.frame(steps, lights=moved)
        assert not np.allclose(carried.sim.coefficients, expected), "a carried frame is the accumulated one"
        carried.sim.release()
        sim.release()
    with pytest.raises(FlowlightError, match=r"^scheme: the flow model carries its volume across frames \(carry only\)"):
        DynamicSimulation(Simulation(scene), lights, scheme="accumulate")
    with pytest.raises(FlowlightError, match="scheme: 'paper' is not one of carry, accumulate"):
        DynamicSimulation(Simulation(scene, model="lpv"), lights, scheme="paper")
