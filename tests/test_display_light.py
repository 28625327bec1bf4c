"""What the view draws, ``DynamicSimulation.total_light(np.float32)`` (issue 24's
read-out): on OpenCL summed on the device in float32 and read back once, the direct
light traced again only after the lights or objects moved; on every engine the same
numbers as ``total_light().astype(np.float32)`` (the float64 sum of two float32 values,
rounded to float32, is their float32 sum), and a kept direct light the same as a fresh
trace."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Simulation
from flowlight.io.builtins import cornell
from flowlight.light.direct import DirectionalLight, PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Sphere

N = 12
SCENE = cornell(N, lamps=False)  # RGB, albedo: the bounce makes a volume light to add
LAMP = PointLight((7.5, 8.5, 5.0), intensity=300.0)
SUN = DirectionalLight((0.3, 1.0, 0.2), intensity=2.0)  # the hole-less box: it reaches no open cell, but its paths are tested
STATES = [  # (lights, objects) frame by frame: the first, the light moved, the sphere moved, nothing moved, ...
    ([PointLight((6.0, 8.5, 6.0), intensity=300.0)], [Sphere((5.5, 4.5, 6.0), 1.5)]),
    ([LAMP], [Sphere((5.5, 4.5, 6.0), 1.5)]),
    ([LAMP], [Sphere((6.5, 3.5, 7.0), 1.5)]),
    ([LAMP], [Sphere((6.5, 3.5, 7.0), 1.5)]),
    ([LAMP, SUN], [Sphere((6.5, 3.5, 7.0), 1.5), Sphere((3.5, 7.5, 8.0), 1.0)]),
    ([LAMP, SUN], [Sphere((6.5, 5.5, 6.0), 1.5), Sphere((3.5, 7.5, 8.0), 1.0)]),
    ([LAMP, SUN], [Sphere((8.5, 3.5, 3.5), 1.5)]),  # moved twice before a read: what both moves rewrote
    ([LAMP, SUN], [Sphere((8.5, 3.5, 5.5), 1.5)]),
]


def simulation(engine: str, request) -> Simulation:
    if engine == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        return Simulation(SCENE, backend="opencl", options=OpenCLOptions(context=request.getfixturevalue("cl_context")))
    if engine == "gl":
        from flowlight.backends.gl import GLOptions

        return Simulation(SCENE, backend="gl", options=GLOptions(context=request.getfixturevalue("gl_context"), pack="off"))
    return Simulation(SCENE)


@pytest.mark.parametrize("engine", ["numpy", "opencl", "gl"])
def test_the_drawn_light_is_the_float64_sum_rounded(engine, request):
    """Frame by frame (the light moved, the sphere moved, nothing moved): float32, the
    grid's shape, bit for bit the float64 total rounded to float32, and not all dark."""
    with DynamicSimulation(simulation(engine, request), *STATES[0]) as dyn:
        for lights, objects in STATES:
            dyn.frame(3, lights=lights, objects=objects)
            shown = dyn.total_light(np.float32)
            assert shown.dtype == np.float32 and shown.shape == SCENE.shape + (3,)
            expected = dyn.total_light().astype(np.float32)
            assert np.array_equal(shown, expected), f"{engine}: {np.abs(shown - expected).max()} off at most"
            assert dyn.sim.light.max() > 0 and shown.max() > dyn.sim.light.max()  # both parts are there


def test_a_kept_direct_light_is_a_fresh_trace(request):
    """OpenCL keeps the direct light at the cells between frames until the lights or
    objects move: after each move (and none) it is what a new frame traces from
    nothing, exactly."""
    with DynamicSimulation(simulation("opencl", request), *STATES[0]) as dyn:
        assert dyn.path == "device"
        dyn.total_light(np.float32)  # traced once for the first state
        for k, (lights, objects) in enumerate(STATES[1:], start=1):
            dyn.frame(2, lights=lights, objects=objects)
            if k == len(STATES) - 2:
                continue  # no read: the next frame moves the sphere again
            dyn.total_light(np.float32)
            with DynamicSimulation(simulation("opencl", request), lights, objects) as fresh:
                assert np.array_equal(dyn.engine.direct_cells(), fresh.engine.direct_cells())


def test_a_dtype_other_than_float32_or_float64_is_refused():
    with DynamicSimulation(Simulation(SCENE), *STATES[0]) as dyn:
        with pytest.raises(FlowlightError, match="dtype is float64 or float32"):
            dyn.total_light(np.int32)


def test_a_kept_texture_is_written_as_a_new_one_would_be(gl_context):
    """``Renderer.upload_volume(light, into=texture)``: the kept texture (the atlas's
    size) holds what a new upload holds and is the one returned; one of another size
    is left alone and a new one made."""
    from flowlight.render.renderer import Renderer

    renderer = Renderer(gl_context)
    rng = np.random.default_rng(7)
    first, second = (rng.random((12, 12, 12, 3)).astype(np.float32) for _ in range(2))
    t = np.ones((12, 12, 12), np.float32)
    t[0] = 0.0
    made = []  # every texture made here, released at the end

    def upload(*args, **kw):
        out = renderer.upload_volume(*args, **kw)
        made.append(out[0])
        return out

    with renderer.current():
        try:
            kept, grid, columns = upload(first)
            small = upload(first[:6])[0]
            again = upload(second, t, into=kept)
            fresh = upload(second, t)
            assert again[0] is kept and again[1:] == fresh[1:] == (grid, columns)
            assert kept.read() == fresh[0].read()
            other = upload(second, t, into=small)
            assert other[0] is not small and other[0].read() == fresh[0].read()
            assert small.read() == upload(first[:6])[0].read()
        finally:
            for texture in {id(x): x for x in made}.values():
                texture.release()
    renderer.release()
