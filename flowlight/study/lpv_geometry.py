"""The study's section ``lpv_geometry``: what the lpv's geometry volume changes (``LpvModel(occlusion="geometry")``, DESIGN.md
"Occlusion, the geometry volume", docs/lpv.md): the light leaking through thin walls and
behind a free-standing wall, cell against geometry occlusion, at rest on the exact
operator in float64 (:func:`flowlight.model.lpv.lpv_steady_state`) against the physical
light (:func:`flowlight.light.physical.fluence`), and in motion on the motion study's
scripts and measures (:mod:`flowlight.study.motion`: the lag error, the model error in
motion and at rest, the milliseconds a frame on the numpy host path).

    flowlight study --out docs --section lpv_geometry
    .venv/bin/python -m flowlight.study.lpv_geometry      (the figures alone, as JSON)
"""

from __future__ import annotations

import json
import time

import numpy as np

from flowlight.backends.models import LpvModel
from flowlight.light.physical import fluence
from flowlight.model.geometry import OCCLUSIONS, transmission_for
from flowlight.model.lpv import LpvConfig, constants, lpv_steady_state
from flowlight.model.scene import Scene
from flowlight.model.steady import steady_state
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import model_error, model_mask
from flowlight.study.motion import PhysicalReferences, SteadyStates, moving_light_rooms, run_frames, sphere_crossing, summary
from flowlight.study.scenes import Profile, shadow_scene

WALLS = (0.0, 0.25, 0.5)
"""The thin walls' transmittance."""
STEPS = 8
"""The authors' operating point: propagation steps a frame (the accumulated frame)."""


