"""Every engine of every model reproduces the conformance vectors, bit for bit.

The flow's vectors (tests/vectors/, the team's shared/vectors) and the lpv's
(tests/vectors/lpv/), each run from zero light for its iterations on the numpy reference,
OpenCL (PoCL's CPU device in CI) and GL (Mesa llvmpipe through EGL), with each engine's
ways of holding a scene: ids read ``[ENGINE-CASE-WAY]`` for the flow and
``[lpv-ENGINE-CASE]`` for the lpv. Bit for bit means DESIGN.md's tolerance: exact, except
2^-120 where the device flushes subnormals to zero (``float_atol``, ``SUBNORMAL_SLACK``).

The generators of both sets are checked too: tests/flow_vectors.py (the light by
tests/naive.py) and tests/vectors/lpv/make_vectors.py (by tests/naive_lpv.py) reproduce
the committed arrays bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flowlight.backends import get_backend
from flowlight.backends.lpv import get_lpv_backend
from flowlight.model.compare import SUBNORMAL_SLACK

import flow_vectors
import naive_lpv
from conftest import assert_same_light, load_vector_cases, vector_config
from lpv_vectors import case_id, load_lpv_cases, lpv_config, assert_as_committed, vector_maker

FLOW = load_vector_cases()
LPV = load_lpv_cases()


def flow_ways(engine: str, scene):
    """(name, the scene as the engine gets it, the engine's options) for each way an
    engine holds a flow scene. GL's two ways each compile their own shader: emitters as
    points, packed where grey, read with imageLoad; a dense emission texture, unpacked,
    read with texelFetch (tests/test_gl.py crosses the options further)."""
    if engine in ("numpy", "opencl"):
        return [("dense", scene, {}), ("sparse", scene.as_sparse(), {})]
    grey = scene.channels == 1
    return [
        (f"points-{'packed' if grey else 'unpacked'}-imageload", scene.as_sparse(),
         dict(emission="points", pack="on" if grey else "off", read="image_load")),
        ("texture-unpacked-texelfetch", scene, dict(emission="texture", pack="off", read="texel_fetch")),
    ]


def _flow_params():
    for engine in ("numpy", "opencl", "gl"):
        for case, scene, expected in FLOW:
            for way, held, options in flow_ways(engine, scene):
                name = f"{engine}-{case['file'].removesuffix('.npz')}-{way}"
                yield pytest.param(engine, case, held, options, expected, id=name)


def engine_options(request, engine: str, model: str, **options):
    """(the options object, the tolerance) of an engine on the session's one context;
    the contexts are made only for the engines asked for."""
    if engine == "numpy":
        return None, 0.0
    if engine == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        return OpenCLOptions(context=request.getfixturevalue("cl_context"), **options), request.getfixturevalue("float_atol")
    gl = request.getfixturevalue("gl_context")
    assert gl.error == "GL_NO_ERROR"
    if model == "lpv":
        from flowlight.backends.lpv.gl import GLLpvOptions

        return GLLpvOptions(context=gl, **options), SUBNORMAL_SLACK
    from flowlight.backends.gl import GLOptions

    return GLOptions(context=gl, **options), 0.0  # the flow's vectors are exact on llvmpipe: no subnormals arise


@pytest.fixture
def released():
    """Backends made by a test, released after it (and GL left without an error)."""
    made = []
    yield made
    for backend in made:
        backend.release()
        context = getattr(getattr(backend, "options", None), "context", None)
        if context is not None and hasattr(context, "error"):
            assert context.error == "GL_NO_ERROR"


@pytest.mark.parametrize("engine,case,scene,options,expected", list(_flow_params()))
def test_flow_reproduces_vector(request, released, engine, case, scene, options, expected):
    opts, atol = engine_options(request, engine, "flow", **options)
    backend = get_backend(engine)(scene, vector_config(case, scene), opts)
    released.append(backend)
    backend.step(case["iterations"])
    assert_same_light(backend.read_light(), expected, atol=atol, context=case["file"])


LPV_PARAMS = [pytest.param(engine, *c, id=f"lpv-{engine}-{case_id(c[0])}") for engine in ("numpy", "opencl", "gl") for c in LPV]


@pytest.mark.parametrize("engine,case,scene,directional,expected", LPV_PARAMS)
def test_lpv_reproduces_vector(request, released, engine, case, scene, directional, expected):
    opts, atol = engine_options(request, engine, "lpv")
    backend = get_lpv_backend(engine)(scene, lpv_config(case, scene), opts)
    released.append(backend)
    if directional is not None:
        backend.set_directional(directional)
    backend.step(case["iterations"])
    assert_same_light(backend.read_coefficients(), expected, atol=atol, context=case_id(case))
    if engine == "numpy":  # the light read from the coefficients, by naive_lpv's read-out
        assert_same_light(backend.read_light(), naive_lpv.light(expected), context=case_id(case))


@pytest.mark.parametrize("case", flow_vectors.cases(), ids=[c["file"].removesuffix(".npz") for c in flow_vectors.cases()])
def test_flow_generator_reproduces_the_committed_vector(case):
    data = flow_vectors.read(case)
    light = flow_vectors.light(case, data)
    assert light.dtype == data["light"].dtype
    assert np.array_equal(light.view(np.uint8), data["light"].view(np.uint8)), f"{case['file']}: tests/naive.py's light differs"


@pytest.mark.parametrize("spec", vector_maker().CASES, ids=lambda c: f"lpv-{c['file'].removesuffix('.npz')}")
def test_lpv_generator_reproduces_the_committed_vector(spec):
    maker = vector_maker()
    data = maker.scene(spec)
    data["coefficients"] = naive_lpv.run(data["transmittance"], data["emission"], spec["iterations"], spec["boundary"],
                                         a=data.get("axis_transmittance"), d=data.get("directional"),
                                         faces=spec.get("faces", "centre"))
    data["light"] = naive_lpv.light(data["coefficients"])
    assert_as_committed(maker, spec, data)
