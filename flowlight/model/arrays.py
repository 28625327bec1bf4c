"""The one check of an array handed to flowlight: :func:`checked_array`; and
:func:`digest`, what a cache keyed by an array's contents compares.

A scene's fields, the lpv's directional part, a light written back: each is a real
number array of a known shape whose values must be finite, and a bad one is a
one-line :class:`FlowlightError` that names the field and, for a grid, the first bad
cell (``transmittance: NaN at cell (y=2, x=3)``).
"""

from __future__ import annotations

import hashlib

import numpy as np

from flowlight.model.errors import FlowlightError


def digest(array: np.ndarray) -> str:
    """A digest of ``array``'s bytes (C order): equal for equal contents of one dtype
    and shape, so a cache of results made from an array can tell when it changed."""
    return hashlib.sha1(np.ascontiguousarray(array).tobytes()).hexdigest()


def first_bad(mask: np.ndarray) -> tuple[int, ...]:
    """The index of the first True of ``mask`` (C order)."""
    return tuple(int(i) for i in np.unravel_index(int(np.argmax(mask)), mask.shape))


def cell_text(index: tuple[int, ...], dims: int) -> str:
    """``cell (y=2, x=3)``, with ``component k`` for an index past the grid's axes."""
    names = ("z", "y", "x")[-dims:]
    grid = ", ".join(f"{n}={i}" for n, i in zip(names, index[:dims]))
    extra = index[dims:]
    return f"cell ({grid})" + (f" component {extra[0]}" if extra else "")


def as_array(name: str, value) -> np.ndarray:
    """``np.asarray(value)``, or a FlowlightError naming the field (ragged lists)."""
    try:
        return np.asarray(value)
    except Exception as exc:  # ragged lists and other non-arrays
        raise FlowlightError(f"{name}: not an array ({' '.join(str(exc).split())[:120]})") from None


def checked_array(name: str, value, *, shape: tuple[int, ...] | None = None, dims: int | None = None,
                  finite: bool = True, expected: str = "the grid") -> np.ndarray:
    """``value`` as an array of real numbers (integers or floats, not bool), checked:
    its ``shape`` when given (``expected`` says what it must match) and, with
    ``finite``, no NaN or Inf. ``dims``: the leading axes are a grid of that many
    dimensions, and a bad value is named by its cell. Returns the array as it came
    (no copy, no conversion); raises a one-line :class:`FlowlightError` naming ``name``."""
    arr = as_array(name, value)
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise FlowlightError(f"{name}: dtype {arr.dtype} is not a real number type")
    if shape is not None and arr.shape != tuple(shape):
        raise FlowlightError(f"{name}: shape {arr.shape} does not match {expected}, expected {tuple(shape)}")
    if finite and np.issubdtype(arr.dtype, np.floating):
        bad = ~np.isfinite(arr)
        if bad.any():
            index = first_bad(bad)
            what = "NaN" if np.isnan(arr[index]) else "Inf"
            where = cell_text(index, dims) if dims else f"index {index}"
            raise FlowlightError(f"{name}: {what} at {where}")
    return arr
