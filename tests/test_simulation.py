"""The simulation API: edits that keep the light flowing, refused edits, reset."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import assert_same_light
from flowlight import FlowlightError, NotConvergentError, Scene, Simulation, builtin_scene, get_backend
from flowlight.backends.base import changed_fields


def test_edits_keep_the_light_flowing():
    scene = builtin_scene("room")
    sim = Simulation(scene)
    sim.step(200)
    before = sim.light
    t = scene.transmittance.copy()
    t[28:35, 48] = 0.0  # close the door
    sim.edit(transmittance=t)
    assert sim.iterations == 200
    assert_same_light(sim.light, before)  # the edit itself changes no light
    sim.step(1)
    # one step later, the same as a reference that made the same edit at the same time
    ref = get_backend("numpy")(scene, sim.config)
    ref.step(200)
    ref.update_scene(sim.scene)
    ref.step(1)
    assert_same_light(sim.light, ref.read_light())


def test_closing_the_door_darkens_the_far_room():
    scene = builtin_scene("room")
    open_door = Simulation(scene)
    open_door.step(3000)
    t = scene.transmittance.copy()
    t[28:35, 48] = 0.0
    closed = Simulation(scene)
    closed.step(1500)
    closed.edit(transmittance=t)
    closed.step(1500)
    far = (slice(1, -1), slice(49, -1))
    assert open_door.light[far].max() > 0
    # what had flowed in before the door closed decays (slowly: the room's slowest mode)
    assert closed.light[far].max() < 1e-2 * open_door.light[far].max()


def test_refused_edit_leaves_the_simulation_as_it_was():
    scene = builtin_scene("room")
    sim = Simulation(scene, boundary="clamp")
    sim.step(50)
    light, config, current = sim.light, sim.config, sim.scene
    bad = scene.transmittance.copy()
    bad[3, 3] = np.nan
    with pytest.raises(FlowlightError, match=r"transmittance: NaN at cell \(y=3, x=3\)"):
        sim.edit(transmittance=bad)
    with pytest.raises(NotConvergentError):
        sim.edit(transmittance=np.ones(scene.shape, np.float32))  # no walls in a clamp box
    with pytest.raises(FlowlightError, match="keeps the grid"):
        sim.set_scene(builtin_scene("maze"))
    assert sim.scene is current and sim.config == config and sim.iterations == 50
    assert_same_light(sim.light, light)
    sim.step(1)  # and it still runs exactly as before
    ref = get_backend("numpy")(scene, config)
    ref.step(51)
    assert_same_light(sim.light, ref.read_light())


def test_edit_reports_only_changed_fields():
    scene = builtin_scene("room")
    t = scene.transmittance.copy()
    t[5, 5] = 0.5
    assert changed_fields(scene, scene.replace(transmittance=t)) == {"transmittance"}
    assert changed_fields(scene, scene.as_dense()) == {"emission"}
    assert changed_fields(scene, scene) == set()


def test_moving_a_light():
    scene = builtin_scene("room")
    sim = Simulation(scene)
    sim.step(100)
    cells, colours = scene.emitter_cells.copy(), scene.emitter_colours
    cells[:, 1] += 60  # into the right room
    sim.edit(emitter_cells=cells, emitter_colours=colours)
    sim.step(400)
    assert sim.light[10, 80].max() > sim.light[10, 18].max() * 0.5


def test_reset_goes_back_to_dark():
    scene = builtin_scene("cornell")
    sim = Simulation(scene)
    sim.step(10)
    sim.reset()
    # Simulation.residual is 0 whenever iterations == 0, whatever the buffers hold: the
    # contract's "a reset sets both buffers" is checked on the buffers themselves
    assert sim.iterations == 0 and sim.light.max() == 0
    assert sim.backend.read_previous().max() == 0 and sim.backend.residual() == 0
    sim.step(1)  # and the next step is the first step from dark
    fresh = get_backend("numpy")(scene, sim.config)
    fresh.step(1)
    assert_same_light(sim.backend.read_previous(), fresh.read_previous())
    assert_same_light(sim.light, fresh.read_light())


def test_unknown_backend_and_wrong_scene_type():
    with pytest.raises(FlowlightError, match="backend: 'cuda' is not one of numpy, opencl, gl"):
        Simulation(builtin_scene("room"), backend="cuda")
    with pytest.raises(FlowlightError, match="expected a flowlight.Scene"):
        Simulation(np.ones((3, 3)))


MISSING_PACKAGE = """
import sys
sys.modules["moderngl"] = None  # importing it fails as it does where it is not installed
from flowlight import backends
from flowlight.model.errors import BackendUnavailableError
try:
    backends.get_backend("gl")
