"""The colour-bleeding section: the Cornell box lit by one point light; the flow's bounce
(direct light injected in front of the lit faces, run to an estimated 1e-4) against the
physically based one-bounce fluence, up to scale; how much red the red wall bleeds onto
the cells in front of it in each; and the time each took.
"""

from __future__ import annotations

import time

import numpy as np

from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight, direct_light
from flowlight.light.frame import LitSimulation
from flowlight.light.physical import bounce_fluence
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import model_error, model_mask
from flowlight.study.scenes import Profile


def measure_bleeding(profile: Profile) -> dict:
    """On the box of edge ``n`` (``profile.cornell``): the model error (``total_l2``,
    ``total_max``: direct + bounce; ``indirect_l2``, ``indirect_max``: the bounce alone),
    ``red_over_green`` in front of the red wall per field, and the ``flow_seconds``,
    ``flow_iterations`` and ``physical_seconds``."""
    n = profile.cornell
    scene = cornell(n, lamps=False)
    lights = [PointLight(position=(n / 2, 2.5, n / 2), intensity=1000.0 * (n / 16) ** 2)]
    direct, _ = direct_light(scene, lights)
    start = time.perf_counter()
    bounce = bounce_fluence(scene, lights)
    physical_seconds = time.perf_counter() - start
    lit = LitSimulation(Simulation(scene), lights)
    start = time.perf_counter()
    lit.sim.set_scene(scene.replace(emission=lit.frame_emission()))
    result = lit.sim.run_to(1e-4)
    flow_seconds = time.perf_counter() - start
    flow_total = lit.total_light()
    mask = model_mask(scene)
    total_err, _ = model_error(flow_total, direct + bounce, mask)
    indirect_err, _ = model_error(lit.sim.light, bounce, mask)
    q = max(1, n // 3)
    near = (slice(q, n - q), slice(q, n - q), slice(1, 3))
    ratios = {}
    for name, field in (("flow (indirect)", lit.sim.light), ("physical (one bounce)", bounce)):
        v = np.asarray(field, np.float64)[near].reshape(-1, 3).mean(axis=0)
        ratios[name] = float(v[0] / v[1])
    return dict(n=n, total_l2=total_err.l2, total_max=total_err.max, indirect_l2=indirect_err.l2, indirect_max=indirect_err.max, red_over_green=ratios, flow_seconds=flow_seconds, flow_iterations=result.iterations, physical_seconds=physical_seconds)


def markdown_bleeding(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_bleeding`'s figures."""
    n = data["n"]
    return "\n".join(
        [
            "## Colour bleeding: bounce against physically based light",
            "",
            f"The Cornell box at {n}^3 without lamps (red left wall, green right wall, white "
            "elsewhere), one white point light under the ceiling. The flow: the lit faces' "
            "bounce injected in front of them (`flowlight.light.direct`, one bounce), run to an "
            "estimated 1e-4, plus the direct light. The physical reference: the direct light "
            "plus one diffuse bounce, every lit face a Lambertian emitter seen through the "
            "transmittance (`flowlight.light.physical.bounce_fluence`). Errors up to the best "
            "global scale over open cells.",
            "",
            md_table(
                ["compared", "error L2", "error max"],
                [["direct + bounce", num(data["total_l2"]), num(data["total_max"])], ["bounce (indirect) alone", num(data["indirect_l2"]), num(data["indirect_max"])]],
            ),
            "",
            "Red over green in the cells just in front of the red wall (1 would be no bleeding): "
            + ", ".join(f"{k} {num(v)}" for k, v in data["red_over_green"].items())
            + f". The flow took {num(data['flow_seconds'])} s ({data['flow_iterations']} iterations), the physical bounce {num(data['physical_seconds'])} s.",
            "",
        ]
    )
