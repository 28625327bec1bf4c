"""The OpenCL backend against the numpy reference (the oracle), on PoCL's CPU device.

Every comparison is bit for bit: DESIGN.md's contract in float32, and the same holds for
float16 storage (both round to half, nearest even, after every iteration, and PoCL
computes in IEEE float) and float64. The one allowance DESIGN.md makes, 2^-120 where a
device flushes subnormals to zero, is applied only where the device says it does.
"""

from __future__ import annotations

import numpy as np
import pyopencl as cl  # a hard dependency (pyproject.toml): a broken install fails here, never skips
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flowlight import FlowConfig, Scene
from flowlight.backends import get_backend
from flowlight.backends import opencl
from flowlight.backends.opencl import backend as opencl_backend
from flowlight.backends.reference import NumpyBackend
from flowlight.backends.opencl import OpenCLBackend, OpenCLOptions
from flowlight.model import config
from flowlight.model.compare import compare
from flowlight.model.errors import BackendUnavailableError, FlowlightError

from helpers import covering
from conftest import SLOW, assert_same_light
from scenes_for_tests import config_for, random_scene, scene_strategy


# ------------------------------------------------------------------ fixtures
# cl_context and float_atol (the session's OpenCL context and DESIGN.md's tolerance
# on its device) are in conftest.py, shared with the cross-backend tests.
@pytest.fixture(scope="session")
def options(cl_context):
    return OpenCLOptions(context=cl_context)


def run_both(scene, config, options, iterations):
    """The light after ``iterations`` on the reference and on OpenCL."""
    reference = NumpyBackend(scene, config)
    backend = OpenCLBackend(scene, config, options)
    reference.step(iterations)
    backend.step(iterations)
    return backend, reference


# The conformance vectors (dense and sparse) are tests/test_conformance.py's.


# ------------------------------------------------------------------ the matrix
SHAPES = {2: (10, 13), 3: (5, 6, 7)}
KERNELS = [(dims, kernel) for dims, kernels in config.KERNELS.items() for kernel in kernels]
BOUNDARIES = ("dark", "clamp", "sky")


def matrix(precisions, variants, channel_counts, boundaries=BOUNDARIES):
    cases = []
    for dims, kernel in KERNELS:
        for boundary in boundaries:
            for variant in variants:
                for channels in channel_counts:
                    for precision in precisions:
                        name = f"{dims}d-k{kernel}-{boundary}-{variant}-{'rgb' if channels == 3 else 'grey'}-{precision}"
                        cases.append(pytest.param(dims, kernel, boundary, variant, channels, precision, id=name))
    return cases


# float32 over everything; float16 storage and float64 with both features on and in
# colour (grey half storage is in the vectors and the half tests below). Each case is a
# specialisation that PoCL compiles on first use (0.5-2 s cold), which bounds the matrix.
MATRIX = (
    matrix(["float32"], ["axis", "sw"], [1, 3])
    + matrix(["float16"], ["axis-sw"], [3])
    + matrix(["float64"], ["axis-sw"], [3], boundaries=("clamp", "sky"))
)


def matrix_scene(dims, variant, channels, seed):
    rng = np.random.default_rng(seed)
    return random_scene(rng, SHAPES[dims], channels=channels, axis="axis" in variant, emitters=4)


def representative(cases):
    """The cases, in order, that each take a kernel, boundary, variant, channel count or
    precision not taken before: every one of them at least once, in a few cases."""
    seen, chosen = set(), []
    for case in cases:
        dims, kernel, boundary, variant, channels, precision = case.values
        new = {("kernel", dims, kernel), ("boundary", boundary), ("variant", variant), ("channels", channels),
               ("precision", precision)} - seen
        if new:
            chosen.append(case.id)
            seen |= new
    return chosen


def _factors(case):
    dims, kernel, boundary, variant, channels, precision = case.values
    return (dims, kernel), boundary, variant, channels, precision


FACTORS = {"kernel": KERNELS, "boundary": BOUNDARIES, "variant": ("axis", "sw", "axis-sw"), "channels": (1, 3),
           "precision": ("float32", "float16", "float64")}
_PAIRED = covering(FACTORS, 2, among=[_factors(case) for case in MATRIX])
PAIRS = {case.id for case in MATRIX if _factors(case) in _PAIRED}
REPRESENTATIVE = representative([case for case in MATRIX if case.id in PAIRS])
# one iteration over a covering of every pair of factor values (kernel, boundary, variant,
# channels, precision: each case a kernel specialisation PoCL compiles cold, 0.5-2 s); a
# thousand (the light near its steady state, the halo and the ping-pong pair long used)
# on the representative cases, taken among those (so that they compile nothing more);
# the whole matrix at both counts with FLOWLIGHT_SLOW=1
RUNS = [pytest.param(*case.values, 1, id=f"{case.id}-1it", marks=() if case.id in PAIRS else pytest.mark.slow)
        for case in MATRIX] + [
    pytest.param(*case.values, 1000, id=f"{case.id}-1000it", marks=() if case.id in REPRESENTATIVE else pytest.mark.slow)
    for case in MATRIX
]


