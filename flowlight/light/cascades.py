"""Cascades: a scene larger than one grid lit at the cost of a few small ones
(DESIGN.md "Cascades", issue 23 item 3), for both models on every engine.

:class:`Cascades` holds ``levels`` nested grids of the same ``cells`` per axis, level i
with cells ``2**i`` scene cells wide (:class:`Level`), each placed around a centre (the
view's camera, a scene's centre) and snapped to its own cell lattice, so that the levels
nest cell on cell and a moved centre shifts whole cells. Each level is an ordinary
:class:`~flowlight.solve.Simulation` of a coarsened copy of the scene
(:func:`level_scene`: a block solid where any of its cells is, else its mean
transmittance; the emission ``scale**2`` times the block's mean, the lights' intensity
``scale**(1 - d)`` times theirs, so that the steady state matches the fine one's to first
order) driven by
its own :class:`~flowlight.light.dynamic.DynamicSimulation`, either model, any engine,
either frame path.

A frame (:meth:`Cascades.frame`) runs the coarsest level first, then each finer one with
its outer ring of cells fed from the level above it (:func:`ring_feed`): the ring is solid
and holds, through the frame's scratchpad, the coarser level's light at its cells, the
Dirichlet boundary the finer level's own iterations read. A light far from the centre
(outside a fine level) lights that level through the ring. The read-out
(:meth:`Cascades.light_at`, :meth:`Cascades.light`) takes the finest level covering a
point, blended with the next coarser over ``margin`` cells near its edge.

    cascades = Cascades(scene, levels=3, cells=16, centre=(64, 64, 64), backend="opencl")
    for t in range(100):
        cascades.frame(lights=[PointLight((64 + t, 60, 64), intensity=1e4)])
    light = cascades.light()          # the scene's grid + (C,), the blended indirect light

Layer: :mod:`flowlight.light`; drives :class:`flowlight.solve.Simulation`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from flowlight.light.direct import DirectionalLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.light.sampling import interpolate
from flowlight.model.errors import FlowlightError
from flowlight.model.frame import check_objects, listed, number
from flowlight.model.lpv import constants
from flowlight.model.objects import Box, Sphere
from flowlight.model.scene import Scene
from flowlight.solve.simulation import Simulation

@dataclass(frozen=True)
class Level:
    """Level ``index`` of a cascade: ``cells`` per axis, each ``scale = 2**index`` scene
    cells wide, its cell [0, ..., 0]'s low corner at ``origin`` ((x, y[, z]) scene cell
    units, a multiple of ``scale``); ``ring``: its outer cells are the boundary fed from
    the coarser level (every level but the coarsest)."""

    index: int
    cells: int
    origin: tuple
    ring: bool

    @property
    def scale(self) -> int:
        return 2**self.index

    @property
    def dims(self) -> int:
        return len(self.origin)

    def to_level(self, points) -> np.ndarray:
        """Scene positions (..., d) in (x, y[, z]) as this level's cell units."""
        return (np.asarray(points, np.float64) - np.asarray(self.origin, np.float64)) / self.scale

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners in scene units of what the level computes: its cells less
        the ring."""
        inset = self.scale if self.ring else 0
        low = np.asarray(self.origin, np.float64) + inset
        return low, low + self.cells * self.scale - 2 * inset

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners in scene units of the level's whole grid (the ring included)."""
        low = np.asarray(self.origin, np.float64)
        return low, low + self.cells * self.scale

    def weight(self, points, margin: float) -> np.ndarray:
        """The blend weight of this level at scene ``points`` (..., d): 1 deeper than
        ``margin`` of its cells inside the centres of its computed cells, falling
        linearly to 0 at them (and 0 outside)."""
        u = self.to_level(points)
        low = 1.5 if self.ring else 0.5
        high = self.cells - low
        depth = np.minimum(u - low, high - u).min(axis=-1)
        if margin <= 0:
            return (depth >= 0).astype(np.float64)
        return np.clip(depth / margin, 0.0, 1.0)


