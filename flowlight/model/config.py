"""The iteration's settings, validated, and what DESIGN.md derives from them.

:class:`FlowConfig` is the one place where the kernel, boundary, centre weight and
precision of a run are checked; every backend receives a validated config together
with the scene.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from flowlight.model.errors import FlowlightError

# Each kernel by dimension, as (reach, moves): its offsets are the cells at most `reach`
# away along every axis and at most `moves` away in L1 distance (k4 and k6: the faces;
# k8, k18: faces and edges, or the diagonals in 2D; k26: corners too). The one table of
# kernels: the CLIs, the study, the tests and every engine take their choices from it.
KERNEL_SHAPES = {2: {4: (1, 1), 8: (1, 2)}, 3: {6: (1, 1), 18: (1, 2), 26: (1, 3)}}
KERNELS = {dims: tuple(kernels) for dims, kernels in KERNEL_SHAPES.items()}
ALL_KERNELS = tuple(dict.fromkeys(k for kernels in KERNELS.values() for k in kernels))  # for --kernel
DEFAULT_KERNEL = {2: 4, 3: 6}
PRECISIONS = ("float32", "float64", "float16")

# The halo. Every engine pads the light by the kernel's reach (``FlowConfig.halo``: 1
# for every kernel of the faces, edges and corners) and reads that width wherever it
# addresses a padded cell: the reference's and OpenCL's buffers (padded_shape, interior,
# fill_clamp_halo here; kernels/padded.h's HALO), the resident frame's padded index. GL's
# layout has one-texel gutters and refuses a kernel reaching further, by name.


def kernel_reach(offsets) -> int:
    """How far a kernel's offsets reach along any axis: the halo it needs."""
    return max(abs(d) for o in offsets for d in o)


def padded_shape(grid: tuple[int, ...], halo: int) -> tuple[int, ...]:
    """The grid with a halo of ``halo`` cells on every side: ``n + 2 * halo`` per axis."""
    return tuple(n + 2 * halo for n in grid)


def interior(grid: tuple[int, ...], halo: int, offset: tuple[int, ...] | None = None) -> tuple[slice, ...]:
    """The slices of a padded array (:func:`padded_shape`) that hold the grid's cells,
    or with ``offset`` each cell's neighbour ``c + offset`` (numpy axis order)."""
    offset = (0,) * len(grid) if offset is None else offset
    return tuple(slice(halo + d, halo + d + n) for d, n in zip(offset, grid))


def fill_clamp_halo(buf: np.ndarray, grid_axes: int, halo: int) -> None:
    """Write the clamp boundary into the halo (``halo`` cells) of a padded array whose
    last ``grid_axes`` axes are the padded grid: each halo cell gets its nearest edge
    cell (np.pad's "edge" mode). Axis by axis, each copy spanning the others' halo too,
    so corners get the corner cell."""
    for k in range(buf.ndim - grid_axes, buf.ndim):
        lo = [slice(None)] * buf.ndim
        src = list(lo)
        n = buf.shape[k]
        lo[k], src[k] = slice(0, halo), slice(halo, halo + 1)
        buf[tuple(lo)] = buf[tuple(src)]
        lo[k], src[k] = slice(n - halo, n), slice(n - halo - 1, n - halo)
        buf[tuple(lo)] = buf[tuple(src)]


def kernel_choices(dims: int | None = None) -> str:
    """``4, 8`` (one dimension) or ``4 or 8 in 2D, 6, 18 or 26 in 3D`` (all), for
    help texts and messages."""
    if dims is not None:
        return ", ".join(map(str, KERNELS[dims]))
    return ", ".join(
        f"{' or '.join(', '.join(map(str, ks)).rsplit(', ', 1))} in {d}D" for d, ks in KERNELS.items()
    )


def check_grid_kind(dims, channels) -> None:
    """Raise :class:`FlowlightError` unless ``dims`` is 2 or 3 and ``channels`` 1 or 3
    (the first check of every model's config)."""
    if dims not in KERNELS:
        raise FlowlightError(f"dims: {dims} is not 2 or 3")
    if channels not in (1, 3):
        raise FlowlightError(f"channels: {channels} is not 1 or 3")


@lru_cache(maxsize=None)
def neighbourhood(dims: int, kernel: int) -> tuple[tuple[int, ...], ...]:
    """The offsets of a kernel, in DESIGN.md's order.

    Lexicographic over (-reach .. reach)^dims in numpy axis order, the centre left out,
    the offsets within L1 distance ``moves`` (:data:`KERNEL_SHAPES`).
    """
    if dims not in KERNELS:
        raise FlowlightError(f"dims: {dims!r} is not 2 or 3")
    if kernel not in KERNELS.get(dims, ()):
        raise FlowlightError(f"kernel: {kernel} is not a {dims}D kernel (choose from {kernel_choices(dims)})")
    reach, moves = KERNEL_SHAPES[dims][kernel]
    steps = range(-reach, reach + 1)
    offsets = tuple(o for o in itertools.product(steps, repeat=dims) if 0 < sum(map(abs, o)) <= moves)
    if len(offsets) != kernel:
        raise FlowlightError(f"kernel: k{kernel}'s shape {KERNEL_SHAPES[dims][kernel]} gives {len(offsets)} offsets")
    return offsets


def neighbour_list(offsets) -> dict[str, str]:
    """The offsets as the OpenCL kernels' list macro ``NEIGHBOURHOOD(FIRST, NEXT)``:
    ``FIRST(dz, dy, dx)`` for the first offset, ``NEXT(dz, dy, dx)`` for each other, in
    their order (2D: dz = 0), so that the neighbour sum is unrolled in DESIGN.md's order."""
    terms = [
        f"{'NEXT' if k else 'FIRST'}({', '.join(map(str, (0,) * (3 - len(o)) + tuple(o)))})" for k, o in enumerate(offsets)
    ]
    return {"NEIGHBOURHOOD(FIRST, NEXT)": " ".join(terms)}


