"""Reading the LPV out at a surface: the irradiance at a point with a normal, straight
from the coefficients (no fudge factor).

The coefficients (DESIGN.md, "Light propagation volumes") describe the intensity
``I(w) = v0 Y0 + Y1 (v . w)`` of the light travelling in direction w. A surface with
unit normal n (pointing into the open space it faces) receives the light travelling
against n:

    E(n) = integral of I(w) max(0, -n . w) dw
         = pi Y0 v0 - (2 pi / 3) Y1 (v . n)   = sqrt(pi)/2 v0 - sqrt(pi/3) (v . n)   (3D)
         = 2 Y0 v0 - (pi / 2) Y1 (v . n)       = sqrt(2/pi) v0 - (sqrt(pi)/2) (v . n)  (2D)

so isotropic light of mean intensity L gives pi L (3D) and 2 L (2D), the irradiance of
uniform radiance. The coefficients are interpolated between cell centres as the flow's
light is (:func:`flowlight.light.sampling.interpolate`).
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.light.sampling import interpolate
from flowlight.model.errors import FlowlightError


def irradiance_weights(dims: int) -> tuple[float, float]:
    """(w0, w1) with E(n) = w0 v0 - w1 (v . n)."""
    if dims == 3:
        return math.sqrt(math.pi) / 2.0, math.sqrt(math.pi / 3.0)
    if dims == 2:
        return math.sqrt(2.0 / math.pi), math.sqrt(math.pi) / 2.0
    raise FlowlightError(f"dims: {dims} is not 2 or 3")


def lpv_irradiance(coefficients: np.ndarray, points, normals) -> np.ndarray:
    """The irradiance at ``points`` (..., d) in (x, y[, z]) cell units on surfaces with
    unit ``normals`` (same shape, x first), from ``coefficients`` (grid + (C, d + 1), a
    Simulation's ``coefficients``). Returns (..., C) float64."""
    coefficients = np.asarray(coefficients)
    dims = coefficients.ndim - 2
    if dims not in (2, 3) or coefficients.shape[-1] != dims + 1:
        raise FlowlightError(f"coefficients: expected grid + (C, d + 1), got shape {coefficients.shape}")
    channels = coefficients.shape[-2]
    normals = np.asarray(normals, np.float64)
    points = np.asarray(points, np.float64)
    if normals.shape != points.shape:
        raise FlowlightError(f"normals: shape {normals.shape} differs from the points' {points.shape}")
    flat = coefficients.reshape(coefficients.shape[:-2] + (channels * (dims + 1),))
    v = interpolate(flat, points).reshape(points.shape[:-1] + (channels, dims + 1))
    w0, w1 = irradiance_weights(dims)
    along = np.einsum("...ci,...i->...c", v[..., 1:], normals)
    return w0 * v[..., 0] - w1 * along
