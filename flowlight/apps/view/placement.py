"""Where the view puts what a scene does not place itself: the default point light and
sphere, in the scene's open space (:func:`open_region`, the largest connected open
region; the light under the ceiling where that region is farthest from its walls,
:func:`open_spot`), and any position moved out of a wall into the nearest open cell.

Positions are (x, y, z) in cell units, y down (as :mod:`flowlight.apps.view.session`).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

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


def open_region(scene: Scene) -> np.ndarray:
    """The largest connected open region of the scene (face-connected cells that let
    light through), a boolean grid (nz, ny, nx); all False where nothing is open."""
    labels, count = ndimage.label(scene.transmittance > 0)
    if count == 0:
        return np.zeros(scene.shape, bool)
    sizes = np.bincount(labels.ravel())[1:]
    return labels == 1 + int(np.argmax(sizes))


def open_spot(region: np.ndarray, row: int, preferred) -> tuple | None:
    """(x, z) in the horizontal slice ``row`` (y) of ``region`` farthest from its walls
    (the grid's edges count as walls): ``preferred`` (x, z) where it is within a cell of
    the farthest, else the centre of the farthest cell (the first of equally far ones,
    the nearest the slice's middle). None where the slice holds none of the region."""
    plane = region[:, row, :]  # (nz, nx)
    if not plane.any():
        return None
    distance = ndimage.distance_transform_edt(np.pad(plane, 1))[1:-1, 1:-1]
    nz, nx = plane.shape
    px, pz = (min(max(int(v), 0), n - 1) for v, n in zip(preferred, (nx, nz)))
    if plane[pz, px] and distance[pz, px] >= distance.max() - 1.0:
        return tuple(float(v) for v in preferred)
    far = np.argwhere(distance >= distance.max() - 1e-9)  # (z, x) of the farthest cells
    middle = np.array([nz / 2, nx / 2])
    z, x = far[np.argmin(((far + 0.5 - middle) ** 2).sum(axis=1))]
    return float(x) + 0.5, float(z) + 0.5


def default_light(scene: Scene) -> PointLight:
    """A white point light under the ceiling in the scene's open space: at the height
    of today's rule (0.18 of the grid's height, at least 1.5 cells), where the largest
    open region is farthest from its walls (:func:`open_spot`: the grid's middle where
    that is as far, as in a box; a room's middle, not a dividing wall, in two rooms),
    moved into the nearest open cell; its intensity growing with the grid's area (3000
    at 24 cells, as docs/bounce.md lights the Cornell box)."""
    nz, ny, nx = scene.shape
    x, y, z = nx / 2, max(1.5, ny * 0.18), nz / 2
    region = open_region(scene)
    row = min(int(y), ny - 1)
    if region.any() and not region[:, row, :].any():  # the region lies lower: its highest row
        row = int(np.flatnonzero(region.any(axis=(0, 2)))[0])
        y = row + 0.5
    spot = open_spot(region, row, (x, z)) if region.any() else None
    if spot is not None:
        x, z = spot
    position = open_position(scene, (x, y, z))
    return PointLight(position, intensity=3000.0 * (max(scene.shape) / 24) ** 2)


def default_sphere(scene: Scene) -> Sphere:
    """The sphere a view starts with (:func:`flowlight.apps.view.objects.new_sphere`):
    where that rule puts it when its centre lies in the scene's open space
    (:func:`open_region`) clear of the walls by its radius; else under the light
    (:func:`default_light`), as far down as the open space holds it."""
    sphere = view_objects.new_sphere(scene.shape)
    region = open_region(scene)
    if not region.any():
        return sphere
    clear = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1, 1:-1]
    nz, ny, nx = scene.shape
    cx, cy, cz = (min(max(int(v), 0), n - 1) for v, n in zip(sphere.centre, (nx, ny, nz)))
    if region[cz, cy, cx] and clear[cz, cy, cx] >= sphere.radius:
        return sphere
    lx, _, lz = default_light(scene).position
    column = clear[int(lz), :, int(lx)]
    rows = np.flatnonzero(column >= min(sphere.radius, column.max()))
    y = float(rows[-1]) + 0.5 if len(rows) else ny * 0.72
    return view_objects.new_sphere(scene.shape, (lx, y, lz))
