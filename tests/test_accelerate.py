"""Multigrid cycles around a backend's own iteration reach the same fixed point, sooner."""

from __future__ import annotations

import numpy as np
import pytest

from flowlight import Simulation, builtin_scene, steady_state
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.io.builtins import room
from flowlight.study.measures import convergence_error
from scenes_for_tests import random_scene

CASES = {
    "room-128": (lambda: room(128, 128, channels=1), dict()),
    "room-k8-sky-sw": (lambda: room(64, 64), dict(kernel=8, boundary="sky:0.1", self_weight=0.2)),
    "cornell": (lambda: builtin_scene("cornell"), dict()),
    "random-3d-axis-clamp": (
        lambda: random_scene(np.random.default_rng(9), (18, 17, 20), channels=1, axis=True),
        dict(kernel=26, boundary="clamp"),
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_multigrid_reaches_the_steady_state_to_tolerance(name):
    make, settings = CASES[name]
    scene = make()
    sim = Simulation(scene, **settings)
    result = multigrid_run_to(sim, tolerance=1e-3)
    assert result.stopped_by == "tolerance"
    exact = steady_state(scene, sim.config)
    assert convergence_error(sim.light, exact).max <= 1e-3
    if name == "room-128":
        plain = Simulation(scene, **settings).run_to(1e-3)
        assert result.iterations * 50 < plain.iterations  # far fewer iterations