def parse_boundary(value) -> str | tuple[float, ...]:
    """``"dark"``, ``"clamp"``, ``"sky:R,G,B"`` / ``"sky:V"`` or a sequence of sky values."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("dark", "clamp"):
            return text
        if text.startswith("sky:"):
            try:
                return tuple(float(v) for v in text[4:].split(","))
            except ValueError:
                raise FlowlightError(f"boundary: cannot read sky colour {value[4:]!r} (write sky:R,G,B)") from None
        raise FlowlightError(f"boundary: {value!r} is not one of dark, clamp, sky:R,G,B")
    if value is None or isinstance(value, (bool, dict, set)):
        raise FlowlightError(f"boundary: {value!r} is not one of dark, clamp, sky:R,G,B")
    try:
        return tuple(float(v) for v in np.atleast_1d(np.asarray(value, dtype=np.float64)))
    except (TypeError, ValueError):
        raise FlowlightError(f"boundary: {value!r} is not one of dark, clamp, sky:R,G,B") from None


class BoundaryNames:
    """What a model's config says of its parsed ``boundary`` (``"dark"``, ``"clamp"``
    or a tuple of sky values): shared by :class:`FlowConfig` and the lpv's config."""

    boundary: str | tuple[float, ...]

    @property
    def sky(self) -> tuple[float, ...] | None:
        """The sky values, or None for dark and clamp."""
        return self.boundary if isinstance(self.boundary, tuple) else None

    @property
    def boundary_name(self) -> str:
        """``dark``, ``clamp`` or ``sky``."""
        return "sky" if self.sky is not None else self.boundary


@dataclass(frozen=True)
class FlowConfig(BoundaryNames):
    """How a scene's light flows: DESIGN.md's free parameters of one iteration."""

    dims: int
    """2 or 3: the dimension of the scene's grid."""
    channels: int
    """1 (grey) or 3 (linear RGB): the scene's colour channels."""
    kernel: int | None = None
    """Neighbourhood size, one of :data:`KERNELS` (4 or 8 in 2D, 6, 18 or 26 in 3D); None picks 4 or 6."""
    boundary: str | tuple[float, ...] = "dark"
    """``dark`` (0 outside), ``clamp`` (the nearest edge cell) or sky values, one per channel."""
    self_weight: float = 0.0
    """The centre weight sw in [0, 1): wn = (1 - sw) / |K|, wc = sw."""
    precision: str = "float32"
    """``float32`` (default), ``float64``, or ``float16`` (float32 compute, half storage)."""
    offsets: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_grid_kind(self.dims, self.channels)
        kernel = DEFAULT_KERNEL[self.dims] if self.kernel is None else self.kernel
        if isinstance(kernel, bool) or not isinstance(kernel, (int, np.integer)):
            raise FlowlightError(f"kernel: {kernel!r} is not an integer")
        object.__setattr__(self, "kernel", int(kernel))
        object.__setattr__(self, "offsets", neighbourhood(self.dims, self.kernel))
        boundary = parse_boundary(self.boundary)
        if isinstance(boundary, tuple):
            if len(boundary) == 1 and self.channels == 3:
                boundary = boundary * 3
            if len(boundary) != self.channels:
                raise FlowlightError(
                    f"boundary: the sky has {len(boundary)} values, the scene has {self.channels} channels"
                )
            if not all(np.isfinite(boundary)) or min(boundary) < 0:
                raise FlowlightError(f"boundary: sky values must be finite and >= 0, not {boundary}")
            too_big = [v for v in boundary if v > float(np.finfo(np.float32).max)]
            if too_big:
                raise FlowlightError(f"boundary: sky value {too_big[0]:g} is beyond float32's range (the sky is held in float32)")
        object.__setattr__(self, "boundary", boundary)
        try:
            sw = float(self.self_weight)
        except (TypeError, ValueError):
            raise FlowlightError(f"self_weight: {self.self_weight!r} is not a number") from None
        if not (0.0 <= sw < 1.0):
            raise FlowlightError(
                f"self_weight: {self.self_weight} is outside [0, 1) (at 1 no light would ever flow)"
            )
        object.__setattr__(self, "self_weight", sw)
        if self.precision not in PRECISIONS:
            raise FlowlightError(f"precision: {self.precision!r} is not one of {', '.join(PRECISIONS)}")

    @property
    def halo(self) -> int:
        """Cells of halo the engines pad the light with: the kernel's reach (1 for k4,
        k8, k6, k18, k26)."""
        return kernel_reach(self.offsets)

    @property
    def compute_dtype(self) -> np.dtype:
        """The dtype arithmetic runs in: float64 for float64, else float32."""
        return np.dtype(np.float64 if self.precision == "float64" else np.float32)

    @property
    def storage_dtype(self) -> np.dtype:
        """The dtype the light is stored in between iterations."""
        return np.dtype(self.precision)

    @property
    def neighbour_weight(self):
        """wn = (1 - sw) / |K|, rounded once to the working precision."""
        return self.compute_dtype.type((1.0 - self.self_weight) / len(self.offsets))

    @property
    def centre_weight(self):
        """wc = sw in the working precision (used only when sw > 0)."""
        return self.compute_dtype.type(self.self_weight)

    def describe(self) -> str:
        """A short text such as ``k4 dark sw=0 float32``."""
        boundary = "sky:" + ",".join(f"{v:g}" for v in self.sky) if self.sky else self.boundary
        return f"k{self.kernel} {boundary} sw={self.self_weight:g} {self.precision}"
