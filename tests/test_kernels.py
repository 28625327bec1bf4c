"""Every kernel of ``config.KERNELS`` on every engine, end to end (a smoke test).

The per-engine matrices (test_reference, test_opencl, test_gl) hold one iteration to
the oracle bit for bit; this file runs what they do not: a :class:`Simulation` built
with the convergence check (``model.steady``), run to a tolerance, and ``flowlight
run`` (the CLI, one subprocess for every kernel and engine). A kernel added to
``KERNELS`` that some engine, the steady-state check or the CLI does not know fails
here. Small grids, so that the whole file stays in seconds beside its OpenCL builds.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from flowlight import Scene, Simulation, steady_state
from flowlight.backends import backend_names
from flowlight.backends.gl import GLOptions
from flowlight.backends.opencl import OpenCLOptions
from flowlight.io.scenefiles import save_scene
from flowlight.backends.gl.layout import GUTTER
from flowlight.model.config import KERNEL_SHAPES, KERNELS
from flowlight.model.errors import FlowlightError, NotConvergentError
from helpers import python_script

CASES = [(dims, kernel) for dims, kernels in KERNELS.items() for kernel in kernels]
IDS = [f"{dims}d-k{kernel}" for dims, kernel in CASES]
ENGINES = backend_names()
SHAPES = {2: (10, 12), 3: (6, 6, 8)}
TOLERANCE = 1e-3


def refuses(engine: str, dims: int, kernel: int) -> bool:
    """Whether ``engine`` refuses the kernel by name: GL's one-texel gutters hold a reach
    of one (test_gl_refuses_a_kernel_beyond_its_gutter_by_name)."""
    return engine == "gl" and KERNEL_SHAPES[dims][kernel][0] > GUTTER


def small_room(dims: int) -> Scene:
    """Two rooms joined by a door, a light in one; the open middle of each room is
    lossless (T = 1, every neighbour open), so the convergence check labels regions."""
    shape = SHAPES[dims]
    t = np.ones(shape, np.float32)
    wall = shape[-1] // 2
    t[..., wall] = 0.0
    t[(slice(None),) * (dims - 1) + (wall,)][(0,) * (dims - 1)] = 0.9  # the door, a corner cell
    e = np.zeros(shape + (1,), np.float32)
    e[tuple(n // 2 for n in shape[:-1]) + (1, 0)] = 1.0
    return Scene(transmittance=t, emission=e)


@pytest.fixture
def engine_options(request):
    """The options that put an engine in the session's one context."""

    def options(engine: str):
        if engine == "opencl":
            return OpenCLOptions(context=request.getfixturevalue("cl_context"))
        if engine == "gl":
            return GLOptions(context=request.getfixturevalue("gl_context"))
        return None

    return options


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("dims,kernel", CASES, ids=IDS)
def test_simulation_runs_every_kernel_to_its_steady_state(engine, dims, kernel, engine_options):
    scene = small_room(dims)
    if refuses(engine, dims, kernel):
        with pytest.raises(FlowlightError, match=r"^kernel: it reaches"):
            Simulation(scene, backend=engine, kernel=kernel, options=engine_options(engine))
        return
    with Simulation(scene, backend=engine, kernel=kernel, options=engine_options(engine)) as sim:
        result = sim.run_to(TOLERANCE, max_iterations=20_000)
        light = sim.light
    assert result.stopped_by == "tolerance", result.summary()
    exact = steady_state(scene, kernel=kernel)
    error = float(np.max(np.abs(light - exact)) / np.max(exact))
    assert error < 10 * TOLERANCE, f"{engine} k{kernel}: {error:.2e} from the steady state after {result.summary()}"


@pytest.mark.parametrize("dims,kernel", CASES, ids=IDS)
def test_convergence_check_refuses_a_lossless_room_for_every_kernel(dims, kernel):
    """Open everywhere under clamp: nothing ever leaves, and every kernel's region
    labelling (model.steady) must find it and say so in one FlowlightError."""
    scene = Scene(transmittance=np.ones(SHAPES[dims], np.float32), emission=np.zeros(SHAPES[dims] + (1,), np.float32))
    with pytest.raises(NotConvergentError, match="loses no light"):
        Simulation(scene, kernel=kernel, boundary="clamp")


