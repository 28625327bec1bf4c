"""The second model beside the flow, what it costs: iterations to converge on the rooms,
time per iteration on every backend, memory per cell, and both models on one Pareto
front of time against the error to the physical reference.

The flow is the face-neighbour kernel (4 in 2D, 6 in 3D), float32, as the lpv is.
"""

from __future__ import annotations

import time
from pathlib import Path

from flowlight.backends import backend_names
from flowlight.io.builtins import cornell, room
from flowlight.light.physical import fluence
from flowlight.model.limits import simulation_bytes
from flowlight.model.lpv import lpv_bytes
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.lpv_models import FACE_KERNEL, MODELS, steady
from flowlight.study.measures import fit_power, model_error, model_mask
from flowlight.study.pareto import front_chart, pareto_front
from flowlight.study.scenes import Profile, shadow_scene
from flowlight.study.timing import iterations_to, time_per_iteration, time_where_available

LARGEST_ITERATION_ROOM = 128  # the lpv's exact steady state is a direct solve of 3 N^2 unknowns


def _iteration_sizes(profile: Profile):
    return [n for n in profile.sizes if n <= LARGEST_ITERATION_ROOM]


def _timing_scenes(profile: Profile):
    """(label, scene): the 2D room of the backends section and a 3D Cornell box."""
    n3 = max(12, profile.shadow3d)
    return [(f"room {profile.timing}^2, 1 channel", room(profile.timing, profile.timing, channels=1)), (f"Cornell box {n3}^3, 3 channels", cornell(n3))]


