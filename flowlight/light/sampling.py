"""Sampling the volume (DESIGN.md "Sampling the volume").

Positions are in cell units with x along the last numpy axis: cell ``[k, j, i]`` has its
centre at (x, y, z) = (i + 0.5, j + 0.5, k + 0.5), cell ``[j, i]`` in 2D at
(i + 0.5, j + 0.5). Between centres the light is interpolated bilinearly (2D) or
trilinearly (3D); beyond the outermost centres each coordinate clamps to the edge.

With normals, the talk's gradient rule: Ss = sample(p), Sn = sample(p + n), and
``light = Ss + F * (Sn - Ss)``, F the fudge factor.
"""

from __future__ import annotations

import numpy as np

from flowlight.model.errors import FlowlightError


def _check(light: np.ndarray, points: np.ndarray, name: str = "points"):
    light = np.asarray(light)
    if light.ndim not in (3, 4):
        raise FlowlightError(f"light: expected grid + (C,) of a 2D or 3D volume, got shape {light.shape}")
    dims = light.ndim - 1
    points = np.asarray(points, dtype=np.float64)
    if points.shape[-1:] != (dims,):
        raise FlowlightError(f"{name}: expected (..., {dims}) positions (x, y{', z' if dims == 3 else ''}), got shape {points.shape}")
    if not np.isfinite(points).all():
        raise FlowlightError(f"{name}: positions must be finite")
    return light, points, dims


def interpolate(light: np.ndarray, points) -> np.ndarray:
    """Bi/trilinear samples of ``light`` (grid + (C,)) at ``points`` (..., d) in (x, y[, z])
    cell units; returns (..., C) float64."""
    light, points, dims = _check(light, points)
    grid = light.shape[:-1]
    flat = points.reshape(-1, dims)
    # (x, y, z) -> numpy axis order (z, y, x), then to index space of cell centres
    u = flat[:, ::-1] - 0.5
    lo = np.empty(u.shape, np.int64)
    frac = np.empty(u.shape)
    for k, n in enumerate(grid):
        uk = np.clip(u[:, k], 0.0, n - 1.0)
        i0 = np.minimum(np.floor(uk).astype(np.int64), max(n - 2, 0))
        lo[:, k] = i0
        frac[:, k] = uk - i0
    values = np.asarray(light, np.float64)
    out = np.zeros((len(flat), light.shape[-1]))
    for corner in np.ndindex(*(2,) * dims):
        weight = np.ones(len(flat))
        index = []
        for k, (c, n) in enumerate(zip(corner, grid)):
            weight *= frac[:, k] if c else 1.0 - frac[:, k]
            index.append(np.minimum(lo[:, k] + c, n - 1))
        out += weight[:, None] * values[tuple(index)]
    return out.reshape(points.shape[:-1] + (light.shape[-1],))


def sample(light: np.ndarray, points, normals=None, fudge: float = 1.0) -> np.ndarray:
    """Samples at ``points``; with ``normals`` (same shape, unit length by convention,
    in cell units), the normal rule ``Ss + fudge * (Sn - Ss)`` with Sn one normal
    length along the normal. Returns (..., C) float64."""
    ss = interpolate(light, points)
    if normals is None:
        return ss
    light, normals, _ = _check(light, normals, "normals")
    points = np.asarray(points, np.float64)
    if normals.shape != points.shape:
        raise FlowlightError(f"normals: shape {normals.shape} differs from the points' {points.shape}")
    if not np.isfinite(fudge):
        raise FlowlightError(f"fudge: {fudge} is not finite")
    sn = interpolate(light, points + normals)
    return ss + float(fudge) * (sn - ss)


def cell_centres(shape) -> np.ndarray:
    """The (x, y[, z]) centre of every cell, shape grid + (d,)."""
    idx = np.indices(shape).astype(np.float64) + 0.5
    return np.moveaxis(idx[::-1], 0, -1)
