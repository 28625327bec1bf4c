"""The cells the 3D view samples (issue 24): what its picture can read of the volume.

The view reads the volume only by trilinear samples (``shaders/render/sample_volume.glsl``,
:func:`flowlight.light.sampling.sample`): the normal rule at a surface point p takes
``sample(p)`` and ``sample(p + n)`` (n a unit normal), each of them the 2 x 2 x 2 cells
around it (per axis ``lo = floor(clamp(p - 0.5, 0, n - 1))``, at most ``n - 2``, and
``lo + 1``). Its samples lie on the walls (drawn per pixel on the merged walls, the vertex
colours at the cell faces' corners, the auto exposure's wall vertices: all on the scene's
wall triangles) and on or around the objects (their surfaces per pixel, the
fixed-function shell's eight points ``centre + radius d`` or the box's corners, each with
its unit normal). So the cells the view can touch are, per wall triangle, the footprint
of its bounding box and of that box moved one cell along its normals, and per object the
footprint of its bounding box grown by one cell, and by :data:`MARGIN` cells besides,
so that a rasterised point a rounding outside its triangle is still inside. The walls
need no margin: their triangles' corners lie on integer coordinates, where ``p - 0.5``
is half a cell from the nearest change of ``floor``, and so does a point one cell along
their axis-aligned normals.

This module owns :class:`SampledCells`: the wall band made once per scene's walls, and
:meth:`SampledCells.cells`, the band plus the objects' boxes of this frame (bool, grid);
and :class:`SampledRead`, the session's read-out by them
(:meth:`~flowlight.light.dynamic.DynamicSimulation.total_light` ``wanted=``), which
reads every cell instead while an overlay that reads other cells is on (the slice view,
the error overlay, the lag), and where the light is not read that way (the host path,
cascades, the lpv's coefficients, GL: drawn from its textures, or read back whole).
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.view import objects as view_objects
from flowlight.render.surfaces import Surfaces

MARGIN = 1
"""Cells added on every side of an object's sample footprint (a point a rounding off its triangle)."""


def footprint(low: np.ndarray, high: np.ndarray, shape, margin: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The cells, (first, stop) per numpy axis as (m, 3) int arrays, whose trilinear
    weights any point of the (x, y, z) boxes ``[low, high]`` ((m, 3) each, cell units)
    can use, grown by ``margin`` cells and clamped to the grid ``shape`` (numpy order)."""
    n = np.asarray(shape[::-1], np.int64)  # x y z
    def lower(p):  # the lower cell of a sample at p, as sampling's: clamped, at most n - 2
        return np.minimum(np.floor(np.clip(np.asarray(p, np.float64) - 0.5, 0, n - 1)).astype(np.int64), np.maximum(n - 2, 0))

    first = np.maximum(lower(low) - margin, 0)
    last = np.minimum(lower(high) + 1 + margin, n - 1)
    return first[:, ::-1], last[:, ::-1] + 1  # numpy order


def mark_boxes(shape, first: np.ndarray, stop: np.ndarray) -> np.ndarray:
    """A bool grid of ``shape`` (3D), True in every box [first, stop) (per numpy axis,
    (m, 3) each): a difference array summed along each axis."""
    d = np.zeros(tuple(n + 1 for n in shape), np.int32)
    for corner in range(8):
        bits = [(corner >> k) & 1 for k in range(3)]
        at = tuple(np.where(bit, stop[:, k], first[:, k]) for k, bit in enumerate(bits))
        np.add.at(d, at, (-1) ** sum(bits))
    for axis in range(3):
        np.cumsum(d, axis=axis, out=d)
    return d[: shape[0], : shape[1], : shape[2]] > 0


def wall_band(shape, surfaces: list[Surfaces]) -> np.ndarray:
    """The cells the samples on ``surfaces``' triangles can read (see the module), bool grid."""
    firsts, stops = [], []
    for surf in surfaces:
        if not len(surf.triangles):
            continue
        corners = np.asarray(surf.positions, np.float64)[surf.triangles]  # (m, 3 vertices, xyz)
        ahead = corners + np.asarray(surf.normals, np.float64)[surf.triangles]
        both = np.concatenate([corners, ahead], axis=1)
        first, stop = footprint(both.min(axis=1), both.max(axis=1), shape)
        firsts.append(first)
        stops.append(stop)
    if not firsts:
        return np.zeros(shape, bool)
    return mark_boxes(shape, np.concatenate(firsts), np.concatenate(stops))


class SampledCells:
    """The cells the view samples for ``shape``'s walls (see the module): the band made
    once from ``walls`` (each a :class:`~flowlight.render.surfaces.Surfaces`: the cell
    faces, the merged walls), the objects' boxes added per call."""

    def __init__(self, shape, walls: list[Surfaces]):
        self.shape = tuple(int(n) for n in shape)
        self.band = wall_band(self.shape, walls)
        self.band.setflags(write=False)

    def cells(self, objects) -> np.ndarray:
        """The band plus, per object (spheres, boxes), the footprint of its bounding box
        grown by one cell (its surface's samples one cell along its normals, the
        fixed-function shell's eight points) and :data:`MARGIN`: bool, grid."""
        out = self.band.copy()
        for obj in objects:
            centre, half = view_objects.centre(obj), view_objects.half_size(obj)
            first, stop = footprint((centre - half - 1.0)[None], (centre + half + 1.0)[None], self.shape, MARGIN)
            out[tuple(slice(a, b) for a, b in zip(first[0], stop[0]))] = True
        return out


class SampledRead:
    """A view session's read-out of the light at the cells its picture samples alone
    (see the module). ``on``: whether it may (tests compare against off); ``partial``:
    whether the volume last read holds the light only at those cells (the others the
    flow's light alone). The session's public parts it reads: ``settings``, ``sim``,
    ``dyn``, ``scene``, ``walls``, ``pixel_walls``, ``objects``."""

    def __init__(self):
        self.on = True
        self.partial = False
        self._cells = None  # SampledCells, made at the first read

    def applies(self, session) -> bool:
        """Whether ``session``'s read-out may hold the light at the sampled cells alone."""
        s = session.settings
        return not (not self.on or s.slices or s.errors or s.lag or session.sim.variant.coefficients
                    or getattr(session.dyn, "cascaded", False) or session.dyn.path != "device"
                    or session.sim.backend.name != "opencl")  # the read-out that traces the wanted cells alone

    def wanted(self, session):
        """The cells ``session``'s picture samples this frame (bool, grid), or None (every
        cell) where :meth:`applies` says no."""
        if not self.applies(session):
            return None
        if self._cells is None:
            self._cells = SampledCells(session.scene.shape, [session.walls, session.pixel_walls])
        return self._cells.cells(session.objects)

    def read(self, session) -> np.ndarray:
        """``session``'s light, grid + (C,) float32: at the :meth:`wanted` cells, or whole."""
        wanted = self.wanted(session)
        self.partial = wanted is not None
        return whole_light(session.dyn) if wanted is None else session.dyn.total_light(np.float32, wanted=wanted)


def whole_light(dyn) -> np.ndarray:
    """Every cell's light of a view's frame ``dyn`` (one grid's or the cascades'), grid + (C,) float32."""
    return dyn.total_light(np.float32)


__all__ = ["MARGIN", "SampledCells", "SampledRead", "footprint", "mark_boxes", "wall_band", "whole_light"]
