"""The lpv's geometry volume (DESIGN.md "Occlusion, the geometry volume"): the numpy
engine's step, its Phi rebuilt when T changes, and the free first step of the injection."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from flowlight import Scene
from flowlight.backends.lpv import get_lpv_backend
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig

import naive_lpv
from conftest import assert_same_light
from lpv_vectors import case_id, load_geometry_cases, lpv_config, phi_of


def walled_scene(dims: int, seed: int = 0) -> Scene:
    """A small scene with a one-cell wall of transmittance 0.5, fractional cells and two lamps."""
    rng = np.random.default_rng(seed)
    shape = (6, 7) if dims == 2 else (4, 5, 6)
    t = rng.choice(np.array([0.25, 0.9, 1.0], np.float32), size=shape, p=[0.2, 0.3, 0.5])
    t[..., 3] = 0.5
    e = np.zeros(shape + (1,), np.float32)
    e[(1,) * dims] = 1.0
    e[(2,) * (dims - 1) + (5,)] = 0.5
    return Scene(transmittance=t, emission=e)


def numpy_engine(scene: Scene, occlusion: str, precision: str = "float32", boundary="dark"):
    config = LpvConfig(scene.dims, scene.channels, boundary=boundary, precision=precision, occlusion=occlusion)
    return get_lpv_backend("numpy")(scene, config)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_from_v_equal_j_the_first_step_is_free_of_the_geometry_volume(dims):
    """From V = J with a dark boundary, u = j + Phi (J(s) - J(s)) = J(s): the first step is
    the cell rule's; a second one is not (the walls' faces block)."""
    scene = walled_scene(dims)
    cell = numpy_engine(scene, "cell")
    geometry = numpy_engine(scene, "geometry")
    start = np.moveaxis(cell.injection(), (0, 1), (-2, -1))
    for engine in (cell, geometry):
        engine.write_coefficients(start)
        engine.step(1)
    assert_same_light(geometry.read_coefficients(), cell.read_coefficients())
    cell.step(1)
    geometry.step(1)
    assert (geometry.read_light() < cell.read_light()).any()
    assert (geometry.read_light() <= cell.read_light() * (1 + 1e-6)).all()


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_phi_is_rebuilt_when_the_transmittance_changes(precision):
    """An edited T (an object moved in) gives the same bits as an engine made for it."""
    scene = walled_scene(3)
    moved = scene.transmittance.copy()
    moved[1:3, 1:3, 1] = 0.0
    edited = scene.replace(transmittance=moved)
    engine = numpy_engine(scene, "geometry", precision)
    engine.step(3)
    engine.update_scene(edited)
    engine.write_coefficients(np.zeros_like(engine.read_coefficients()))
    engine.step(5)
    fresh = numpy_engine(edited, "geometry", precision)
    fresh.step(5)
    assert_same_light(engine.read_coefficients(), fresh.read_coefficients())


def test_engines_that_do_not_compute_it_refuse_in_one_line():
    scene = walled_scene(2)
    config = LpvConfig(2, 1, occlusion="geometry")
    assert "geometry" in get_lpv_backend("numpy").occlusions
    with pytest.raises(FlowlightError, match="occlusion"):
        LpvConfig(2, 1, occlusion="voxels")
    assert config.describe().endswith("geometry occlusion")
    numpy_engine(scene, "geometry").step(1)


def random_scene(dims: int, seed: int) -> Scene:
    """Walls, fractional cells (an object's coverage), lamps, some set in a wall."""
    rng = np.random.default_rng(seed)
    shape = (6, 7) if dims == 2 else (4, 5, 5)
    t = rng.choice(np.array([0.0, 0.25, 0.5, 0.9, 1.0], np.float32), size=shape)
    e = np.zeros(shape + (1,), np.float32)
    for _ in range(3):
        e[tuple(int(rng.integers(n)) for n in shape)] = rng.uniform(0.5, 2.0, 1)
    return Scene(transmittance=t, emission=e)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_the_plain_loop_implementation_agrees_with_the_builder_and_the_engine(dims, precision):
    """tests/naive_lpv.py (written from DESIGN.md's text) against flowlight.model.geometry's
    Phi and the numpy engine's coefficients, bit for bit, under each boundary."""
    dtype = np.dtype(precision).type
    for seed, boundary in enumerate(["dark", "clamp", (0.5,)]):
        scene = random_scene(dims, seed)
        t, e = scene.transmittance, scene.dense_emission()
        phi = naive_lpv.face_passes(t, dtype)
        assert_same_light(transmission_for(t, dtype), phi, context=f"Phi, seed {seed}")
        assert phi.min() < 0.5 and phi.max() == 1
        steps = 4
        engine = numpy_engine(scene, "geometry", precision, boundary)
        engine.step(steps)
        expected = naive_lpv.run(t, e, steps, boundary if isinstance(boundary, str) else list(boundary),
                                 occlusion="geometry", dtype=dtype)
        assert_same_light(engine.read_coefficients(), expected, context=f"seed {seed}, {boundary}")


# ------------------------------------------------------------- conformance vectors
ENGINES = ["numpy", "gl"]
"""The engines that compute the geometry volume, each run on every vector below: an engine
joins this list (one line) when its ``occlusions`` include "geometry"."""
PRECISIONS = {"numpy": ("float32", "float64"), "opencl": ("float32", "float64"), "gl": ("float32",)}
"""The precisions each engine offers (GL computes in float32 only)."""
GEOMETRY = load_geometry_cases()


def engine_options(request, engine: str):
    """(options, tolerance) on the session's one context: bit for bit, except 2^-120 where
    the device flushes subnormals to zero (DESIGN.md's tolerance)."""
    if engine == "numpy":
        return None, 0.0
    if engine == "opencl":
        from flowlight.backends.opencl import OpenCLOptions

        return OpenCLOptions(context=request.getfixturevalue("cl_context")), request.getfixturevalue("float_atol")
    from flowlight.backends.lpv.gl import GLLpvOptions
    from flowlight.model.compare import SUBNORMAL_SLACK

    return GLLpvOptions(context=request.getfixturevalue("gl_context")), SUBNORMAL_SLACK


VECTOR_PARAMS = [pytest.param(engine, *c, id=f"{engine}-{case_id(c[0])}") for engine in ENGINES for c in GEOMETRY
                 if c[0]["precision"] in PRECISIONS[engine]]


@pytest.mark.parametrize("engine,case,scene,directional,expected", VECTOR_PARAMS)
def test_engine_reproduces_the_geometry_vector(request, engine, case, scene, directional, expected):
    assert "geometry" in get_lpv_backend(engine).occlusions
    options, atol = engine_options(request, engine)
    config = lpv_config(case, scene)
    assert config.occlusion == "geometry"
    backend = get_lpv_backend(engine)(scene, config, options)
    try:
        if directional is not None:
            backend.set_directional(directional)
        if case.get("start") == "injection":
            backend.write_coefficients(np.moveaxis(backend.injection(), (0, 1), (-2, -1)))
        backend.step(case["iterations"])
        assert_same_light(backend.read_coefficients(), expected, atol=atol, context=f"{engine} {case_id(case)}")
    finally:
        backend.release()


def make_vectors():
    path = Path(__file__).parent / "vectors" / "lpv" / "make_vectors.py"
    spec = importlib.util.spec_from_file_location("make_lpv_vectors", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_vectors_cover_what_they_say():
    """Both dimensions and precisions, each boundary kind, a fractional one-cell wall, a free
    wall, both starts; Phi blocks somewhere in each; the builder's Phi is naive_lpv's."""
    cases = [c for c, *_ in GEOMETRY]
    kinds = {(len(s.shape), c["precision"]) for c, s, *_ in GEOMETRY}
    assert kinds == {(d, p) for d in (2, 3) for p in ("float32", "float64")}
    assert {str(c["boundary"])[:4] for c in cases} >= {"dark", "clam", "[0.5"}
    assert {c.get("start", "zero") for c in cases} == {"zero", "injection"}
    maker = make_vectors()
    assert {0.25, 0.5} <= {c["wall"] for c in maker.GEOMETRY_CASES} and any(c["free"] for c in maker.GEOMETRY_CASES)
    for case, scene, _, _ in GEOMETRY:
        phi = phi_of(case)
        assert phi.min() < 0.7 and phi.dtype == np.dtype(case["precision"])
        assert_same_light(transmission_for(scene.transmittance, phi.dtype), phi, context=case_id(case))


@pytest.mark.parametrize("spec", make_vectors().GEOMETRY_CASES, ids=lambda c: c["file"].removesuffix(".npz"))
def test_the_generator_reproduces_the_committed_geometry_vector(spec):
    maker = make_vectors()
    data = maker.geometry_vector(spec)
    with np.load(maker.HERE / spec["file"], allow_pickle=False) as z:
        committed = {k: z[k] for k in z.files}
    assert sorted(data) == sorted(committed), spec["file"]
    for name, array in committed.items():
        assert data[name].dtype == array.dtype and np.array_equal(data[name].view(np.uint8), array.view(np.uint8)), (
            f"{spec['file']}: the generator's {name} differs from the committed one")
