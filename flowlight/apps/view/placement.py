"""Where the view puts what a scene does not place itself: the default point light and
sphere, and any position moved out of a wall into the nearest open cell.

Positions are (x, y, z) in cell units, y down (as :mod:`flowlight.apps.view.session`).
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.view import objects as view_objects
from flowlight.light.direct import PointLight
from flowlight.model.objects import Sphere
from flowlight.model.scene import Scene


def open_position(scene: Scene, position) -> tuple:
    """``position`` (x, y, z cells) where its cell is open; else the centre of the
    nearest open cell (a light set inside a wall would light nothing)."""
    nz, ny, nx = scene.shape
    cell = tuple(min(max(int(v), 0), n - 1) for v, n in zip(position[::-1], (nz, ny, nx)))
    if scene.transmittance[cell] > 0:
        return tuple(float(v) for v in position)
    open_cells = np.argwhere(scene.transmittance > 0)
    if not len(open_cells):
        return tuple(float(v) for v in position)
    centres = open_cells[:, ::-1] + 0.5
    best = centres[np.argmin(((centres - np.asarray(position, np.float64)) ** 2).sum(axis=1))]
    return tuple(float(v) for v in best)


def default_light(scene: Scene) -> PointLight:
    """A white point light under the ceiling (in the nearest open cell), its intensity
    growing with the grid's area (3000 at 24 cells, as docs/bounce.md lights the Cornell
    box)."""
    nz, ny, nx = scene.shape
    position = open_position(scene, (nx / 2, max(1.5, ny * 0.18), nz / 2))
    return PointLight(position, intensity=3000.0 * (max(scene.shape) / 24) ** 2)


def default_sphere(scene: Scene) -> Sphere:
    """The sphere a view starts with (:func:`flowlight.apps.view.objects.new_sphere`)."""
    return view_objects.new_sphere(scene.shape)
