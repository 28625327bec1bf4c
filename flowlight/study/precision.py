"""The precision section: the room run to an estimated 1e-6 in float64, float32 and
float16 storage (iterations, how it stopped, the true error left), the time per
iteration of each storage on each backend, float16 with stochastic rounding as a remedy,
and where float16 stalls.

A backend that cannot run a precision here (not installed, no device, float64 on GL) is
not timed; the figures and the Markdown say which and why.
"""

from __future__ import annotations

import numpy as np

from flowlight.io.builtins import room
from flowlight.model.scene import Scene
from flowlight.model.steady import steady_state
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import convergence_error
from flowlight.study.scenes import Profile
from flowlight.study.timing import time_where_available

PRECISIONS = ("float64", "float32", "float16")
TIMED_BACKENDS = ("numpy", "opencl", "gl")


def _stochastic_float16(scene: Scene, iterations: int, seed: int = 1):
    """float16 storage with stochastic rounding (a study remedy, not the contract's
    rounding): each stored value rounds up with probability equal to its distance past
    the half value below, so small updates survive on average."""
    rng = np.random.default_rng(seed)
    sim = Simulation(scene)
    for _ in range(iterations):
        sim.step(1)
        light = sim.light.astype(np.float32)
        down = light.astype(np.float16)
        down = np.where(down.astype(np.float32) > light, np.nextafter(down, np.float16(-np.inf)), down)
        up = np.nextafter(down, np.float16(np.inf))
        gap = up.astype(np.float32) - down.astype(np.float32)
        p = np.where(gap > 0, (light - down.astype(np.float32)) / np.where(gap > 0, gap, 1), 0)
        stored = np.where(rng.random(light.shape) < p, up, down)
        sim.backend.write_light(np.maximum(stored.astype(np.float32), 0))
    return sim.light


def measure_precision(profile: Profile, log=print) -> dict:
    """Per storage precision: ``iterations``, ``stopped_by``, the true ``error`` left (rel.
    max), ``seconds`` per iteration per backend on the room of edge ``profile.timing``
    (None where not timed) and ``not_timed``: backend -> why it could not run here (also
    sent to ``log``). ``float16-stochastic``: ``iterations`` and ``error`` with stochastic
    rounding; ``float16-where``: float16's worst error in the ``left_room`` and
    ``right_room``."""
    n = profile.sizes[1]
    scene = room(n, n, channels=1)
    exact = steady_state(scene, kernel=4)
    data = {}
    budget = 6 * n * n
    timing_scene = room(profile.timing, profile.timing, channels=1)
    for precision in PRECISIONS:
        sim = Simulation(scene, precision=precision)
        result = sim.run_to(1e-6, budget)
        err = convergence_error(sim.light, exact)
        seconds, not_timed = {}, {}
        for backend in TIMED_BACKENDS:
            seconds[backend], why = time_where_available(timing_scene, backend, precision=precision, **profile.timed)
            if why is not None:
                not_timed[backend] = why
                log(f"study: precision: {backend} not timed at {precision}: {why}")
        data[precision] = dict(iterations=result.iterations, stopped_by=result.stopped_by, error=err.max, seconds=seconds, not_timed=not_timed)
    stall = data["float16"]["iterations"]
    stochastic = _stochastic_float16(scene, min(budget, max(stall * 2, 4 * n)))
    err = convergence_error(stochastic, exact)
    data["float16-stochastic"] = dict(iterations=min(budget, max(stall * 2, 4 * n)), error=err.max)
    # where float16 stalls: the cells whose error is largest
    sim = Simulation(scene, precision="float16")
    sim.run_to(1e-6, budget)
    rel = np.abs(sim.light.astype(np.float64) - exact) / np.abs(exact).max()
    far = float(rel[:, n // 2 :].max())
    near = float(rel[:, : n // 2].max())
    data["float16-where"] = dict(left_room=near, right_room=far)
    return data


def _not_timed_text(data: dict) -> str:
    """One sentence naming each backend that was not timed, at which precisions, and why;
    empty where every backend was timed."""
    missed: dict[tuple[str, str], list[str]] = {}  # (backend, why) -> precisions
    for precision in PRECISIONS:
        for backend, why in data[precision].get("not_timed", {}).items():
            missed.setdefault((backend, why), []).append(precision)
    if not missed:
        return ""
    return "Not timed here (`-` in the table): " + "; ".join(f"{backend} at {', '.join(precisions)} ({why})" for (backend, why), precisions in missed.items()) + "."


def markdown_precision(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_precision`'s figures."""
    n = profile.sizes[1]
    budget = 6 * n * n
    rows = []
    for precision in PRECISIONS:
        case = data[precision]
        rows.append([precision, case["iterations"], case["stopped_by"], num(case["error"])] + [num(None if v is None else v * 1e3) for v in case["seconds"].values()])
    stochastic = data["float16-stochastic"]
    rows.append(["float16, stochastic rounding", stochastic["iterations"], "iterations", num(stochastic["error"]), "(host loop)", "-", "-"])
    where = data["float16-where"]
    not_timed = _not_timed_text(data)
    return "\n".join(
        [
            "## Precision",
            "",
            f"Room {n}^2, kernel 4, run to an estimated 1e-6 (or a stall, or {budget} "
            "iterations). float16 storage stalls where updates fall below half a unit in "
            "the last place: the simulator reports `stalled`, never `tolerance`. Stochastic "
            "rounding (a study remedy) keeps small updates alive on average.",
            "",
            md_table(["storage", "iterations", "stopped by", "error left (rel. max)"] + [f"ms / iteration {b} ({profile.timing}^2)" for b in TIMED_BACKENDS], rows),
            "",
        ]
        + ([not_timed, ""] if not_timed else [])
        + [
            f"Where float16 stalls: the worst relative error is {num(where['left_room'])} in the lit left room "
            f"and {num(where['right_room'])} in the dim right room, behind the door.",
            "",
        ]
    )
