"""The Pareto section: ways to spend time on the room (plain iteration stopped at various
counts per precision and kernel, multigrid to several tolerances, the direct solve), the
convergence error each leaves, and the front of those no other beats in both, as a table
and a chart.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from flowlight.io.builtins import room
from flowlight.model.steady import steady_state
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num, write_chart_png
from flowlight.study.measures import convergence_error
from flowlight.study.scenes import Profile
from flowlight.study.timing import time_per_iteration


def measure_pareto(profile: Profile) -> dict:
    """``points``: every (``seconds``, ``error``, ``method``) measured on the room of edge
    ``profile.curve``; ``front``: the points no other point beats in both, by time."""
    n = profile.curve
    scene = room(n, n, channels=1)
    exact = steady_state(scene, kernel=4)
    points = []
    for precision in ("float32", "float16", "float64"):
        seconds = time_per_iteration(scene, precision=precision, **profile.timed)
        sim = Simulation(scene, precision=precision)
        chunk = max(8, n * n // 64)
        for _ in range(48):
            sim.step(chunk)
            err = convergence_error(sim.light, exact).max
            points.append({"seconds": seconds * sim.iterations, "error": err, "method": f"plain {precision}"})
    for kernel in (8,):
        exact8 = steady_state(scene, kernel=kernel)
        seconds = time_per_iteration(scene, kernel=kernel, **profile.timed)
        sim = Simulation(scene, kernel=kernel)
        chunk = max(8, n * n // 64)
        for _ in range(48):
            sim.step(chunk)
            points.append({"seconds": seconds * sim.iterations, "error": convergence_error(sim.light, exact8).max, "method": "plain float32 k8"})
    for tol in (1e-2, 1e-3, 1e-4, 1e-5):
        sim = Simulation(scene)
        mg = multigrid_run_to(sim, tol)
        points.append({"seconds": mg.seconds, "error": convergence_error(sim.light, exact).max, "method": "multigrid float32"})
    start = time.perf_counter()
    steady_state(scene, kernel=4)
    points.append({"seconds": time.perf_counter() - start, "error": 1e-12, "method": "direct solve (float64)"})
    points = [p for p in points if p["error"] > 0]
    return dict(points=points, front=pareto_front(points))


def pareto_front(points: list) -> list:
    """The points (dicts with ``seconds`` and ``error``) that no other point beats in
    both, by time."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p["seconds"], p["error"])):
        if p["error"] < best:
            front.append(p)
            best = p["error"]
    return front


def markdown_pareto(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_pareto`'s figures."""
    n = profile.curve
    rows = [[p["method"], num(p["seconds"]), num(p["error"])] for p in data["front"]]
    return "\n".join(
        [
            "## Time against error: the Pareto front",
            "",
            f"Room {n}^2. Each point is a way to spend time on this machine (plain iteration "
            "stopped at various counts, per precision and kernel; multigrid to several "
            "tolerances; the direct solve) and the convergence error it leaves (kernel 8 "
            "against its own steady state). The front: the points no other point beats in "
            "both.",
            "",
            md_table(["on the front", "seconds", "error"], rows),
            "",
            "![Pareto front](study/pareto.png)",
            "",
        ]
    )


def chart_pareto(data: dict, profile: Profile, out: Path) -> None:
    """``out/pareto.png``: every point, time against error on log axes, the front dashed."""
    front_chart(data, "convergence error (rel. max)", f"Room {profile.curve}^2: time against error, Pareto front dashed", out / "pareto.png")


def front_chart(data: dict, error_title: str, title: str, path: Path) -> None:
    """``path``: ``data["points"]`` (seconds, error, method), time against error on log
    axes, ``data["front"]`` dashed."""
    import altair as alt  # a large import, only needed where charts are drawn

    base = alt.Chart(alt.Data(values=data["points"])).mark_point().encode(
        x=alt.X("seconds:Q", scale=alt.Scale(type="log"), title="seconds (this machine)"),
        y=alt.Y("error:Q", scale=alt.Scale(type="log"), title=error_title),
        color="method:N",
    )
    line = alt.Chart(alt.Data(values=data["front"])).mark_line(color="black", strokeDash=[4, 3]).encode(x="seconds:Q", y="error:Q")
    write_chart_png((base + line).properties(width=520, height=320, title=title), path)
