"""The cascades section (issue 23 items 3 and 4): cascades against one grid of the same
reach, on a scene larger than one level, for both models: the bytes held, the frame's
milliseconds on each engine, and the error, against that one grid's exact steady state
and (2D) against the physical reference, with the motion study's measures
(:class:`flowlight.study.motion.SteadyStates`, :func:`~flowlight.study.motion.model_errors`,
:func:`~flowlight.study.motion.compared_cells`).

The scenes (:func:`two_rooms`, :func:`corridor_3d`) have walls as thick as the
coarsest level's cells are wide where that costs nothing, so that what is measured is
the cascades' rule, not a wall the coarsening moves; the corridor's side walls are
thinner, and grow in the coarse levels (DESIGN.md "Cascades": walls grow to the block).
Each scene has a light near the centre (in the finest level) and one far from it.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from flowlight.light.cascades import Cascades, Level, level_lights, level_scene
from flowlight.light.direct import PointLight, direct_light
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.sampling import interpolate
from flowlight.model.errors import BackendUnavailableError
from flowlight.model.limits import simulation_bytes
from flowlight.model.lpv import lpv_bytes
from flowlight.model.scene import Scene
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import convergence_error
from flowlight.study.motion import PhysicalReferences, SteadyStates, compared_cells, model_errors
from flowlight.study.scenes import Profile

MODELS = ("flow", "lpv")
INTENSITY = 1e3
COMMAND = "flowlight study --out OUT --section cascades"


def two_rooms(n: int, dims: int = 2) -> Scene:
    """n^d: two rooms side by side along x, walls n / 16 thick (albedo 0.6), a door in
    the dividing wall n / 4 across in each other axis."""
    w = max(1, n // 16)
    t = np.zeros((n,) * dims, np.float32)
    t[(slice(w, n - w),) * dims] = 1
    x = slice(n // 2 - w // 2, n // 2 - w // 2 + w)
    t[..., x] = 0
    t[(slice(n // 2 - n // 8, n // 2 + n // 8),) * (dims - 1) + (x,)] = 1
    albedo = np.where(t == 0, 0.6, 0.0).astype(np.float32)[..., None]
    return Scene(transmittance=t, emission=np.zeros(t.shape + (1,), np.float32), albedo=albedo, name="two rooms")


def corridor_3d(n: int) -> Scene:
    """3D, n long (x) and n / 4 across (y, z): a corridor with walls n / 32 thick
    (albedo 0.6), closed at both ends by walls n / 16 thick."""
    a, w, end = n // 4, max(1, n // 32), max(1, n // 16)
    t = np.ones((a, a, n), np.float32)
    t[:w], t[-w:], t[:, :w], t[:, -w:], t[..., :end], t[..., -end:] = 0, 0, 0, 0, 0, 0
    albedo = np.where(t == 0, 0.6, 0.0).astype(np.float32)[..., None]
    return Scene(transmittance=t, emission=np.zeros(t.shape + (1,), np.float32), albedo=albedo, name="corridor")


def case(scene: Scene, cells: int, along: float = 0.25) -> dict:
    """The cascades' set-up on ``scene``: the centre (``along`` its length in x, mid-way across),
    levels enough for the coarsest to reach the scene's farthest side from it (half its
    grid at least that far), and the lights (one near the centre, one three quarters
    along x)."""
    shape = scene.shape[::-1]  # (x, y[, z])
    long = shape[0]
    centre = (long * along,) + tuple(s / 2 for s in shape[1:])
    farthest = max(max(c, s - c) for c, s in zip(centre, shape))
    levels = max(1, int(math.ceil(math.log2(2 * farthest / cells))) + 1)
    near = (centre[0] + 2.5,) + tuple(c + 1.5 for c in centre[1:])
    far = (3 * long / 4,) + tuple(c - 0.5 for c in centre[1:])
    lights = [PointLight(near, intensity=INTENSITY), PointLight(far, intensity=INTENSITY)]
    return dict(levels=levels, centre=centre, lights=lights)


def held_bytes(sim: Simulation, shape=None) -> int:
    """What a simulation holds on the host, as its model's memory check counts it (for a
    grid of ``shape``: as a simulation of the same settings on that grid would)."""
    scene, config = sim.scene, sim.config
    shape = scene.shape if shape is None else tuple(shape)
    if sim.variant.coefficients:
        return lpv_bytes(shape, scene.channels, config.compute_dtype.itemsize, False)
    return simulation_bytes(shape, scene.channels, config.kernel, config.compute_dtype.itemsize, False)


def _median_ms(frame, frames: int, finish) -> float:
    seconds = []
    for _ in range(frames + 1):
        start = time.perf_counter()
        frame()
        finish()
        seconds.append(time.perf_counter() - start)
    return 1e3 * statistics.median(seconds[1:])  # the first builds the device's programs


def _errors(light: np.ndarray, exact: np.ndarray, where: np.ndarray) -> dict:
    e = convergence_error(light[where], exact[where])
    return dict(l2=e.l2, max=e.max)


def fine_box(cascades: Cascades) -> np.ndarray:
    """The scene cells inside the finest level's computed cells, a boolean grid."""
    low, high = cascades.levels[0].box()
    centres = np.moveaxis(np.indices(cascades.scene.shape)[::-1], 0, -1) + 0.5
    return ((centres >= low) & (centres < high)).all(axis=-1)


