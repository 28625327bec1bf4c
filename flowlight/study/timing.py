"""How long and how many: seconds per iteration on a backend (best of a few batches), the
same where the backend may not run here (with the reason it cannot), and the iterations
the plain iteration needs to reach a true error.

The errors are :mod:`flowlight.study.measures`'s.
"""

from __future__ import annotations

import math
import time

import numpy as np

from flowlight.backends import get_backend
from flowlight.model.errors import BackendUnavailableError
from flowlight.model.scene import Scene
from flowlight.solve.simulation import Simulation
from flowlight.study.measures import convergence_error


def time_per_iteration(scene: Scene, backend="numpy", options=None, repeats: int = 3, batch: int = 2_000_000,
                       **settings) -> float:
    """Seconds per iteration, the best of ``repeats`` timed batches of about ``batch``
    cell updates each, after a warm-up."""
    sim = Simulation(scene, backend=backend, options=options, **settings)
    try:
        sim.step(2)
        sim.light
        n = max(2, int(batch // max(1, scene.cells)))
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            sim.step(n)
            sim.light  # waits for the device
            best = min(best, (time.perf_counter() - start) / n)
        return best
    finally:
        sim.release()


def time_where_available(scene: Scene, backend: str, **settings) -> tuple[float | None, str | None]:
    """``(seconds per iteration, None)``, or ``(None, why)`` where ``backend`` cannot run
    ``settings`` here: its Python package is missing, or it raises
    :class:`BackendUnavailableError` (no device or context, a precision it does not offer).
    Any other error is a fault, and propagates."""
    try:
        get_backend(backend)
        return time_per_iteration(scene, backend=backend, **settings), None
    except BackendUnavailableError as exc:
        return None, str(exc)


def iterations_to(scene: Scene, exact: np.ndarray, targets, max_iterations: int, chunk: int, **settings):
    """For each target, the first iteration (to within ``chunk``) where the true
    relative max error is at or below it; with the residual and the estimate there,
    and the true error when the raw residual first fell below each target.

    Returns ``(found, residual_stop, curve)``: target -> dict(iterations, residual,
    estimate); target -> true error; and (iterations, true error, residual, estimate)
    at every check."""
    sim = Simulation(scene, **settings)
    found: dict[float, dict] = {}
    residual_stop: dict[float, float] = {}
    curve = []
    pending = sorted(targets, reverse=True)
    while pending and sim.iterations < max_iterations:
        sim.step(chunk)
        sim.measure()
        err = convergence_error(sim.light, exact).max
        residual = sim.residual
        estimate = sim.estimated_error
        curve.append((sim.iterations, err, residual, estimate))
        for target in list(targets):
            if target not in residual_stop and residual <= target:
                residual_stop[target] = err
        while pending and err <= pending[0]:
            found[pending.pop(0)] = dict(iterations=sim.iterations, residual=residual, estimate=estimate)
    return found, residual_stop, curve