def test_the_representative_cases_take_every_factor():
    chosen = [case.values for case in MATRIX if case.id in REPRESENTATIVE]
    for index, factor in enumerate(("kernel", "boundary", "variant", "channels", "precision")):
        everything = {case.values[:2] if index == 0 else case.values[index + 1] for case in MATRIX}
        assert {values[:2] if index == 0 else values[index + 1] for values in chosen} == everything, factor
    assert len(chosen) < len(MATRIX) / 4


@pytest.mark.parametrize("dims,kernel,boundary,variant,channels,precision,iterations", RUNS)
def test_matches_reference(dims, kernel, boundary, variant, channels, precision, iterations, options, float_atol):
    scene = matrix_scene(dims, variant, channels, seed=kernel * 7 + channels)
    config = config_for(scene, kernel, boundary, self_weight=0.25 if "sw" in variant else 0.0, precision=precision)
    backend, reference = run_both(scene, config, options, iterations)
    # float16: exact, both store half rounded to nearest even each iteration; float64:
    # exact, the same operations in double.
    atol = float_atol if precision == "float32" else 0.0
    assert_same_light(backend.read_light(), reference.read_light(), atol=atol)
    assert_same_light(backend.read_previous(), reference.read_previous(), atol=atol)
    assert backend.read_light().dtype == config.storage_dtype


@pytest.mark.parametrize("precision", ["float32", "float16"])
@pytest.mark.parametrize("dims,kernel", [(2, 8), (3, 26)], ids=["2d-k8", "3d-k26"])
def test_dense_emission_matches_sparse_and_reference(dims, kernel, precision, options, float_atol):
    """Many emitters take the dense path (DENSE_EMISSION), few the emit kernel."""
    rng = np.random.default_rng(5)
    scene = random_scene(rng, SHAPES[dims], channels=3, emitters=60)
    config = config_for(scene, kernel, "sky", self_weight=0.1, precision=precision)
    dense, reference = run_both(scene, config, options, 40)
    assert "DENSE_EMISSION" in dense.specialisation
    sparse = OpenCLBackend(scene.as_sparse(), config, options)
    sparse.step(40)
    assert "DENSE_EMISSION" not in sparse.specialisation
    assert_same_light(dense.read_light(), reference.read_light(), atol=float_atol)
    assert_same_light(sparse.read_light(), reference.read_light(), atol=float_atol)