def measure_case(scene: Scene, model: str, profile: Profile, cells: int, along: float, physical: bool) -> dict:
    """One scene and model, levels of ``cells`` per axis centred ``along`` the scene
    (:func:`case`): bytes, the error of the settled cascades and of both after
    ``cascade_frames`` frames from dark, the physical comparison, and each engine's
    frame milliseconds (or why it did not run)."""
    k, frames = profile.cascade_iterations, profile.cascade_frames
    setup = case(scene, cells, along)
    lights = setup["lights"]
    one = Simulation(scene, model=model)
    with DynamicSimulation(one, lights=lights) as dyn:
        dyn.frame(0)
        directional = dyn.directional() if one.variant.directional else None
        exact = SteadyStates().of(one, scene.replace(emission=dyn.emission()), directional)
        for _ in range(frames):
            dyn.frame(k)
        lagging = one.light.astype(np.float64)
    open_ = np.broadcast_to((scene.transmittance > 0)[..., None], exact.shape)
    out = dict(scene=scene.name, shape=list(scene.shape), model=model, cells=cells, levels=setup["levels"],
               iterations=k, frames=frames, one_bytes=held_bytes(one), errors={}, engines={})
    with Cascades(scene, levels=setup["levels"], cells=cells, centre=setup["centre"], model=model, iterations=k, lights=lights) as cascades:
        out["reach_bytes"] = held_bytes(one, (cells * 2 ** (setup["levels"] - 1),) * scene.dims)  # the coarsest level's box
        out["cascade_bytes"] = sum(held_bytes(sim) for sim in cascades.sims)
        for _ in range(frames):
            cascades.frame()
        early = cascades.light()
        for _ in range(12):
            cascades.frame(4 * cells)
        settled = cascades.light()
        inside = np.broadcast_to(fine_box(cascades)[..., None], exact.shape) & open_
        out["errors"] = dict(
            settled=_errors(settled, exact, open_), settled_fine=_errors(settled, exact, inside),
            early=_errors(early, exact, open_), early_fine=_errors(early, exact, inside),
            one_early=_errors(lagging, exact, open_), one_early_fine=_errors(lagging, exact, inside))
        if physical:
            direct = direct_light(scene, lights)[0]  # the same direct light for both
            reference = PhysicalReferences([0]).of(scene, lights) + direct
            mask = compared_cells(scene.transmittance, scene)
            measured = model_errors([(0, (settled + direct)[mask], (exact + direct)[mask], reference[mask])])[0]
            out["physical"] = dict(cascades=measured["motion"], one=measured["rest"])
    for engine in profile.cascade_engines:
        out["engines"][engine] = _engine_ms(scene, model, engine, setup, cells, profile)
    return out


def _engine_ms(scene, model, engine, setup, cells, profile) -> dict:
    """Median milliseconds a frame of the cascades and of one grid on ``engine``, or ``error``."""
    k, frames = profile.cascade_iterations, profile.cascade_frames
    try:
        with Cascades(scene, levels=setup["levels"], cells=cells, centre=setup["centre"], backend=engine, model=model,
                      iterations=k, lights=setup["lights"]) as cascades:
            cascade_ms = _median_ms(cascades.frame, frames, cascades.finish)
            path = cascades.path
        sim = Simulation(scene, backend=engine, model=model)
        with DynamicSimulation(sim, lights=setup["lights"]) as dyn:
            one_ms = _median_ms(lambda: dyn.frame(k), frames, sim.finish)
            one_path = dyn.path
        sim.release()
    except BackendUnavailableError as exc:
        return dict(error=str(exc))
    return dict(cascades_ms=cascade_ms, one_ms=one_ms, path=path, one_path=one_path)


