"""The resolution section: the same room at several resolutions; the time per iteration,
the iterations and seconds to a true error of 1e-3, and the model error against physical
light (up to scale) that the resolution buys.
"""

from __future__ import annotations

from flowlight.io.builtins import room
from flowlight.light.physical import fluence
from flowlight.model.steady import steady_state
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import model_error, model_mask
from flowlight.study.scenes import Profile
from flowlight.study.timing import time_per_iteration

MODEL_ERROR_UP_TO = 128  # the physical fluence is slow beyond this edge


def measure_resolution(profile: Profile, iterations: dict) -> dict:
    """Room edge -> ``seconds`` per iteration (numpy), ``iterations`` to 1e-3 (taken from
    ``iterations``, the iterations section's figures as :func:`measure_iterations
    <flowlight.study.iterations.measure_iterations>` returned them), and the model error
    (``model_l2``, ``model_max``; None beyond :data:`MODEL_ERROR_UP_TO`)."""
    data = {}
    for n in profile.sizes:
        scene = room(n, n, channels=1)
        exact = steady_state(scene, kernel=4)
        seconds = time_per_iteration(scene, **profile.timed)
        its = iterations["per_size"][n]["found"].get("0.001", {}).get("iterations")
        model = None
        if n <= MODEL_ERROR_UP_TO:
            physical = fluence(scene, source_samples=2 if n < 64 else 1)
            model = model_error(exact, physical, model_mask(scene))[0]
        data[n] = dict(seconds=seconds, iterations=its, model_l2=None if model is None else model.l2, model_max=None if model is None else model.max)
    return data


def markdown_resolution(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_resolution`'s figures."""
    rows = []
    for n, case in data.items():
        seconds, its = case["seconds"], case["iterations"]
        rows.append([f"{n}^2", num(seconds * 1e3), its or "-", num(seconds * its if its else None), num(case["model_l2"]), num(case["model_max"])])
    return "\n".join(
        [
            "## Resolution",
            "",
            "The same room at several resolutions (same layout, same total light power). "
            "Cost per iteration grows with the cells, iterations with N^2, so time to a "
            "given convergence error grows about as N^4; the model error against physical "
            "light (up to scale, computed for N <= 128) is what the resolution buys.",
            "",
            md_table(["room", "ms / iteration", "iterations to 1e-3", "seconds to 1e-3", "model error L2", "model error max"], rows),
            "",
        ]
    )