# ------------------------------------------------------------------ random scenes
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
@settings(max_examples=20 if SLOW else 8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_scenes_match_reference(dims, data, options, float_atol):
    scene = data.draw(scene_strategy(dims), label="scene")
    kernel = data.draw(st.sampled_from([k for d, k in KERNELS if d == dims]), label="kernel")
    boundary = data.draw(st.sampled_from(BOUNDARIES), label="boundary")
    self_weight = data.draw(st.sampled_from([0.0, 0.25]), label="self_weight")
    iterations = data.draw(st.integers(1, 60), label="iterations")
    config = config_for(scene, kernel, boundary, self_weight=self_weight)
    backend, reference = run_both(scene, config, options, iterations)
    assert_same_light(backend.read_light(), reference.read_light(), atol=float_atol)


# ------------------------------------------------------------------ float16 storage
def test_half_store_rounds_to_nearest_even(options):
    """T = 0 makes L' = E: every value is stored through the kernel's float-to-half
    conversion, and must be numpy's (IEEE round to nearest even), ties, subnormal
    halves, the largest half and overflow to infinity included."""
    rng = np.random.default_rng(3)
    halves = np.arange(0, 0x7C00, dtype=np.uint16).view(np.float16).astype(np.float32)
    ties = (halves[:-1] + (halves[1:] - halves[:-1]) / 2).astype(np.float32)
    spread = np.exp2(rng.uniform(-30, 16, 20000)).astype(np.float32)
    extra = np.array([0.0, 2.0**-25, 2.0**-26, 65504.0, 65519.0, 65520.0, 70000.0], np.float32)
    values = np.concatenate([halves, ties, spread, extra])
    shape = (len(values),)
    emission = values.reshape(1, -1, 1)
    scene = Scene(transmittance=np.zeros((1,) + shape, np.float32), emission=emission)
    config = FlowConfig(dims=2, channels=1, kernel=4, precision="float16")
    backend = OpenCLBackend(scene, config, options)
    backend.step(1)
    with np.errstate(over="ignore"):  # 65520 and above round to infinity, as they should
        expected = values.astype(np.float16).reshape(1, -1, 1)
    assert_same_light(backend.read_light(), expected)


def test_half_load_is_exact(options):
    """Every finite non-negative half, read through the kernel's half-to-float
    conversion (one step from written light), against the reference."""
    halves = np.arange(0, 0x7C00, dtype=np.uint16).view(np.float16)
    light = halves.reshape(124, 256, 1)
    scene = Scene.empty(light.shape[:2])
    config = FlowConfig(dims=2, channels=1, kernel=4, self_weight=0.5, precision="float16")
    backend = OpenCLBackend(scene, config, options)
    reference = NumpyBackend(scene, config)
    for b in (backend, reference):
        b.write_light(light)
        b.step(1)
    assert_same_light(backend.read_light(), reference.read_light())


# ------------------------------------------------------------------ editing and writing
EDITS = [
    pytest.param(2, 8, "float32", id="2d-k8-float32"),
    pytest.param(3, 26, "float32", id="3d-k26-float32"),
    pytest.param(3, 6, "float16", id="3d-k6-float16"),
]


@pytest.mark.parametrize("dims,kernel,precision", EDITS)
def test_scene_edits_keep_the_light(dims, kernel, precision, options, float_atol):
    rng = np.random.default_rng(11)
    scene = random_scene(rng, SHAPES[dims], channels=3, sparse=True)
    config = config_for(scene, kernel, "clamp", self_weight=0.2, precision=precision)
    backend, reference = run_both(scene, config, options, 9)
    t = scene.transmittance.copy()
    t[(1,) * dims] = 0.35
    edits = [
        ("transmittance", scene.replace(transmittance=t)),
        ("axis appears", scene.replace(transmittance=t, axis_transmittance=rng.uniform(0, 1, scene.shape + (dims,)))),
        ("dense emission", scene.replace(transmittance=t, emission=rng.uniform(0, 2, scene.shape + (3,)))),
        ("axis goes", scene.replace(transmittance=t, emission=rng.uniform(0, 2, scene.shape + (3,)))),
        ("sparse emission", scene),
    ]
    for what, edited in edits:
        backend.update_scene(edited)
        reference.update_scene(edited)
        backend.step(7)
        reference.step(7)
        result = compare(backend.read_light(), reference.read_light(), atol=float_atol if precision == "float32" else 0.0)
        assert result.ok, f"after the edit '{what}': {result}"


def test_update_uploads_only_changed_fields_and_keeps_the_program(options, monkeypatch):
    rng = np.random.default_rng(2)
    scene = random_scene(rng, SHAPES[3], channels=1, axis=True)
    backend = OpenCLBackend(scene, config_for(scene, 18, "dark"), options)
    uploads, builds = [], []
    to_device = backend._to_device
    monkeypatch.setattr(backend, "_to_device", lambda array, old=None: uploads.append(array.shape) or to_device(array, old))
    # patched where the backend looks it up (its own module), not on the package that
    # re-exports it: a patch there is never called, and "builds == []" would always hold
    build = opencl_backend.build_program
    monkeypatch.setattr(opencl_backend, "build_program", lambda *a: builds.append(a) or build(*a))
    t = scene.transmittance.copy()
    t[2, 2, 2] = 0.5
    backend.update_scene(scene.replace(transmittance=t))
    assert uploads == [scene.shape] and builds == []
    backend.update_scene(scene.replace(transmittance=t))  # nothing changed
    assert uploads == [scene.shape] and builds == []
    backend.update_scene(scene.replace(transmittance=t, axis_transmittance=None))
    assert uploads == [scene.shape] and len(builds) == 1  # a new specialisation, no upload


def test_write_light(options, float_atol):
    rng = np.random.default_rng(4)
    scene = random_scene(rng, SHAPES[2], channels=3)
    config = config_for(scene, 4, "sky")
    backend = OpenCLBackend(scene, config, options)
    reference = NumpyBackend(scene, config)
    light = rng.uniform(0, 3, scene.shape + (3,)).astype(np.float32)
    for b in (backend, reference):
        b.step(3)
        b.write_light(light)
    assert_same_light(backend.read_light(), light)
    assert_same_light(backend.read_previous(), light)
    backend.step(5)
    reference.step(5)
    assert_same_light(backend.read_light(), reference.read_light(), atol=float_atol)
    assert backend.residual() == reference.residual()
    with pytest.raises(FlowlightError, match="light: shape"):
        backend.write_light(light[..., :1])


# ------------------------------------------------------------------ devices and options
def test_registry_and_describe(options):
    assert get_backend("opencl") is OpenCLBackend
    scene = random_scene(np.random.default_rng(0), SHAPES[2])
    text = OpenCLBackend(scene, config_for(scene, 4, "dark"), options).describe()
    device = options.context.devices[0]
    assert device.platform.name.strip() in text and device.name.strip() in text


@pytest.mark.parametrize("spec", ["0:0", "0", "pocl", "CPU", ""])
def test_device_env_var_selects(spec, monkeypatch):
    monkeypatch.setenv(opencl.DEVICE_ENV, spec)
    device = opencl.select_device()
    assert device.type & cl.device_type.CPU


@pytest.mark.parametrize("spec", ["7:3", "no-such-device"])
def test_bad_device_env_var_is_a_clear_error(spec, monkeypatch):
    monkeypatch.setenv(opencl.DEVICE_ENV, spec)
    scene = random_scene(np.random.default_rng(0), SHAPES[2])
    with pytest.raises(BackendUnavailableError, match=f"FLOWLIGHT_OPENCL_DEVICE={spec!r}.*found: 0:0"):
        OpenCLBackend(scene, config_for(scene, 4, "dark"))


def test_no_device_says_how_to_get_one(monkeypatch):
    def no_platform():
        raise cl.RuntimeError("clGetPlatformIDs failed: PLATFORM_NOT_FOUND_KHR")

    monkeypatch.setattr(cl, "get_platforms", no_platform)
    with pytest.raises(BackendUnavailableError, match="no OpenCL device found.*pip install pocl-binary-distribution"):
        opencl.select_device()
    monkeypatch.setattr(cl, "get_platforms", lambda: [])
    with pytest.raises(BackendUnavailableError, match="no OpenCL device found.*pip install pocl-binary-distribution"):
        opencl.select_device()


def test_float64_needs_a_device_with_fp64():
    class NoDouble:
        name = "a device without doubles"
        double_fp_config = 0

    with pytest.raises(BackendUnavailableError, match="no double precision"):
        opencl.check_precision(NoDouble(), "float64")
    opencl.check_precision(NoDouble(), "float32")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(local_size=(0, 1)), "local_size"),
        (dict(local_size=(4,)), "local_size"),
        (dict(device=""), "device"),
        (dict(context="ctx"), "context"),
    ],
    ids=["zero-local", "one-axis-local", "empty-device", "not-a-context"],
)
def test_options_are_validated(kwargs, message):
    with pytest.raises(FlowlightError, match=message):
        OpenCLOptions(**kwargs)