def test_flowlight_run_runs_every_kernel_on_every_engine(tmp_path):
    """``flowlight run`` for each kernel and engine, in one child (forked from the fork
    server: one import): each case's exit status and summary line, or the traceback
    that escaped the CLI."""
    cases = []
    for dims, kernel in CASES:
        path = tmp_path / f"room{dims}d.npz"
        if not path.exists():
            save_scene(path, small_room(dims))
        for engine in ENGINES:
            cases.append((f"{engine}-{dims}d-k{kernel}", ["run", str(path), "--backend", engine, "--kernel", str(kernel),
                                                          "--tolerance", "1e-2", "--out", str(tmp_path / f"{engine}{kernel}.npy")]))
    program = textwrap.dedent(
        """
        import json, sys, traceback
        from flowlight import cli
        for name, argv in json.loads(sys.argv[1]):
            try:
                status = cli.main(argv)
            except BaseException:
                status = "traceback: " + traceback.format_exc().strip().splitlines()[-1]
            print(f"CASE {name} {status}", flush=True)
        """
    )
    import json

    script = tmp_path / "every_kernel.py"
    script.write_text(program)
    done = python_script(script, json.dumps(cases), timeout=600)
    lines = [line for line in done.stdout.splitlines() if line.startswith("CASE ")]
    statuses = dict(line[5:].split(" ", 1) for line in lines)
    assert done.returncode == 0, done.stderr[-2000:]
    expected = {f"{e}-{d}d-k{k}": "2" if refuses(e, d, k) else "0" for d, k in CASES for e in ENGINES}
    assert statuses == expected, (done.stderr[-2000:])
    summaries = [line for line in done.stdout.splitlines() if "stopped by tolerance" in line]
    assert len(summaries) == list(expected.values()).count("0"), done.stdout
    for engine in ENGINES:
        for dims, kernel in CASES:
            if not refuses(engine, dims, kernel):
                assert np.isfinite(np.load(tmp_path / f"{engine}{kernel}.npy")).all()


# ------------------------------------------------------------------ generated layouts
FRAME_SOURCES = {"kernels": ["frame.cl"], "shaders": ["flow/frame.glsl", "flow/frame_objects.frag", "flow/frame_emission.frag",
                                                       "flow/frame_cells.frag"]}


def test_frame_sources_hold_no_record_layout_literal():
    """Record offsets, widths and kind codes come from model.frame.frame_defines: no
    ``L[7]``, ``o[0]``, ``kind == 2``, ``#define LIGHT_WIDTH 16`` or fixed vec4 row
    arithmetic in the device sources."""
    import re

    from flowlight import resources

    literal = re.compile(r"\b[Lo]\[\s*\d|\bkind\s*==\s*\d|#define\s+(LIGHT|OBJECT)_\w+\s+\d|_rows\[\s*\d\s*\*|\br[0-2]\.[xyzw]")
    for folder, names in FRAME_SOURCES.items():
        for name in names:
            for number, line in enumerate(resources.source(folder, name).splitlines(), 1):
                assert not literal.search(line), f"{folder}/{name}:{number}: a literal record layout: {line.strip()}"


def _frame_room(dims: int) -> Scene:
    n = 10
    shape = (n,) * dims
    t = np.zeros(shape, np.float32)
    t[(slice(1, -1),) * dims] = 1.0
    t[(slice(2, n - 2),) * (dims - 1) + (slice(4, 5),)] = 0.5
    albedo = np.where((t == 0)[..., None], 0.6, 0).astype(np.float32)
    return Scene(transmittance=t, emission=np.zeros(shape + (1,), np.float32), albedo=albedo)


def _frame_light(engine: str, dims: int, options) -> np.ndarray:
    from flowlight.light.direct import DirectionalLight, PointLight, SpotLight
    from flowlight.light.dynamic import DynamicSimulation
    from flowlight.model.objects import Box, Sphere

    z = (4.5,) if dims == 3 else ()
    lights = [PointLight((6.3, 7.4) + z, intensity=40.0), SpotLight((2.4, 2.7) + z, direction=(1.0, 0.6) + (0.2,) * (dims - 2),
              angle=25.0, softness=10.0, intensity=30.0), DirectionalLight((0.3, 1.0) + (0.2,) * (dims - 2), intensity=0.7)]
    objects = [Sphere((5.25, 6.5) + z, 1.5, opacity=0.75), Box((6.0, 2.5) + z, (8.5, 3.75) + tuple(v + 2 for v in z), opacity=0.5)]
    with Simulation(_frame_room(dims), backend=engine, options=options) as sim:
        frame = DynamicSimulation(sim, lights, objects, further_bounces=True, path="device")
        frame.frame(4)
        return np.asarray(frame.total_light()).copy()


