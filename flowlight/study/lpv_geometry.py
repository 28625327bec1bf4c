"""What the lpv's geometry volume changes (``LpvModel(occlusion="geometry")``, DESIGN.md
"Occlusion, the geometry volume", docs/lpv.md): the light leaking through thin walls and
behind a free-standing wall, cell against geometry occlusion, at rest on the exact
operator in float64 (:func:`flowlight.model.lpv.lpv_steady_state`) against the physical
light (:func:`flowlight.light.physical.fluence`), and in motion on the motion study's
scripts and measures (:mod:`flowlight.study.motion`: the lag error, the model error in
motion and at rest, the milliseconds a frame on the numpy host path).

    .venv/bin/python -m flowlight.study.lpv_geometry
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
from flowlight.study.measures import model_error, model_mask
from flowlight.study.motion import PhysicalReferences, SteadyStates, moving_light_rooms, run_frames, sphere_crossing, summary
from flowlight.study.scenes import shadow_scene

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
            steady = SteadyStates()  # its keys do not tell the occlusions apart: one per rule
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


if __name__ == "__main__":
    print(json.dumps(measure_lpv_geometry(), indent=1))
