"""The kernels section: how far each neighbourhood kernel's steady state is from physical
light beside a free-standing wall (model error, light that bends into the shadow, cost
per cell update), how anisotropic each is in open space (a ring measure:
:func:`flowlight.study.measures.ring_anisotropy`), and
how much light each leaks through a wall whose cells meet only at corners.
"""

from __future__ import annotations

import numpy as np

from flowlight.light.physical import fluence
from flowlight.model.config import KERNELS
from flowlight.model.steady import steady_state
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import RING_SAMPLES, model_error, model_mask, ring_anisotropy, ring_radii
from flowlight.study.scenes import Profile, diagonal_gap_scene, open_field, shadow_scene
from flowlight.study.timing import time_per_iteration

SHADOW_KERNELS = tuple(KERNELS.items())  # (dims, kernels) beside the wall and in the open: every kernel
GAP_KERNELS = KERNELS[2]  # the zigzag wall is 2D


def _shadow_edge(profile: Profile, dims: int) -> int:
    return profile.shadow2d if dims == 2 else profile.shadow3d


def _open_edge(profile: Profile, dims: int) -> int:
    return profile.open2d if dims == 2 else profile.open3d


def measure_kernels(profile: Profile) -> dict:
    """``{dims}d-k{k}``: model error (l2, max), ``shadow_light`` (mean scaled flow light
    where physical light is zero, over the mean physical light) and ``seconds`` per
    iteration; ``ring-{dims}d-k{k}``: the ring anisotropy around a light in open space at
    ``radii``, of the ``steady`` state and of the light ``spreading`` after ``transient``
    = n/2 iterations from dark; ``gap-k{k}``: mean light in ``front``
    of and ``behind`` the zigzag wall."""
    data = {}
    for dims, kernels in SHADOW_KERNELS:
        scene = shadow_scene(_shadow_edge(profile, dims), dims)
        physical = fluence(scene, source_samples=4 if dims == 2 else 2)
        mask = model_mask(scene)
        shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
        for k in kernels:
            flow = steady_state(scene, kernel=k)
            err, scale = model_error(flow, physical, mask)
            leak = float((scale * flow[shadow]).mean() / (physical[mask].mean())) if shadow.any() else 0.0
            seconds = time_per_iteration(scene, kernel=k, **profile.timed)
            data[f"{dims}d-k{k}"] = dict(l2=err.l2, max=err.max, shadow_light=leak, seconds=seconds)
    # anisotropy in open space, and leaks through diagonal gaps
    for dims, kernels in SHADOW_KERNELS:
        n = _open_edge(profile, dims)
        scene = open_field(n, dims)
        centre = (n // 2 + 0.5,) * dims
        radii = ring_radii(n)
        for k in kernels:
            steady = steady_state(scene, kernel=k)
            with Simulation(scene, kernel=k) as sim:
                sim.run(n // 2)
                spreading = sim.light.astype(np.float64)
            data[f"ring-{dims}d-k{k}"] = dict(
                radii=radii, transient=n // 2,
                steady=[ring_anisotropy(steady, centre, r) for r in radii],
                spreading=[ring_anisotropy(spreading, centre, r) for r in radii],
            )
    gap = diagonal_gap_scene(profile.shadow2d)
    n = profile.shadow2d
    for k in GAP_KERNELS:
        flow = steady_state(gap, kernel=k)[..., 0]
        front = flow[:, : n // 2].mean()
        behind = flow[:, n // 2 + 2 :].mean()
        data[f"gap-k{k}"] = dict(front=float(front), behind=float(behind))
    return data


def markdown_kernels(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_kernels`'s figures."""
    rows, leak_rows = [], []
    for dims, kernels in SHADOW_KERNELS:
        cells = _shadow_edge(profile, dims) ** dims
        for k in kernels:
            case = data[f"{dims}d-k{k}"]
            rows.append([f"{dims}D", k, num(case["l2"]), num(case["max"]), num(case["shadow_light"]), num(case["seconds"] * 1e6 / cells * 1e3, 3)])
    aniso_tables = []
    for dims, kernels in SHADOW_KERNELS:
        cases = [(k, data[f"ring-{dims}d-k{k}"]) for k in kernels if f"ring-{dims}d-k{k}" in data]
        if not cases:
            continue
        aniso_rows = [[f"k{k}"] + [f"{num(g['cv'])}, {num(g['diagonal_over_axis'])}" for g in case["steady"]] for k, case in cases]
        aniso_rows += [[f"k{k} after {case['transient']}"] + [f"{num(g['cv'])}, {num(g['diagonal_over_axis'])}" for g in case["spreading"]] for k, case in cases]
        edge = _open_edge(profile, dims)
        aniso_tables += [f"{dims}D, {edge}^{dims}, {'a ring' if dims == 2 else 'a shell'} of radius r (CV, diagonal / axis):", "",
                         md_table(["kernel"] + [f"r = {r}" for r in cases[0][1]["radii"]], aniso_rows), ""]
    for k in GAP_KERNELS:
        case = data[f"gap-k{k}"]
        leak_rows.append([k, num(case["behind"] / case["front"])])
    return "\n".join(
        [
            "## Kernels: how far the flow is from physical light, and where",
            "",
            "A light in open space (dark boundary) beside a free-standing wall. Model error: "
            "the steady state against the physical fluence up to the best global scale, over "
            "open non-emitter cells. *Light in the shadow*: the mean scaled flow light in the "
            "cells that physical light does not reach at all, relative to the mean physical "
            "light: the flow bends around walls, real light does not. Cost: nanoseconds per "
            "cell update (numpy backend).",
            "",
            md_table(["dims", "kernel", "model error L2", "model error max", "light in the shadow", "ns / cell update"], rows),
            "",
            "**Anisotropy** (open field, dark boundary, one light at the centre): the light "
            f"sampled (bi/trilinear) on a ring (2D, {RING_SAMPLES[2]} angles) or shell (3D, "
            f"{RING_SAMPLES[3]} directions) of radius r around it; each cell gives the coefficient "
            "of variation over the ring (std / mean: 0 is round) and the mean light along the "
            "diagonals (3D: the body diagonals) over the mean along the axes (1 is round): the "
            "steady state, then the light after n/2 iterations from dark, still spreading (the "
            "\"square light\"). The physical light's own figures are in the two-models section.",
            "",
            *aniso_tables,
            "**Leaks through diagonal gaps**: a zigzag wall whose cells meet only at corners "
            "splits a room; the mean light behind it relative to in front.",
            "",
            md_table(["kernel", "behind / in front"], leak_rows),
            "",
        ]
    )
