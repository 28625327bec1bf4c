"""The faster-convergence section: the time to an estimated 1e-3 on rooms of several
sizes by plain iteration, by multigrid cycles around the same backend's iteration, and
by the sparse direct solve, on the numpy reference and on the run's fastest backend;
with the true error each reaches.
"""

from __future__ import annotations

import time

from flowlight.io.builtins import room
from flowlight.model.steady import steady_state
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.solve.simulation import Simulation
from flowlight.study.backends import fastest_backend
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import convergence_error
from flowlight.study.scenes import Profile


def measure_methods(profile: Profile, backends: dict) -> dict:
    """``{backend}-{n}`` -> seconds of the ``direct`` solve, of ``plain`` iteration (with
    its ``plain_iterations`` and true ``plain_error``) and of ``multigrid`` (with its
    ``multigrid_setup`` seconds, ``multigrid_cycles``, ``multigrid_iterations`` and true
    ``multigrid_error``), for numpy and the fastest backend of ``backends`` (the backends
    section's figures)."""
    data = {}
    for backend in ["numpy"] + [b for b in (fastest_backend(backends),) if b != "numpy"]:
        for n in profile.methods:
            scene = room(n, n, channels=1)
            start = time.perf_counter()
            exact = steady_state(scene, kernel=4)
            direct = time.perf_counter() - start
            sim = Simulation(scene, backend=backend)
            start = time.perf_counter()
            plain = sim.run_to(1e-3, 8 * n * n)
            plain_s = time.perf_counter() - start
            plain_err = convergence_error(sim.light, exact).max
            sim.release()
            sim = Simulation(scene, backend=backend)
            mg = multigrid_run_to(sim, 1e-3)
            mg_err = convergence_error(sim.light, exact).max
            sim.release()
            data[f"{backend}-{n}"] = dict(backend=backend, n=n, direct=direct, plain=plain_s, plain_iterations=plain.iterations, plain_error=plain_err, multigrid=mg.seconds, multigrid_setup=mg.setup_seconds, multigrid_cycles=mg.cycles, multigrid_iterations=mg.iterations, multigrid_error=mg_err)
    return data


def markdown_methods(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_methods`'s figures."""
    rows = [
        [c["backend"], f"{c['n']}^2", num(c["direct"]), f"{num(c['plain'])} ({c['plain_iterations']} it.)", num(c["plain_error"]), f"{num(c['multigrid'])} ({c['multigrid_cycles']} cycles, {c['multigrid_iterations']} it.)", num(c["multigrid_error"]), num(c["plain"] / c["multigrid"], 3)]
        for c in data.values()
    ]
    return "\n".join(
        [
            "## Faster convergence",
            "",
            "Time to an estimated 1e-3 on the room: plain iteration, multigrid cycles around "
            "the same backend's iteration (`flowlight.solve.multigrid`; the coarse grids on the "
            "host, setup included), and the sparse direct solve (exact), on the numpy "
            "reference and on the fastest backend of the run. The true error reached is "
            "measured against the direct solve.",
            "",
            md_table(["backend", "room", "direct solve s", "plain s", "plain true error", "multigrid s", "multigrid true error", "speed-up"], rows),
            "",
        ]
    )