def scene_centre(scene: Scene) -> tuple:
    """The centre of ``scene``'s grid, (x, y[, z]) scene units: where cascades are placed by default."""
    return tuple(n / 2 for n in scene.shape[::-1])


def placement(centre, dims: int, cells: int, levels: int) -> list[Level]:
    """The levels around ``centre`` ((x, y[, z]) scene units), finest first: level i's
    origin is the multiple of its scale nearest to ``centre - cells * scale / 2`` (a tie
    goes up)."""
    if not isinstance(cells, int) or cells < 8 or cells % 2:
        raise FlowlightError(f"cells: {cells!r} is not an even whole number >= 8")
    if not isinstance(levels, int) or not 1 <= levels <= 8:
        raise FlowlightError(f"levels: {levels!r} is not a whole number from 1 to 8")
    c = np.asarray(centre, np.float64)
    if c.shape != (dims,) or not np.isfinite(c).all():
        raise FlowlightError(f"centre: {centre!r} is not {dims} finite numbers (x, y{', z' if dims == 3 else ''})")
    out = []
    for i in range(levels):
        s = 2**i
        origin = tuple(int(s * np.floor((x - cells * s / 2) / s + 0.5)) for x in c)  # ties upwards
        out.append(Level(i, cells, origin, ring=i < levels - 1))
    return out


def _window(array: np.ndarray, start, size: int) -> np.ndarray:
    """The cube ``array[start : start + size]`` along each of its first len(start) axes
    (numpy order), zeros where it leaves the array."""
    dims = len(start)
    out = np.zeros((size,) * dims + array.shape[dims:], array.dtype)
    src, dst = [], []
    for a, n in zip(start, array.shape):
        lo, hi = max(a, 0), min(a + size, n)
        if hi <= lo:
            return out
        src.append(slice(lo, hi))
        dst.append(slice(lo - a, hi - a))
    out[tuple(dst)] = array[tuple(src)]
    return out


def _blocks(array: np.ndarray, dims: int, s: int) -> np.ndarray:
    """The mean over each block of s^d cells (the first ``dims`` axes)."""
    n = array.shape[0] // s
    shape = sum(((n, s) for _ in range(dims)), ()) + array.shape[dims:]
    return array.reshape(shape).mean(axis=tuple(range(1, 2 * dims, 2)), dtype=np.float64)


def _ring(cells: int, dims: int) -> np.ndarray:
    """The outer ring's cells of a grid of ``cells``^d, a boolean grid."""
    inner = np.zeros((cells,) * dims, bool)
    inner[(slice(1, -1),) * dims] = True
    return ~inner


def level_scene(scene: Scene, level: Level) -> Scene:
    """The scene as ``level`` sees it: over each block of its ``scale``^d scene cells,
    solid where any of its cells is (walls do not leak; they grow to the block), else the
    mean transmittance; ``scale**2`` times the mean emission (a random walk's
    steady state scales with the square of the cell width, DESIGN.md "Cascades"); the mean albedo of
    its solid cells; scene cells outside the scene count as solid, dark and black (the scene's
    dark boundary); the ring (if any) solid, dark and black, its light fed each frame."""
    s, n, dims = level.scale, level.cells, scene.dims
    start = [o for o in level.origin[::-1]]  # numpy axis order
    fine = n * s
    t_fine = _window(scene.transmittance, start, fine)
    solid = _blocks((t_fine == 0).astype(np.float32), dims, s)
    t = np.where(solid > 0, 0.0, _blocks(t_fine, dims, s))  # any solid cell makes the block solid
    e = s * s * _blocks(_window(scene.dense_emission(), start, fine), dims, s)
    albedo = None
    if scene.albedo is not None:  # the mean over the block's solid cells
        walls = (t_fine == 0)[..., None] * _window(scene.albedo, start, fine)
        albedo = _blocks(walls, dims, s) / np.maximum(solid, 1e-30)[..., None]
    if level.ring:
        ring = _ring(n, dims)
        t[ring], e[ring] = 0.0, 0.0
        if albedo is not None:
            albedo[ring] = 0.0
    return Scene(transmittance=t.astype(np.float32), emission=e.astype(np.float32),
                 albedo=None if albedo is None else albedo.astype(np.float32), name=f"{scene.name} level {level.index}".strip())


