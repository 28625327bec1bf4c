"""The 3D view's dynamic objects: spheres and boxes as the view adds, moves, picks and
saves them.

This module owns what the session does with one object apart from the simulation: a
new sphere or box sized to the grid (:func:`new_sphere`, :func:`new_box`), its centre
and a copy moved to a new centre kept inside the grid (:func:`centre`, :func:`moved`),
where a ray from the camera meets it (:func:`hit`, :func:`pick`: the nearest object
along the ray, walls not counted), and the object as plain data and back
(:func:`as_data`, :func:`from_data`: what the report and the saved view state hold).

Positions are (x, y, z) in cell units (DESIGN.md "Sampling the volume").
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere

MAX_OBJECTS = 8
"""The most objects a view holds (the GL resident frame takes 16; eight keep a class's
scene readable and the fixed-function mode's per-object lights cheap)."""


def _grid_xyz(shape) -> np.ndarray:
    nz, ny, nx = shape
    return np.array([nx, ny, nz], np.float64)


def half_size(obj) -> np.ndarray:
    """Half the object's extent along x, y, z (a sphere's radius on each)."""
    if isinstance(obj, Sphere):
        return np.full(3, float(obj.radius))
    return (np.asarray(obj.high, np.float64) - np.asarray(obj.low, np.float64)) / 2


def centre(obj) -> np.ndarray:
    """The object's centre (x, y, z), float64."""
    if isinstance(obj, Sphere):
        return np.asarray(obj.centre, np.float64)
    return (np.asarray(obj.low, np.float64) + np.asarray(obj.high, np.float64)) / 2


def moved(obj, new_centre, shape, margin: float = 1.0):
    """A copy of ``obj`` with its centre at ``new_centre``, pulled back so that the
    object stays ``margin`` cells inside the grid (the boundary walls)."""
    half = half_size(obj)
    grid = _grid_xyz(shape)
    low, high = margin + half, grid - margin - half
    c = np.where(low <= high, np.clip(np.asarray(new_centre, np.float64), low, high), grid / 2)
    if np.array_equal(c, centre(obj)):
        return obj  # not moved: kept bit for bit (a box's corners would round through its centre)
    if isinstance(obj, Sphere):
        return Sphere(tuple(float(v) for v in c), obj.radius, obj.opacity)
    return Box(tuple(float(v) for v in c - half), tuple(float(v) for v in c + half), obj.opacity)


def new_sphere(shape, where=None) -> Sphere:
    """A sphere sized to the grid (0.145 of its smallest side, at least 1.5 cells), at
    ``where`` (default: on the floor, a third of the way along x)."""
    nz, ny, nx = shape
    radius = max(1.5, 0.145 * min(shape))
    position = where if where is not None else (nx / 3, ny * 0.72, nz * 0.42)
    return moved(Sphere((0.0, 0.0, 0.0), radius), position, shape)


def new_box(shape, where=None) -> Box:
    """A box sized to the grid (0.22 of its smallest side across, a little taller than
    wide), at ``where`` (default: two thirds of the way along x, near the floor)."""
    nz, ny, nx = shape
    side = max(2.0, 0.22 * min(shape))
    half = np.array([side / 2, side * 0.6, side / 2])
    position = where if where is not None else (nx * 0.62, ny * 0.7, nz * 0.55)
    box = Box(tuple(-half), tuple(half))
    return moved(box, position, shape)


def overlaps(a, b) -> bool:
    """Whether the boxes around the objects ``a`` and ``b`` overlap (touching does not)."""
    return bool((np.abs(centre(a) - centre(b)) < half_size(a) + half_size(b)).all())


def clear_spot(obj, objects, shape, spacing: float = 0.5):
    """``obj`` where it overlaps none of ``objects``: where it is when clear, else at
    the nearest clear centre on a lattice of ``spacing`` cells that keeps it inside the
    grid (:func:`moved`'s margin), the nearer the camera (-z), then the lower x, the
    first of equally near ones; where it is when no spot is clear (a full grid)."""
    if not any(overlaps(obj, o) for o in objects):
        return obj
    half, grid, here = half_size(obj), _grid_xyz(shape), centre(obj)
    axes = [np.arange(lo, hi + 1e-9, spacing) if lo <= hi else np.array([g / 2]) for lo, hi, g in zip(1.0 + half, grid - 1.0 - half, grid)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    clear = np.ones(len(points), bool)
    for o in objects:
        clear &= ~(np.abs(points - centre(o)) < half + half_size(o)).all(axis=1)
    if not clear.any():
        return obj
    points = points[clear]
    distance = np.round(np.linalg.norm(points - here, axis=1), 9)
    return moved(obj, points[np.lexsort((points[:, 0], points[:, 2], distance))[0]], shape)


def hit(obj, origin, direction) -> float | None:
    """The distance along the ray (``origin`` + t ``direction``, t >= 0, ``direction``
    a unit vector) to where it enters ``obj``, or None when it misses (a ray starting
    inside an object hits it at 0)."""
    o, d = np.asarray(origin, np.float64), np.asarray(direction, np.float64)
    if isinstance(obj, Sphere):
        to = o - np.asarray(obj.centre, np.float64)
        b = float(to @ d)
        disc = b * b - (float(to @ to) - obj.radius**2)
        if disc < 0:
            return None
        root = math.sqrt(disc)
        near, far = -b - root, -b + root
    else:  # a box: the slab method
        low, high = np.asarray(obj.low, np.float64), np.asarray(obj.high, np.float64)
        near, far = -math.inf, math.inf
        for axis in range(3):
            if abs(d[axis]) < 1e-12:
                if not low[axis] <= o[axis] <= high[axis]:
                    return None
                continue
            t0, t1 = sorted(((low[axis] - o[axis]) / d[axis], (high[axis] - o[axis]) / d[axis]))
            near, far = max(near, t0), min(far, t1)
        if near > far:
            return None
    if far < 0:
        return None
    return max(near, 0.0)


def pick(objects, origin, direction) -> int | None:
    """The index of the nearest object the ray meets, or None."""
    best, index = math.inf, None
    for i, obj in enumerate(objects):
        t = hit(obj, origin, direction)
        if t is not None and t < best:
            best, index = t, i
    return index


def as_data(obj) -> dict:
    """The object as plain data: ``{"kind": "sphere", "centre": [x, y, z], "radius": r}``
    or ``{"kind": "box", "low": [...], "high": [...]}``, with its ``opacity``."""
    if isinstance(obj, Sphere):
        return {"kind": "sphere", "centre": [float(v) for v in obj.centre], "radius": float(obj.radius), "opacity": float(obj.opacity)}
    return {"kind": "box", "low": [float(v) for v in obj.low], "high": [float(v) for v in obj.high], "opacity": float(obj.opacity)}


def _xyz(data: dict, name: str) -> tuple:
    value = data.get(name)
    if not (isinstance(value, list) and len(value) == 3 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)):
        raise FlowlightError(f"{name} is not three finite numbers")
    return tuple(float(v) for v in value)


def from_data(data) -> Sphere | Box:
    """The object :func:`as_data` gave; anything else is a :class:`FlowlightError`
    saying what is wrong."""
    if not isinstance(data, dict):
        raise FlowlightError("an object is not a JSON object")
    opacity = data.get("opacity", 1.0)
    if not (isinstance(opacity, (int, float)) and 0.0 <= opacity <= 1.0):
        raise FlowlightError(f"opacity {opacity!r} is not a number in [0, 1]")
    if data.get("kind") == "sphere":
        radius = data.get("radius")
        if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0):
            raise FlowlightError(f"radius {radius!r} is not a positive number")
        return Sphere(_xyz(data, "centre"), float(radius), float(opacity))
    if data.get("kind") == "box":
        low, high = _xyz(data, "low"), _xyz(data, "high")
        if not all(h > lo for lo, h in zip(low, high)):
            raise FlowlightError(f"box high {list(high)} does not exceed low {list(low)} on every axis")
        return Box(low, high, float(opacity))
    raise FlowlightError(f"object kind {data.get('kind')!r} is not sphere or box")


__all__ = ["MAX_OBJECTS", "as_data", "centre", "clear_spot", "from_data", "half_size", "hit", "moved", "overlaps", "new_box", "new_sphere", "pick"]