except BackendUnavailableError as exc:
    print(exc)
print(backends.available("flow"))
"""


def test_registry_says_a_backend_is_unavailable_when_its_package_is_missing():
    """In a fresh interpreter where moderngl cannot be imported (the registry of this
    one has gl in it already)."""
    done = subprocess.run([sys.executable, "-c", MISSING_PACKAGE], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["backend: 'gl' needs the Python package 'moderngl', which is not installed",
                                        "[('flow', 'numpy'), ('flow', 'opencl')]"], done.stdout


def _count_reads(backend, monkeypatch) -> list:
    """The reads of ``backend``'s light (either buffer) from now on, one entry each."""
    reads = []
    for name in ("read_light", "read_previous"):
        method = getattr(backend, name)

        def counted(method=method, name=name):
            reads.append(name)
            return method()

        monkeypatch.setattr(backend, name, counted)
    return reads


@pytest.mark.parametrize("backend", ["numpy", "opencl", "gl"])
def test_an_edit_reads_no_light_back(backend, monkeypatch):
    from flowlight.solve.simulation import _EDITS_KEPT

    scene = builtin_scene("room")
    sim = Simulation(scene, backend=backend)
    ref = get_backend("numpy")(scene, sim.config)
    reads = _count_reads(sim.backend, monkeypatch)
    t = scene.transmittance.copy()
    for k in range(_EDITS_KEPT):  # each edit after some steps: each one kept for a replay
        sim.step(20)
        ref.step(20)
        t[28 + k % 7, 48] = 0.0 if k % 2 == 0 else 1.0  # the door, shut and opened a bit at a time
        sim.edit(transmittance=t)
        ref.update_scene(sim.scene)
    assert reads == []  # the light stayed on the backend, across every scene change
    sim.step(20)
    ref.step(20)
    t[30, 48] = 0.5
    sim.edit(transmittance=t)  # one edit too many to keep: it reads the light for a checkpoint
    ref.update_scene(sim.scene)
    assert reads == ["read_light"]
    sim.step(7)
    ref.step(7)
    assert_same_light(sim.light, ref.read_light())  # bit for bit, as if each edit had read it


