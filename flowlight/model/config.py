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

KERNELS = {2: (4, 8), 3: (6, 18, 26)}
DEFAULT_KERNEL = {2: 4, 3: 6}
PRECISIONS = ("float32", "float64", "float16")


@lru_cache(maxsize=None)
def neighbourhood(dims: int, kernel: int) -> tuple[tuple[int, ...], ...]:
    """The offsets of a kernel, in DESIGN.md's order.

    Lexicographic over (-1, 0, 1)^dims in numpy axis order, the centre left out; a
    kernel keeps the offsets that move along at most 1 (faces), 2 (faces and edges or
    diagonals in 2D) or all axes.
    """
    if dims not in KERNELS:
        raise FlowlightError(f"dims: {dims!r} is not 2 or 3")
    if kernel not in KERNELS.get(dims, ()):
        raise FlowlightError(
            f"kernel: {kernel} is not a {dims}D kernel (choose from {', '.join(map(str, KERNELS[dims]))})"
        )
    moves = {4: 1, 8: 2, 6: 1, 18: 2, 26: 3}[kernel]
    return tuple(
        o for o in itertools.product((-1, 0, 1), repeat=dims) if 0 < sum(map(abs, o)) <= moves
    )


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


@dataclass(frozen=True)
class FlowConfig:
    """How a scene's light flows: DESIGN.md's free parameters of one iteration."""

    dims: int
    """2 or 3: the dimension of the scene's grid."""
    channels: int
    """1 (grey) or 3 (linear RGB): the scene's colour channels."""
    kernel: int | None = None
    """Neighbourhood size: 4 or 8 in 2D, 6, 18 or 26 in 3D; None picks 4 or 6."""
    boundary: str | tuple[float, ...] = "dark"
    """``dark`` (0 outside), ``clamp`` (the nearest edge cell) or sky values, one per channel."""
    self_weight: float = 0.0
    """The centre weight sw in [0, 1): wn = (1 - sw) / |K|, wc = sw."""
    precision: str = "float32"
    """``float32`` (default), ``float64``, or ``float16`` (float32 compute, half storage)."""
    offsets: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.dims not in KERNELS:
            raise FlowlightError(f"dims: {self.dims} is not 2 or 3")
        if self.channels not in (1, 3):
            raise FlowlightError(f"channels: {self.channels} is not 1 or 3")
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

    @property
    def sky(self) -> tuple[float, ...] | None:
        """The sky values, or None for dark and clamp."""
        return self.boundary if isinstance(self.boundary, tuple) else None

    @property
    def boundary_name(self) -> str:
        """``dark``, ``clamp`` or ``sky``."""
        return "sky" if self.sky is not None else self.boundary

    def describe(self) -> str:
        """A short text such as ``k4 dark sw=0 float32``."""
        boundary = "sky:" + ",".join(f"{v:g}" for v in self.sky) if self.sky else self.boundary
        return f"k{self.kernel} {boundary} sw={self.self_weight:g} {self.precision}"
