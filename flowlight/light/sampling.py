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

from flowlight.model.arrays import checked_array
from flowlight.model.errors import FlowlightError


def _check(light: np.ndarray, points: np.ndarray, name: str = "points"):
    light = np.asarray(light)
    if light.ndim not in (3, 4):
        raise FlowlightError(f"light: expected grid + (C,) of a 2D or 3D volume, got shape {light.shape}")
    dims = light.ndim - 1
    points = np.asarray(checked_array(name, points), dtype=np.float64)  # real numbers, finite
    if points.shape[-1:] != (dims,):
        raise FlowlightError(f"{name}: expected (..., {dims}) positions (x, y{', z' if dims == 3 else ''}), got shape {points.shape}")
    return light, points, dims


def interpolate(light: np.ndarray, points, dtype=np.float64) -> np.ndarray:
    """Bi/trilinear samples of ``light`` (grid + (C,)) at ``points`` (..., d) in (x, y[, z])
    cell units; returns (..., C) in ``dtype``.

    The blends are written out as ``a (1 - f) + b f``, along x first, then y, then z, in
    the order of ``shaders/render/sample_volume.glsl``. ``dtype`` float64 is the reference;
    float32 rounds every operation to float32 as a float32 GPU does, so the shader (its
    blends ``precise``) gives the same bits."""
    light, points, dims = _check(light, points)
    dtype = _working(dtype)
    grid = light.shape[:-1]
    flat = points.reshape(-1, dims).astype(dtype)
    # (x, y, z) -> numpy axis order (z, y, x), then to index space of cell centres
    u = flat[:, ::-1] - dtype.type(0.5)
    ends, fractions = [], []
    for k, n in enumerate(grid):
        uk = np.clip(u[:, k], dtype.type(0), dtype.type(n - 1))
        lower = np.minimum(np.floor(uk).astype(np.int64), max(n - 2, 0))
        ends.append(np.stack([lower, np.minimum(lower + 1, n - 1)]))  # (2, n)
        fractions.append((uk - lower.astype(dtype))[:, None])
    # the 2^d neighbouring cells, shape (2,) * d + (n, C): corner axes in numpy order
    index = tuple(e.reshape((1,) * k + (2,) + (1,) * (dims - 1 - k) + (-1,)) for k, e in enumerate(ends))
    values = np.asarray(light)[index].astype(dtype)
    one = dtype.type(1)
    for k in reversed(range(dims)):  # x (the last numpy axis) first
        values = values[..., 0, :, :] * (one - fractions[k]) + values[..., 1, :, :] * fractions[k]
    return values.reshape(points.shape[:-1] + (light.shape[-1],))


def sample(light: np.ndarray, points, normals=None, fudge: float = 1.0, dtype=np.float64) -> np.ndarray:
    """Samples at ``points``; with ``normals`` (same shape, unit length by convention,
    in cell units), the normal rule ``Ss + fudge * (Sn - Ss)`` with Sn one normal
    length along the normal. Returns (..., C) in ``dtype`` (see :func:`interpolate`:
    float32 is the shader's arithmetic, operation by operation)."""
    dtype = _working(dtype)
    ss = interpolate(light, points, dtype)
    if normals is None:
        return ss
    light, normals, _ = _check(light, normals, "normals")
    points = np.asarray(points, np.float64)
    if normals.shape != points.shape:
        raise FlowlightError(f"normals: shape {normals.shape} differs from the points' {points.shape}")
    if not np.isfinite(fudge):
        raise FlowlightError(f"fudge: {fudge} is not finite")
    sn = interpolate(light, points.astype(dtype) + normals.astype(dtype), dtype)
    return ss + dtype.type(fudge) * (sn - ss)


def _working(dtype) -> np.dtype:
    dtype = np.dtype(dtype)
    if dtype not in (np.float32, np.float64):
        raise FlowlightError(f"dtype: sampling computes in float32 or float64, not {dtype}")
    return dtype


def cell_centres(shape) -> np.ndarray:
    """The (x, y[, z]) centre of every cell, shape grid + (d,)."""
    idx = np.indices(shape).astype(np.float64) + 0.5
    return np.moveaxis(idx[::-1], 0, -1)