def level_lights(lights, level: Level):
    """The lights ``level`` injects, in its cell units: those inside its box
    (:meth:`Level.box`; the others reach it through its ring), their intensity times
    ``scale**(1 - d)``: the bounce a level casts sits one of its cells from an absorbing
    wall, ``scale`` times farther than the scene's, and the spread is 1/r in 2D, 1/r^2 in
    3D (DESIGN.md "Cascades")."""
    low, high = level.box()
    gain = 2.0 ** (level.index * (1 - level.dims))
    out = []
    for light in lights:
        p = np.asarray(light.position, np.float64)
        if ((p >= low) & (p < high)).all():
            position = tuple(float(x) for x in level.to_level(p))
            out.append(dataclasses.replace(light, position=position, intensity=light.intensity * gain))
    return out


def level_objects(objects, level: Level):
    """The objects in ``level``'s cell units (each level writes those that cover it)."""
    out = []
    for obj in objects:
        if isinstance(obj, Sphere):
            out.append(Sphere(tuple(level.to_level(obj.centre)), obj.radius / level.scale, obj.opacity))
        else:
            out.append(Box(tuple(level.to_level(obj.low)), tuple(level.to_level(obj.high)), obj.opacity))
    return out


class RingFeed:
    """The ring cells of a level with a coarser one: their indices, their centres in the
    coarser level's units, and (for the lpv) the inward axis and sign of each ring cell
    that faces the level's computed cells."""

    def __init__(self, fine: Level, coarse: Level):
        n, dims = fine.cells, fine.dims
        index = np.argwhere(_ring(n, dims))  # numpy order
        border = (index == 0) | (index == n - 1)
        face = border.sum(axis=1) == 1  # a ring cell beside a computed cell: on one face only
        self.cells = index[face]
        self.keys = list(map(tuple, self.cells.tolist()))  # the scratchpad's cells
        centres = (self.cells[:, ::-1] + 0.5) * fine.scale + np.asarray(fine.origin, np.float64)
        self.points = coarse.to_level(centres)  # (x, y[, z]) in the coarse level's units
        axis_np = np.argmax(border[face], axis=1)  # the numpy axis the ring cell is on the face of
        self.axis = dims - 1 - axis_np  # its world axis (x = 0)
        self.sign = np.where(self.cells[np.arange(len(self.cells)), axis_np] == 0, 1.0, -1.0)  # inward

    def values(self, coarse_sim, dims: int) -> np.ndarray:
        """(n, C) float32: the emission that holds each ring cell at the coarse level's
        light: the flow's light itself (a solid cell with emission E holds E); for the lpv
        the isotropic light that sends the same flux inwards as the coarse coefficients
        u, ``Y0 * max(0, u0 + (c0a / c00) * (inward . u_a))`` (the scratchpad is isotropic)."""
        if not coarse_sim.variant.coefficients:
            return np.maximum(interpolate(coarse_sim.light, self.points), 0.0).astype(np.float32)
        v = coarse_sim.coefficients  # grid + (C, d + 1)
        shape = v.shape
        u = interpolate(v.reshape(shape[:-2] + (-1,)), self.points).reshape(len(self.points), shape[-2], shape[-1])
        k = constants(dims, coarse_sim.config.faces)  # the level's own face rule
        along = u[np.arange(len(u)), :, 1 + self.axis] * self.sign[:, None]
        return (k["Y0"] * np.maximum(0.0, u[:, :, 0] + (k["c0a"] / k["c00"]) * along)).astype(np.float32)


