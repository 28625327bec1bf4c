"""The LPV in GLSL (Mesa llvmpipe through EGL in CI) against the numpy reference, bit for
bit in float32 (2^-120 where subnormals flush), under the cell rule and the geometry
volume; its conformance vectors are tests/test_conformance.py's and, for the geometry
volume, tests/test_lpv_geometry.py's."""

from __future__ import annotations

import re

import moderngl  # noqa: F401  a hard dependency: a broken install fails here, never skips
import numpy as np
import pytest

import flowlight as fl
from flowlight.backends.lpv import get_lpv_backend
from flowlight.backends.lpv.gl import GLLpvOptions
from flowlight.model.compare import SUBNORMAL_SLACK
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig

from conftest import assert_same_light
from test_lpv_reference import shadow_scene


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
    for method in (sim.backend.read_face_transmission, sim.backend.build_geometry):  # the cell rule holds no Phi
        with pytest.raises(FlowlightError, match=r"^\w+: this lpv computes the cell rule [^\n]*$"):
            method()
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
    u = j + Phi (u - j) before the five weights (J 0 outside the grid whatever the
    boundary), bit for bit the numpy engine's; an edited T uploads its Phi."""
    scene = geometry_scene(dims)
    config = LpvConfig(dims, scene.channels, boundary=boundary, occlusion="geometry")
    ref = get_lpv_backend("numpy")(scene, config)
    sim = get_lpv_backend("gl")(scene, config, GLLpvOptions(context=gl))
    assert np.array_equal(sim.read_face_transmission(), transmission_for(scene.transmittance, np.float32))
    t = scene.transmittance.copy()
    t[(2,) * dims] = 0.0
    for edit in (scene, scene.replace(transmittance=t)):
        for engine in (ref, sim):
            engine.update_scene(edit)
            engine.step(6)
        assert_same_light(sim.read_coefficients(), ref.read_coefficients(), atol=SUBNORMAL_SLACK)
    sim.release()


@pytest.mark.parametrize("shape", [(5, 7), (3, 4, 6), (11, 5, 3)], ids=["2d", "3d", "3d-tall"])
def test_device_builder_is_the_host_builder(shape, gl):
    """build_geometry (the resident frame's rebuild, shaders/lpv/geometry.frag) run on the
    backend's own T: Phi bit for bit the host's transmission_for, on grids whose axes all
    differ (the corner atlas has its own tile columns and unused tiles)."""
    rng = np.random.default_rng(len(shape))
    t = rng.choice(np.array([0.0, 0.25, 0.5, 0.9, 1.0], np.float32), size=shape)
    scene = fl.Scene(transmittance=t, emission=np.ones(shape + (1,), np.float32))
    sim = get_lpv_backend("gl")(scene, LpvConfig(len(shape), 1, occlusion="geometry"), GLLpvOptions(context=gl))
    host = transmission_for(t, np.float32)
    assert np.array_equal(sim.read_face_transmission(), host)  # uploaded from the host
    sim._upload_phi(np.full_like(host, 7.0))  # the textures hold something else (a private hook: tests only)
    sim.build_geometry()
    assert np.array_equal(sim.read_face_transmission(), host)  # drawn on the device
    sim.release()


def test_the_cost_benchmark_runs(gl):
    """benchmarks/lpv_occlusion_cost.py (docs/lpv.md's GL cost line) in its smallest form."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "lpv_occlusion_cost.py"
    spec = importlib.util.spec_from_file_location("lpv_occlusion_cost", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    lines = []
    module.measure("gl", [6], 1, 1, GLLpvOptions(context=gl), log=lines.append)
    pattern = r"gl 6\^3, ms per iteration, wall \(CPU\): cell [\d.]+ \([\d.]+\), geometry [\d.]+ .*Phi rebuilt"
    assert len(lines) == 1 and re.match(pattern, lines[0]), lines


def test_a_corner_texture_beyond_the_limit_is_refused_in_one_line(gl):
    """Rows of cells whose atlas fits (four slices, two tile columns) while their corner
    grid's (five slices, three columns) does not."""
    from flowlight.model.errors import ResourceLimitError

    n = gl.info["GL_MAX_TEXTURE_SIZE"] // 3
    scene = fl.Scene(transmittance=np.ones((4, 1, n), np.float32), emission=np.zeros((4, 1, n, 1), np.float32))
    sim = get_lpv_backend("gl")(scene, LpvConfig(3, 1, occlusion="geometry"), GLLpvOptions(context=gl))
    with pytest.raises(ResourceLimitError, match=r"^scene: the geometry volume's \d+x4 corner texture is beyond this GL's limit$"):
        sim.build_geometry()
    sim.release()
