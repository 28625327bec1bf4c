"""The motion section's measure (flowlight.study.motion): a still light's lag follows the
measured contraction, the driver changes nothing of a frame, and the section's figures."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight.light.dynamic import DynamicSimulation
from flowlight.solve.simulation import Simulation
from flowlight.study.motion import markdown_motion, measure_motion, moving_light_cornell, run_frames
from flowlight.study.scenes import QUICK


def test_a_still_lights_lag_falls_as_the_stop_rules_contraction_predicts():
    """From dark, one iteration a frame, a light that does not move: after k iterations
    the lag (L2) is C rho^k within a factor 0.75 to 1 for k = 8 to 32, rho the stop
    rule's estimate (Simulation.contraction after run_to) on the lit frame's emission.
    Never above it: the stop rule keeps the largest of its last estimates, an upper bound
    on the decay; the faster modes make up the rest early on."""
    still = moving_light_cornell(12, 32, 0.0)
    run = run_frames(Simulation(still.scene, kernel=6), still, 1, warm=True)
    with DynamicSimulation(Simulation(still.scene, kernel=6), lights=still.frames[0][0]) as dyn:
        dyn.frame(0)
        lit = still.scene.replace(emission=dyn.emission())
    stop = Simulation(lit, kernel=6)
    stop.run_to(1e-6)
    rho = stop.contraction
    assert 0.9 < rho < 1, rho
    k = np.arange(1, 33)
    lag = np.array(run["l2"])
    predicted = lag[7] / rho**8 * rho**k
    ratio = lag[7:] / predicted[7:]
    assert ratio.max() <= 1 + 1e-9 and ratio.min() >= 0.75, ratio


@pytest.mark.parametrize("engine", ["numpy", "opencl"])
def test_a_light_that_does_not_move_gives_the_same_frames_through_the_motion_driver(engine):
    """v = 0 through run_frames against plain DynamicSimulation.frame calls: the same
    total light every frame, bit for bit (the host frame on numpy, the device's on OpenCL)."""
    still = moving_light_cornell(12, 4, 0.0)
    driven = run_frames(Simulation(still.scene, backend=engine, kernel=6), still, 3, keep=True)
    plain = []
    with DynamicSimulation(Simulation(still.scene, backend=engine, kernel=6), lights=still.frames[0][0]) as dyn:
        assert dyn.path == driven["path"] == ("host" if engine == "numpy" else "device")
        for lights, objects in still.frames:
            dyn.frame(3, lights=lights, objects=objects)
            plain.append(dyn.total_light())
    assert len(driven["totals"]) == len(plain) == 4
    for a, b in zip(driven["totals"], plain):
        assert np.array_equal(a, b)
    assert driven["max"][0] > driven["max"][-1] > 0  # the frames do differ: the light settles


def test_the_motion_sections_figures_and_markdown():
    """The quick profile's section on two frames: warm lags less than dark at 32
    iterations a frame, more iterations lag less, every engine that runs here has rows,
    the rooms' model error in motion is above its model error at rest, and the Markdown
    has every table."""
    data = measure_motion(QUICK.__class__(**{**QUICK.__dict__, "motion_frames": 2}))
    rows = {(r["engine"], r["warm"], r["iterations"]): r for r in data["lag"]}
    assert {e for e, _, _ in rows} >= {"numpy"}
    for engine in {e for e, _, _ in rows}:
        assert rows[engine, True, 32]["max"] < rows[engine, True, 1]["max"]
        assert rows[engine, True, 32]["l2"] <= rows[engine, False, 32]["l2"]
        assert rows[engine, True, 1]["ms"] > 0
    assert {r["script"] for r in data["scripts"]} == {"rooms", "sphere", "switch"}
    assert data["lpv"] and all(np.isfinite(r["max"]) for r in data["lpv"])
    (rooms,) = [r for r in data["scripts"] if r["script"] == "rooms"]
    assert 0 < rooms["model_rest_l2"] < rooms["model_motion_l2"] < 1  # the lag adds to the model's own error
    text = markdown_motion(data, QUICK)
    assert text.startswith("## Light in motion") and sum(line.startswith("| --- |") for line in text.splitlines()) == 5