class Cascades:
    """Nested grids over ``scene`` (see the module): ``levels`` of ``cells`` per axis
    around ``centre`` (scene units; default the scene's centre), each a
    :class:`~flowlight.solve.Simulation` on ``backend`` of ``model`` (``kernel``,
    ``precision``, ``options`` as a simulation's; a dark boundary), framed by a
    :class:`~flowlight.light.dynamic.DynamicSimulation` (``path``). ``iterations``: a
    frame's iterations, one number or one a level (finest first). ``feed``: fill the
    rings from the coarser level (False: dark rings, for the tests). ``margin``: the
    blend's width in a level's cells."""

    def __init__(self, scene: Scene, *, levels: int = 3, cells: int = 16, centre=None, backend="numpy", model="flow",
                 kernel=None, precision: str = "float32", options=None, iterations=4, lights=(), objects=(), feed: bool = True,
                 margin: float = 2.0, path: str = "auto"):
        if not isinstance(scene, Scene):
            raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
        if scene.axis_transmittance is not None:
            raise FlowlightError("axis_transmittance: cascades coarsen the transmittance T only; this scene has A")
        margin = number(margin, "margin")  # finite, >= 0: one line otherwise
        self.scene = scene
        self.centre = scene_centre(scene) if centre is None else tuple(float(v) for v in centre)
        self.levels = placement(self.centre, scene.dims, cells, levels)
        self.iterations = self._iterations(iterations)
        self.feed, self.margin = bool(feed), float(margin)
        self._settings = dict(backend=backend, model=model, kernel=kernel, precision=precision, options=options)
        self._path = path
        self.sims, self.frames, self.rings = [], [], []
        self.lights, self.objects = [], []
        try:
            for level in self.levels:
                self._add(level)
            self.rings = [RingFeed(fine, coarse) for fine, coarse in zip(self.levels, self.levels[1:])]
            self.move(lights=lights, objects=objects)
        except BaseException:
            self.release()
            raise

    def _add(self, level: Level, index: int | None = None) -> None:
        """Level ``level``'s simulation and frame, appended (or put in at ``index``)."""
        sim = Simulation(level_scene(self.scene, level), **self._settings)
        try:
            dyn = DynamicSimulation(sim, path=self._path)
        except BaseException:
            sim.release()
            raise
        if index is None:
            self.sims.append(sim)
            self.frames.append(dyn)
        else:
            self.sims[index], self.frames[index] = sim, dyn

    def recentre(self, centre) -> list[int]:
        """Place the levels around a new ``centre`` (scene units; the view's camera): a
        level whose origin moves (by whole cells of its own) is made again from the
        scene, its light carried over where the old and new grids overlap (the lpv's as
        isotropic light, its mean; dark elsewhere), with the current lights and objects.
        Returns the indices of the levels made again."""
        levels = placement(centre, self.scene.dims, self.levels[0].cells, len(self.levels))
        self.centre = tuple(float(v) for v in centre)
        moved = [i for i, (old, new) in enumerate(zip(self.levels, levels)) if old.origin != new.origin]
        for i in moved:
            old, new = self.levels[i], levels[i]
            light = self.sims[i].light
            self.frames[i].release()
            self.sims[i].release()
            self._add(new, i)
            shift = [(a - b) // new.scale for a, b in zip(old.origin[::-1], new.origin[::-1])]  # numpy order, whole cells
            self.sims[i].set_light(_window(light, [-k for k in shift], new.cells))
            self.levels[i] = new
        if moved:
            self.rings = [RingFeed(fine, coarse) for fine, coarse in zip(self.levels, self.levels[1:])]
            self.move(lights=self.lights, objects=self.objects)
        return moved

    def _iterations(self, iterations) -> list[int]:
        values = [iterations] * len(self.levels) if isinstance(iterations, int) else list(iterations)
        if len(values) != len(self.levels) or not all(isinstance(i, int) and i >= 0 for i in values):
            raise FlowlightError(f"iterations: {iterations!r} is not a whole number >= 0 or one a level ({len(self.levels)})")
        return values

    @property
    def model(self) -> str:
        return self.sims[0].model

    @property
    def path(self) -> str:
        """The frames' path (``device`` or ``host``), the finest level's."""
        return self.frames[0].path

    def move(self, lights=None, objects=None) -> None:
        """New lights and/or objects (scene units; None: unchanged) for the next frame."""
        if lights is not None:
            lights = listed(lights, "lights")
            for light in lights:
                if isinstance(light, DirectionalLight):
                    raise FlowlightError("lights: a DirectionalLight (sun) enters each level through its solid ring; cascades take point and spot lights")
            for level, dyn in zip(self.levels, self.frames):
                dyn.move(lights=level_lights(lights, level))
            self.lights = lights
        if objects is not None:
            objects = check_objects(objects, self.scene.dims)
            for level, dyn in zip(self.levels, self.frames):
                dyn.move(objects=level_objects(objects, level))
            self.objects = objects

    def frame(self, iterations=None, *, lights=None, objects=None) -> None:
        """One frame: move what moved, then the coarsest level's frame, then each finer
        level's with its ring fed from the level above it (as that level stands after
        its frame), each its own iterations."""
        counts = self.iterations if iterations is None else self._iterations(iterations)
        self.move(lights=lights, objects=objects)
        for i in reversed(range(len(self.levels))):
            dyn = self.frames[i]
            if i < len(self.rings) and self.feed:
                ring = self.rings[i]
                values = ring.values(self.sims[i + 1], self.scene.dims)
                dyn.scratchpad.replace(ring.keys, values, what=f"cascades: level {i}'s ring")
            dyn.frame(counts[i])

    def finish(self) -> None:
        for sim in self.sims:
            sim.finish()

    # ------------------------------------------------------------------ read-out
    def light_at(self, points) -> np.ndarray:
        """The blended indirect light at scene ``points`` (..., d) in (x, y[, z]):
        ``(..., C)`` float64, the coarsest level's, then each finer level's over it by
        its :meth:`Level.weight`."""
        points = np.asarray(points, np.float64)
        if points.shape[-1:] != (self.scene.dims,):
            raise FlowlightError(f"points: expected (..., {self.scene.dims}) positions, got shape {points.shape}")
        out = None
        for level, sim in zip(reversed(self.levels), reversed(self.sims)):
            value = interpolate(sim.light, level.to_level(points))
            if out is None:
                out = value
            else:
                w = level.weight(points, self.margin)[..., None]
                out = (1.0 - w) * out + w * value
        return out

    def light(self) -> np.ndarray:
        """:meth:`light_at` every scene cell's centre: the scene's grid + (C,) float64."""
        shape = self.scene.shape
        centres = np.moveaxis(np.indices(shape)[::-1], 0, -1) + 0.5
        return self.light_at(centres)

    def level_light(self, index: int) -> np.ndarray:
        """Level ``index``'s own light, its grid + (C,)."""
        return self.sims[index].light

    def describe(self) -> list[str]:
        """One line a level: its index, cell width, extent in scene units and engine."""
        out = []
        for level, sim in zip(self.levels, self.sims):
            low, high = level.extent()
            box = " x ".join(f"[{a:g}, {b:g})" for a, b in zip(low, high))
            out.append(f"level {level.index}: {level.cells}^{level.dims} cells {level.scale} wide, {box}, {sim.engine} {self.frames[level.index].path}")
        return out

    def release(self) -> None:
        for dyn in self.frames:
            dyn.release()
        for sim in self.sims:
            sim.release()
        self.frames, self.sims = [], []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
