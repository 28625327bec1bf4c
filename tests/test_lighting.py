"""Direct light, bounce and the scratchpad."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import FlowlightError, Scene, Simulation, builtin_scene, load_scene, save_scene
from flowlight.io.builtins import cornell
from flowlight.light.direct import DirectionalLight, PointLight, SpotLight, bounce_emission, direct_light
from flowlight.light.frame import LitSimulation
from flowlight.light.traversal import exposed_faces


def slab_scene(albedo_value=0.5, shape=(9, 9, 15)):
    """Open space split by a solid slab across x at x = 7."""
    t = np.ones(shape, np.float32)
    t[:, :, 7] = 0.0
    albedo = np.zeros(shape + (3,), np.float32)
    albedo[t == 0] = albedo_value
    return Scene(transmittance=t, emission=np.zeros(shape + (3,), np.float32), albedo=albedo)


LIGHT = PointLight(position=(3.5, 4.5, 4.5), colour=(1.0, 0.5, 0.25), intensity=100.0)


def test_a_lit_wall_injects_only_on_its_lit_side():
    scene = slab_scene()
    faces = exposed_faces(scene.transmittance)
    cells, received = direct_light(scene, [LIGHT], faces)
    bounce = bounce_emission(scene, faces, received)
    assert bounce[:, :, 6].max() > 0  # in front of the lit face
    assert bounce[:, :, 8:].max() == 0  # nothing on the far side
    assert cells[:, :, 8:].max() == 0  # and the wall casts a hard shadow
    sim = LitSimulation(Simulation(scene), [LIGHT])
    for _ in range(5):
        sim.frame(40)
    assert sim.sim.light[:, :, 8:].max() == 0  # the far side stays dark
    assert sim.sim.light[:, :, :7].max() > 0


def test_zero_albedo_gives_no_bounce_and_bounce_is_linear():
    zero = slab_scene(0.0)
    faces = exposed_faces(zero.transmittance)
    _, received = direct_light(zero, [LIGHT], faces)
    assert bounce_emission(zero, faces, received).max() == 0
    half = bounce_emission(slab_scene(0.25), faces, received)
    assert np.array_equal(bounce_emission(slab_scene(0.5), faces, received), 2 * half)  # linear in albedo
    brighter = PointLight(LIGHT.position, LIGHT.colour, 2 * LIGHT.intensity)
    _, received2 = direct_light(zero, [brighter], faces)
    np.testing.assert_allclose(bounce_emission(slab_scene(0.25), faces, received2), 2 * half, rtol=1e-12)  # linear in intensity


def test_fractional_occlusion_casts_a_partial_shadow():
    t = np.ones((3, 3, 20), np.float32)
    t[:, :, 10] = 0.5
    scene = Scene(transmittance=t, emission=np.zeros((3, 3, 20, 1), np.float32))
    sun = DirectionalLight(direction=(1.0, 0.0, 0.0), intensity=2.0)
    cells, _ = direct_light(scene, [sun])
    assert cells[1, 1, 5, 0] == pytest.approx(2.0)
    assert cells[1, 1, 15, 0] == pytest.approx(1.0)  # half behind the half-transmitting slab


def test_a_sun_in_a_uniform_medium_follows_beer_lambert():
    """Every cell T = 0.5, a sun along +x entering at x = 0: the path to the centre of
    cell x is x + 0.5 cells long, all of it in the medium: 0.5 ** (x + 0.5)."""
    t = np.full((3, 3, 8), 0.5, np.float32)
    scene = Scene(transmittance=t, emission=np.zeros((3, 3, 8, 1), np.float32))
    cells, _ = direct_light(scene, [DirectionalLight(direction=(1.0, 0.0, 0.0), intensity=1.0)])
    # optical depths are held in float32 (-ln 0.5 rounded): relative error < 1e-6 here
    np.testing.assert_allclose(cells[1, 1, :, 0], 0.5 ** (np.arange(8) + 0.5), rtol=1e-6, atol=0)


def test_a_sun_does_not_shine_into_a_closed_box():
    scene = cornell(12, lamps=False)  # walls one cell thick all round
    cells, received = direct_light(scene, [DirectionalLight(direction=(0.3, 1.0, 0.2), intensity=1.0)])
    lit_cells = int(np.count_nonzero(cells.any(axis=-1)))
    assert lit_cells == 0 and received.max() == 0, f"{lit_cells} open cells of the closed box are lit by the sun"


def test_spot_light_cone():
    scene = Scene.empty((1, 21, 21))
    spot = SpotLight(position=(10.5, 10.5, 0.5), direction=(1.0, 0.0, 0.0), angle=20.0, softness=2.0, intensity=10.0)
    cells, _ = direct_light(scene, [spot])
    assert cells[0, 10, 18, 0] > 0  # on the axis
    assert cells[0, 18, 10, 0] == 0  # 90 degrees off


def test_scratchpad_light_lives_one_frame():
    scene = builtin_scene("room").replace(emission=np.zeros((48, 96, 3), np.float32))
    lit = LitSimulation(Simulation(scene))
    lit.scratchpad.add((20, 20), (50.0, 50.0, 50.0))
    assert lit.frame_emission()[20, 20, 0] == 50.0
    lit.frame(8)
    assert lit.frame_emission().max() == 0  # cleared: gone from the next frame's emission
    after_flash = lit.sim.light[20, 20, 0]
    lit.frame(8)
    assert 0 < lit.sim.light[20, 20, 0] < after_flash  # what flowed into the volume fades


def test_further_bounces_converge_and_add_light():
    scene = cornell(16, lamps=False)
    light = PointLight(position=(8.0, 3.0, 8.0), intensity=400.0)
    one = LitSimulation(Simulation(scene), [light])
    more = LitSimulation(Simulation(scene), [light], further_bounces=True)
    for _ in range(60):
        one.frame(20)
        more.frame(20)
    a, b = one.sim.light, more.sim.light
    assert (b >= a - 1e-6).all() and b.sum() > 1.05 * a.sum()
    previous = more.sim.light
    more.frame(20)
    assert np.abs(more.sim.light - previous).max() < 1e-3 * previous.max()  # settled


def test_colour_bleeding_in_the_cornell_box():
    scene = cornell(24, lamps=False)
    lit = LitSimulation(Simulation(scene), [PointLight(position=(12.0, 3.0, 12.0), intensity=1000.0)])
    for _ in range(20):
        lit.frame(50)
    light = lit.sim.light
    near_red = light[8:16, 8:16, 1:3].reshape(-1, 3).mean(axis=0)
    near_green = light[8:16, 8:16, 21:23].reshape(-1, 3).mean(axis=0)
    assert near_red[0] > 1.5 * near_red[1]  # red in front of the red wall
    assert near_green[1] > 1.5 * near_green[0]


def test_albedo_is_validated_and_saved(tmp_path):
    scene = cornell(12)
    with pytest.raises(FlowlightError, match=r"albedo: 1 at cell .* is not in \[0, 1\)"):
        scene.replace(albedo=np.ones((12, 12, 12, 3), np.float32))
    save_scene(tmp_path / "c.npz", scene)
    back = load_scene(tmp_path / "c.npz")
    assert back.same_as(scene) and np.array_equal(back.albedo, scene.albedo)


def test_physical_bounce_reference():
    from flowlight.light.physical import bounce_fluence

    scene = slab_scene(0.5)
    light = [LIGHT]
    bounce = bounce_fluence(scene, light)
    assert bounce[:, :, :7].max() > 0 and bounce[:, :, 8:].max() == 0  # only the lit side
    assert bounce_fluence(slab_scene(0.0), light).max() == 0
    np.testing.assert_allclose(bounce_fluence(slab_scene(0.25), light) * 2, bounce, rtol=1e-12)


# ------------------------------------------------------------------ bounce on every backend
# docs/bounce.md: the bounce is computed on the host into each frame's emission, so every
# backend computes it identically, bit for bit. Each backend's lit frames are held to a
# numpy reference that follows the doc's frame rule directly, step by step.
BOUNCE_FRAMES, BOUNCE_ITERATIONS = 4, 8


def bounce_lights(frame):
    """One point light under the ceiling, moved every frame ((x, y, z) cell units)."""
    return [PointLight(position=(3.5 + frame, 2.5, 6.0), colour=(1.0, 0.9, 0.8), intensity=300.0)]


def reference_bounce_frames(scene, config, further_bounces):
    """docs/bounce.md's frames on the numpy reference: E_frame = E_scene +
    bounce(direct light) [+ further bounce(L at the frame's start)], summed in float64
    and rounded to float32 once, then the frame's iterations."""
    from flowlight.backends.reference import NumpyBackend
    from flowlight.light.direct import feedback_emission

    reference = NumpyBackend(scene, config)
    faces = exposed_faces(scene.transmittance)
    for frame in range(BOUNCE_FRAMES):
        _, received = direct_light(scene, bounce_lights(frame), faces, cells=False)
        emission = scene.dense_emission().astype(np.float64) + bounce_emission(scene, faces, received)
        if further_bounces:
            emission = emission + feedback_emission(scene, faces, reference.read_light(), config)
        reference.update_scene(scene.replace(emission=emission.astype(np.float32)))
        reference.step(BOUNCE_ITERATIONS)
    return reference.read_light()


@pytest.mark.parametrize("further_bounces", [False, True], ids=["one-bounce", "further-bounces"])
@pytest.mark.parametrize("backend", ["numpy", "opencl", "gl"])
def test_bounce_is_identical_on_every_backend(request, backend, further_bounces):
    from flowlight.model.compare import SUBNORMAL_SLACK, compare

    scene = cornell(12, lamps=False)
    # the session's contexts (tests/conftest.py), and DESIGN.md's tolerance: bit for
    # bit, except 2^-120 where a device flushes subnormals (llvmpipe may; the OpenCL
    # device where it says so)
    if backend == "gl":
        from flowlight.backends.gl import GLOptions

        gl_context = request.getfixturevalue("gl_context")
        options, atol = GLOptions(context=gl_context), SUBNORMAL_SLACK
    elif backend == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        options, atol = OpenCLOptions(context=request.getfixturevalue("cl_context")), request.getfixturevalue("float_atol")
    else:
        options, atol = None, 0.0
    sim = Simulation(scene, backend=backend, options=options)
    try:
        lit = LitSimulation(sim, bounce_lights(0), further_bounces=further_bounces)
        for frame in range(BOUNCE_FRAMES):
            lit.move_lights(bounce_lights(frame))
            lit.frame(BOUNCE_ITERATIONS)
        light = sim.light
    finally:
        sim.release()
    if backend == "gl":
        with gl_context:
            assert gl_context.error == "GL_NO_ERROR"
    expected = reference_bounce_frames(scene, sim.config, further_bounces)
    assert expected.max() > 0 and np.count_nonzero(expected) > 0.9 * expected.size * (scene.transmittance > 0).mean()
    result = compare(light, expected, atol=atol)
    assert result.ok, f"{backend}, after {BOUNCE_FRAMES} frames of {BOUNCE_ITERATIONS} iterations: {result}"


def test_a_lit_lpv_run_keeps_the_directional_part_of_its_lit_faces(tmp_path):
    """``flowlight run``/``demo`` of a lit scene and ``flowlight render --point-light`` are
    one lit run (:func:`flowlight.light.frame.lit_run`): for the lpv model both inject the
    lit faces' directional part, so the light ``run_one`` writes is the mean intensity
    of what ``lit_volume`` returns (it once uploaded the emission alone)."""
    from argparse import Namespace

    from flowlight.apps.run import run_one
    from flowlight.model.lpv import constants
    from flowlight.render.compose import lit_volume

    scene = cornell(12, lamps=False)
    save_scene(tmp_path / "box.npz", scene)
    lights = (PointLight(position=(6.0, 2.0, 6.0), intensity=300.0),)
    args = Namespace(backend="numpy", model="lpv", tolerance=1e-4, max_iterations=20_000)
    run_one(str(tmp_path / "box.npz"), args, tmp_path / "light.npy", None, lights=lights)
    written = np.load(tmp_path / "light.npy")
    coefficients = lit_volume(scene, lights, tolerance=1e-4, model="lpv")
    expected = constants(3)["Y0"] * coefficients[..., 0].astype(np.float64)
    np.testing.assert_allclose(written, expected, rtol=1e-5, atol=1e-6 * float(expected.max()))
