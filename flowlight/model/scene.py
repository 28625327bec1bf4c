"""Scenes: the fields of DESIGN.md on a 2D or 3D grid, validated.

A :class:`Scene` holds

- ``transmittance`` T, shape ``grid``, in [0, 1] (0 solid, 1 open);
- ``axis_transmittance`` A, shape ``grid + (d,)`` in [0, 1], or None when the scene
  has none (then the factor is left out of the iteration, not multiplied by 1);
- the emission E, either dense (``emission``, shape ``grid + (C,)``) or as a sparse list
  of emitters (``emitter_cells``, shape ``(n, d)`` integer cell indices in numpy axis
  order, and ``emitter_colours``, shape ``(n, C)``); both give the same iteration.

Fields are stored as float32, the contract's working precision. A scene is immutable
in spirit: edits make a new scene with :meth:`Scene.replace`.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np

from flowlight.model.arrays import as_array, cell_text, checked_array, first_bad
from flowlight.model.display import Picture, ShowsItself, count_text, grid_text
from flowlight.model.errors import FlowlightError

# Keep a scene small enough that its fields can be addressed with int32 on devices.
MAX_CELLS = 2**31 - 1


def _as_float_array(name: str, value, shape: tuple[int, ...] | None, dims: int) -> np.ndarray:
    """Checks dtype, shape and finiteness (:func:`checked_array`), returns a float32 array."""
    arr = checked_array(name, value, shape=shape, dims=dims)
    with np.errstate(over="ignore"):
        out = np.array(arr, dtype=np.float32, order="C", copy=True)  # a copy: the scene owns its fields
    bad = ~np.isfinite(out)  # finite float64 beyond float32's range
    if bad.any():
        index = first_bad(bad)
        raise FlowlightError(f"{name}: {arr[index]!r} at {cell_text(index, dims)} is beyond float32's range")
    return out


def _check_range(name: str, arr: np.ndarray, dims: int, low: float, high: float | None):
    bad = arr < low if high is None else (arr < low) | (arr > high)
    if bad.any():
        index = first_bad(bad)
        allowed = f">= {low:g}" if high is None else f"in [{low:g}, {high:g}]"
        raise FlowlightError(f"{name}: {float(arr[index]):g} at {cell_text(index, dims)} is not {allowed}")


@dataclass(frozen=True, eq=False, repr=False)
class Scene(ShowsItself):
    """A validated scene. Build it with ``Scene(transmittance=..., emission=...)``,
    ``Scene(transmittance=..., emitter_cells=..., emitter_colours=...)`` or
    :meth:`Scene.empty`."""

    transmittance: np.ndarray
    """T, shape ``grid``, float32 in [0, 1]: 0 solid, 1 open, between: fractional occlusion."""
    emission: np.ndarray | None = None
    """Dense E, shape ``grid + (C,)``, float32 >= 0, or None when emitters are sparse."""
    axis_transmittance: np.ndarray | None = None
    """A, shape ``grid + (d,)``, float32 in [0, 1]: ``A[..., k]`` scales flow along axis k."""
    emitter_cells: np.ndarray | None = None
    """Sparse emitters: int64 cell indices, shape ``(n, d)``, numpy axis order, no repeats."""
    emitter_colours: np.ndarray | None = None
    """Sparse emitters: their emission, shape ``(n, C)``, float32 >= 0."""
    name: str = ""
    """A label for summaries and file names."""
    albedo: np.ndarray | None = None
    """The surface colour of solid cells, shape ``grid + (C,)``, float32 in [0, 1): the
    share of the direct light a wall face casts back into the volume (bounce). None: no
    bounce. Values of open cells are ignored."""

    def __post_init__(self):
        set_ = object.__setattr__
        if not isinstance(self.name, str):
            raise FlowlightError(f"name: {self.name!r} is not text")
        t = as_array("transmittance", self.transmittance) if self.transmittance is not None else None
        if t is None or t.ndim not in (2, 3):
            raise FlowlightError(
                f"transmittance: a scene's grid is 2D (ny, nx) or 3D (nz, ny, nx), not shape {None if t is None else t.shape}"
            )
        if min(t.shape) < 1:
            raise FlowlightError(f"transmittance: grid shape {t.shape} has an empty axis")
        if t.size > MAX_CELLS:
            raise FlowlightError(f"transmittance: {t.size} cells is more than flowlight addresses ({MAX_CELLS})")
        dims = t.ndim
        t = _as_float_array("transmittance", t, None, dims)
        _check_range("transmittance", t, dims, 0.0, 1.0)
        set_(self, "transmittance", t)
        grid = t.shape

        if self.axis_transmittance is not None:
            a = _as_float_array("axis_transmittance", self.axis_transmittance, grid + (dims,), dims)
            _check_range("axis_transmittance", a, dims, 0.0, 1.0)
            set_(self, "axis_transmittance", a)

        sparse = self.emitter_cells is not None or self.emitter_colours is not None
        if sparse and self.emission is not None:
            raise FlowlightError("emission: give dense emission or a sparse emitter list, not both")
        if sparse:
            self._validate_sparse(grid)
        elif self.emission is None:
            raise FlowlightError("emission: missing (give emission=, or emitter_cells= and emitter_colours=)")
        else:
            e = as_array("emission", self.emission)
            if e.ndim != dims + 1 or e.shape[:dims] != grid or e.shape[-1] not in (1, 3):
                raise FlowlightError(
                    f"emission: shape {e.shape} does not match the grid, expected {grid + (1,)} or {grid + (3,)}"
                )
            e = _as_float_array("emission", e, None, dims)
            _check_range("emission", e, dims, 0.0, None)
            set_(self, "emission", e)
        if self.albedo is not None:
            al = as_array("albedo", self.albedo)
            if al.shape != grid + (self.channels,):
                raise FlowlightError(f"albedo: shape {al.shape} does not match the grid, expected {grid + (self.channels,)}")
            al = _as_float_array("albedo", al, None, dims)
            bad = (al < 0) | (al >= 1)
            if bad.any():
                index = first_bad(bad)
                raise FlowlightError(
                    f"albedo: {float(al[index]):g} at {cell_text(index, dims)} is not in [0, 1) "
                    "(at 1 a wall would give back all it receives and bounce light would never settle)"
                )
            set_(self, "albedo", al)
        for arr in (self.transmittance, self.emission, self.axis_transmittance, self.emitter_cells, self.emitter_colours, self.albedo):
            if arr is not None:
                arr.setflags(write=False)

    def _validate_sparse(self, grid):
        dims = len(grid)
        if self.emitter_cells is None or self.emitter_colours is None:
            raise FlowlightError("emitter_cells: sparse emitters need both emitter_cells and emitter_colours")
        cells = as_array("emitter_cells", self.emitter_cells)
        if cells.size == 0:
            cells = cells.reshape(0, dims)
        if cells.ndim != 2 or cells.shape[1] != dims or not (
            np.issubdtype(cells.dtype, np.integer) or cells.size == 0
        ):
            raise FlowlightError(f"emitter_cells: expected integer indices of shape (n, {dims}), got {cells.dtype} {cells.shape}")
        cells = cells.astype(np.int64)
        colours = as_array("emitter_colours", self.emitter_colours)
        if colours.ndim != 2 or colours.shape[0] != cells.shape[0] or colours.shape[1] not in (1, 3):
            raise FlowlightError(
                f"emitter_colours: expected shape ({cells.shape[0]}, 1 or 3), got {colours.shape}"
            )
        for i, cell in enumerate(cells):
            if any(c < 0 or c >= n for c, n in zip(cell, grid)):
                raise FlowlightError(f"emitter_cells: emitter {i} at {tuple(int(c) for c in cell)} is outside the grid {grid}")
        flat = np.ravel_multi_index(cells.T, grid) if len(cells) else np.zeros(0, np.int64)
        uniq, first, counts = np.unique(flat, return_index=True, return_counts=True)
        if (counts > 1).any():
            dup = int(uniq[np.argmax(counts > 1)])
            raise FlowlightError(f"emitter_cells: {cell_text(np.unravel_index(dup, grid), dims)} is listed twice")
        colours = _as_float_array("emitter_colours", colours, None, 1)
        bad = colours < 0
        if bad.any():
            i, c = first_bad(bad)
            raise FlowlightError(f"emitter_colours: emitter {i} channel {c} is {float(colours[i, c]):g}, not >= 0")
        # A canonical order (flat cell index) so that equal scenes compare equal.
        order = np.argsort(flat, kind="stable")
        object.__setattr__(self, "emitter_cells", np.ascontiguousarray(cells[order]))
        object.__setattr__(self, "emitter_colours", np.ascontiguousarray(colours[order]))

    # ----------------------------------------------------------------- construction
    @classmethod
    def empty(cls, shape, channels: int = 1, name: str = "") -> "Scene":
        """An open scene (T = 1 everywhere) with no emitters, for painting into. The
        shape is checked, and the memory it needs, before anything is allocated."""
        from flowlight.model.limits import check_fits

        try:
            shape = tuple(operator.index(n) for n in shape)
        except TypeError:
            raise FlowlightError(f"shape: {shape!r} is not a tuple of whole numbers") from None
        if len(shape) not in (2, 3) or min(shape) < 1:
            raise FlowlightError(f"shape: {shape} is not a 2D (ny, nx) or 3D (nz, ny, nx) grid of at least one cell")
        cells = math.prod(shape)
        if cells > MAX_CELLS:
            raise FlowlightError(f"shape: {cells} cells is more than flowlight addresses ({MAX_CELLS})")
        if channels not in (1, 3):
            raise FlowlightError(f"channels: {channels} is not 1 or 3")
        check_fits(cells * 4 * 2, f"an empty {'x'.join(map(str, shape))} scene")
        return cls(
            transmittance=np.ones(shape, np.float32),
            emitter_cells=np.zeros((0, len(shape)), np.int64),
            emitter_colours=np.zeros((0, channels), np.float32),
            name=name,
        )

    def replace(self, **changes) -> "Scene":
        """A new scene with some fields changed (validated like a new one).

        Passing ``emission=`` drops a sparse list, and ``emitter_cells=`` with
        ``emitter_colours=`` drops dense emission.
        """
        fields = dict(
            transmittance=self.transmittance,
            emission=self.emission,
            axis_transmittance=self.axis_transmittance,
            emitter_cells=self.emitter_cells,
            emitter_colours=self.emitter_colours,
            name=self.name,
            albedo=self.albedo,
        )
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise FlowlightError(f"replace: no field {', '.join(unknown)} (choose from {', '.join(fields)})")
        if "emission" in changes:
            fields["emitter_cells"] = fields["emitter_colours"] = None
        if "emitter_cells" in changes or "emitter_colours" in changes:
            fields["emission"] = None
        fields.update(changes)
        return Scene(**fields)

    # ----------------------------------------------------------------- properties
    @property
    def shape(self) -> tuple[int, ...]:
        """The grid shape, numpy axis order."""
        return self.transmittance.shape

    @property
    def dims(self) -> int:
        """2 or 3."""
        return self.transmittance.ndim

    @property
    def channels(self) -> int:
        """1 or 3."""
        if self.emission is not None:
            return self.emission.shape[-1]
        return self.emitter_colours.shape[1]

    @property
    def cells(self) -> int:
        """The number of cells in the grid."""
        return self.transmittance.size

    @property
    def is_sparse(self) -> bool:
        """True when the emitters are held as a sparse list."""
        return self.emission is None

    @property
    def emitter_count(self) -> int:
        """The number of cells with nonzero emission."""
        if self.is_sparse:
            return int(np.count_nonzero(self.emitter_colours.any(axis=1)))
        return int(np.count_nonzero(self.emission.any(axis=-1)))

    def dense_emission(self) -> np.ndarray:
        """E as a dense float32 array, shape ``grid + (C,)`` (read-only for dense scenes)."""
        if not self.is_sparse:
            return self.emission
        e = np.zeros(self.shape + (self.channels,), np.float32)
        if len(self.emitter_cells):
            e[tuple(self.emitter_cells.T)] = self.emitter_colours
        return e

    def sparse_emitters(self) -> tuple[np.ndarray, np.ndarray]:
        """(cells, colours) of every cell with nonzero emission, in flat cell order."""
        if self.is_sparse:
            keep = self.emitter_colours.any(axis=1)
            return self.emitter_cells[keep], self.emitter_colours[keep]
        idx = np.nonzero(self.emission.any(axis=-1))
        return np.stack(idx, axis=1).astype(np.int64), self.emission[idx]

    def as_sparse(self) -> "Scene":
        """The same scene with its emitters as a sparse list."""
        cells, colours = self.sparse_emitters()
        return self.replace(emitter_cells=cells, emitter_colours=colours)

    def as_dense(self) -> "Scene":
        """The same scene with dense emission."""
        return self.replace(emission=self.dense_emission())

    def with_channels(self, channels: int) -> "Scene":
        """Grey to RGB (the value in every channel), or RGB kept as it is."""
        if channels == self.channels:
            return self
        if channels == 3 and self.channels == 1:
            albedo = None if self.albedo is None else np.repeat(self.albedo, 3, axis=-1)
            if self.is_sparse:
                return self.replace(emitter_cells=self.emitter_cells, emitter_colours=np.repeat(self.emitter_colours, 3, axis=1), albedo=albedo)
            return self.replace(emission=np.repeat(self.emission, 3, axis=-1), albedo=albedo)
        raise FlowlightError(f"channels: cannot turn a {self.channels}-channel scene into {channels} channels")

    def same_as(self, other: "Scene") -> bool:
        """True when both scenes define the same iteration field by field."""

        def same(a, b):
            return (a is None and b is None) or (
                a is not None and b is not None and a.shape == b.shape and np.array_equal(a, b)
            )

        return (
            same(self.transmittance, other.transmittance)
            and same(self.axis_transmittance, other.axis_transmittance)
            and same(self.albedo, other.albedo)
            and self.channels == other.channels
            and np.array_equal(self.dense_emission(), other.dense_emission())
        )

    # ----------------------------------------------------------------- notebook display
    def summary(self) -> str:
        """One line (the text repr and a notebook's caption): the name, the grid, the
        channels, the emitters and how much is wall."""
        emit = count_text(len(self.emitter_cells), "sparse emitter") if self.is_sparse else f"dense emission in {count_text(self.emitter_count, 'cell')}"
        axis = ", axis transmittance" if self.axis_transmittance is not None else ""
        bounce = ", albedo" if self.albedo is not None else ""
        label = f"{self.name!r}, " if self.name else ""
        solid = 1.0 - np.count_nonzero(self.transmittance) / self.cells  # no grid-sized temporary
        return f"Scene({label}{grid_text(self.shape)}, {count_text(self.channels, 'channel')}, {emit}, {solid:.0%} solid{axis}{bounce})"

    def picture(self) -> Picture:
        """The emission where it is, the walls in the wall colour (a 3D grid as the atlas)."""
        emission = self.dense_emission()
        return Picture(emission, self.transmittance, emission, f"{self.name or 'scene'}: emission and walls")
