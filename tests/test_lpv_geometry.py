"""The lpv's geometry volume (DESIGN.md "Occlusion, the geometry volume"): the numpy
engine's step, its Phi rebuilt when T changes, and the free first step of the injection."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flowlight import LpvModel, Scene, Simulation
from flowlight.backends.lpv import get_lpv_backend
from flowlight.light.dynamic import DynamicSimulation
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import geometry_volume, transmission_for
from flowlight.model.lpv import LpvConfig, lpv_steady_state
from flowlight.model.objects import Box

import naive_lpv
from conftest import assert_same_light
from lpv_vectors import case_id, load_geometry_cases, lpv_config, phi_of, assert_as_committed, vector_maker
from test_frame import lights_for, room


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


def test_engines_that_do_not_compute_it_refuse_in_one_line(monkeypatch):
    scene = walled_scene(2)
    config = LpvConfig(2, 1, occlusion="geometry")
    engine = get_lpv_backend("numpy")
    assert "geometry" in engine.occlusions
    monkeypatch.setattr(engine, "occlusions", ("cell",))  # an engine that computes the cell rule only
    with pytest.raises(FlowlightError, match=r"^occlusion: the numpy lpv engine does not compute 'geometry'") as refused:
        engine(scene, config)
    assert "\n" not in str(refused.value)
    monkeypatch.undo()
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
def test_the_plain_loop_implementation_agrees_with_the_builder(dims, precision):
    """tests/naive_lpv.py's corner potentials and Phi (written from DESIGN.md's text) are
    flowlight.model.geometry's, bit for bit, on random walls and coverage; its step is the numpy engine's on the
    conformance vectors below (their files are its output)."""
    dtype = np.dtype(precision).type
    for seed in range(3):
        t = random_scene(dims, seed).transmittance
        assert_same_light(geometry_volume(t, dtype), naive_lpv.potential_volume(t, dtype), context=f"G, seed {seed}")
        phi = naive_lpv.face_passes(t, dtype)
        assert_same_light(transmission_for(t, dtype), phi, context=f"Phi, seed {seed}")
        assert phi.min() < 0.5 and phi.max() == 1


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_what_a_flat_wall_passes_is_what_design_says(dims):
    """A solid half-space beyond x = 3 (numpy's last axis): light crossing into it head on
    passes 1 - (kappa0 + kappa1) (3D 1/4, 2D 0.1817), light travelling along it through a
    face with half its corners on it 1 - kappa0 / 2 (3D 7/8, 2D 0.8408), light leaving it
    and light away from it all (DESIGN.md "Occlusion, the geometry volume")."""
    from flowlight.model.config import neighbourhood

    k0, k1 = {2: (1 / np.pi, 0.5), 3: (0.25, 0.5)}[dims]
    t = np.ones((6,) * dims, np.float32)
    t[..., 3:] = 0.0
    phi = transmission_for(t, np.float64)
    row = (2,) * (dims - 1)
    for i, o in enumerate(neighbourhood(dims, 2 * dims)):
        wall, beside, away = (float(phi[(i,) + row + (x,)]) for x in (3, 2, 1))
        if o[-1] == -1:  # from x = 2 into the wall, head on
            assert wall == pytest.approx(1 - (k0 + k1), abs=1e-15) and beside == 1
        elif o[-1] == 1:  # from x = 3 (the wall) into x = 2: leaving its surface
            assert beside == 1 and wall == 1
        else:  # along the wall's face: half the face's corners on it
            assert wall == beside == pytest.approx(1 - k0 / 2, abs=1e-15)
        assert away == 1


# ------------------------------------------------------------- conformance vectors
ENGINES = ["numpy", "opencl", "gl"]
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


def test_the_vectors_cover_what_they_say():
    """Both dimensions and precisions, each boundary kind, a fractional one-cell wall, a free
    wall, both starts; Phi blocks somewhere in each; the builder's Phi is naive_lpv's."""
    cases = [c for c, *_ in GEOMETRY]
    kinds = {(len(s.shape), c["precision"]) for c, s, *_ in GEOMETRY}
    assert kinds == {(d, p) for d in (2, 3) for p in ("float32", "float64")}
    assert {str(c["boundary"])[:4] for c in cases} >= {"dark", "clam", "[0.5"}
    assert {c.get("start", "zero") for c in cases} == {"zero", "injection"}
    maker = vector_maker()
    assert {0.25, 0.5} <= {c["wall"] for c in maker.GEOMETRY_CASES} and any(c["free"] for c in maker.GEOMETRY_CASES)
    for case, scene, _, _ in GEOMETRY:
        phi = phi_of(case)
        assert phi.min() < 0.7 and phi.dtype == np.dtype(case["precision"])
        assert_same_light(transmission_for(scene.transmittance, phi.dtype), phi, context=case_id(case))


@pytest.mark.parametrize("spec", vector_maker().GEOMETRY_CASES, ids=lambda c: c["file"].removesuffix(".npz"))
def test_the_generator_reproduces_the_committed_geometry_vector(spec):
    maker = vector_maker()
    data = maker.geometry_vector(spec)
    assert_as_committed(maker, spec, data)


# ------------------------------------------------------------- a beam through a wall
def corridor(dims: int, wall: float) -> Scene:
    """A corridor along numpy's last axis, a one-cell wall of transmittance ``wall``
    across it at x = 6, a lamp on its axis at x = 2."""
    shape = (5,) * (dims - 1) + (12,)
    t = np.ones(shape, np.float32)
    t[..., 6] = wall
    e = np.zeros(shape + (1,), np.float32)
    e[(2,) * (dims - 1) + (2,)] = 1.0
    return Scene(transmittance=t, emission=e)


def arriving(dims: int, wall: float, occlusion: str, steps: int, start: str) -> tuple[float, float]:
    """(the light on the lamp's axis just behind the wall, the light in all the cells
    behind it) after ``steps`` from V = J (``start="injection"``) or from V = 0."""
    engine = numpy_engine(corridor(dims, wall), occlusion)
    if start == "injection":
        engine.write_coefficients(np.moveaxis(engine.injection(), (0, 1), (-2, -1)))
    engine.step(steps)
    light = engine.read_light()[..., 0]
    return float(light[(2,) * (dims - 1) + (7,)]), float(light[..., 7:].sum())


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_the_geometry_volume_blocks_a_beam_that_the_cell_rule_lets_through(dims):
    """A one-cell wall of transmittance t = 0.5 across a corridor. The light that first
    reaches the cell behind it, 5 steps from the lamp (only the straight path, from V = J),
    arrives as a fraction of the same light without the wall: t under the cell rule,
    t (1 - (kappa0 + kappa1) (1 - t)) under the geometry volume (DESIGN.md: 3D 0.3125, 2D
    0.2954). Near the steady state the light behind the wall falls by about half again."""
    t = 0.5
    k0, k1 = {2: (1 / np.pi, 0.5), 3: (0.25, 0.5)}[dims]
    expected = {"cell": t, "geometry": t * (1 - (k0 + k1) * (1 - t))}
    head_on, behind = {}, {}
    for occlusion in ("cell", "geometry"):
        head_on[occlusion] = arriving(dims, t, occlusion, 5, "injection")[0] / arriving(dims, 1.0, occlusion, 5, "injection")[0]
        behind[occlusion] = arriving(dims, t, occlusion, 150, "zero")[1] / arriving(dims, 1.0, occlusion, 150, "zero")[1]
        assert head_on[occlusion] == pytest.approx(expected[occlusion], rel=1e-5), occlusion
    print(f"{dims}D one-cell wall t = {t}: head on cell {head_on['cell']:.4f} geometry {head_on['geometry']:.4f}; "
          f"behind it after 150 steps cell {behind['cell']:.4f} geometry {behind['geometry']:.4f}")
    assert behind["geometry"] < 0.6 * behind["cell"]


# ------------------------------------------------------------- plumbing
@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
@pytest.mark.parametrize("boundary", ["dark", "clamp", (0.5,)], ids=["dark", "clamp", "sky"])
def test_the_exact_steady_state_is_where_the_engine_converges(dims, boundary):
    """lpv_steady_state with the geometry volume, ``(I - P)^-1 (b + (I + Q) J)``, against
    the numpy engine iterated to convergence in float64 (from dark, lit faces' D included);
    it is not the cell rule's."""
    scene = random_scene(dims, 1)
    t = scene.transmittance.copy()
    t.flat[0] = 0.5  # a lossy cell even in a clamp box
    scene = scene.replace(transmittance=t)
    rng = np.random.default_rng(4)
    d = np.where(rng.random(scene.shape + (1, dims)) < 0.2, rng.uniform(-1, 1, scene.shape + (1, dims)), 0.0)
    engine = numpy_engine(scene, "geometry", "float64", boundary)
    engine.set_directional(d)
    engine.step(700)
    exact = lpv_steady_state(scene, engine.config, d)
    worst = np.abs(engine.read_coefficients() - np.moveaxis(exact, (0, 1), (-2, -1))).max() / np.abs(exact).max()
    assert worst < 1e-13
    cell = lpv_steady_state(scene, LpvConfig(dims, 1, boundary=boundary, precision="float64"), d)
    assert np.abs(cell - exact).max() > 1e-3 * np.abs(exact).max()


def test_a_simulation_takes_the_occlusion_from_its_model():
    """``Simulation(model=LpvModel(occlusion="geometry"))``: its config, its summary and
    describe(), its steady light (the model's exact one), a bad rule refused in one line."""
    scene = walled_scene(2)
    sim = Simulation(scene, model=LpvModel(occlusion="geometry"), precision="float64")
    assert sim.config.occlusion == "geometry" and Simulation(scene, model="lpv").config.occlusion == "cell"
    assert repr(LpvModel(occlusion="geometry")) == "LpvModel(occlusion='geometry')"
    assert repr(LpvModel(faces="exact", occlusion="geometry")) == "LpvModel(faces='exact', occlusion='geometry')"
    assert "geometry occlusion" in sim.summary() and "occlusion" not in Simulation(scene, model="lpv").summary()
    assert sim.config.describe() == "lpv dark float64 geometry occlusion"
    sim.run_to(1e-12, max_iterations=3000)
    steady = sim.variant.steady_light(scene)
    assert np.abs(sim.light - steady).max() < 1e-9 * steady.max()
    assert np.abs(LpvModel().steady_light(scene) - steady).max() > 1e-3 * steady.max()
    with pytest.raises(FlowlightError, match="^occlusion: 'voxels' is not one of cell, geometry") as info:
        LpvModel(occlusion="voxels")
    assert "\n" not in str(info.value)
    with pytest.raises(FlowlightError, match="^coefficients: only the lpv model has them"):
        Simulation(scene).set_coefficients(sim.coefficients)


@pytest.mark.parametrize("dims", [2, 3], ids=["2d", "3d"])
def test_the_host_frame_accumulates_from_j_and_rebuilds_phi_when_objects_move(dims):
    """DynamicSimulation(scheme="accumulate") on the host path under the geometry volume:
    each frame is J and its N propagation steps, V = J then N iterations (naive_lpv's, from
    the frame's own J and T, bit for bit), the second frame with an object moved in (the
    geometry volume rebuilt from the new T); ``frame(0)`` leaves V = J. A carried frame
    is N more steps of the same rule from the last."""
    n, steps = (8, 3) if dims == 2 else (6, 2)
    scene = room(dims, n=n)
    lights = lights_for(dims, n=n)
    sim = Simulation(scene, model=LpvModel(occlusion="geometry"))
    dyn = DynamicSimulation(sim, lights, scheme="accumulate", path="host")
    moved = [Box((1.0, 1.0, 1.0)[:dims], (3.0, 2.0, 3.0)[:dims], opacity=0.5)]
    for objects in ([], moved):
        dyn.frame(steps, objects=objects)
        t = dyn.transmittance()
        expected = naive_lpv.run(t, dyn.emission(), steps, "dark", d=dyn.directional(), occlusion="geometry",
                                 start="injection")
        assert np.array_equal(naive_lpv.injection(dyn.emission(), dyn.directional()), dyn.injection())
        assert_same_light(sim.coefficients, expected, context=f"{dims}D accumulated, objects {objects}")
    assert not np.array_equal(t, scene.transmittance)
    assert sim.iterations == 2 * steps
    dyn.frame(0)
    assert_same_light(sim.coefficients, dyn.injection())
    carried = DynamicSimulation(Simulation(scene, model=LpvModel(occlusion="geometry")), lights, moved, path="host")
    carried.frame(steps)
    before = carried.sim.coefficients
    carried.frame(1)
    phi = naive_lpv.face_passes(carried.transmittance())
    j = naive_lpv.injection(carried.emission(), carried.directional())
    assert_same_light(carried.sim.coefficients, naive_lpv.iterate(carried.transmittance(), j, before, "dark", phi=phi))


def test_the_study_measures_the_leak_through_thin_walls():
    """flowlight.study.lpv_geometry at a small size: a solid one-cell wall passes nothing
    under either rule (nor physically); a fractional one leaks less under the geometry
    volume than under the cell rule, and both less than the physical light."""
    from flowlight.study.lpv_geometry import WALLS, thin_walls

    rows = thin_walls(2, 12)
    assert sorted(rows) == sorted(f"{t:g}" for t in WALLS)
    assert all(row["leak"] == 0 for row in rows["0"].values())
    for t in ("0.25", "0.5"):
        leak = {name: row["leak"] for name, row in rows[t].items()}
        assert 0 < leak["lpv geometry"] < 0.6 * leak["lpv cell"] < leak["physical"], (t, leak)
        assert 0 < rows[t]["lpv geometry"]["l2"] < 1


def test_the_memory_check_counts_the_geometry_volume(monkeypatch):
    """A grid that fits under the cell rule but not with Phi, J's halo and the scratch
    (lpv_bytes(..., geometry=True)) is refused in one line before anything is allocated."""
    import flowlight.model.limits as limits
    from flowlight.model.errors import ResourceLimitError
    from flowlight.model.lpv import lpv_bytes

    scene = walled_scene(3)
    cell, geometry = (lpv_bytes(scene.shape, 1, 4, False, g) for g in (False, True))
    assert geometry > cell
    monkeypatch.setattr(limits, "available_memory", lambda: (cell + geometry) // 2)
    Simulation(scene, model="lpv").release()
    with pytest.raises(ResourceLimitError, match="^an lpv volume of 4x5x6 cells") as info:
        Simulation(scene, model=LpvModel(occlusion="geometry"))
    assert "\n" not in str(info.value)
