"""Dynamic objects that occlude the flow.

:class:`Sphere` and :class:`Box`: their coverage of each cell (supersampled) scales the
transmittance: ``T' = T * (1 - coverage * opacity)``, the talk's "dynamic objects as
semi-occluded space", written into the scene between steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


@dataclass
class Sphere:
    """A sphere at ``centre`` (x, y[, z], cell units) of ``radius`` cells."""

    centre: tuple
    radius: float
    opacity: float = 1.0
    """1: blocks all the light through the cells it covers; less: semi-transparent."""

    def inside(self, points: np.ndarray) -> np.ndarray:
        c = np.asarray(self.centre, np.float64)
        return ((points - c) ** 2).sum(axis=-1) <= self.radius**2


@dataclass
class Box:
    """An axis-aligned box from ``low`` to ``high`` (x, y[, z], cell units)."""

    low: tuple
    high: tuple
    opacity: float = 1.0

    def inside(self, points: np.ndarray) -> np.ndarray:
        return ((points >= np.asarray(self.low)) & (points <= np.asarray(self.high))).all(axis=-1)


def coverage(shape, obj, samples: int = 4) -> np.ndarray:
    """The fraction of each cell inside ``obj``, from samples^d points per cell."""
    dims = len(shape)
    sub = (np.arange(samples) + 0.5) / samples
    offsets = np.stack(np.meshgrid(*([sub] * dims), indexing="ij"), axis=-1).reshape(-1, dims)
    centres_low = np.moveaxis(np.indices(shape)[::-1], 0, -1).astype(np.float64)  # (x, y[, z]) of cell corners
    total = np.zeros(shape)
    for off in offsets:
        total += obj.inside(centres_low + off)
    return total / len(offsets)


def with_objects(scene: Scene, objects, samples: int = 4) -> Scene:
    """The scene with the objects' coverage written into its transmittance."""
    t = scene.transmittance.astype(np.float64)
    for obj in objects:
        if not 0.0 <= obj.opacity <= 1.0:
            raise FlowlightError(f"opacity: {obj.opacity} is outside [0, 1]")
        t = t * (1.0 - coverage(scene.shape, obj, samples) * obj.opacity)
    return scene.replace(transmittance=t.astype(np.float32))
