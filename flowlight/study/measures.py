"""Error measures, in one place, as the study and the lessons use them.

- **Convergence error**: the light against the exact steady state of the same rule
  (``flowlight.steady_state``): relative L2, ``||L - L*||_2 / ||L*||_2``, and relative max,
  ``max |L - L*| / max |L*|``, over every cell and channel.
- **Model error**: the steady state against the physical fluence
  (``flowlight.light.physical.fluence``), over the open cells that are not emitters, after the
  best-fitting global scale ``s = <F, P> / <F, F>`` (the flow's units are arbitrary):
  relative L2 ``||s F - P||_2 / ||P||_2`` and relative max ``max |s F - P| / max |P|``.
- **Radial fall-off**: the mean light in rings (2D) or shells (3D) of unit width around
  a point, to compare with log r / 1/r (flow) and 1/r / 1/r^2 (light).
- **Ring anisotropy** (:func:`ring_anisotropy`): the light sampled (bilinear / trilinear,
  :func:`flowlight.light.sampling.interpolate`) on a circle (2D) or sphere (3D) of radius
  r around a point, at many directions: its spread ``(max - min) / mean``, its
  coefficient of variation ``std / mean``, and the mean light along the diagonals
  (2D: the four at 45 degrees; 3D: the eight body diagonals) over the mean along the
  axes at the same radius (the "square light" of a point source: 1 is round).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flowlight.light.sampling import interpolate

RING_SAMPLES = {2: 256, 3: 1024}
"""Directions a ring (2D, every 360/256 degrees: the axes and diagonals among them) or a
shell (3D, a Fibonacci lattice) is sampled at."""


@dataclass(frozen=True)
class Error:
    """A relative L2 and a relative max error."""

    l2: float
    max: float

    def __str__(self):
        return f"L2 {self.l2:.3g}, max {self.max:.3g}"


def convergence_error(light: np.ndarray, exact: np.ndarray) -> Error:
    """The light's distance to the exact steady state (see the module docstring)."""
    light = np.asarray(light, np.float64)
    exact = np.asarray(exact, np.float64)
    norm = np.linalg.norm(exact)
    top = np.abs(exact).max()
    if norm == 0:
        return Error(float(np.linalg.norm(light) > 0) * np.inf, float(np.abs(light).max() > 0) * np.inf)
    return Error(float(np.linalg.norm(light - exact) / norm), float(np.abs(light - exact).max() / top))


def model_mask(scene) -> np.ndarray:
    """The cells where flow and light are compared: open, and not emitters."""
    return (scene.transmittance > 0) & ~scene.dense_emission().any(axis=-1)


def best_scale(flow: np.ndarray, physical: np.ndarray) -> float:
    """s minimising ``||s F - P||_2``."""
    f = np.asarray(flow, np.float64).ravel()
    p = np.asarray(physical, np.float64).ravel()
    denom = float(f @ f)
    return float(f @ p) / denom if denom > 0 else 0.0


def model_error(flow: np.ndarray, physical: np.ndarray, mask: np.ndarray) -> tuple[Error, float]:
    """The flow's error against physical light up to scale, and the scale used."""
    f = np.asarray(flow, np.float64)[mask]
    p = np.asarray(physical, np.float64)[mask]
    s = best_scale(f, p)
    diff = s * f - p
    norm = np.linalg.norm(p)
    top = np.abs(p).max() if p.size else 0.0
    if norm == 0:
        return Error(0.0, 0.0), s
    return Error(float(np.linalg.norm(diff) / norm), float(np.abs(diff).max() / top)), s


def radial_profile(light: np.ndarray, centre, max_radius: float | None = None, mask: np.ndarray | None = None):
    """(radii, mean light) in unit-width rings or shells around ``centre`` (cell units,
    DESIGN.md's positions: cell ``[j, i]`` has its centre at (i + 0.5, j + 0.5)).
    ``centre`` is given in numpy axis order, like the light's grid."""
    light = np.asarray(light, np.float64)
    grid = light.shape[:-1]
    coords = np.indices(grid).astype(np.float64) + 0.5
    r = np.sqrt(sum((c - float(x)) ** 2 for c, x in zip(coords, centre)))
    values = light.mean(axis=-1)
    keep = np.ones(grid, bool) if mask is None else mask.copy()
    if max_radius is not None:
        keep &= r <= max_radius
    bins = np.floor(r[keep]).astype(np.int64)
    total = np.bincount(bins, weights=values[keep])
    count = np.bincount(bins)
    have = count > 0
    radii = np.nonzero(have)[0] + 0.5
    return radii, total[have] / count[have]


def fit_power(x, y) -> tuple[float, float]:
    """(exponent, prefactor) of the least-squares fit y = a * x^p in log-log."""
    x = np.log(np.asarray(x, np.float64))
    y = np.log(np.asarray(y, np.float64))
    p, log_a = np.polyfit(x, y, 1)
    return float(p), float(np.exp(log_a))


def ring_directions(dims: int, count: int | None = None) -> np.ndarray:
    """(count, d) unit vectors in (x, y[, z]) order: 2D evenly spaced angles from 0;
    3D the Fibonacci lattice on the sphere (even in area). ``count`` defaults to
    :data:`RING_SAMPLES`."""
    count = RING_SAMPLES[dims] if count is None else int(count)
    if dims == 2:
        angle = 2.0 * math.pi * np.arange(count) / count
        return np.stack([np.cos(angle), np.sin(angle)], axis=1)
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    rho = np.sqrt(1.0 - z * z)
    phi = math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def ring_radii(n: int) -> list[int]:
    """The radii the anisotropy is measured at in an open field of edge n: 2, 4, n/8,
    3n/16, n/4 (whole cells, each once), up to n/4, so that a ring stays well inside the
    dark boundary (whose square shape makes the far light square in every model)."""
    return sorted({r for r in (2, 4, n // 8, 3 * n // 16, n // 4) if 2 <= r <= max(2, n // 4)})


def ring_anisotropy(light: np.ndarray, centre, radius: float, count: int | None = None) -> dict:
    """The light (grid + (C,), channels averaged) on the ring or shell of ``radius``
    cells around ``centre`` ((x, y[, z]) cell units, DESIGN.md's positions): ``spread``
    (max - min) / mean, ``cv`` std / mean over :func:`ring_directions`, and
    ``diagonal_over_axis`` (see the module). A ring that leaves the grid is sampled
    clamped to the edge, as the volume is."""
    light = np.asarray(light, np.float64)
    dims = light.ndim - 1
    centre = np.asarray(centre, np.float64)

    def on(directions):
        return interpolate(light, centre + radius * directions).mean(axis=-1)

    values = on(ring_directions(dims, count))
    axes = np.concatenate([np.eye(dims), -np.eye(dims)])
    diagonals = np.array(np.meshgrid(*[[-1.0, 1.0]] * dims)).reshape(dims, -1).T / math.sqrt(dims)
    mean = float(values.mean())
    if not mean > 0:
        return dict(radius=float(radius), spread=math.nan, cv=math.nan, diagonal_over_axis=math.nan)
    axis = float(on(axes).mean())
    return dict(
        radius=float(radius),
        spread=float((values.max() - values.min()) / mean),
        cv=float(values.std() / mean),
        diagonal_over_axis=float(on(diagonals).mean() / axis) if axis > 0 else math.nan,
    )
