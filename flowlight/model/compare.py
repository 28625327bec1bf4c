"""Comparing two light fields the way DESIGN.md's tolerance is stated.

:func:`compare` reports how many cells differ, the worst cell, its ULP distance and the
values, so that a failing cross-backend test says where and by how much.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# DESIGN.md: where a backend flushes subnormals to zero, a cell may differ by at most
# 2^-120 in absolute terms; everywhere else float32 results are bit-identical.
SUBNORMAL_SLACK = 2.0**-120


def ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The number of representable values between a and b (same float dtype, >= 0)."""
    a = np.asarray(a)
    b = np.asarray(b)
    itype = {2: np.int16, 4: np.int32, 8: np.int64}[a.dtype.itemsize]
    ia = a.view(itype).astype(np.int64)
    ib = b.view(itype).astype(np.int64)
    return np.abs(ia - ib)


@dataclass
class Comparison:
    """The result of :func:`compare`."""

    cells: int
    """Cells (and channels) compared."""
    differing: int
    """How many are not bit-identical."""
    beyond_tolerance: int
    """How many differ by more than the allowed absolute tolerance."""
    worst_index: tuple[int, ...] | None
    worst_ulps: int
    worst_abs: float
    worst_values: tuple[float, float] | None

    @property
    def ok(self) -> bool:
        return self.beyond_tolerance == 0

    def __str__(self):
        if self.differing == 0:
            return f"all {self.cells} values bit-identical"
        a, b = self.worst_values
        return (
            f"{self.differing} of {self.cells} values differ, {self.beyond_tolerance} beyond tolerance; "
            f"worst at {self.worst_index}: {a!r} vs {b!r} ({self.worst_ulps} ULP, {self.worst_abs:.3g} absolute)"
        )


def compare(actual: np.ndarray, expected: np.ndarray, *, atol: float = 0.0) -> Comparison:
    """Compare two light fields of the same shape and dtype, cell by cell.

    ``atol`` is the absolute difference allowed (0: bit-identical); pass
    :data:`SUBNORMAL_SLACK` for backends that may flush subnormals.
    """
    actual = np.asarray(actual)
    expected = np.asarray(expected)
    if actual.shape != expected.shape:
        raise ValueError(f"shapes differ: {actual.shape} vs {expected.shape}")
    if actual.dtype != expected.dtype:
        raise ValueError(f"dtypes differ: {actual.dtype} vs {expected.dtype}")
    same = (actual == expected) | (np.isnan(actual) & np.isnan(expected))
    differing = int(np.count_nonzero(~same))
    if differing == 0:
        return Comparison(actual.size, 0, 0, None, 0, 0.0, None)
    absdiff = np.abs(actual.astype(np.float64) - expected.astype(np.float64))
    absdiff[same] = 0.0
    nan = ~same & (np.isnan(actual) | np.isnan(expected))
    absdiff[nan] = np.inf
    beyond = int(np.count_nonzero(absdiff > atol))
    ulps = ulp_distance(actual, expected)
    worst = np.unravel_index(int(np.argmax(absdiff)), actual.shape)
    return Comparison(
        cells=actual.size,
        differing=differing,
        beyond_tolerance=beyond,
        worst_index=tuple(int(i) for i in worst),
        worst_ulps=int(ulps[worst]),
        worst_abs=float(absdiff[worst]),
        worst_values=(float(actual[worst]), float(expected[worst])),
    )
