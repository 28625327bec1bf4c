"""The notebook pictures of scenes, simulations and light volumes
(:mod:`flowlight.model.display`): :func:`draw_picture`, the drawer that
``flowlight/__init__.py`` registers there.

A picture is the annotated preview that ``flowlight run --png`` writes
(:func:`flowlight.io.images.preview_picture`: the tone map, the walls, the colour bar, a
3D grid as the atlas with each tile's z), as PNG bytes. It stays small whatever the
grid: a grid whose picture would be more than :data:`MAX_SIDE` pixels on a side is first
averaged over blocks of cells (in x and y only, so that every z slice keeps its tile),
and the title says so.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from flowlight.io.images import preview_picture, write_image
from flowlight.model.atlas import atlas_shape
from flowlight.model.display import Picture

MAX_SIDE = 768
"""The most pixels on a side of a notebook picture's preview (before its title and bar)."""


def block_factor(shape) -> int:
    """The block (cells a side, in x and y) that keeps the preview of a grid ``shape``
    (2D, or 3D as its atlas) within :data:`MAX_SIDE` pixels a side: 1 where it fits."""
    height, width = shape if len(shape) == 2 else atlas_shape(tuple(shape))[:2]
    return -(-max(height, width) // MAX_SIDE)


def _block_mean(values: np.ndarray, block: int, channels: bool) -> np.ndarray:
    """The mean over blocks of ``block`` x ``block`` cells in y and x (the last, short
    blocks over the cells they have)."""
    grid = values.shape[:-1] if channels else values.shape
    ny, nx = grid[-2:]
    sums = _reduce_blocks(values, block, np.add, channels)
    rows = np.diff(np.append(np.arange(0, ny, block), ny))
    columns = np.diff(np.append(np.arange(0, nx, block), nx))
    counts = rows[:, None] * columns[None, :]
    return sums / (counts[..., None] if channels else counts)


def _reduce_blocks(values: np.ndarray, block: int, reduce, channels: bool) -> np.ndarray:
    """``values`` (grid, or grid + (C,) with ``channels``) with each ``block`` x ``block``
    of cells in y and x (the grid's last two axes) reduced to one by the ufunc ``reduce``
    (``np.add``: their sum, ``np.maximum``: the largest); a last, short block reduces the
    cells it has. In the values' own dtype (a float32 sum of a few dozen cells is exact
    enough for 8 bits), so that nothing grid-sized is allocated: ``reduceat`` in another
    dtype converts the whole grid first."""
    y = values.ndim - (3 if channels else 2)
    for axis in (y, y + 1):
        values = reduce.reduceat(values, np.arange(0, values.shape[axis], block), axis=axis)
    return values


def bounded(picture: Picture) -> Picture:
    """``picture`` averaged over blocks of cells where its preview would be larger than
    :data:`MAX_SIDE` a side (the light and the transmittance averaged, the emission its
    largest, so that a block with an emitter is not drawn as wall); as it is otherwise."""
    grid = picture.values.shape[:-1]
    block = block_factor(grid)
    if block == 1:
        return picture
    t, e = picture.transmittance, picture.emission
    return Picture(
        _block_mean(picture.values, block, channels=True),
        None if t is None else _block_mean(t, block, channels=False).astype(np.float32),
        None if e is None else _reduce_blocks(e, block, np.maximum, channels=True),
        f"{picture.title} (each pixel the mean of {block}x{block} cells)",
    )


def png_bytes(image: np.ndarray, attributes: dict | None = None) -> bytes:
    """The bytes of ``image`` (h, w, 3) uint8 as a PNG with ``attributes``, written and
    verified by :func:`flowlight.io.images.write_image`."""
    with tempfile.TemporaryDirectory(prefix="flowlight-picture-") as folder:
        path = Path(folder) / "picture.png"
        write_image(path, image, attributes=attributes)
        return path.read_bytes()


def draw_picture(picture: Picture) -> bytes:
    """The annotated preview of ``picture`` (bounded, see the module) as PNG bytes; it
    carries ``flowlight:picture`` like every annotated PNG, so a load refuses it as a
    painting."""
    small = bounded(picture)
    image, attributes = preview_picture(small.values, small.transmittance, small.emission, title=small.title)
    return png_bytes(image, attributes)
