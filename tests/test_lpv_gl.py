"""The LPV in GLSL (Mesa llvmpipe through EGL in CI) against the numpy reference, bit for
bit in float32 (2^-120 where subnormals flush); its conformance vectors are
tests/test_conformance.py's."""

from __future__ import annotations

import moderngl  # noqa: F401  a hard dependency: a broken install fails here, never skips
import numpy as np
import pytest

import flowlight as fl
from flowlight.backends.lpv import get_lpv_backend
from flowlight.backends.lpv.gl import GLLpvOptions
from flowlight.model.compare import SUBNORMAL_SLACK
from flowlight.model.config import neighbourhood
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig, injection

from conftest import assert_same_light
from test_lpv_reference import shadow_scene

import naive_lpv


@pytest.fixture
def gl(gl_context):
    assert gl_context.error == "GL_NO_ERROR"
    yield gl_context
    assert gl_context.error == "GL_NO_ERROR"


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_gl_matches_the_reference_on_a_run(dims, gl):
    scene = shadow_scene(dims, 16 if dims == 2 else 8)
    ref = fl.Simulation(scene, model="lpv").step(37)
    sim = fl.Simulation(scene, model="lpv", backend="gl", options=GLLpvOptions(context=gl)).step(37)
    assert_same_light(sim.coefficients, ref.coefficients, atol=SUBNORMAL_SLACK)
    edited = scene.replace(emission=scene.dense_emission() * 2)
    ref.set_scene(edited)
    sim.set_scene(edited)
    ref.step(5)
    sim.step(5)
    assert_same_light(sim.coefficients, ref.coefficients, atol=SUBNORMAL_SLACK)
    sim.release()


def test_centre_and_exact_faces_side_by_side_on_one_context(gl):
    """Two backends of the same defines share one program on a context: each sets its own
    weights (and grid, sky) before it iterates, so interleaved steps keep each rule."""
    scene = shadow_scene(2, 12)
    engines = {}
    for faces in ("centre", "exact"):
        config = LpvConfig(2, scene.channels, faces=faces)
        engines[faces] = (get_lpv_backend("numpy")(scene, config), get_lpv_backend("gl")(scene, config, GLLpvOptions(context=gl)))
    for _ in range(3):
        for faces in ("centre", "exact"):
            for backend in engines[faces]:
                backend.step(4)
    for faces, (ref, sim) in engines.items():
        assert_same_light(sim.read_coefficients(), ref.read_coefficients(), atol=SUBNORMAL_SLACK, context=faces)
        sim.release()


def geometry_steps(t, j, v, steps: int, boundary="dark") -> np.ndarray:
    """``steps`` of DESIGN.md's geometry rule ("Occlusion, the geometry volume", step 4)
    from ``v`` under T ``t`` and J ``j`` (grid + (C, d + 1)), in a few numpy lines of this
    test's own, float32, each operation rounding once: Phi from the host's builder, the
    five weights as naive_lpv's; outside the grid V is 0 (``dark``), the nearest cell's
    (``clamp``) or the sky's u0 per channel (``boundary`` its values), J is 0."""
    dims, f = t.ndim, np.float32
    c = {name: naive_lpv.const(dims, name) for name in ("c00", "c0a", "ca0", "caa", "ctt")}
    phi = transmission_for(t, f)
    t = np.asarray(t, f)[..., None, None]
    pad = [(1, 1)] * dims + [(0, 0), (0, 0)]
    halo = ~np.pad(np.ones(t.shape[:dims], bool), 1)
    jp = np.pad(j, pad)
    for _ in range(steps):
        vp = np.pad(v, pad, mode="edge" if boundary == "clamp" else "constant")
        for ch, value in enumerate(() if isinstance(boundary, str) else boundary):
            vp[halo, ch, 0] = value
        s = None
        for i, o in enumerate(neighbourhood(dims, 2 * dims)):
            k = next(n for n, step in enumerate(o) if step)
            a, sg = dims - k, f(-o[k])
            window = tuple(slice(1 + step, 1 + step + n) for step, n in zip(o, t.shape[:dims]))
            js = jp[window]
            u = js + phi[i][..., None, None] * (vp[window] - js)
            p = c["ctt"] * u
            p[..., 0] = c["c00"] * u[..., 0] + (sg * c["c0a"]) * u[..., a]
            p[..., a] = (sg * c["ca0"]) * u[..., 0] + c["caa"] * u[..., a]
            s = p if s is None else s + p
        v = t * s + j
    return v


def geometry_scene(dims: int):
    """shadow_scene with a quarter-open cell by the wall and a lamp on the grid's border."""
    scene = shadow_scene(dims, 12 if dims == 2 else 7)
    t = scene.transmittance.copy()
    t[(4,) * dims] = 0.25
    e = scene.dense_emission().copy()
    e[(0,) + (1,) * (dims - 1)] = 0.5
    return scene.replace(transmittance=t, emission=e)


@pytest.mark.parametrize("boundary", ["dark", "clamp", (0.5,)], ids=["dark", "clamp", "sky"])
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_geometry_occlusion_is_the_rule(dims, boundary, gl):
    """occlusion="geometry": Phi from the host's builder, uploaded with T, and the step
    u = j + Phi (u - j) before the five weights, bit for bit; an edited T uploads its Phi."""
    scene = geometry_scene(dims)
    config = LpvConfig(dims, scene.channels, boundary=boundary, occlusion="geometry")
    sim = get_lpv_backend("gl")(scene, config, GLLpvOptions(context=gl))
    assert np.array_equal(sim.read_face_transmission(), transmission_for(scene.transmittance, np.float32))
    sim.step(9)
    j = np.moveaxis(injection(scene, config), (0, 1), (-2, -1))
    outside = boundary if config.sky is None else config.sky_coefficient()
    expected = geometry_steps(scene.transmittance, j, np.zeros_like(j), 9, outside)
    assert_same_light(sim.read_coefficients(), expected, atol=SUBNORMAL_SLACK)
    t = scene.transmittance.copy()
    t[(2,) * dims] = 0.0
    edited = scene.replace(transmittance=t)
    sim.update_scene(edited)
    sim.step(3)
    expected = geometry_steps(edited.transmittance, j, expected, 3, outside)
    assert_same_light(sim.read_coefficients(), expected, atol=SUBNORMAL_SLACK)
    sim.release()
