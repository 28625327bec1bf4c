"""The motion section: what a frame shows while the light moves (issue 22, item 1).

Scripted motions (:data:`SCRIPTS`): a point light moving at v cells a frame through the
Cornell box and through the two rooms and their door, a sphere crossing under a still
light, a light switched on and off. Each is run through
:class:`flowlight.light.dynamic.DynamicSimulation` a few iterations a frame, and each
frame's light as the view shows it (direct plus indirect,
:meth:`~flowlight.light.dynamic.DynamicSimulation.total_light`) is compared with the
steady state for the frame's positions: the exact fixed point of the frame's own
emission and transmittance (what the device or the host assembled for that frame, read
back by ``emission()`` and ``transmittance()``) plus the same direct light. That
distance is the **lag error**: the max and L2 of the difference, relative to the
largest steady state of the run (its max and L2 norm: a light switched off has a dark
steady state).

The knobs: iterations a frame, v, the kernel, the model, warm start (the volume carried
across frames) against starting each frame from dark, and the engine (numpy; OpenCL and
GL on their resident frame where the configuration has one, ``path="auto"``), with the
seconds a frame (the frame and a wait for the device, not the read-back) in the same run.

:func:`run_frames` is the driver (plain data per frame); :func:`measure_motion` the
sweep; :func:`markdown_motion` writes the section from its figures alone.
"""

from __future__ import annotations

import hashlib
import statistics
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flowlight.backends import get_backend
from flowlight.io.builtins import cornell, room
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.physical import bounce_fluence
from flowlight.model.errors import BackendUnavailableError
from flowlight.model.objects import Sphere
from flowlight.model.steady import flow_matrix
from flowlight.solve.simulation import Simulation
from flowlight.study.formatting import md_table, num
from flowlight.study.measures import best_scale, model_mask
from flowlight.study.scenes import Profile

ITERATIONS = (1, 2, 4, 8, 16, 32)
"""Iterations a frame the section sweeps (the quick profile takes the first and the last)."""
SPEEDS = (0.5, 1.0, 2.0, 4.0)
"""v, cells a frame, of the moving-light sweep."""
ENGINES = ("numpy", "opencl", "gl")
INTENSITY = 1e3


@dataclass
class Motion:
    """A scripted motion: the scene it runs in and each frame's lights and objects."""

    name: str
    scene: object
    frames: list = field(default_factory=list)  # [(lights, objects)] a frame

    def describe(self) -> str:
        return f"{self.name} ({'x'.join(map(str, self.scene.shape))}, {len(self.frames)} frames)"


def _ping_pong(t: float, lo: float, hi: float) -> float:
    """t cells along a path from lo to hi and back (a light bouncing between walls)."""
    span = hi - lo
    if span <= 0:
        return lo
    s = t % (2 * span)
    return lo + (s if s <= span else 2 * span - s)


def moving_light_cornell(n: int, frames: int, v: float) -> Motion:
    """A point light under the ceiling of the Cornell box (no lamps), moving along x at
    v cells a frame, back and forth between the side walls."""
    scene = cornell(n, lamps=False)
    y, z = n / 4, n / 4
    script = [([PointLight((_ping_pong(v * t, 2.0, n - 2.0), y, z), intensity=INTENSITY)], []) for t in range(frames)]
    return Motion(f"cornell v={v:g}", scene, script)


def moving_light_rooms(n: int, frames: int, v: float) -> Motion:
    """The two rooms (2D, n x 2n, one channel, white walls of albedo 0.7) and a point
    light moving along the door's row at v cells a frame: through the door and back."""
    base = room(n, 2 * n, channels=1)
    t = base.transmittance
    albedo = np.where(t == 0, 0.7, 0.0).astype(np.float32)[..., None]
    scene = base.replace(emission=np.zeros(t.shape + (1,), np.float32), albedo=albedo, name="rooms")
    door = np.flatnonzero(t[:, n] > 0)  # the open rows of the dividing wall's column
    door = door[(door > 0) & (door < n - 1)]
    y = float(door.mean()) + 0.5
    script = [([PointLight((_ping_pong(v * k, 2.0, 2 * n - 2.0), y), intensity=INTENSITY)], []) for k in range(frames)]
    return Motion(f"rooms v={v:g}", scene, script)


