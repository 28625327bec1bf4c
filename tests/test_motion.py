"""The motion section's measure (flowlight.study.motion): a still light's lag follows the
measured contraction, the driver changes nothing of a frame, the model error in motion
and the 60 fps answer. The section's figures from the quick study: tests/test_study.py."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight.light.dynamic import DynamicSimulation
from flowlight.model.errors import FlowlightError
from flowlight.solve.simulation import Simulation
from flowlight.study.motion import compared_cells, model_errors, moving_light_cornell, run_frames
from flowlight.study.motion_report import budget_answer, markdown_motion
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


def test_the_model_error_fits_one_scale_to_the_steady_states_and_measures_each_frame_against_the_brightest():
    """model_errors: the flow's arbitrary units go by the one scale fitted to the steady
    states (here 2), so a frame at its steady state has no error at rest and its lag
    alone in motion; a dark frame (a light switched off) is measured against the
    brightest reference, not its own zero."""
    reference = np.array([2.0, 4.0, 6.0])
    exact = reference / 2
    lit = (0, exact * 0.9, exact, reference)
    dark = (1, np.full(3, 0.3), np.zeros(3), np.zeros(3))
    lit_error, dark_error = model_errors([lit, dark])
    assert lit_error["rest"] == dict(max=0.0, l2=0.0)
    assert lit_error["motion"]["max"] == pytest.approx(0.1)  # |2 * 0.9 * 3 - 6| / 6
    assert lit_error["motion"]["l2"] == pytest.approx(0.1)
    assert dark_error["motion"]["max"] == pytest.approx(0.6 / 6) and dark_error["rest"]["max"] == 0.0
    assert model_errors([]) == []


def test_the_compared_cells_leave_out_walls_the_cells_beside_them_and_emitters():
    still = moving_light_cornell(12, 1, 0.0)
    t = still.scene.transmittance
    cells = compared_cells(t, still.scene)
    assert cells.any() and not (cells & (t <= 0)).any()
    solid = np.argwhere(t <= 0)
    for z, y, x in solid[:: max(1, len(solid) // 50)]:
        for axis in range(3):
            for step in (-1, 1):
                near = [z, y, x]
                near[axis] += step
                if all(0 <= c < n for c, n in zip(near, t.shape)):
                    assert not cells[tuple(near)]
    emission = np.zeros(t.shape + (still.scene.channels,), np.float32)
    first = tuple(np.argwhere(cells)[0])
    emission[first] = 1.0
    lit = compared_cells(t, still.scene.replace(emission=emission))
    assert lit.sum() == cells.sum() - 1 and not lit[first]


def test_the_60_fps_answer_is_each_engines_lowest_error_whose_frame_fits():
    points = [dict(engine="a", ms=10.0, error=0.3, method="a1"), dict(engine="a", ms=16.0, error=0.1, method="a2"),
              dict(engine="a", ms=30.0, error=0.01, method="a3"), dict(engine="b", ms=20.0, error=0.2, method="b1"),
              dict(engine="b", ms=25.0, error=0.1, method="b2")]
    answers = {engine: (best, fastest) for engine, best, fastest in budget_answer(points, 1e3 / 60)}
    assert answers["a"][0]["method"] == "a2"
    assert answers["b"][0] is None and answers["b"][1]["method"] == "b1"


def test_motion_figures_of_an_older_study_are_refused_in_one_line():
    with pytest.raises(FlowlightError, match=r"^results.json: motion has no runs, large, budget_ms .*--section motion"):
        markdown_motion(dict(scene="s", frames=2, lag=[], speed=[], scripts=[], lpv=[], not_run={}), QUICK)