def thin_wall(dims: int, n: int, t: float) -> Scene:
    """Two rooms split by a wall one cell thick, wall to wall, of transmittance ``t``
    (numpy's last axis at n // 2), the light in the first one at n // 6 on the axis."""
    shape = (n,) * dims
    transmittance = np.ones(shape, np.float32)
    transmittance[..., n // 2] = t
    e = np.zeros(shape + (1,), np.float32)
    e[(n // 2,) * (dims - 1) + (n // 6,)] = 1.0
    return Scene(transmittance=transmittance, emission=e, name=f"thin-wall{dims}d-{t:g}")


def lpv_light(scene: Scene, occlusion: str) -> np.ndarray:
    """The lpv's exact steady-state light (float64, grid + (C,)) under ``occlusion``."""
    v = lpv_steady_state(scene, LpvConfig(scene.dims, scene.channels, precision="float64", occlusion=occlusion))
    return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)


def _lights(scene: Scene) -> dict:
    """Physical, the flow (its default kernel) and the lpv under each occlusion."""
    out = {"physical": fluence(scene, source_samples=4 if scene.dims == 2 else 2), "flow": steady_state(scene)}
    out.update({f"lpv {occlusion}": lpv_light(scene, occlusion) for occlusion in OCCLUSIONS})
    return out


def thin_walls(dims: int, n: int) -> dict:
    """Per wall transmittance: for the physical light and each model, ``leak`` (the mean
    light behind the wall over the mean in front, open cells), and each model's error
    against the physical light up to scale (L2 and max, DESIGN.md's model error, on the
    open non-emitter cells off the wall)."""
    out = {}
    for t in WALLS:
        scene = thin_wall(dims, n, t)
        mask = model_mask(scene) & (scene.transmittance == 1)
        front, behind = mask.copy(), mask.copy()
        front[..., n // 2:] = False
        behind[..., : n // 2 + 1] = False
        row = {}
        lights = _lights(scene)
        for name, light in lights.items():
            v = light[..., 0]
            row[name] = dict(leak=float(v[behind].mean() / v[front].mean()))
            if name != "physical":
                err, _ = model_error(light, lights["physical"], mask)
                row[name].update(l2=err.l2, max=err.max)
        out[f"{t:g}"] = row
    return out


def free_wall(dims: int, n: int) -> dict:
    """The study's free-standing wall (:func:`flowlight.study.scenes.shadow_scene`): per
    model, its error against the physical light (L2, max) and ``shadow``, the light in the
    wall's shadow (where no direct light reaches), scaled, over the mean physical light."""
    scene = shadow_scene(n, dims)
    mask = model_mask(scene)
    lights = _lights(scene)
    physical = lights.pop("physical")
    shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
    out = {}
    for name, light in lights.items():
        err, scale = model_error(light, physical, mask)
        out[name] = dict(l2=err.l2, max=err.max, shadow=float((scale * light[shadow]).mean() / physical[mask].mean()))
    return out


MOTIONS = {"rooms": moving_light_rooms, "sphere": sphere_crossing}
"""The motion study's scripts measured here: the two rooms' one-cell dividing wall and its
door (2D), the sphere crossing the Cornell box (3D: the geometry volume rebuilt each frame)."""


def in_motion(sizes: dict, frames: int, physical_frames: dict, v: float = 1.0) -> dict:
    """Per script (``sizes``: its grid edge), occlusion and scheme (accumulated at the
    operating point, :data:`STEPS` a frame; carried, 2 a frame): the motion study's
    :func:`~flowlight.study.motion.summary` of the run (lag error, model error in motion
    and at rest on ``physical_frames[script]``, milliseconds a frame on numpy's host path)."""
    out = {}
    for key, n in sizes.items():
        motion = MOTIONS[key](n, frames, v)
        physical = PhysicalReferences(physical_frames.get(key, ()))
        for occlusion in OCCLUSIONS:
            steady = SteadyStates()
            for scheme, iterations in (("accumulate", STEPS), ("carry", 2)):
                sim = Simulation(motion.scene, model=LpvModel(occlusion=occlusion))
                run = run_frames(sim, motion, iterations, scheme=scheme, steady=steady, physical=physical, path="host")
                sim.release()
                row = summary(run)
                row.pop("path")
                out[f"{key} {occlusion} {scheme} {iterations}"] = row
    return out


def step_cost(n: int = 32, iterations: int = 4, repeats: int = 5) -> dict:
    """The numpy engine's milliseconds an iteration of the Cornell box (3D, edge ``n``),
    best of ``repeats`` batches, under each occlusion, and the geometry volume's build
    from T (:func:`~flowlight.model.geometry.transmission_for`, what a frame whose
    objects moved adds), best of ``repeats``."""
    scene = sphere_crossing(n, 1, 1.0).scene
    out = {}
    for occlusion in OCCLUSIONS:
        sim = Simulation(scene, model=LpvModel(occlusion=occlusion))
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            sim.step(iterations)
            best = min(best, (time.perf_counter() - start) / iterations)
        sim.release()
        out[f"iteration {occlusion}"] = 1e3 * best
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        transmission_for(scene.transmittance, np.float32)
        best = min(best, time.perf_counter() - start)
    out["build geometry"] = 1e3 * best
    return out


def measure_lpv_geometry(quick: bool = False) -> dict:
    """The thin walls (2D edge 24, 3D 12), the free-standing wall (2D 32, 3D 16), the
    motions (rooms 12, sphere 12, 12 frames) and the cost (32^3); ``quick``: smaller, for
    a test."""
    start = time.process_time()
    if quick:
        out = dict(thin2d=thin_walls(2, 12), free2d=free_wall(2, 16),
                   motion=in_motion({"rooms": 8}, 4, {"rooms": (3,)}))
    else:
        out = dict(thin2d=thin_walls(2, 24), thin3d=thin_walls(3, 12), free2d=free_wall(2, 32), free3d=free_wall(3, 16),
                   motion=in_motion({"rooms": 12, "sphere": 12}, 12, {"rooms": (8, 11), "sphere": (11,)}), cost=step_cost())
    out["cpu_seconds"] = time.process_time() - start
    return out


def measure_section(profile: Profile) -> dict:
    """The report's measurement: :func:`measure_lpv_geometry` at the profile's sizes."""
    return measure_lpv_geometry(quick=not profile.lpv_geometry_full)


NAMES = ("flow", "lpv cell", "lpv geometry")


def markdown_lpv_geometry(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_lpv_geometry`'s figures."""
    thin_rows = []
    for dims in (2, 3):
        for t, row in data.get(f"thin{dims}d", {}).items():
            thin_rows.append([f"{dims}D", t, num(row["physical"]["leak"])]
                             + [f"{num(row[name]['leak'])}; {num(row[name]['l2'])}" for name in NAMES])
    free_rows = []
    for dims in (2, 3):
        case = data.get(f"free{dims}d")
        if case:
            free_rows += [[f"{dims}D", name, num(case[name]["l2"]), num(case[name]["max"]), num(case[name]["shadow"])] for name in NAMES]
    motion_rows = [[key, num(row["max"]), num(row["l2"]), num(row.get("model_motion_l2")), num(row.get("model_rest_l2"))]
                   for key, row in data["motion"].items()]
    parts = [
        "## The lpv's occlusion: the cells' transmittance or the geometry volume",
        "",
        "The lpv under its two occlusion rules (DESIGN.md \"Occlusion, the geometry volume\"; docs/lpv.md), beside the flow: "
        "at rest on the exact steady states in float64 against the physical light (direct light of the lamp), errors up to "
        "scale on the open non-emitter cells (relative L2). A one-cell wall across the grid of transmittance T, the lamp in the "
        "first room; `leak` is the mean light behind the wall over the mean in front "
        "(`flowlight study --out OUT --section lpv_geometry` measures it again):",
        "",
        md_table(["dims", "wall T", "physical leak", "flow leak; L2", "lpv cell leak; L2", "lpv geometry leak; L2"], thin_rows),
        "",
        "The free-standing wall (`scenes.shadow_scene`): the light in its shadow, scaled, over the mean physical light "
        "(physically 0):",
        "",
        md_table(["dims", "model", "L2", "max", "shadow"], free_rows),
        "",
        "In motion (the motion study's scripts and measures on numpy's host path: the two rooms' dividing wall and its door "
        "in 2D, the sphere crossing the Cornell box in 3D with the geometry volume rebuilt every frame; the lag error's max "
        "and L2, the model error in motion and at rest, L2):",
        "",
        md_table(["run (script, occlusion, scheme, steps a frame)", "lag max", "lag L2", "model L2 in motion", "model L2 at rest"], motion_rows),
        "",
    ]
    cost = data.get("cost")
    if cost:
        parts += [f"Cost on numpy (the Cornell box at 32^3, best of 5): {num(cost['iteration cell'])} ms an iteration under the "
                  f"cell rule, {num(cost['iteration geometry'])} ms under the geometry volume, {num(cost['build geometry'])} ms "
                  "to build it from T (once a frame whose objects moved).", ""]
    parts += [_reading(data), ""]
    return "\n".join(parts)


def _reading(data: dict) -> str:
    """Where the paper's choice wins and where the cell rule or the flow does, from the figures."""
    said = []
    for dims in (3, 2):
        case = data.get(f"free{dims}d")
        if case:
            g, c, f = (case[name]["shadow"] for name in ("lpv geometry", "lpv cell", "flow"))
            said.append(f"behind the free-standing wall ({dims}D) the geometry volume leaves {num(g)} in the shadow against "
                        f"the cell rule's {num(c)} ({'less' if g < c else 'more'}), the flow {num(f)}")
            break
    for dims in (3, 2):
        rows = data.get(f"thin{dims}d")
        if rows and "0.5" in rows:
            row = rows["0.5"]
            physical, cell, geometry = (row[name]["leak"] for name in ("physical", "lpv cell", "lpv geometry"))
            closer = "further from" if abs(geometry - physical) > abs(cell - physical) else "closer to"
            said.append(f"through a one-cell wall of T = 0.5 ({dims}D) the physical leak is {num(physical)}: "
                        f"the cell rule {num(cell)}, the geometry volume {num(geometry)}, "
                        f"the flow {num(row['flow']['leak'])}, so on fractional walls the paper's choice moves {closer} "
                        "the physical light")
            break
    rest = {" ".join(key.split(" ")[:2]): row.get("model_rest_l2") for key, row in data["motion"].items()}
    for script in ("sphere", "rooms"):
        cell, geometry = rest.get(f"{script} cell"), rest.get(f"{script} geometry")
        if cell is not None and geometry is not None:
            said.append(f"the model error at rest in the {script} script is {num(geometry)} under the geometry volume "
                        f"against {num(cell)} under the cell rule")
    return "**Reading** (from this run's figures): " + "; ".join(said) + "."


if __name__ == "__main__":
    print(json.dumps(measure_lpv_geometry(), indent=1))
