"""Where a cell lives on the GL backend's textures: :class:`Layout` (DESIGN.md's sliced
atlas with gutters, packing four cells per texel) and the split of a texture image into
the texel columns of each phase (:func:`split_columns`, :func:`join_columns`).

Pure numpy, no GL calls: the backend turns a field into a texture image here, and a
texture image back into a field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.atlas import atlas_columns
from flowlight.model.errors import FlowlightError

GUTTER = 1
"""Texels of gutter around every tile (and, packed, one texel of four cells along x):
the shaders read a neighbour at most one texel away, so this layout holds a kernel of
reach 1 (``FlowConfig.halo``: k4 .. k26) and refuses a wider one (:meth:`Layout.of`)."""


@dataclass(frozen=True)
class Layout:
    """Where the cells of a grid lie on a texture: DESIGN.md's sliced atlas with a
    one-texel gutter around every tile, and in 3D a gutter tile before slice 0 and
    after the last (tile t holds slice t - 1; ``cols`` tile columns, ``rows`` rows).
    A tile is ``(ny + 2, tile_w + 2)`` texels; a 2D grid is one tile. When ``packed``,
    four cells along x share an RGBA texel, x padded to ``4 * tile_w`` cells."""

    grid: tuple[int, ...]
    packed: bool
    cols: int
    rows: int
    tile_w: int
    phases: int = 2

    @classmethod
    def of(cls, grid: tuple[int, ...], packed: bool, phases: int = 2, halo: int = 1) -> "Layout":
        """The layout of ``grid``; ``halo``: the kernel's reach, at most :data:`GUTTER`."""
        if halo > GUTTER:
            raise FlowlightError(
                f"kernel: it reaches {halo} cells, and the gl backend's {GUTTER}-texel gutters hold a reach of "
                f"{GUTTER} (use the numpy or opencl backend)"
            )
        nz, ny, nx = (1,) + grid if len(grid) == 2 else grid
        tiles = 1 if len(grid) == 2 else nz + 2
        cols = atlas_columns(tiles)
        return cls(tuple(grid), packed, cols, -(-tiles // cols), -(-nx // 4) if packed else nx, phases)

    @property
    def volume(self) -> tuple[int, int, int]:
        return (1,) + self.grid if len(self.grid) == 2 else self.grid

    @property
    def tiles(self) -> int:
        """Tiles in use: the slices, and in 3D the two gutter tiles."""
        return 1 if len(self.grid) == 2 else self.volume[0] + 2

    @property
    def tile_pad(self) -> int:
        """Unused texel columns after a tile's east gutter: tile widths are multiples
        of ``phases``, so that a fragment's texels never straddle two tiles."""
        return -(self.tile_w + 2) % self.phases

    @property
    def tile_size(self) -> tuple[int, int]:
        """(width, height) of a tile with its gutter, in texels."""
        return self.tile_w + 2 + self.tile_pad, self.volume[1] + 2

    @property
    def half_size(self) -> tuple[int, int]:
        """(width, height) of each of the ``phases`` textures of a field, texture k
        holding the texel columns x with x % phases == k."""
        width, height = self.size
        return width // self.phases, height

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the texture, in texels."""
        tw, th = self.tile_size
        return self.cols * tw, self.rows * th

    def components(self, channels: int) -> int:
        """Texture components for a field of ``channels`` values per cell."""
        return 4 if self.packed or channels == 3 else 1

    def to_texels(self, field: np.ndarray, gutter: str = "zero") -> np.ndarray:
        """``grid + (C,)`` -> the texture image ``(height, width, components)``.

        ``gutter``: ``zero``, or ``edge`` (the nearest cell, for the clamp boundary;
        also the padding lanes of a packed row)."""
        nz, ny, nx = self.volume
        channels = field.shape[-1]
        vol = field.reshape((nz, ny, nx, channels))
        if not self.packed and channels == 3:
            vol = np.concatenate([vol, np.zeros((nz, ny, nx, 1), field.dtype)], axis=-1)
        mode = dict(mode="edge") if gutter == "edge" else dict(mode="constant", constant_values=0)
        pad = self.tile_pad
        x_pad = (4, 4 * self.tile_w - nx + 4 + 4 * pad) if self.packed else (1, 1 + pad)
        z_pad = (1, 1) if len(self.grid) == 3 else (0, 0)
        vol = np.pad(vol, (z_pad, (1, 1), x_pad, (0, 0)), **mode)
        tiles_z, th = vol.shape[0], vol.shape[1]
        tw = self.tile_size[0]
        vol = vol.reshape((tiles_z, th, tw, -1))
        comps = vol.shape[-1]
        tiles = np.zeros((self.rows * self.cols, th, tw, comps), field.dtype)
        tiles[:tiles_z] = vol
        tiles = tiles.reshape((self.rows, self.cols, th, tw, comps)).swapaxes(1, 2)
        return np.ascontiguousarray(tiles.reshape((self.rows * th, self.cols * tw, comps)))

    def from_texels(self, image: np.ndarray, channels: int) -> np.ndarray:
        """The texture image ``(height, width, components)`` -> ``grid + (C,)``."""
        nz, ny, nx = self.volume
        tw, th = self.tile_size
        comps = image.shape[-1]
        tiles = image.reshape((self.rows, th, self.cols, tw, comps)).swapaxes(1, 2)
        tiles = tiles.reshape((self.rows * self.cols, th, tw, comps))
        first = 0 if len(self.grid) == 2 else 1
        vol = tiles[first : first + nz, 1:-1, 1 : 1 + self.tile_w]
        if self.packed:
            vol = vol.reshape((nz, ny, 4 * self.tile_w, 1))[:, :, :nx]
        else:
            vol = vol[..., :channels]
        return np.ascontiguousarray(vol.reshape(self.grid + (channels,)))

    def cover(self) -> np.ndarray:
        """Two triangles per rectangle, in clip coordinates, covering every texel of
        the tiles in use once: the full tile rows, then the rest of the last row."""
        tw, th = self.tile_size
        width, height = self.size
        full_rows, rest = divmod(self.tiles, self.cols)
        rects = []
        if full_rows:
            rects.append((0, 0, width, full_rows * th))
        if rest:
            rects.append((0, full_rows * th, rest * tw, (full_rows + 1) * th))
        verts = []
        for x0, y0, x1, y1 in rects:
            a, b = 2 * x0 / width - 1, 2 * y0 / height - 1
            c, d = 2 * x1 / width - 1, 2 * y1 / height - 1
            verts += [a, b, c, b, a, d, a, d, c, b, c, d]
        return np.array(verts, np.float32)


def split_columns(image: np.ndarray, phases: int = 2) -> tuple[np.ndarray, ...]:
    """A texture image -> its texel columns of each phase x % phases (the textures)."""
    return tuple(np.ascontiguousarray(image[:, k::phases]) for k in range(phases))


def join_columns(*parts: np.ndarray) -> np.ndarray:
    """The inverse of :func:`split_columns`."""
    n, first = len(parts), parts[0]
    image = np.empty((first.shape[0], n * first.shape[1]) + first.shape[2:], first.dtype)
    for k, part in enumerate(parts):
        image[:, k::n] = part
    return image