@pytest.mark.parametrize("backend", ["numpy", "opencl", "gl"])
def test_an_overflow_after_an_edit_is_replayed_under_each_scene(backend):
    from flowlight.model.errors import LightOverflowError

    t = np.ones((9, 17), np.float32)
    t[:, 8] = 0.0
    faint = np.zeros((9, 17, 1), np.float32)
    faint[4, 2] = faint[4, 14] = 1.0
    scene = Scene(transmittance=t, emission=faint)
    sim = Simulation(scene, backend=backend)
    sim.step(5)
    bright = faint.copy()
    bright[4, 2] = 3e38  # E, then E + T * (E / 4) ... overflows float32 at the third step
    sim.edit(emission=bright)  # no light read back: the overflow comes later
    sim.step(10)
    with pytest.raises(LightOverflowError, match=r"at iteration 8: 1 cell\(s\) became Inf, the first at cell \(y=4, x=2\)") as info:
        sim.checkpoint()
    assert info.value.iteration == 8  # 5 steps of the faint scene and 3 of the bright one, not 3 of the bright
    assert sim.iterations == 7 and sim.backend.scene is sim.scene and sim.scene.emission[4, 2, 0] == np.float32(3e38)
    ref = get_backend("numpy")(scene, sim.config)
    ref.step(5)
    ref.update_scene(sim.scene)
    ref.step(2)
    assert_same_light(sim.light, ref.read_light())


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # K1 * D overflows on purpose
def test_an_lpv_overflow_is_replayed_under_each_directional_injection():
    """The lpv model's directional injection is an edit too: an overflow found after
    set_directional is replayed with the injection each iteration had (its first
    iteration found, not the first after the checkpoint; the coefficients' overflow, which
    comes before their mean's), and the simulation is kept at the iteration before it
    with its coefficients, not only their mean."""
    from flowlight.model.errors import LightOverflowError

    t = np.ones((9, 17), np.float32)
    t[:, 8] = 0.0
    faint = np.zeros((9, 17, 1), np.float32)
    faint[4, 2] = 1.0
    scene = Scene(transmittance=t, emission=faint)
    sim = Simulation(scene, model="lpv")
    sim.step(5)
    directional = np.zeros((9, 17, 1, 2))
    directional[4, 2, 0, 1] = 3e38
    sim.set_directional(directional)  # no light read back: the overflow comes later
    sim.step(10)
    with pytest.raises(LightOverflowError) as info:
        sim.checkpoint()
    ref = Simulation(scene, model="lpv")
    ref.step(5)
    ref.set_directional(directional)
    found = None
    for _ in range(10):
        ref.backend.step(1)
        if not np.isfinite(ref.backend.read_coefficients()).all():  # the lpv's state, not only its mean
            found = ref.backend.iterations
            break
    assert found is not None and found > 5, "the injection overflows after it came, not before"
    assert info.value.iteration == found and sim.iterations == found - 1
    keep = Simulation(scene, model="lpv")
    keep.step(5)
    keep.set_directional(directional)
    keep.backend.step(found - 1 - 5)
    assert np.array_equal(sim.coefficients, keep.backend.read_coefficients()), "the coefficients, not an isotropic guess"


def test_one_registry_keyed_by_model_and_engine():
    """The flow's and the lpv's engines live in one registry, ``(model, engine)``; each
    model is one object that picks its own engines and refuses another model's."""
    from flowlight import backends
    from flowlight.backends.lpv.base import LpvBackend
    from flowlight.backends.models import MODELS, get_model

    assert set(MODELS) == {"flow", "lpv"}
    pairs = backends.available()
    assert ("flow", "numpy") in pairs and ("lpv", "numpy") in pairs
    lpv_numpy = backends.get_backend("numpy", model="lpv")
    assert issubclass(lpv_numpy, LpvBackend) and lpv_numpy is not backends.get_backend("numpy")
    assert get_model("lpv").available() == [name for model, name in pairs if model == "lpv"]
    scene = builtin_scene("room")
    assert Simulation(scene, backend=lpv_numpy, model="lpv").variant is get_model("lpv")
    with pytest.raises(FlowlightError, match="is not a backend name .* or a Backend class"):
        Simulation(scene, backend=lpv_numpy)  # an lpv engine for the flow
    with pytest.raises(FlowlightError, match="model: 'radiosity' is not one of flow, lpv"):
        Simulation(scene, model="radiosity")


def test_a_simulation_is_what_the_light_layer_needs():
    """:class:`flowlight.light.protocol.SimulationLike` lists what the light layer uses
    of a simulation; a Simulation of either model has every member, and the light
    layer's modules use no other (no ``sim.backend``)."""
    import re
    from pathlib import Path

    from flowlight.light import protocol

    needed = protocol.members()
    assert {"scene", "config", "variant", "model", "light", "step", "resident_frame", "finish"} <= needed
    scene = builtin_scene("room")
    for model in ("flow", "lpv"):
        with Simulation(scene, model=model) as sim:
            assert all(hasattr(type(sim), name) or name in vars(sim) for name in needed), needed
            assert sim.no_resident_frame() and sim.resident_frame() is None  # numpy: the host's frame
    light = Path(protocol.__file__).parent
    used = {m for path in light.glob("*.py") for m in re.findall(r"\bsim\.(\w+)", path.read_text(encoding="utf-8"))}
    assert used <= needed, f"the light layer uses {sorted(used - needed)} of a simulation beyond its protocol"