def coarsening_check(n: int, dims: int, model: str) -> dict:
    """The coarsening rule checked (DESIGN.md "Cascades"): a box of edge ``n`` (walls 4
    cells thick, albedo 0.6) lit by one emitter cell at its centre (``emitter``) or by a
    point light there (``lit``, the walls' bounce), solved exactly on its own grid and as
    level 1 and 2 see it (:func:`~flowlight.light.cascades.level_scene`, no ring); per
    level, the coarse steady state sampled at the fine open cells over the fine one, summed
    over the cells at least 2 of the level's cells from a wall and 8 cells from the
    centre (the near field of a point source differs at any width; None where the box has
    none such). 1 is a match."""
    shape = (n,) * dims
    t = np.zeros(shape, np.float32)
    t[(slice(4, n - 4),) * dims] = 1.0
    albedo = np.where(t == 0, 0.6, 0.0).astype(np.float32)[..., None]
    centre = np.full(dims, n / 2 + 0.3)
    points = np.moveaxis(np.indices(shape)[::-1], 0, -1) + 0.5
    steady = SteadyStates()
    out = {}
    for source in ("emitter", "lit"):
        e = np.zeros(shape + (1,), np.float32)
        lights = []
        if source == "emitter":
            e[(n // 2,) * dims] = 100.0
        else:
            lights = [PointLight(tuple(centre), intensity=INTENSITY)]
        scene = Scene(transmittance=t, emission=e, albedo=albedo)

        def solve(sc, ls):
            sim = Simulation(sc, model=model)
            with DynamicSimulation(sim, lights=ls) as dyn:
                dyn.frame(0)
                directional = dyn.directional() if sim.variant.directional else None
                return steady.of(sim, sc.replace(emission=dyn.emission()), directional)

        fine = solve(scene, lights)[..., 0]
        far = np.linalg.norm(points - centre, axis=-1) >= 8
        for index in (1, 2):
            level = Level(index, n // 2**index, (0,) * dims, ring=False)
            coarse = solve(level_scene(scene, level), level_lights(lights, level))
            inside = ((points >= 4 + 2 * level.scale) & (points <= n - 4 - 2 * level.scale)).all(axis=-1) & far
            sampled = interpolate(coarse, level.to_level(points[inside]))[:, 0]
            out[f"{source} level {index}"] = float(sampled.sum() / fine[inside].sum()) if inside.any() else None  # None: no such cells
    return out


def large_frames(profile: Profile) -> list:
    """The frame's milliseconds where one grid is large: the 3D two rooms of edge
    ``cascade_large_3d`` with levels of ``cascade_cells`` on each device engine of the
    section (their resident frames; numpy's host frame would trace every face of the
    large grid on the host), against one grid of the scene; no light is read."""
    n = profile.cascade_large_3d
    if not n:
        return []
    scene = two_rooms(n, 3)
    setup = case(scene, profile.cascade_cells)
    out = []
    for model in MODELS:
        for engine in profile.cascade_engines:
            if engine == "numpy":
                continue
            row = dict(scene=scene.name, shape=list(scene.shape), model=model, engine=engine, levels=setup["levels"])
            row.update(_engine_ms(scene, model, engine, setup, profile.cascade_cells, profile))
            out.append(row)
    return out


def measure_cascades(profile: Profile) -> dict:
    """The section's figures: one row per scene and model (:func:`measure_case`): the two
    rooms (against the physical reference too, where the profile says), the larger two
    rooms and the 3D corridor (centred mid-way: its side walls leave its coarsest level
    nothing open across it farther out)."""
    p = profile
    scenes = [(two_rooms(p.cascade_rooms), p.cascade_cells, 0.25, p.cascade_physical)]
    if p.cascade_large:
        scenes.append((two_rooms(p.cascade_large), p.cascade_cells, 0.25, False))
    if p.cascade_corridor:
        scenes.append((corridor_3d(p.cascade_corridor), p.cascade_cells_3d, 0.5, False))
    rows = [measure_case(scene, model, p, cells, along, physical) for scene, cells, along, physical in scenes for model in MODELS]
    check = {}
    if p.cascade_check:
        check = {f"{dims}d {model}": coarsening_check(p.cascade_check // (dims - 1), dims, model) for dims in (2, 3) for model in MODELS}
    return dict(rows=rows, coarsening=check, large=large_frames(p))


def _pair(e: dict) -> str:
    return f"{num(e['l2'])} / {num(e['max'])}"


def _reading(rows: list, frames: int) -> str:
    """Where the cascades win and where one grid does, from the rows alone."""
    def name(r):
        return f"{r['scene']} {'x'.join(map(str, r['shape'][::-1]))} {r['model']}"

    faster = [name(r) for r in rows if r["errors"]["early"]["l2"] < r["errors"]["one_early"]["l2"]]
    slower = [name(r) for r in rows if r["errors"]["early"]["l2"] >= r["errors"]["one_early"]["l2"]]
    memory = ", ".join(f"{num(r['one_bytes'] / r['cascade_bytes'], 2)}x" for r in rows)
    floor = ", ".join(num(r["errors"]["settled"]["l2"], 2) for r in rows)
    text = (f"**Reading** (from the figures of this run): one grid over the scene holds {memory} the cascades' bytes "
            f"(row by row); settled, they stay {floor} (L2) from its steady state, the coarse levels' error (their walls "
            f"grow to a block, their bounce is coarse), which their rings carry into the finer levels. ")
    if faster:
        text += f"After {frames} frames from dark they are closer than one grid at the same iterations a frame in {', '.join(faster)}: each level's light travels as many of its cells a frame, the coarse ones reach the whole scene. "
    if slower:
        text += f"One grid is closer in {', '.join(slower)}, where it is small enough to settle in {frames} frames."
    return text.strip()


def markdown_cascades(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_cascades`'s figures."""
    rows, timing, physical = [], [], []
    for r in data["rows"]:
        name = f"{r['scene']} {'x'.join(map(str, r['shape'][::-1]))}, {r['model']}"
        e = r["errors"]
        rows.append([name, f"{r['levels']} x {r['cells']}^{len(r['shape'])}", num(r["cascade_bytes"] / 1e6), num(r["one_bytes"] / 1e6),
                     num(r["reach_bytes"] / 1e6),
                     _pair(e["settled"]), _pair(e["settled_fine"]), _pair(e["early"]), _pair(e["one_early"])])
        for engine, t in r["engines"].items():
            if "error" in t:
                timing.append([name, engine, "not run: " + t["error"][:70], "-", "-"])
            else:
                timing.append([name, engine, num(t["cascades_ms"]), num(t["one_ms"]), f"{t['path']} / {t['one_path']}"])
        if "physical" in r:
            physical.append([name, _pair(r["physical"]["cascades"]), _pair(r["physical"]["one"])])
    k, frames = profile.cascade_iterations, profile.cascade_frames
    out = [
        "## Cascades against one grid",
        "",
        f"Nested grids twice as coarse each around a centre (DESIGN.md \"Cascades\"), against one grid over the whole "
        f"scene; a light near the centre and one far from it, {k} iterations a frame (each level its own). "
        f"Error against the one grid's exact steady state, relative L2 / max over the open cells (\"fine box\": the "
        f"finest level's computed cells); \"after {frames} frames\": from dark, both at {k} iterations a frame. "
        f"`{COMMAND}` measures it again.",
        "",
        md_table(["scene, model", "levels", "cascades MB", "one grid MB", "one grid of the reach MB", "settled", "settled, fine box",
                  f"cascades after {frames} frames", f"one grid after {frames} frames"], rows),
        "",
        md_table(["scene, model", "engine", "cascades ms / frame", "one grid ms / frame", "paths"], timing),
        "",
    ]
    large = data.get("large") or []
    if large:
        n = large[0]["shape"][0]
        out += [f"The frame where one grid is large: the 3D two rooms at {n}^3 (one grid of {n ** 3} cells) against "
                f"{large[0]['levels']} levels of {profile.cascade_cells}^3, the same lights, {k} iterations a frame, no light read:", "",
                md_table(["model", "engine", "cascades ms / frame", "one grid ms / frame", "paths"],
                         [[r["model"], r["engine"], "not run: " + r["error"][:70], "-", "-"] if "error" in r else
                          [r["model"], r["engine"], num(r["cascades_ms"]), num(r["one_ms"]), f"{r['path']} / {r['one_path']}"] for r in large]), ""]
    out += [_reading(data["rows"], frames), ""]
    check = data.get("coarsening") or {}
    if check:
        keys = list(next(iter(check.values())))
        out += ["**The coarsening rule checked** (`coarsening_check`): a walled box lit by an emitter cell or by a point "
                "light (the walls' bounce), its exact steady state as levels 1 and 2 see it over the fine one's, away from "
                "the walls and the source (1 is a match):", "",
                md_table(["dims, model"] + keys, [[name] + [num(v[k]) for k in keys] for name, v in check.items()]), ""]
    if physical:
        out += ["Against the physical reference (direct plus one bounce, one scale fitted to the one grid's steady "
                "state, the motion study's `model_errors` on its compared cells), relative L2 / max:", "",
                md_table(["scene, model", "cascades settled", "one grid's steady state"], physical), ""]
    return "\n".join(out)
