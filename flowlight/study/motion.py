"""The motion section's scripts and driver: what a frame shows while the light moves
(issue 22, item 1).

Scripted motions (:data:`SCRIPTS`): a point light moving at v cells a frame through the
Cornell box and through the two rooms and their door, a sphere crossing under a still
light, a light switched on and off. Each is run through
:class:`flowlight.light.dynamic.DynamicSimulation` a few iterations a frame, and each
frame's light as the view shows it (direct plus indirect,
:meth:`~flowlight.light.dynamic.DynamicSimulation.total_light`) is compared with:

- the steady state for the frame's positions: the exact fixed point of the frame's own
  emission and transmittance (what the device or the host assembled for that frame, read
  back by ``emission()`` and ``transmittance()``) plus the same direct light. That
  distance is the **lag error**: the max and L2 of the difference, relative to the
  largest steady state of the run (its max and L2 norm: a light switched off has a dark
  steady state);
- the physical reference for them (direct plus one bounce,
  :func:`flowlight.light.physical.bounce_fluence` plus the same direct light), on chosen
  frames: the **model error in motion**, beside the frame's steady state's own error
  (the model error at rest) (:func:`model_errors`).

:func:`run_frames` is the driver (plain data per frame), :func:`frame_ms` the timing
alone; the sweep is :mod:`flowlight.study.motion_sweep`, the section's Markdown and
charts :mod:`flowlight.study.motion_report`.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flowlight.io.builtins import cornell, room
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.physical import bounce_fluence
from flowlight.model.arrays import digest
from flowlight.model.objects import Sphere
from flowlight.model.steady import flow_matrix
from flowlight.solve.simulation import Simulation
from flowlight.study.measures import best_scale

ITERATIONS = (1, 2, 4, 8, 16, 32)
"""Iterations a frame the section sweeps (the quick profile takes the first and the last)."""
SPEEDS = (0.5, 1.0, 2.0, 4.0)
"""v, cells a frame, of the moving-light sweep."""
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
    light moving along the door's row at v cells a frame, from the first room through the
    door half-way through the frames (from x = n - v frames / 2, within the walls), back
    at the far wall."""
    base = room(n, 2 * n, channels=1)
    t = base.transmittance
    albedo = np.where(t == 0, 0.7, 0.0).astype(np.float32)[..., None]
    scene = base.replace(emission=np.zeros(t.shape + (1,), np.float32), albedo=albedo, name="rooms")
    door = np.flatnonzero(t[:, n] > 0)  # the open rows of the dividing wall's column
    door = door[(door > 0) & (door < n - 1)]
    y = float(door.mean()) + 0.5
    start = min(max(2.0, n - v * frames / 2), 2 * n - 2.0) - 2.0  # along the path: the door half-way through
    script = [([PointLight((_ping_pong(start + v * k, 2.0, 2 * n - 2.0), y), intensity=INTENSITY)], []) for k in range(frames)]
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


