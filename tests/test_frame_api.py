"""The frame API's promises (issue 26, docs/reliability.md "The frame API"): every
misuse is one FlowlightError, the same on the host and the device path (one check of
lights and objects); a spot's cone edge the same on every engine; a light far outside
the grid costs the cells inside it, not its distance; a view click at 1e308 gives no
numpy warning."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from flowlight import Scene, Simulation
from flowlight.light.direct import DirectionalLight, PointLight, SpotLight, direct_light
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.frame import LitSimulation
from flowlight.light.traversal import optical_depth, optical_depths
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere

N = 7


def box_scene(n: int = N, channels: int = 1) -> Scene:
    """An open n^3 room with a floor of albedo 0.5: faces to light, cells to see."""
    t = np.ones((n,) * 3, np.float32)
    t[0] = 0.0
    albedo = np.where((t == 0)[..., None], 0.5, 0.0).astype(np.float32).repeat(channels, -1)
    return Scene(transmittance=t, emission=np.zeros(t.shape + (channels,), np.float32), albedo=albedo)


C = N / 2
MISUSES = {
    "a light that is text": dict(lights=["lamp"]),
    "lights that are not a list": dict(lights=5),
    "a text intensity": dict(lights=[PointLight((C, C, C), intensity="1")]),
    "an intensity beyond float32": dict(lights=[PointLight((C, C, C), intensity=1e39)]),
    "a text colour": dict(lights=[PointLight((C, C, C), colour="red")]),
    "a 2D position in 3D": dict(lights=[PointLight((C, C))]),
    "a NaN position": dict(lights=[PointLight((C, math.nan, C))]),
    "a position beyond float32": dict(lights=[PointLight((1e39, C, C))]),
    "a NaN spot angle": dict(lights=[SpotLight((C, C, C), (1, 0, 0), angle=math.nan)]),
    "a text spot angle": dict(lights=[SpotLight((C, C, C), (1, 0, 0), angle="30")]),
    "a negative softness": dict(lights=[SpotLight((C, C, C), (1, 0, 0), softness=-1.0)]),
    "a spot with no direction": dict(lights=[SpotLight((C, C, C), (0, 0, 0))]),
    "a sun of text": dict(lights=[DirectionalLight("down")]),
    "a sun of NaN": dict(lights=[DirectionalLight((math.nan, 1.0, 0.0))]),
    "an object that is text": dict(objects=["ball"]),
    "a 2D centre in 3D": dict(objects=[Sphere((C, C), 1.0)]),
    "a negative radius": dict(objects=[Sphere((C, C, C), -1.0)]),
    "a NaN radius": dict(objects=[Sphere((C, C, C), math.nan)]),
    "a NaN centre": dict(objects=[Sphere((C, math.nan, C), 1.0)]),
    "a text radius": dict(objects=[Sphere((C, C, C), "1")]),
    "a text opacity": dict(objects=[Sphere((C, C, C), 1.0, opacity="a")]),
    "an opacity of 2": dict(objects=[Box((1, 1, 1), (2, 2, 2), opacity=2.0)]),
    "a NaN box corner": dict(objects=[Box((1, math.nan, 1), (2, 2, 2))]),
}


def one_error(call) -> str:
    with pytest.raises(FlowlightError) as caught:
        call()
    message = str(caught.value)
    assert message and "\n" not in message, message
    return message


@pytest.mark.parametrize("path", ["host", "device"])
def test_every_frame_api_misuse_is_one_flowlight_error_the_same_on_both_paths(path, cl_context):
    """Each misuse through move() and frame() on each path: a FlowlightError, and the
    two paths say the same (they check through one function)."""
    from flowlight.backends.opencl import OpenCLOptions

    scene = box_scene()
    options = OpenCLOptions(context=cl_context) if path == "device" else None
    sim = Simulation(scene, backend="opencl" if path == "device" else "numpy", options=options)
    host = DynamicSimulation(Simulation(scene), path="host")
    dyn = DynamicSimulation(sim, path=path)
    assert dyn.path == path
    for what, misuse in MISUSES.items():
        message = one_error(lambda: dyn.frame(1, **misuse))
        assert message == one_error(lambda: host.move(**misuse)), what
    lit = LitSimulation(Simulation(scene))
    for what in ("a light that is text", "a NaN position", "a NaN spot angle", "a text intensity"):
        one_error(lambda: LitSimulation(Simulation(scene), MISUSES[what]["lights"]))
        one_error(lambda: lit.move_lights(MISUSES[what]["lights"]))
    one_error(lambda: dyn.scratchpad.add(("a", 0, 0), 1.0))
    one_error(lambda: dyn.scratchpad.add((1, 1, 1), "bright"))
    one_error(lambda: lit.scratchpad.add((1, 1, 1), "bright"))
    dyn.frame(1, lights=[PointLight((C, C, C), intensity=5.0)])  # still usable after the refusals
    fresh = Simulation(scene, backend="opencl" if path == "device" else "numpy", options=options)
    one_error(lambda: DynamicSimulation(fresh, lights=["lamp"], path=path))
    DynamicSimulation(fresh, path=path).release()  # the refused one held nothing
    dyn.release()
    for call in (lambda: dyn.frame(1), lambda: dyn.move(lights=[]), dyn.total_light, dyn.emission, dyn.transmittance):
        assert "released" in one_error(call)
    dyn.release()  # twice is harmless
    host.release()
    assert "released" in one_error(lambda: host.frame(1))


def test_set_directional_of_the_wrong_kind_is_a_flowlight_error():
    scene = box_scene()
    lpv = Simulation(scene, model="lpv")
    shape = scene.shape + (scene.channels, scene.dims)
    for directional in ("up", [["a"]], np.zeros(shape[:-1]), np.full(shape, np.nan)):
        one_error(lambda: lpv.set_directional(directional))
    lpv.set_directional(np.zeros(shape))
    one_error(lambda: Simulation(scene).set_directional(np.zeros(shape)))


def inside_cone(deltas: np.ndarray, angle: int) -> np.ndarray:
    """Exactly (integer arithmetic), which integer offsets from a spot along +x lie in
    its cone of half-angle 45, 90 or 180 degrees, the edge included."""
    dx, rest = deltas[:, 0], (deltas[:, 1:] ** 2).sum(axis=1)
    return {45: (dx >= 0) & (dx * dx >= rest), 90: dx >= 0, 180: np.ones(len(deltas), bool)}[angle]


def direct_cells(engine: str, scene: Scene, lights, request) -> np.ndarray:
    """The direct light at every open cell on ``engine`` (host: the numpy reference)."""
    if engine == "host":
        return direct_light(scene, lights)[0][..., 0]
    if engine == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        options = OpenCLOptions(context=request.getfixturevalue("cl_context"))
    else:
        from flowlight.backends.gl import GLOptions

        options = GLOptions(context=request.getfixturevalue("gl_context"), pack="off")
    with DynamicSimulation(Simulation(scene, backend=engine, options=options), lights=lights, path="device") as dyn:
        return dyn.total_light()[..., 0]  # no frame yet: the volume's light is 0


@pytest.mark.parametrize("engine", ["host", "opencl", "gl"])
def test_a_spot_cone_edge_falls_inside_on_every_engine(engine, request):
    """A hard spot (softness 0) at a cell centre along +x, half-angles 45, 90 and 180:
    every cell centre exactly on the edge is lit as fully as by a point light (the
    plane x = the spot's at 90, straight behind at 180, the diagonals at 45); every
    cell outside is dark. Before the edge was defined, the host gave 0.5 there and the
    device 0 or 1."""
    scene = box_scene()
    centre = (3.5, 3.5, 3.5)
    cells = np.indices(scene.shape).reshape(3, -1).T[:, ::-1]  # (x, y, z) cells
    deltas = cells - 3  # the spot's cell is (3, 3, 3)
    point = direct_cells(engine, scene, [PointLight(centre, intensity=100.0)], request).ravel()
    own = (deltas == 0).all(axis=1)
    assert (point[(scene.transmittance.ravel() > 0) & ~own] > 0).all()  # all lit but the spot's own cell
    edges = {45: (deltas[:, 0] > 0) & (deltas[:, 0] ** 2 == (deltas[:, 1:] ** 2).sum(axis=1)),
             90: deltas[:, 0] == 0, 180: (deltas[:, 0] < 0) & (deltas[:, 1:] == 0).all(axis=1)}
    for angle in (45, 90, 180):
        spot = SpotLight(centre, direction=(1.0, 0.0, 0.0), angle=float(angle), softness=0.0, intensity=100.0)
        lit = direct_cells(engine, scene, [spot], request).ravel()
        expected = np.where(inside_cone(deltas, angle), point, 0.0)
        assert (expected[edges[angle]] > 0).sum() >= 3  # cells exactly on the edge, lit
        assert np.array_equal(lit, expected), (
            f"{engine}, {angle} degrees: {int((lit != expected).sum())} cells differ "
            f"({int((lit != expected)[edges[angle]].sum())} on the edge), the worst by "
            f"{np.abs(lit - expected).max() / point.max():.3g} of the largest")


@pytest.mark.parametrize("engine", ["opencl", "gl"])
def test_a_light_far_outside_is_seen_through_the_grid_on_the_device(engine, request):
    """Point lights outside the grid (x = 40 and 1e4 for a 7^3 room, one beside a
    corner) behind a half-transparent slab: the device's direct light at the cells is
    the host's within the frame's tolerance (tests/test_frame.py: 1e-4 of each value
    plus 1e-6 of the largest). Before, the device's traversal started at the light and
    gave up before it reached the grid, so a far light ignored the slab (twice the
    host's light behind it)."""
    from helpers import assert_close

    scene = box_scene()
    t = scene.transmittance.copy()
    t[:, :, N - 2] = 0.5  # a slab across x, between the far lights and most cells
    scene = Scene(transmittance=t, emission=scene.emission, albedo=scene.albedo)
    for position in [(40.0, 3.2, 3.7), (1e4, 2.6, 4.1), (-3.0, 9.5, -2.0)]:
        lights = [PointLight(position, intensity=1e6 if position[0] > 100 else 100.0)]
        host = direct_cells("host", scene, lights, request)
        device = direct_cells(engine, scene, lights, request)
        assert host.max() > 0
        assert_close(device, host, rtol=1e-4, atol=1e-6 * host.max(), what=f"{engine}, a light at {position}")


@pytest.mark.parametrize("far", [1e4, 1e30])
def test_a_far_light_costs_the_cells_inside_not_its_distance(far):
    """The traversal from a light far outside the grid takes as many steps as from one
    beside it (the segments clipped to the grid), and at 1e30 no numpy warning."""
    shape = np.array((6, 6, 6))
    t = np.random.default_rng(3).uniform(0.3, 1.0, tuple(shape))
    tau = optical_depth(t).astype(np.float64).ravel()
    targets = np.indices(tuple(shape)).reshape(3, -1).T + 0.5
    near, away = {}, {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        optical_depths(tau, shape, np.array([3.5, 3.5, 6.5]), targets, stats=near)
        depth = optical_depths(tau, shape, np.array([3.5, 3.5, far]), targets, stats=away)
        lit = direct_light(box_scene(6), [PointLight((far, 3.0, 3.0), intensity=1e30)])
    assert away["steps"] <= near["steps"] + 1 and away["cells"] <= near["cells"] + len(targets), (near, away)
    assert np.isfinite(depth).all() and (depth > 0).all()
    assert all(np.isfinite(part).all() for part in lit)


def test_a_view_click_far_outside_picks_nothing_without_a_warning():
    from flowlight.apps.view import ViewSession

    session = ViewSession(box_scene(8, channels=3), "numpy")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            for ndc in ((1e308, 1e308), (-1e308, 1e308), (math.inf, -math.inf), (2 * 1e308 / 640 - 1, 0.0)):
                assert session.pick(ndc, 4 / 3) is None
            for far in (1e308, -1e308):  # a script's {"light": [far, far, far]}: clipped into the grid
                session.move_light([far - p for p in session.light.position])
                assert all(1.0 <= v <= 7.0 for v in session.light.position), session.light.position
    finally:
        session.release()