def sphere_crossing(n: int, frames: int, v: float) -> Motion:
    """A still light under the Cornell box's ceiling and a sphere of radius n / 6
    crossing below it along x at v cells a frame (its shadow sweeps the floor)."""
    scene = cornell(n, lamps=False)
    light = PointLight((n / 2, n / 4, n / 3), intensity=INTENSITY)
    r = n / 6
    script = [([light], [Sphere((_ping_pong(v * t, 1 + r, n - 1 - r), n / 2, n / 3), r)]) for t in range(frames)]
    return Motion(f"sphere v={v:g}", scene, script)


def switched_light(n: int, frames: int, v: float) -> Motion:
    """A still light in the Cornell box switched on and off: on for ``period`` frames,
    off for as many (``v`` is unused: nothing moves)."""
    scene = cornell(n, lamps=False)
    light = PointLight((n / 2, n / 4, n / 3), intensity=INTENSITY)
    period = max(2, frames // 4)
    script = [([light] if (t // period) % 2 == 0 else [], []) for t in range(frames)]
    return Motion("switch", scene, script)


SCRIPTS = {"cornell": moving_light_cornell, "rooms": moving_light_rooms, "sphere": sphere_crossing, "switch": switched_light}


def _digest(array: np.ndarray) -> str:
    return hashlib.sha1(np.ascontiguousarray(array).tobytes()).hexdigest()


class SteadyStates:
    """The exact steady state of a frame's emission and transmittance: for the flow with
    one factorisation a transmittance and kernel (the matrix does not depend on the
    emission), for the lpv by its model's solve
    (:meth:`flowlight.backends.models.Model.steady_light`); each kept by the digest of
    what it was solved from, since every run of a script meets the same frames."""

    def __init__(self):
        self.factors: dict = {}
        self.solved: dict = {}

    def of(self, sim: Simulation, scene, directional=None) -> np.ndarray:
        config = sim.config
        key = (sim.model, _digest(scene.transmittance), config.kernel, str(config.boundary), config.self_weight)
        solved = key + (_digest(scene.dense_emission()), None if directional is None else _digest(directional))
        if solved not in self.solved:
            self.solved[solved] = self._solve(sim, scene, directional, key)
        return self.solved[solved]

    def _solve(self, sim, scene, directional, key) -> np.ndarray:
        if sim.variant.directional:
            return sim.variant.steady_light(scene, directional=directional)
        if key not in self.factors:
            m, b = flow_matrix(scene, sim.config)
            self.factors[key] = (spla.splu(sp.identity(scene.cells, format="csc") - m.tocsc()), b)
        solve, b = self.factors[key]
        e = scene.dense_emission().astype(np.float64).reshape(scene.cells, scene.channels)
        return solve.solve(np.ascontiguousarray(e + b)).reshape(scene.shape + (scene.channels,))


def lag_error(dyn: DynamicSimulation, steady: SteadyStates, total: np.ndarray | None = None):
    """The frame's lag: its total light against the steady state of its own emission and
    transmittance plus the same direct light. Returns (max |difference|, L2 of the
    difference, max |steady|, L2 of steady, the total light): unnormalised, so that a run
    can scale them by its brightest frame (a light switched off has a dark steady state)."""
    sim = dyn.sim
    total = dyn.total_light() if total is None else total
    indirect = sim.light.astype(np.float64)
    scene = dyn.base.replace(transmittance=dyn.transmittance(), emission=dyn.emission())
    directional = sim.variant.directional_now(sim.backend) if sim.variant.directional else None
    exact = steady.of(sim, scene, directional) + (total - indirect)  # the same direct light
    diff = total - exact
    return float(np.abs(diff).max()), float(np.linalg.norm(diff)), float(np.abs(exact).max()), float(np.linalg.norm(exact)), total, exact, scene


class PhysicalReferences:
    """The physical reference of chosen frames (direct plus one bounce,
    :func:`flowlight.light.physical.bounce_fluence` plus the frame's direct light), kept by
    the frame's transmittance and lights: every run of a script meets the same frames,
    and the reference costs seconds a frame (3 CPU-s at 12^3, 17 at 16^3)."""

    def __init__(self, frames, face_samples: int = 1):
        self.frames = set(frames)
        self.face_samples = face_samples
        self.fluence: dict = {}

    def of(self, scene, lights) -> np.ndarray:
        key = (_digest(scene.transmittance), repr(lights))
        if key not in self.fluence:
            self.fluence[key] = bounce_fluence(scene, lights, face_samples=self.face_samples)
        return self.fluence[key]


def _model_error(light: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> dict:
    diff = (light - reference)[mask]
    ref = reference[mask]
    return dict(max=float(np.abs(diff).max() / np.abs(ref).max()), l2=float(np.linalg.norm(diff) / np.linalg.norm(ref)))


def run_frames(sim: Simulation, motion: Motion, iterations: int, *, warm: bool = True, path: str = "auto",
               steady: SteadyStates | None = None, keep: bool = False, physical: PhysicalReferences | None = None) -> dict:
    """Drive ``sim`` through ``motion``'s frames, ``iterations`` a frame, from dark each
    frame unless ``warm``. Per frame: its lag error (max, L2) and seconds; ``totals``
    (each frame's total light) with ``keep``. ``path`` as DynamicSimulation's. With
    ``physical``, ``model``: for its frames, the model error in motion (the frame's total
    light against the physical reference) and at rest (the frame's steady state against
    it), both after the one scale that best fits the steady state to the reference
    (the flow's units are arbitrary; fitting each frame's own light would hide its lag)."""
    steady = SteadyStates() if steady is None else steady
    first_lights, first_objects = motion.frames[0]
    out = dict(max=[], l2=[], seconds=[], totals=[], model=[])
    raw = []
    with DynamicSimulation(sim, lights=first_lights, objects=first_objects, path=path) as dyn:
        out["path"] = dyn.path
        for index, (lights, objects) in enumerate(motion.frames):
            if not warm:
                sim.reset()
            start = time.perf_counter()
            dyn.frame(iterations, lights=lights, objects=objects)
            sim.finish()
            out["seconds"].append(time.perf_counter() - start)
            worst, l2, top, norm, total, exact, scene = lag_error(dyn, steady)
            raw.append((worst, l2, top, norm))
            if physical is not None and index in physical.frames:
                direct = total - sim.light.astype(np.float64)
                reference = physical.of(scene, dyn.lights) + direct
                mask = model_mask(scene)
                scale = best_scale(exact[mask], reference[mask])
                out["model"].append(dict(frame=index, motion=_model_error(scale * total, reference, mask),
                                         rest=_model_error(scale * exact, reference, mask)))
            if keep:
                out["totals"].append(total)
    top = max(r[2] for r in raw) or 1.0
    norm = max(r[3] for r in raw) or 1.0
    out["max"] = [r[0] / top for r in raw]
    out["l2"] = [r[1] / norm for r in raw]
    return out


def summary(run: dict) -> dict:
    """One run's figures: the mean lag error (max and L2) over the second half of its
    frames (the light in steady motion), the worst frame's, and the median seconds a
    frame after the first (the first builds the device's programs)."""
    half = len(run["max"]) // 2
    late = slice(half, None)
    seconds = run["seconds"][1:] or run["seconds"]
    out = dict(max=statistics.fmean(run["max"][late]), l2=statistics.fmean(run["l2"][late]),
               worst=max(run["max"]), ms=1e3 * statistics.median(seconds), path=run["path"])
    if run["model"]:  # the model error's mean over the frames it was measured on
        for when in ("motion", "rest"):
            for norm in ("max", "l2"):
                out[f"model_{when}_{norm}"] = statistics.fmean(m[when][norm] for m in run["model"])
    return out


def _engines(model: str) -> dict:
    """engine -> None where it may run here, else why not."""
    out = {}
    for engine in ENGINES:
        try:
            get_backend(engine, model)
            out[engine] = None
        except BackendUnavailableError as exc:
            out[engine] = str(exc)
    return out


def _simulation(scene, engine: str, model: str, kernel):
    """A simulation, or the reason the engine cannot run here."""
    try:
        return Simulation(scene, backend=engine, kernel=kernel, model=model), None
    except BackendUnavailableError as exc:
        return None, str(exc)


def _run(motion, engine, model, kernel, iterations, warm, steady, not_run, devices=None, physical=None) -> dict | None:
    sim, why = _simulation(motion.scene, engine, model, kernel)
    if sim is None:
        not_run[engine] = why
        return None
    if devices is not None:
        devices.setdefault(engine, sim.backend.describe())
    try:
        return summary(run_frames(sim, motion, iterations, warm=warm, steady=steady, physical=physical))
    except BackendUnavailableError as exc:
        not_run[engine] = str(exc)
        return None
    finally:
        sim.release()


def measure_motion(profile: Profile) -> dict:
    """The section's figures (plain data). ``lag``: the moving light in the Cornell box at
    v = 1, one row per (engine, kernel, warm or dark, iterations a frame); ``speed``: the
    lag at 4 iterations a frame, warm, against v; ``scripts``: every motion at a few
    iterations a frame; ``lpv``: the lpv on the same moving light (host path); ``not_run``:
    engine -> why it did not run here; ``devices``: engine -> its ``describe()``.
    ``model_*`` in a row: the model error in motion and at rest (:func:`run_frames`), on
    numpy, for the rooms' second half and a few late frames of the Cornell box (none in
    the quick profile). Sizes from ``profile.cornell`` and ``profile.motion_frames``."""
    n, frames = profile.cornell, profile.motion_frames
    quick = frames < 12
    iterations = (ITERATIONS[0], ITERATIONS[-1]) if quick else ITERATIONS
    kernels = (6,) if quick else (6, 26)
    few = (4,) if quick else (1, 4, 32)  # iterations a frame of the other motions and the lpv
    steady = SteadyStates()
    not_run: dict = {e: why for e, why in _engines("flow").items() if why}
    engines = [e for e in ENGINES if e not in not_run]
    lag, devices = [], {}
    moving = moving_light_cornell(n, frames, 1.0)
    # the physical reference costs seconds a frame in 3D: a few late frames, none in the quick profile
    cornell_physical = PhysicalReferences(() if quick else range(frames // 2, frames, max(1, frames // 6)))
    rooms_physical = PhysicalReferences(range(frames - 1 if quick else frames // 2, frames))
    for engine in engines:
        for kernel in kernels:
            for warm in (True, False):
                for k in iterations:
                    row = _run(moving, engine, "flow", kernel, k, warm, steady, not_run, devices,
                               cornell_physical if engine == "numpy" else None)
                    if row is None:
                        break
                    lag.append(dict(engine=engine, kernel=kernel, warm=warm, iterations=k, **row))
    speed = []
    for v in (SPEEDS[1], SPEEDS[-1]) if quick else SPEEDS:
        row = _run(moving_light_cornell(n, frames, v), "numpy", "flow", 6, 4, True, steady, not_run)
        speed.append(dict(v=v, **row))
    scripts = []
    for name in ("rooms", "sphere", "switch"):
        motion = SCRIPTS[name](n if name != "rooms" else 2 * n, frames, 1.0)
        for k in few:
            row = _run(motion, "numpy", "flow", None, k, True, steady, not_run, physical=rooms_physical if name == "rooms" else None)
            scripts.append(dict(script=name, scene=motion.describe(), iterations=k, **row))
    lpv = []
    slow = Motion(moving.name, moving.scene, moving.frames[: 2 if quick else None])  # its exact solve is the cost
    for k in few:
        row = _run(slow, "numpy", "lpv", None, k, True, steady, not_run)
        lpv.append(dict(model="lpv", iterations=k, **row))
    return dict(scene=moving.describe(), frames=frames, devices=devices, lag=lag, speed=speed, scripts=scripts, lpv=lpv,
                not_run={e: why for e, why in not_run.items() if why})


def _reading(lag: list) -> str:
    """One sentence from the figures: the fewest iterations a frame that keep the mean
    lag (max) under 1% and 10%, warm and from dark (numpy, the first kernel)."""
    first = [r for r in lag if r["engine"] == lag[0]["engine"] and r["kernel"] == lag[0]["kernel"]] if lag else []
    parts = []
    for warm in (True, False):
        for target in (0.1, 0.01):
            ks = [r["iterations"] for r in first if r["warm"] == warm and r["max"] <= target]
            parts.append(f"{'warm' if warm else 'from dark'} under {target:g}: {min(ks) if ks else 'more than ' + str(max((r['iterations'] for r in first), default=0))}")
    if not first:
        return ""
    return (f"**Reading** ({first[0]['engine']}, kernel {first[0]['kernel']}): the fewest iterations a frame that keep the mean lag "
            f"(max) under a target: {'; '.join(parts)}. The engines agree on the lag to the digits shown where they run the same frame; "
            "what differs is the time.")


def markdown_motion(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_motion`'s figures."""
    out = [
        "## Light in motion: the lag",
        "",
        f"A point light moving at v cells a frame through {data['scene']}, a few iterations a frame "
        "(`flowlight.study.motion`). The lag error is each frame's light as the view shows it (direct plus "
        "indirect) against the steady state of that frame's own emission and transmittance plus the same "
        "direct light: relative max (and L2), the mean over the second half of the frames (the light in steady "
        "motion), with the worst frame's max. ms: the median milliseconds a frame (the frame and the wait for the "
        "device, not the read-back) in the same run. Warm: the volume carried across frames; dark: each frame "
        "starts from no light.",
        "",
    ]
    rows = [[r["engine"], r["path"], r["kernel"], "warm" if r["warm"] else "dark", r["iterations"], num(r["max"]), num(r["l2"]),
             num(r["worst"]), num(r["ms"])] for r in data["lag"]]
    out += [md_table(["engine", "frame", "kernel", "start", "iterations a frame", "lag max", "lag L2", "worst max", "ms a frame"], rows), ""]
    out += [_reading(data["lag"]), ""]
    out += ["The engines: " + "; ".join(f"`{text}`" for text in data.get("devices", {}).values()) + ".", ""]
    out += ["**Against the speed** (numpy, kernel 6, warm, 4 iterations a frame):", ""]
    rows = [[num(r["v"]), num(r["max"]), num(r["l2"]), num(r["worst"]), num(r["ms"])] for r in data["speed"]]
    out += [md_table(["v (cells a frame)", "lag max", "lag L2", "worst max", "ms a frame"], rows), ""]
    out += ["**Other motions** (numpy, each scene's default kernel, warm, v = 1):", ""]
    rows = [[r["scene"], r["iterations"], num(r["max"]), num(r["l2"]), num(r["worst"]), num(r["ms"])] for r in data["scripts"]]
    out += [md_table(["motion", "iterations a frame", "lag max", "lag L2", "worst max", "ms a frame"], rows), ""]
    rows = [[r.get("scene", data["scene"]), r["kernel"] if "kernel" in r else "default", ("warm" if r.get("warm", True) else "dark"),
             r["iterations"], num(r["model_motion_max"]), num(r["model_motion_l2"]), num(r["model_rest_max"]), num(r["model_rest_l2"])]
            for r in data["lag"] + data["scripts"] if "model_motion_max" in r]
    if rows:
        out += ["**The model error in motion** (numpy): each measured frame's light against the physical reference "
                "(direct plus one bounce, one point a face, `flowlight.light.physical.bounce_fluence`), after the one scale "
                "that best fits the frame's steady state to it; \"at rest\": that steady state's own error. The mean over the "
                "frames measured (the rooms' second half, the last frame in the quick profile; a few late frames of the Cornell box).", ""]
        out += [md_table(["motion", "kernel", "start", "iterations a frame", "in motion max", "in motion L2", "at rest max", "at rest L2"], rows), ""]
    out += ["**The lpv on the same moving light** (numpy, host frame, warm; its lag to its own steady state):", ""]
    rows = [[r["iterations"], num(r["max"]), num(r["l2"]), num(r["worst"]), num(r["ms"])] for r in data["lpv"]]
    out += [md_table(["iterations a frame", "lag max", "lag L2", "worst max", "ms a frame"], rows), ""]
    if data["not_run"]:
        out += ["Not run here: " + "; ".join(f"{e} ({why})" for e, why in data["not_run"].items()) + ".", ""]
    return "\n".join(out)
