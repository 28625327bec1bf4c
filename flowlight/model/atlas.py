"""The sliced 2D atlas: a 3D volume as tiles on one 2D image (DESIGN.md).

Slice z of a ``(nz, ny, nx)`` volume sits at tile column ``z % cols`` and tile row
``z // cols``, tile row 0 at the top, without gutters:
``atlas[(z // cols) * ny + y, (z % cols) * nx + x] = V[z, y, x]``. Tiles past the last
slice (when nz does not fill the last row) are zero.
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.model.errors import FlowlightError


def atlas_columns(nz: int) -> int:
    """The default number of tile columns: the smallest with cols * cols >= nz,
    which keeps the atlas near square (16 slices: 4 x 4, as in the talk's figure)."""
    if nz < 1:
        raise FlowlightError(f"atlas: {nz} slices")
    return math.isqrt(nz - 1) + 1


def atlas_shape(volume_shape: tuple[int, int, int], cols: int | None = None) -> tuple[int, int, int]:
    """(rows, cols, ...) -> the atlas's (height, width) and the tile columns used."""
    nz, ny, nx = volume_shape
    cols = atlas_columns(nz) if cols is None else int(cols)
    if cols < 1:
        raise FlowlightError(f"atlas: cols must be >= 1, not {cols}")
    rows = -(-nz // cols)
    return rows * ny, cols * nx, cols


def to_atlas(volume: np.ndarray, cols: int | None = None) -> np.ndarray:
    """Lay a volume ``(nz, ny, nx, ...)`` out as the atlas ``(rows*ny, cols*nx, ...)``."""
    nz, ny, nx = volume.shape[:3]
    height, width, cols = atlas_shape((nz, ny, nx), cols)
    rows = height // ny
    padded = np.zeros((rows * cols,) + volume.shape[1:], volume.dtype)
    padded[:nz] = volume
    tiles = padded.reshape((rows, cols) + volume.shape[1:])
    # (rows, cols, ny, nx, ...) -> (rows, ny, cols, nx, ...)
    tiles = np.swapaxes(tiles, 1, 2)
    return np.ascontiguousarray(tiles.reshape((rows * ny, cols * nx) + volume.shape[3:]))


def from_atlas(atlas: np.ndarray, volume_shape: tuple[int, int, int], cols: int | None = None) -> np.ndarray:
    """The inverse of :func:`to_atlas`."""
    nz, ny, nx = volume_shape
    height, width, cols = atlas_shape(volume_shape, cols)
    if atlas.shape[:2] != (height, width):
        raise FlowlightError(f"atlas: image is {atlas.shape[1]}x{atlas.shape[0]}, a {volume_shape} volume in {cols} columns needs {width}x{height}")
    rows = height // ny
    tiles = atlas.reshape((rows, ny, cols, nx) + atlas.shape[2:])
    tiles = np.swapaxes(tiles, 1, 2).reshape((rows * cols, ny, nx) + atlas.shape[2:])
    return np.ascontiguousarray(tiles[:nz])