@pytest.mark.parametrize("engine", ["opencl", "gl"])
def test_frame_kernels_follow_the_record_layout_of_model_frame(engine, engine_options, monkeypatch):
    """Move the fields of a light and an object record and renumber the kinds in
    model.frame alone: the device frame computes the same light bit for bit (the
    kernels read the layout from its #defines; a literal left anywhere would differ)."""
    from flowlight.light import dynamic
    from flowlight.model import frame

    options = engine_options(engine)
    if engine == "gl":
        options = GLOptions(context=options.context, pack="off")  # the resident frame runs unpacked
    before = _frame_light(engine, 2, options)
    monkeypatch.setitem(frame.LIGHT_FIELDS, "colour", 12)  # 12..14: the unused tail of the row
    monkeypatch.setitem(frame.LIGHT_FIELDS, "kind", 15)
    monkeypatch.setitem(frame.OBJECT_FIELDS, "a", 5)
    monkeypatch.setitem(frame.OBJECT_FIELDS, "b", 2)
    for module in (frame, dynamic):
        for name, code in (("LIGHT_POINT", 3), ("LIGHT_SPOT", 4), ("LIGHT_SUN", 5)):
            if hasattr(module, name):
                monkeypatch.setattr(module, name, code)
    monkeypatch.setattr(frame, "OBJECT_SPHERE", 1)
    monkeypatch.setattr(frame, "OBJECT_BOX", 0)
    assert frame.frame_defines()["LIGHT_COLOUR"] == 12 and frame.frame_defines()["LIGHT_SUN"] == 5
    after = _frame_light(engine, 2, options)
    assert np.array_equal(before, after), f"{engine}: {int((before != after).sum())} cells differ"


@pytest.fixture
def wider_halo(monkeypatch):
    """config with a 12-cell 2D kernel k12 (L1 distance <= 2: reach 2, a 2-cell halo)
    in its table, for one test; the neighbourhood cache is cleared after it, so no k12
    is left behind."""
    from flowlight.model import config

    monkeypatch.setitem(config.KERNEL_SHAPES[2], 12, (2, 2))
    monkeypatch.setitem(config.KERNELS, 2, (4, 8, 12))
    yield config
    config.neighbourhood.cache_clear()


@pytest.mark.parametrize("boundary,precision", [("dark", "float32"), ("clamp", "float32"), ("sky:0.5,1,2", "float32"),
                                                ("sky:0.5,1,2", "float16")], ids=["dark", "clamp", "sky", "sky-half"])
def test_reference_and_opencl_follow_a_wider_halo(boundary, precision, cl_context, float_atol, wider_halo):
    """With k12 (FlowConfig.halo = 2) the reference and OpenCL pad, clamp and read the
    sky two cells out and agree bit for bit: the halo follows the kernel's reach, and
    flow.cl's clamp and sky follow any reach."""
    from conftest import assert_same_light
    from scenes_for_tests import random_scene

    from flowlight.backends.opencl import OpenCLBackend
    from flowlight.backends.reference import NumpyBackend

    scene = random_scene(np.random.default_rng(12), (9, 11), channels=3, axis=True)
    cfg = wider_halo.FlowConfig(2, 3, kernel=12, boundary=boundary, self_weight=0.25, precision=precision)
    assert (0, -2) in cfg.offsets and (-1, -1) in cfg.offsets and cfg.halo == 2
    reference = NumpyBackend(scene, cfg)
    device = OpenCLBackend(scene, cfg, OpenCLOptions(context=cl_context))
    reference.step(6)
    device.step(6)
    assert np.any(reference.read_light())
    assert_same_light(device.read_light(), reference.read_light(), atol=float_atol, context=f"k12 {boundary} {precision}")


@pytest.mark.parametrize("engine", ["numpy", "opencl"])
def test_simulation_runs_a_kernel_reaching_two_cells(engine, engine_options, wider_halo):
    """The convergence check and the run to a tolerance with k12: before model.steady
    followed a kernel's reach this was a raw numpy ValueError (a traceback through
    `flowlight run`), and a lossless room is refused in one line as for every kernel."""
    scene = small_room(2)
    with Simulation(scene, backend=engine, kernel=12, options=engine_options(engine)) as sim:
        result = sim.run_to(TOLERANCE, max_iterations=20_000)
        light = sim.light
    assert result.stopped_by == "tolerance", result.summary()
    exact = steady_state(scene, kernel=12)
    assert float(np.max(np.abs(light - exact)) / np.max(exact)) < 10 * TOLERANCE
    closed = Scene(transmittance=np.ones(SHAPES[2], np.float32), emission=np.zeros(SHAPES[2] + (1,), np.float32))
    with pytest.raises(NotConvergentError, match="loses no light"):
        Simulation(closed, kernel=12, boundary="clamp")


def test_gl_refuses_a_kernel_beyond_its_gutter_by_name(engine_options, wider_halo):
    """GL's layout has one-texel gutters: a kernel reaching two cells is one
    FlowlightError that says so; every kernel's halo is its reach (k4 .. k26: one)."""
    assert all(wider_halo.FlowConfig(d, 1, kernel=k).halo == KERNEL_SHAPES[d][k][0] for d, k in CASES)
    with pytest.raises(FlowlightError, match=r"^kernel: it reaches 2 cells, and the gl backend's 1-texel gutters"):
        Simulation(small_room(2), backend="gl", kernel=12, options=engine_options("gl"))
