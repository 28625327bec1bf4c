"""``flowlight study``: the measured trade between speed and accuracy.

One command sweeps the knobs (iterations, kernel, centre weight, resolution,
precision, backend, representation, method) on this machine, in one run, and writes a
Markdown report with tables and charts (Vega-Altair rendered to PNG by vl-convert,
Pillow-free) plus the raw figures as JSON. ``--quick`` runs the same code paths on
tiny grids (the tests use it). Errors are :mod:`flowlight.study.measures`'s; "exact" is
:func:`flowlight.steady_state`, "physical" is :func:`flowlight.light.physical.fluence`.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flowlight.version import __version__
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.backends import backend_names, get_backend
from flowlight.io.builtins import room
from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError
from flowlight.io.files import atomic_path
from flowlight.study.measures import convergence_error, fit_power, model_error, model_mask, radial_profile
from flowlight.light.physical import convergence_check, fluence
from flowlight.model.scene import Scene
from flowlight.solve.simulation import Simulation
from flowlight.model.steady import flow_matrix, steady_state


@dataclass(frozen=True)
class Profile:
    """Problem sizes of one study run."""

    sizes: tuple[int, ...]  # square rooms for iterations-against-size and resolution
    curve: int  # the room of the convergence curves, precision and Pareto sections
    methods: tuple[int, ...]  # rooms for plain against multigrid against direct
    open2d: int  # open field for fall-off and anisotropy (odd)
    open3d: int
    shadow2d: int
    shadow3d: int
    timing: int  # grid for the per-iteration timings
    targets: tuple[float, ...] = (1e-2, 1e-3, 1e-4)


FULL = Profile(sizes=(32, 64, 128, 256), curve=128, methods=(64, 128, 256), open2d=129, open3d=33, shadow2d=64, shadow3d=24, timing=256)
QUICK = Profile(sizes=(12, 16, 24), curve=16, methods=(16, 24), open2d=21, open3d=11, shadow2d=16, shadow3d=10, timing=32, targets=(1e-2, 1e-3))


# --------------------------------------------------------------------------- helpers
def _time_per_iteration(scene: Scene, backend="numpy", options=None, repeats: int = 3, **settings) -> float:
    """Seconds per iteration, the best of a few timed batches after a warm-up."""
    sim = Simulation(scene, backend=backend, options=options, **settings)
    try:
        sim.step(2)
        sim.light
        n = max(2, int(2e6 // max(1, scene.cells)))  # about 2 M cell updates a batch
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            sim.step(n)
            sim.light  # waits for the device
            best = min(best, (time.perf_counter() - start) / n)
        return best
    finally:
        sim.release()


def _iterations_to(scene: Scene, exact: np.ndarray, targets, max_iterations: int, chunk: int, **settings):
    """For each target, the first iteration (to within ``chunk``) where the true
    relative max error is at or below it; with the residual and the estimate there,
    and the true error when the raw residual first fell below each target."""
    sim = Simulation(scene, **settings)
    found: dict[float, dict] = {}
    residual_stop: dict[float, float] = {}
    curve = []
    pending = sorted(targets, reverse=True)
    while pending and sim.iterations < max_iterations:
        sim.step(chunk)
        sim._record()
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


def _chart_png(chart, path: Path) -> None:
    import vl_convert as vlc

    png = vlc.vegalite_to_png(chart.to_json(), scale=1.5)
    with atomic_path(path) as tmp:
        tmp.write_bytes(png)


def _md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _g(x, digits=3) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf"
    return f"{x:.{digits}g}"


def open_field(n: int, dims: int, channels: int = 1) -> Scene:
    """An open grid (dark boundary: light leaves the world) with one light at its centre."""
    shape = (n,) * dims
    e = np.zeros(shape + (channels,), np.float32)
    e[(n // 2,) * dims] = 1.0
    return Scene(transmittance=np.ones(shape, np.float32), emission=e, name=f"open{dims}d")


def shadow_scene(n: int, dims: int) -> Scene:
    """Open space with a light and a free-standing wall that casts a shadow."""
    shape = (n,) * dims
    t = np.ones(shape, np.float32)
    wall = [slice(n // 3, n - n // 3)] * dims
    wall[-1] = slice(n // 2, n // 2 + max(1, n // 16))
    t[tuple(wall)] = 0.0
    e = np.zeros(shape + (1,), np.float32)
    e[(n // 2,) * (dims - 1) + (n // 6,)] = 1.0
    return Scene(transmittance=t, emission=e, name=f"shadow{dims}d")


def diagonal_gap_scene(n: int) -> Scene:
    """Two rooms split by a staircase wall whose cells touch only at corners."""
    t = np.ones((n, n), np.float32)
    for y in range(n):
        t[y, min(n - 1, n // 2 + (y % 2))] = 0.0  # a zigzag: cells meet corner to corner
    e = np.zeros((n, n, 1), np.float32)
    e[n // 2, n // 6] = 1.0
    return Scene(transmittance=t, emission=e, name="diagonal-gap")


# --------------------------------------------------------------------------- sections
def section_iterations(profile: Profile, report: dict) -> str:
    rows, fits, curves = [], {}, {}
    data = {}
    for n in profile.sizes:
        scene = room(n, n, channels=1)
        exact = steady_state(scene, kernel=4)
        found, residual_stop, curve = _iterations_to(
            scene, exact, profile.targets, max_iterations=8 * n * n, chunk=max(8, n // 4)
        )
        data[n] = dict(found={str(k): v for k, v in found.items()}, residual_stop={str(k): v for k, v in residual_stop.items()})
        if n == profile.curve:
            curves = curve
        row = [f"{n}^2"]
        for target in profile.targets:
            f = found.get(target)
            row.append("-" if f is None else f"{f['iterations']}")
        for target in profile.targets:
            f = found.get(target)
            row.append("-" if f is None else _g(f["estimate"] / target, 2))
        for target in profile.targets:
            row.append(_g(residual_stop.get(target), 2))
        rows.append(row)
    for target in profile.targets:
        xs = [n for n in profile.sizes if target in data[n]["found"] or str(target) in data[n]["found"]]
        ys = [data[n]["found"][str(target)]["iterations"] for n in xs]
        if len(xs) >= 2:
            fits[str(target)] = fit_power(xs, ys)
    report["iterations"] = dict(per_size=data, fits=fits, curve=curves)
    header = ["room"] + [f"iterations to {t:g}" for t in profile.targets]
    header += [f"estimate / true at {t:g}" for t in profile.targets]
    header += [f"true error when residual < {t:g}" for t in profile.targets]
    fit_text = ", ".join(f"{t}: iterations ~ {a:.3g} N^{p:.2f}" for t, (p, a) in fits.items())
    text = [
        "## Iterations: how many, and how well the stop rules predict the error",
        "",
        "Square rooms of N x N cells (the built-in room's layout scaled: two rooms, a door, "
        "one light of the same total power), 1 channel, kernel 4, dark boundary, float32, "
        "numpy backend. *Iterations to e*: the first iteration whose true relative max "
        f"error against `steady_state` is at most e (checked every N/4 iterations). "
        "*Estimate / true*: the stop rule's estimated error there, divided by the target "
        "(near 1: the estimate tells the truth; above 1: it would stop later, safely). "
        "*True error when residual < e*: where the raw residual rule would have stopped.",
        "",
        _md_table(header, rows),
        "",
        f"Fitted: {fit_text}." if fits else "",
        "",
        "![Convergence curves](study/convergence.png)",
        "",
    ]
    return "\n".join(text)


def chart_convergence(report: dict, out: Path, n: int) -> None:
    import altair as alt

    values = []
    for it, err, res, est in report["iterations"]["curve"]:
        for name, v in (("true error", err), ("residual", res), ("estimated error", est)):
            if v and math.isfinite(v) and v > 0:
                values.append({"iterations": it, "value": v, "measure": name})
    chart = (
        alt.Chart(alt.Data(values=values), title=f"Room {n}^2, kernel 4, float32: error against iterations")
        .mark_line()
        .encode(
            x=alt.X("iterations:Q"),
            y=alt.Y("value:Q", scale=alt.Scale(type="log"), title="relative max"),
            color="measure:N",
        )
        .properties(width=520, height=300)
    )
    _chart_png(chart, out / "convergence.png")


def section_kernels(profile: Profile, report: dict) -> str:
    rows = []
    data = {}
    for dims, kernels in ((2, (4, 8)), (3, (6, 18, 26))):
        scene = shadow_scene(profile.shadow2d if dims == 2 else profile.shadow3d, dims)
        physical = fluence(scene, source_samples=4 if dims == 2 else 2)
        mask = model_mask(scene)
        shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
        for k in kernels:
            flow = steady_state(scene, kernel=k)
            err, scale = model_error(flow, physical, mask)
            leak = float((scale * flow[shadow]).mean() / (physical[mask].mean())) if shadow.any() else 0.0
            seconds = _time_per_iteration(scene, kernel=k)
            data[f"{dims}d-k{k}"] = dict(l2=err.l2, max=err.max, shadow_light=leak, seconds=seconds)
            rows.append([f"{dims}D", k, _g(err.l2), _g(err.max), _g(leak), _g(seconds * 1e6 / scene.cells * 1e3, 3)])
    # anisotropy in open space, and leaks through diagonal gaps
    aniso_rows = []
    for dims, kernels, n in ((2, (4, 8), profile.open2d), (3, (6, 18, 26), profile.open3d)):
        scene = open_field(n, dims)
        c = n // 2
        r = max(2, n // 4)
        for k in kernels:
            flow = steady_state(scene, kernel=k)[..., 0]
            axis = flow[(c,) * (dims - 1) + (c + r,)]
            d = round(r / math.sqrt(dims))
            diagonal = flow[(c + d,) * dims]
            data[f"aniso-{dims}d-k{k}"] = dict(axis=float(axis), diagonal=float(diagonal), distance=(r, d * math.sqrt(dims)))
            aniso_rows.append([f"{dims}D", k, f"{r}", _g(d * math.sqrt(dims)), _g(float(diagonal / axis))])
    gap = diagonal_gap_scene(profile.shadow2d)
    n = profile.shadow2d
    leak_rows = []
    for k in (4, 8):
        flow = steady_state(gap, kernel=k)[..., 0]
        front = flow[:, : n // 2].mean()
        behind = flow[:, n // 2 + 2 :].mean()
        data[f"gap-k{k}"] = dict(front=float(front), behind=float(behind))
        leak_rows.append([k, _g(float(behind / front))])
    report["kernels"] = data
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
            _md_table(["dims", "kernel", "model error L2", "model error max", "light in the shadow", "ns / cell update"], rows),
            "",
            "**Anisotropy** (open field, one light at the centre): the steady-state light at "
            "about the same distance along a diagonal, relative to along an axis (1 would be "
            "isotropic; the diagonal distance is the nearest lattice point, so compare the "
            "kernels with each other rather than with 1).",
            "",
            _md_table(["dims", "kernel", "axis distance", "diagonal distance", "diagonal / axis"], aniso_rows),
            "",
            "**Leaks through diagonal gaps**: a zigzag wall whose cells meet only at corners "
            "splits a room; the mean light behind it relative to in front.",
            "",
            _md_table(["kernel", "behind / in front"], leak_rows),
            "",
        ]
    )


def section_falloff(profile: Profile, report: dict, out: Path) -> str:
    import altair as alt

    values = []
    rows = []
    data = {}
    for dims, kernels, n in ((2, (4, 8), profile.open2d), (3, (6, 26), profile.open3d)):
        scene = open_field(n, dims)
        centre = (n // 2 + 0.5,) * dims
        physical = fluence(scene, source_samples=1)
        rmax = n // 2 - 2
        pr, pv = radial_profile(physical, centre, max_radius=rmax)
        keep = pr >= 2
        pp = fit_power(pr[keep], pv[keep])[0] if keep.sum() >= 3 else None
        rows.append([f"{dims}D", "physical", _g(pp), "-"])
        for r, v in zip(pr[keep], pv[keep]):
            values.append({"r": r, "light": v / pv[keep][0], "what": "physical", "dims": f"{dims}D"})
        for k in kernels:
            flow = steady_state(scene, kernel=k)
            fr, fv = radial_profile(flow, centre, max_radius=rmax)
            sel = (fr >= 2) & (fr <= rmax)
            fp, zero = None, None
            if sel.sum() >= 3:
                fp, _ = fit_power(fr[sel], fv[sel])
                # in 2D the flow falls as log(R / r): fit v = a + b ln r; it reaches 0 at R
                slope, intercept = np.polyfit(np.log(fr[sel]), fv[sel], 1)
                zero = float(np.exp(-intercept / slope)) if slope < 0 else None
            data[f"{dims}d-k{k}"] = dict(power=fp, log_zero=zero, boundary_distance=n / 2)
            rows.append([f"{dims}D", f"flow k{k}", _g(fp), _g(zero)])
            for r, v in zip(fr[sel], fv[sel]):
                values.append({"r": r, "light": v / fv[sel][0], "what": f"flow k{k}", "dims": f"{dims}D"})
        data[f"{dims}d-physical"] = dict(power=pp)
    report["falloff"] = data
    chart = (
        alt.Chart(alt.Data(values=values))
        .mark_line(point=True)
        .encode(
            x=alt.X("r:Q", scale=alt.Scale(type="log"), title="distance from the light (cells)"),
            y=alt.Y("light:Q", scale=alt.Scale(type="log"), title="light / light at r = 2"),
            color="what:N",
        )
        .properties(width=300, height=260)
        .facet(column="dims:N")
        .properties(title="Radial fall-off from a single light in open space")
    )
    _chart_png(chart, out / "falloff.png")
    return "\n".join(
        [
            "## Fall-off from a single light",
            "",
            "One light at the centre of an open grid with a dark boundary. Physical light "
            "falls as 1/r (2D) and 1/r^2 (3D); the flow's steady state is a discrete "
            "Green's function of the Laplacian with the boundary at distance R, so it falls "
            "as log(R/r) in 2D and about 1/r in 3D. The fitted power over 2 <= r <= R - 2, "
            "and for the flow the R at which a fitted a + b ln r reaches 0 (near the "
            "boundary's distance in 2D, where the flow is logarithmic):",
            "",
            _md_table(["dims", "field", "fitted power", "R where a + b ln r = 0"], rows),
            "",
            f"The boundary is at distance {profile.open2d // 2} (2D) and {profile.open3d // 2} (3D) from the light.",
            "",
            "![Fall-off](study/falloff.png)",
            "",
        ]
    )


def section_self_weight(profile: Profile, report: dict) -> str:
    import scipy.sparse.linalg as spla

    n = profile.sizes[1]
    scene = room(n, n, channels=1)
    rows = []
    data = {}
    for sw in (0.0, 0.1, 0.25, 0.5):
        cfg = FlowConfig(dims=2, channels=1, kernel=4, self_weight=sw)
        m, _ = flow_matrix(scene, cfg)
        top = spla.eigs(m, k=1, which="LR", return_eigenvectors=False, maxiter=20000, tol=1e-10)[0].real
        low = spla.eigs(m, k=1, which="SR", return_eigenvectors=False, maxiter=20000, tol=1e-10)[0].real
        found, _, _ = _iterations_to(scene, steady_state(scene, cfg), (1e-3,), 8 * n * n, max(4, n // 4), self_weight=sw)
        its = found.get(1e-3, {}).get("iterations")
        data[str(sw)] = dict(largest=float(top), smallest=float(low), iterations=its)
        rows.append([sw, _g(float(top), 6), _g(float(low), 6), its if its is not None else "-"])
    report["self_weight"] = data
    return "\n".join(
        [
            "## The centre weight: odd/even decoupling and speed",
            "",
            f"Room {n}^2, kernel 4. The iteration matrix's largest eigenvalue sets the speed "
            "of the smooth error; its most negative one belongs to the odd/even "
            "(checkerboard) mode, which flips sign every step and decays as |lambda|^t. "
            "With sw = 0 the 4-cell average is bipartite and the two are equal in size: the "
            "checkerboard decays as slowly as the smoothest error. A centre weight pulls the "
            "negative end in, at the cost of slower smooth convergence.",
            "",
            _md_table(["self_weight", "largest eigenvalue", "most negative eigenvalue", "iterations to 1e-3"], rows),
            "",
        ]
    )


def section_resolution(profile: Profile, report: dict) -> str:
    rows = []
    data = {}
    for n in profile.sizes:
        scene = room(n, n, channels=1)
        exact = steady_state(scene, kernel=4)
        seconds = _time_per_iteration(scene)
        its = report["iterations"]["per_size"][n]["found"].get("0.001", {}).get("iterations")
        model = None
        if n <= 128:
            physical = fluence(scene, source_samples=2 if n < 64 else 1)
            model = model_error(exact, physical, model_mask(scene))[0]
        data[n] = dict(seconds=seconds, iterations=its, model_l2=None if model is None else model.l2, model_max=None if model is None else model.max)
        rows.append([f"{n}^2", _g(seconds * 1e3), its or "-", _g(seconds * its if its else None), "-" if model is None else _g(model.l2), "-" if model is None else _g(model.max)])
    report["resolution"] = data
    return "\n".join(
        [
            "## Resolution",
            "",
            "The same room at several resolutions (same layout, same total light power). "
            "Cost per iteration grows with the cells, iterations with N^2, so time to a "
            "given convergence error grows about as N^4; the model error against physical "
            "light (up to scale, computed for N <= 128) is what the resolution buys.",
            "",
            _md_table(["room", "ms / iteration", "iterations to 1e-3", "seconds to 1e-3", "model error L2", "model error max"], rows),
            "",
        ]
    )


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


def section_precision(profile: Profile, report: dict) -> str:
    n = profile.sizes[1]
    scene = room(n, n, channels=1)
    exact = steady_state(scene, kernel=4)
    rows = []
    data = {}
    budget = 6 * n * n
    timing_scene = room(profile.timing, profile.timing, channels=1)
    for precision in ("float64", "float32", "float16"):
        sim = Simulation(scene, precision=precision)
        result = sim.run_to(1e-6, budget)
        err = convergence_error(sim.light, exact)
        seconds = {}
        for backend in ("numpy", "opencl", "gl"):
            try:
                seconds[backend] = _time_per_iteration(timing_scene, backend=backend, precision=precision)
            except FlowlightError:
                seconds[backend] = None  # float64 on GL: not offered
        data[precision] = dict(iterations=result.iterations, stopped_by=result.stopped_by, error=err.max, seconds=seconds)
        rows.append([precision, result.iterations, result.stopped_by, _g(err.max)] + [_g(None if v is None else v * 1e3) for v in seconds.values()])
    stall = data["float16"]["iterations"]
    stochastic = _stochastic_float16(scene, min(budget, max(stall * 2, 4 * n)))
    err = convergence_error(stochastic, exact)
    data["float16-stochastic"] = dict(iterations=min(budget, max(stall * 2, 4 * n)), error=err.max)
    rows.append(["float16, stochastic rounding", data["float16-stochastic"]["iterations"], "iterations", _g(err.max), "(host loop)", "-", "-"])
    # where float16 stalls: the cells whose error is largest
    sim = Simulation(scene, precision="float16")
    sim.run_to(1e-6, budget)
    rel = np.abs(sim.light.astype(np.float64) - exact) / np.abs(exact).max()
    far = float(rel[:, n // 2 :].max())
    near = float(rel[:, : n // 2].max())
    data["float16-where"] = dict(left_room=near, right_room=far)
    report["precision"] = data
    return "\n".join(
        [
            "## Precision",
            "",
            f"Room {n}^2, kernel 4, run to an estimated 1e-6 (or a stall, or {budget} "
            "iterations). float16 storage stalls where updates fall below half a unit in "
            "the last place: the simulator reports `stalled`, never `tolerance`. Stochastic "
            "rounding (a study remedy) keeps small updates alive on average.",
            "",
            _md_table(["storage", "iterations", "stopped by", "error left (rel. max)"] + [f"ms / iteration {b} ({profile.timing}^2)" for b in ("numpy", "opencl", "gl")], rows),
            "",
            f"Where float16 stalls: the worst relative error is {_g(near)} in the lit left room "
            f"and {_g(far)} in the dim right room, behind the door.",
            "",
        ]
    )


def section_backends(profile: Profile, report: dict) -> str:
    n = profile.timing
    scene = room(n, n, channels=1)
    rows, data = [], {}
    for name in backend_names():
        try:
            get_backend(name)
            seconds = _time_per_iteration(scene, backend=name)
        except FlowlightError as exc:
            data[name] = dict(error=str(exc))
            rows.append([name, "unavailable: " + str(exc)[:80], "-"])
            continue
        data[name] = dict(seconds=seconds)
        rows.append([name, _g(seconds * 1e3), _g(scene.cells / seconds / 1e6)])
    report["backends"] = data
    return "\n".join(
        [
            "## Backends",
            "",
            f"Room {n}^2, 1 channel, kernel 4, float32; all backends compute the same bits "
            "(the cross-backend tests hold them to it).",
            "",
            _md_table(["backend", "ms / iteration", "M cells / s"], rows),
            "",
        ]
    )


def section_representation(profile: Profile, report: dict) -> str:
    from flowlight.backends.reference import NumpyOptions

    n = profile.timing
    base = room(n, n, channels=1)
    fractional = base.replace(transmittance=np.where(base.transmittance > 0, np.float32(0.999), np.float32(0)))
    general = base.replace(axis_transmittance=np.ones(base.shape + (2,), np.float32))
    rows, data = [], {}
    cases = [
        ("sparse emitters (added at their cells)", base, NumpyOptions(emission="sparse")),
        ("dense emission (a whole-grid add)", base.as_dense(), NumpyOptions(emission="dense")),
        ("binary transmittance", base, None),
        ("fractional transmittance (0.999)", fractional, None),
        ("1 channel", base, None),
        ("3 channels", room(n, n, channels=3), None),
        ("specialised: no axis transmittance", base, None),
        ("general: axis transmittance of 1 everywhere", general, None),
    ]
    for label, scene, options in cases:
        seconds = _time_per_iteration(scene, options=options)
        data[label] = seconds
        rows.append([label, _g(seconds * 1e3), _g(scene.cells / seconds / 1e6)])
    report["representation"] = data
    return "\n".join(
        [
            "## Representation: model only what the scene requires",
            "",
            f"Room {n}^2, kernel 4, float32, numpy backend. Each pair differs in one choice; "
            "the results are the same (bit for bit, for the pairs that describe the same "
            "scene), the cost is not. Binary and fractional transmittance cost the same: "
            "the rule multiplies by T either way.",
            "",
            _md_table(["representation", "ms / iteration", "M cells / s"], rows),
            "",
        ]
    )


def _fastest_backend(report: dict) -> str:
    """The backend with the lowest time per iteration in the backends section."""
    timed = {k: v["seconds"] for k, v in report.get("backends", {}).items() if "seconds" in v}
    return min(timed, key=timed.get) if timed else "numpy"


def section_methods(profile: Profile, report: dict) -> str:
    rows, data = [], {}
    backends = ["numpy"] + [b for b in (_fastest_backend(report),) if b != "numpy"]
    for backend in backends:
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
            rows.append([backend, f"{n}^2", _g(direct), f"{_g(plain_s)} ({plain.iterations} it.)", _g(plain_err), f"{_g(mg.seconds)} ({mg.cycles} cycles, {mg.iterations} it.)", _g(mg_err), _g(plain_s / mg.seconds, 3)])
    report["methods"] = data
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
            _md_table(["backend", "room", "direct solve s", "plain s", "plain true error", "multigrid s", "multigrid true error", "speed-up"], rows),
            "",
        ]
    )


def section_pareto(profile: Profile, report: dict, out: Path) -> str:
    import altair as alt

    n = profile.curve
    scene = room(n, n, channels=1)
    exact = steady_state(scene, kernel=4)
    points = []
    for precision in ("float32", "float16", "float64"):
        seconds = _time_per_iteration(scene, precision=precision)
        sim = Simulation(scene, precision=precision)
        chunk = max(8, n * n // 64)
        for _ in range(48):
            sim.step(chunk)
            err = convergence_error(sim.light, exact).max
            points.append({"seconds": seconds * sim.iterations, "error": err, "method": f"plain {precision}"})
    for kernel in (8,):
        exact8 = steady_state(scene, kernel=kernel)
        seconds = _time_per_iteration(scene, kernel=kernel)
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
    ordered = sorted(points, key=lambda p: (p["seconds"], p["error"]))
    front, best = [], math.inf
    for p in ordered:
        if p["error"] < best:
            front.append(p)
            best = p["error"]
    report["pareto"] = dict(points=points, front=front)
    base = alt.Chart(alt.Data(values=points)).mark_point().encode(
        x=alt.X("seconds:Q", scale=alt.Scale(type="log"), title="seconds (this machine)"),
        y=alt.Y("error:Q", scale=alt.Scale(type="log"), title="convergence error (rel. max)"),
        color="method:N",
    )
    line = alt.Chart(alt.Data(values=front)).mark_line(color="black", strokeDash=[4, 3]).encode(x="seconds:Q", y="error:Q")
    _chart_png((base + line).properties(width=520, height=320, title=f"Room {n}^2: time against error, Pareto front dashed"), out / "pareto.png")
    rows = [[p["method"], _g(p["seconds"]), _g(p["error"])] for p in front]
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
            _md_table(["on the front", "seconds", "error"], rows),
            "",
            "![Pareto front](study/pareto.png)",
            "",
        ]
    )


def section_bleeding(profile: Profile, report: dict) -> str:
    from flowlight.io.builtins import cornell
    from flowlight.light.direct import PointLight, direct_light
    from flowlight.light.frame import LitSimulation
    from flowlight.light.physical import bounce_fluence

    n = 12 if profile is QUICK else 16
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
    report["bleeding"] = dict(n=n, total_l2=total_err.l2, total_max=total_err.max, indirect_l2=indirect_err.l2, indirect_max=indirect_err.max, red_over_green=ratios, flow_seconds=flow_seconds, flow_iterations=result.iterations, physical_seconds=physical_seconds)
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
            _md_table(
                ["compared", "error L2", "error max"],
                [["direct + bounce", _g(total_err.l2), _g(total_err.max)], ["bounce (indirect) alone", _g(indirect_err.l2), _g(indirect_err.max)]],
            ),
            "",
            "Red over green in the cells just in front of the red wall (1 would be no bleeding): "
            + ", ".join(f"{k} {_g(v)}" for k, v in ratios.items())
            + f". The flow took {_g(flow_seconds)} s ({result.iterations} iterations), the physical bounce {_g(physical_seconds)} s.",
            "",
        ]
    )


def section_reference(profile: Profile, report: dict) -> str:
    scenes = [shadow_scene(profile.shadow2d, 2), room(profile.sizes[0], profile.sizes[0], channels=1)]
    rows, data = [], {}
    for scene in scenes:
        change = convergence_check(scene, source_samples=4)
        data[scene.name] = change
        rows.append([scene.name, "x".join(map(str, scene.shape)), _g(change)])
    report["physical_reference"] = data
    return "\n".join(
        [
            "## The physical reference: how converged it is",
            "",
            "The fluence is exact along each ray (a grid traversal); only the sampling of "
            "each emitter cell by s^d points approximates. The change when s doubles from 4 "
            "to 8, relative max over open non-emitter cells (the largest changes sit in "
            "penumbrae at wall corners):",
            "",
            _md_table(["scene", "grid", "change s 4 -> 8"], rows),
            "",
        ]
    )


def run_study(out: Path, quick: bool = False, log=print) -> dict:
    """Run every section and write ``out/study.md``, ``out/study/*.png`` and
    ``out/study/results.json``. Returns the figures."""
    profile = QUICK if quick else FULL
    out = Path(out)
    charts = out / "study"
    charts.mkdir(parents=True, exist_ok=True)
    report: dict = {}
    started = time.perf_counter()
    parts = []
    steps = [
        ("iterations", lambda: section_iterations(profile, report)),
        ("convergence chart", lambda: chart_convergence(report, charts, profile.curve) or ""),
        ("kernels", lambda: section_kernels(profile, report)),
        ("fall-off", lambda: section_falloff(profile, report, charts)),
        ("self weight", lambda: section_self_weight(profile, report)),
        ("resolution", lambda: section_resolution(profile, report)),
        ("precision", lambda: section_precision(profile, report)),
        ("backends", lambda: section_backends(profile, report)),
        ("representation", lambda: section_representation(profile, report)),
        ("methods", lambda: section_methods(profile, report)),
        ("pareto", lambda: section_pareto(profile, report, charts)),
        ("colour bleeding", lambda: section_bleeding(profile, report)),
        ("physical reference", lambda: section_reference(profile, report)),
    ]
    for name, step in steps:
        t0 = time.perf_counter()
        text = step()
        if text:
            parts.append(text)
        log(f"study: {name} ({time.perf_counter() - t0:.1f} s)")
    elapsed = time.perf_counter() - started
    head = [
        "# The measured trade: speed against accuracy",
        "",
        f"Made by `flowlight study{' --quick' if quick else ''} --out {out}` "
        f"(flowlight {__version__}, Python {platform.python_version()}, {platform.machine()}, "
        f"{_cpu_count()} CPU cores) in {elapsed:.0f} s. Every time in this report was measured in that "
        "run, on that machine; rerun the command to get yours. Errors: relative max unless "
        "marked L2 (`flowlight.study.measures`).",
        "",
    ]
    report["meta"] = dict(quick=quick, seconds=elapsed, version=__version__)
    with atomic_path(out / "study.md") as tmp:
        tmp.write_text("\n".join(head + parts) + "\n")
    with atomic_path(charts / "results.json") as tmp:
        tmp.write_text(json.dumps(report, indent=1, default=_json_default))
    return report


def _cpu_count() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(type(value))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("study-report"), help="folder for study.md and study/ (default %(default)s)")
    parser.add_argument("--quick", action="store_true", help="tiny grids: the same code paths in seconds")


def run(args) -> int:
    if not args.out.parent.exists() and str(args.out.parent):
        raise FlowlightError(f"{args.out}: folder {args.out.parent} does not exist")
    run_study(args.out, quick=args.quick)
    print(f"study: wrote {args.out / 'study.md'} and {args.out / 'study'}/")
    return 0