def test_local_size_must_divide_the_grid(cl_context):
    scene = random_scene(np.random.default_rng(0), SHAPES[2])  # nx = 13
    with pytest.raises(FlowlightError, match="local_size"):
        OpenCLBackend(scene, config_for(scene, 4, "dark"), OpenCLOptions(context=cl_context, local_size=(2, 1)))


def test_local_size_within_the_device_limit(cl_context):
    scene = random_scene(np.random.default_rng(0), (128, 128))
    with pytest.raises(FlowlightError, match="local_size.*allows in a group"):
        OpenCLBackend(scene, config_for(scene, 4, "dark"), OpenCLOptions(context=cl_context, local_size=(128, 128)))


def test_explicit_local_size_gives_the_same_light(cl_context, float_atol):
    scene = random_scene(np.random.default_rng(8), (12, 16), channels=3)
    config = config_for(scene, 8, "clamp")
    lights = []
    for local in [(16, 1), (4, 4), (1, 12)]:
        backend = OpenCLBackend(scene, config, OpenCLOptions(context=cl_context, local_size=local))
        backend.step(30)
        lights.append(backend.read_light())
    reference = NumpyBackend(scene, config)
    reference.step(30)
    for light in lights:
        assert_same_light(light, reference.read_light(), atol=float_atol)


def test_specialised_source_keeps_the_contract(options):
    """The kernel is compiled without fused multiply-add, after the shared padded
    index, with #line markers so that compiler messages point into kernels/padded.h
    and kernels/flow.cl, and a bad specialisation fails with a clear error rather than
    a wrong kernel."""
    from flowlight.backends.opencl.program import program_source

    text = program_source({"DIMS": 3, "KERNEL": 26, "CHANNELS": 3, "HALO": 1})
    assert text.index("#define HALO 1") < text.index('#line 1 "flow.cl"') < text.index('#line 1 "padded.h"')
    assert text.index('#line 1 "padded.h"') < text.index("#define PADDED_INDEX") < text.index('"flow.cl"', text.index("PADDED_INDEX"))
    assert '#include "padded.h"' not in text
    assert "#pragma OPENCL FP_CONTRACT OFF" in text
    with pytest.raises(BackendUnavailableError, match="flow.cl failed to build"):
        opencl.build_program(options.context, {"DIMS": 2, "KERNEL": 26, "CHANNELS": 1})