def _l2(array: np.ndarray) -> float:
    """The L2 norm, summed without BLAS (whose threads spin on a busy machine: 10 ms for
    a 16^3 volume)."""
    return float(np.sqrt(np.square(array).sum()))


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
        key = (repr(sim.variant), digest(scene.transmittance), config.kernel, str(config.boundary), config.self_weight)
        solved = key + (digest(scene.dense_emission()), None if directional is None else digest(directional))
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
    difference, max |steady|, L2 of steady, the total light, the steady state plus the
    direct light, the frame's scene): unnormalised, so that a run can scale them by its
    brightest frame (a light switched off has a dark steady state). Lesson 14 reads it."""
    sim = dyn.sim
    total = dyn.total_light() if total is None else total
    indirect = sim.light.astype(np.float64)
    scene = dyn.base.replace(transmittance=dyn.transmittance(), emission=dyn.emission())
    directional = dyn.directional() if sim.variant.directional else None
    exact = steady.of(sim, scene, directional) + (total - indirect)  # the same direct light
    diff = total - exact
    return float(np.abs(diff).max()), _l2(diff), float(np.abs(exact).max()), _l2(exact), total, exact, scene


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
        key = (digest(scene.transmittance), repr(lights))
        if key not in self.fluence:
            self.fluence[key] = bounce_fluence(scene, lights, face_samples=self.face_samples)
        return self.fluence[key]


def compared_cells(transmittance: np.ndarray, base) -> np.ndarray:
    """Where a frame's light is compared with the physical reference: open cells of the
    frame's transmittance, not the base scene's emitters, and not beside a solid cell
    (face neighbours; the grid's edge counts as open), where one point a face leaves the
    reference far from converged (:func:`~flowlight.light.physical.bounce_fluence`)."""
    solid = transmittance <= 0
    beside = solid.copy()
    for axis in range(solid.ndim):
        for shift in (1, -1):
            moved = np.roll(solid, shift, axis=axis)
            edge = [slice(None)] * solid.ndim
            edge[axis] = 0 if shift == 1 else -1
            moved[tuple(edge)] = False
            beside |= moved
    return ~beside & ~base.dense_emission().any(axis=-1)


def model_errors(measured: list) -> list:
    """The model error in motion and at rest of a run's measured frames, ``measured``:
    (frame, total, exact, reference), each the compared cells' values. One scale for the
    run, the one that best fits the frames' steady states to their references (the
    flow's units are arbitrary but the same every frame; fitting each frame's own light
    would hide its lag), and each frame's difference relative to the largest reference
    of the frames measured (max, and L2 against the largest L2): a light switched off has
    a dark reference."""
    if not measured:
        return []
    scale = best_scale(np.concatenate([m[2] for m in measured]), np.concatenate([m[3] for m in measured]))
    top = max(float(np.abs(m[3]).max(initial=0.0)) for m in measured) or 1.0
    norm = max(_l2(m[3]) for m in measured) or 1.0

    def error(light, reference):
        diff = scale * light - reference
        return dict(max=float(np.abs(diff).max(initial=0.0)) / top, l2=_l2(diff) / norm)

    return [dict(frame=index, motion=error(total, ref), rest=error(exact, ref)) for index, total, exact, ref in measured]


def frame_seconds(dyn: DynamicSimulation, lights, objects, iterations: int, warm: bool) -> float:
    """One frame of ``dyn`` (``iterations``, from dark unless ``warm``) and a wait for the
    device, timed: the seconds a frame of every run of the section."""
    if not warm:
        dyn.sim.reset()
    start = time.perf_counter()
    dyn.frame(iterations, lights=lights, objects=objects)
    dyn.sim.finish()
    return time.perf_counter() - start


def run_frames(sim: Simulation, motion: Motion, iterations: int, *, warm: bool = True, path: str = "auto", scheme: str = "carry",
               steady: SteadyStates | None = None, keep: bool = False, physical: PhysicalReferences | None = None) -> dict:
    """Drive ``sim`` through ``motion``'s frames, ``iterations`` a frame, from dark each
    frame unless ``warm``. Per frame: its lag error (max, L2) and seconds; ``totals``
    (each frame's total light) with ``keep``. ``path`` and ``scheme`` as
    DynamicSimulation's (``accumulate``: the lpv's frame from its own injection). With
    ``physical``, ``model``: for its frames, the model error in motion (the frame's total
    light against the physical reference) and at rest (the frame's steady state against
    it), on :func:`compared_cells` (:func:`model_errors`)."""
    steady = SteadyStates() if steady is None else steady
    first_lights, first_objects = motion.frames[0]
    out = dict(max=[], l2=[], seconds=[], totals=[], model=[])
    raw, measured = [], []
    with DynamicSimulation(sim, lights=first_lights, objects=first_objects, path=path, scheme=scheme) as dyn:
        out["path"] = dyn.path
        for index, (lights, objects) in enumerate(motion.frames):
            out["seconds"].append(frame_seconds(dyn, lights, objects, iterations, warm))
            worst, l2, top, norm, total, exact, scene = lag_error(dyn, steady)
            raw.append((worst, l2, top, norm))
            if physical is not None and index in physical.frames:
                direct = total - sim.light.astype(np.float64)
                reference = physical.of(scene, dyn.lights) + direct
                mask = compared_cells(scene.transmittance, motion.scene)
                measured.append((index, total[mask], exact[mask], reference[mask]))
            if keep:
                out["totals"].append(total)
    top = max(r[2] for r in raw) or 1.0
    norm = max(r[3] for r in raw) or 1.0
    out["max"] = [r[0] / top for r in raw]
    out["l2"] = [r[1] / norm for r in raw]
    out["model"] = model_errors(measured)
    return out


def frame_ms(sim: Simulation, motion: Motion, iterations: int, *, warm: bool = True, scheme: str = "carry") -> tuple[float, str]:
    """The median milliseconds a frame after the first (which builds the device's
    programs) of ``sim`` through ``motion``, and the frame's path; no light is read (the
    timing of grids whose steady state costs too much to solve)."""
    first_lights, first_objects = motion.frames[0]
    with DynamicSimulation(sim, lights=first_lights, objects=first_objects, scheme=scheme) as dyn:
        seconds = [frame_seconds(dyn, lights, objects, iterations, warm) for lights, objects in motion.frames]
        return 1e3 * statistics.median(seconds[1:] or seconds), dyn.path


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