def measure_lpv_cost(profile: Profile, log=print) -> dict:
    """``iterations``: room edge -> model -> target -> iterations to that true error (None:
    not within 8 N^2); ``fits``: model -> target -> (exponent, prefactor);
    ``seconds``: scene label -> model -> backend -> seconds per iteration or ``error``;
    ``bytes_per_cell``: ``{d}d-c{C}`` -> model -> bytes; ``pareto``: ``points`` (seconds,
    error, method) and ``front`` on the shadow scene, error the model error L2 against the
    physical fluence."""
    data: dict = {"iterations": {}, "fits": {}, "seconds": {}, "bytes_per_cell": {}}
    sizes = _iteration_sizes(profile)
    for n in sizes:
        scene = room(n, n, channels=1)
        per_model = {}
        for model in MODELS:
            exact = steady(scene, model)
            found, _, _ = iterations_to(scene, exact, profile.targets, max_iterations=8 * n * n, chunk=max(8, n // 4), model=model)
            per_model[model] = {str(t): (found[t]["iterations"] if t in found else None) for t in profile.targets}
        data["iterations"][n] = per_model
    for model in MODELS:
        data["fits"][model] = {}
        for target in profile.targets:
            xs = [n for n in sizes if data["iterations"][n][model][str(target)] is not None]
            if len(xs) >= 2:
                data["fits"][model][str(target)] = fit_power(xs, [data["iterations"][n][model][str(target)] for n in xs])
    for label, scene in _timing_scenes(profile):
        data["seconds"][label] = {}
        for model in MODELS:
            row = {}
            for name in backend_names():
                seconds, why = time_where_available(scene, name, model=model, **profile.timed)
                row[name] = dict(seconds=seconds) if why is None else dict(error=why)
                if why is not None:
                    log(f"study: lpv cost: {model} on {name} not timed: {why}")
            data["seconds"][label][model] = row
    for dims in (2, 3):
        shape = (64,) * dims
        cells = 64**dims
        for channels in (1, 3):
            data["bytes_per_cell"][f"{dims}d-c{channels}"] = dict(
                flow=simulation_bytes(shape, channels, FACE_KERNEL[dims], 4, False) / cells,
                lpv=lpv_bytes(shape, channels, 4, False) / cells,
            )
    data["pareto"] = _pareto(profile)
    return data


def _pareto(profile: Profile) -> dict:
    n = profile.shadow2d
    scene = shadow_scene(n, 2)
    physical = fluence(scene, source_samples=4)
    mask = model_mask(scene)
    points = []
    for model in MODELS:
        seconds = time_per_iteration(scene, model=model, **profile.timed)
        with Simulation(scene, model=model) as sim:
            chunk = max(4, n * n // 96)
            for _ in range(48):
                sim.step(chunk)
                err, _ = model_error(sim.light, physical, mask)
                points.append({"seconds": seconds * sim.iterations, "error": err.l2, "method": f"{model} plain float32", "iterations": sim.iterations})
        start = time.perf_counter()
        exact = steady(scene, model, kernel=4)
        err, _ = model_error(exact, physical, mask)
        points.append({"seconds": time.perf_counter() - start, "error": err.l2, "method": f"{model} direct solve (float64)", "iterations": None})
    return dict(n=n, points=points, front=pareto_front(points))


def markdown_lpv_cost(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_lpv_cost`'s figures."""
    targets = profile.targets
    rows = []
    for n, per_model in data["iterations"].items():
        for model in MODELS:
            rows.append([f"{n}^2", model] + [str(per_model[model][str(t)]) if per_model[model][str(t)] is not None else "-" for t in targets])
    fit_text = "; ".join(
        f"{model}: " + ", ".join(f"{t}: {a:.3g} N^{p:.2f}" for t, (p, a) in fits.items()) for model, fits in data["fits"].items() if fits
    )
    cost_rows, unavailable = [], []
    for label, per_model in data["seconds"].items():
        names = list(next(iter(per_model.values())))
        for name in names:
            cells = [label, name]
            values = {}
            for model in MODELS:
                case = per_model[model][name]
                if "seconds" in case:
                    values[model] = case["seconds"]
                    cells.append(num(case["seconds"] * 1e3))
                else:
                    cells.append("-")
                    unavailable.append(f"{model} on {name} ({case['error']})")
            cells.append(num(values["lpv"] / values["flow"]) if len(values) == 2 else "-")
            cost_rows.append(cells)
    memory_rows = [[key.replace("-c", "D, ").replace("d", "") + " channel(s)", num(v["flow"]), num(v["lpv"]), num(v["lpv"] / v["flow"])] for key, v in data["bytes_per_cell"].items()]
    pareto = data["pareto"]
    front_rows = []
    for run in _runs(pareto["front"]):  # consecutive front points of one method, one row
        first, last = run[0], run[-1]
        its = "-" if first["iterations"] is None else (f"{first['iterations']}" if len(run) == 1 else f"{first['iterations']} .. {last['iterations']}")
        span = (lambda key: num(first[key]) if len(run) == 1 else f"{num(first[key])} .. {num(last[key])}")
        front_rows.append([first["method"], str(len(run)), its, span("seconds"), span("error")])
    best = {model: min(p["error"] for p in pareto["points"] if p["method"].startswith(model)) for model in MODELS}
    return "\n".join(
        [
            "## Two models: what the direction costs",
            "",
            "**Iterations to converge**: the rooms of the iterations section, 1 channel, float32, "
            "numpy; the first iteration (checked every N/4) whose true relative max error "
            "against the model's own exact steady state is at most the target.",
            "",
            md_table(["room", "model"] + [f"iterations to {t:g}" for t in targets], rows),
            "",
            f"Fitted: {fit_text}." if fit_text else "",
            "",
            "**Cost per iteration** on every backend (float32; the same bits on every backend, "
            "for each model, as the cross-backend tests hold them to):",
            "",
            md_table(["scene", "backend", "flow ms / iteration", "lpv ms / iteration", "lpv / flow"], cost_rows),
            "",
        ]
        + (["Not timed here: " + "; ".join(unavailable) + ".", ""] if unavailable else [])
        + [
            "**Memory per cell**, float32, as each simulation holds it (`model.limits.simulation_bytes` for "
            "the flow: the scene, two padded light buffers, two scratch planes, the read-back and the "
            "convergence checks; `model.lpv.lpv_bytes` for the lpv: two padded coefficient buffers, the "
            "injection, T, the read-back and the same checks), "
            "on a 64-cell-a-side grid:",
            "",
            md_table(["grid", "flow bytes / cell", "lpv bytes / cell", "lpv / flow"], memory_rows),
            "",
            f"**Time against error to the physical reference** (the free-standing wall, {pareto['n']}^2): "
            "each model's plain iteration stopped at various counts (seconds: the measured time per "
            "iteration times the count) and its direct solve, against the physical fluence (model "
            "error L2, up to scale). What iterating longer buys stops at the model's own error: "
            f"flow {num(best['flow'])}, lpv {num(best['lpv'])}. The front: the points no other "
            "point beats in both.",
            "",
            md_table(["on the front", "points", "iterations", "seconds", "model error L2"], front_rows),
            "",
            "![Both models: time against error to the physical reference](study/lpv-pareto.png)",
            "",
            "**Where each model wins** (from the figures of this run): " + _verdict(data),
            "",
        ]
    )


def _verdict(data: dict) -> str:
    """The closing note, written from the figures so that it says what this run measured."""
    numpy_ratio = [per_model["lpv"]["numpy"]["seconds"] / per_model["flow"]["numpy"]["seconds"] for per_model in data["seconds"].values() if "seconds" in per_model["lpv"]["numpy"] and "seconds" in per_model["flow"]["numpy"]]
    largest = max(data["iterations"], key=int)
    target = max(data["iterations"][largest]["flow"], key=lambda t: (data["iterations"][largest]["flow"][t] is not None and data["iterations"][largest]["lpv"][t] is not None, -float(t)))
    its_flow, its_lpv = data["iterations"][largest]["flow"][target], data["iterations"][largest]["lpv"][target]
    memory = [v["lpv"] / v["flow"] for v in data["bytes_per_cell"].values()]
    pareto = data["pareto"]
    best = {model: min(p["error"] for p in pareto["points"] if p["method"].startswith(model)) for model in MODELS}
    on_front = {model for p in pareto["front"] for model in MODELS if p["method"].startswith(model)}
    parts = []
    if numpy_ratio:
        parts.append(f"the flow costs less per iteration (the lpv {num(min(numpy_ratio), 2)} to {num(max(numpy_ratio), 2)} times the flow's time on numpy) and per cell (the lpv {num(min(memory), 2)} to {num(max(memory), 2)} times its memory)")
    if its_flow and its_lpv:
        word = "fewer" if its_lpv < its_flow else "more"
        parts.append(f"the lpv needs {word} iterations to converge ({its_lpv} against {its_flow} to {target} on the {largest}^2 room)")
    better = min(best, key=best.get)
    parts.append(f"against physical light beside the wall the {better} is closer once converged (L2 {num(best[better])} against {num(best[[m for m in MODELS if m != better][0]])})")
    parts.append("on the front of time against that error: " + (" and ".join(sorted(on_front)) if on_front else "none"))
    return "; ".join(parts) + ". The previous section says where the light goes in each: shadows, leaks, roundness, fall-off and one bounce."



def _runs(points):
    """``points`` split into runs of consecutive points with the same method."""
    runs = []
    for p in points:
        if runs and runs[-1][-1]["method"] == p["method"]:
            runs[-1].append(p)
        else:
            runs.append([p])
    return runs


def chart_lpv_cost(data: dict, profile: Profile, out: Path) -> None:
    """``out/lpv-pareto.png``: every point of both models, time against the error to the
    physical reference, the front dashed."""
    pareto = data["pareto"]
    front_chart(pareto, "model error L2 against physical light", f"Free-standing wall {pareto['n']}^2: flow and lpv, Pareto front dashed",
                out / "lpv-pareto.png")
