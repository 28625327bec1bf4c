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

What a white Lambertian surface sends back is E(n) / pi (3D), E(n) / 2 (2D): the
**shading** :func:`lpv_shading` gives and the renderer draws (times the albedo, plus the
emission), ``r0 v0 - r1 (v . n)`` with r0 = Y0 (so isotropic light of mean intensity L
shades as L, as the flow's light does) and r1 = 1 / sqrt(3 pi) (3D), sqrt(pi) / 4 (2D).
In float32 it is computed operation by operation as ``shaders/render/lpv_pixel.frag``
computes it: the interpolation of :func:`~flowlight.light.sampling.interpolate`, then
``along = (vx nx + vy ny) + vz nz``, ``r0 v0 - r1 along``, each rounded once.
:func:`lpv_lights` fits the fixed-function mode's eight directional lights and ambient
to the shading at one point (:func:`flowlight.light.fixedfunction.fit_lights`).
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.light import fixedfunction
from flowlight.light.sampling import interpolate
from flowlight.model.errors import FlowlightError

# What uniform radiance of 1 gives as irradiance: the Lambertian normalisation that turns
# E(n) into the radiance a white diffuse surface sends back.
LAMBERT = {3: math.pi, 2: 2.0}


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
    v, normals, dims = _coefficient_samples(coefficients, points, normals, np.float64)
    w0, w1 = irradiance_weights(dims)
    along = np.einsum("...ci,...i->...c", v[..., 1:], normals)
    return w0 * v[..., 0] - w1 * along


def shading_weights(dims: int) -> tuple[float, float]:
    """(r0, r1) in float64 with shading = E(n) / LAMBERT = r0 v0 - r1 (v . n):
    3D (Y0, 1 / sqrt(3 pi)), 2D (Y0, sqrt(pi) / 4)."""
    w0, w1 = irradiance_weights(dims)
    return w0 / LAMBERT[dims], w1 / LAMBERT[dims]


def _coefficient_samples(coefficients, points, normals, dtype):
    """The coefficients interpolated at ``points`` in ``dtype`` (grid + (C, d + 1) ->
    (..., C, d + 1)), the normals in ``dtype`` and d; bad shapes a FlowlightError."""
    coefficients = np.asarray(coefficients)
    dims = coefficients.ndim - 2
    if dims not in (2, 3) or coefficients.shape[-1] != dims + 1:
        raise FlowlightError(f"coefficients: expected grid + (C, d + 1), got shape {coefficients.shape}")
    channels = coefficients.shape[-2]
    points = np.asarray(points, np.float64)
    normals = np.asarray(normals, np.float64)
    if normals.shape != points.shape:
        raise FlowlightError(f"normals: shape {normals.shape} differs from the points' {points.shape}")
    flat = coefficients.reshape(coefficients.shape[:-2] + (channels * (dims + 1),))
    v = interpolate(flat, points, dtype).reshape(points.shape[:-1] + (channels, dims + 1))
    return v, normals.astype(dtype), dims


def lpv_shading(coefficients: np.ndarray, points, normals, dtype=np.float64) -> np.ndarray:
    """The light a white Lambertian surface at ``points`` (..., d) with unit ``normals``
    sends back, E(n) / pi (3D) or E(n) / 2 (2D): (..., C) in ``dtype``. float32 does the
    fragment shader's operations in its order (see the module docstring), float64 is the
    reference."""
    dtype = np.dtype(dtype)
    v, n, dims = _coefficient_samples(coefficients, points, normals, dtype)
    r0, r1 = (dtype.type(w) for w in shading_weights(dims))
    along = v[..., 1] * n[..., None, 0] + v[..., 2] * n[..., None, 1]
    if dims == 3:
        along = along + v[..., 3] * n[..., None, 2]
    return r0 * v[..., 0] - r1 * along


def lpv_vertex_colours(coefficients: np.ndarray, surfaces) -> np.ndarray:
    """Fixed-function static colours of the lpv model: the shading at each vertex times the
    albedo, plus the emission, (n, 3) float32, rounded as ``render/lpv_pixel.frag`` rounds
    them. ``surfaces`` has ``positions``, ``normals`` (axis-aligned on walls), ``albedo``
    and ``emission`` (n, 3)."""
    lit = lpv_shading(coefficients, surfaces.positions, surfaces.normals, np.float32)
    if lit.shape[-1] == 1:
        lit = np.repeat(lit, 3, axis=-1)
    return surfaces.albedo * lit + surfaces.emission


def lpv_lights(coefficients: np.ndarray, position, count: int = fixedfunction.MAX_LIGHTS, normals=None) -> fixedfunction.LightSet:
    """The fixed-function mode's ambient and at most ``count`` directional lights for an
    object at ``position``, fitted (``nnls``) to the lpv shading there over ``normals``
    (a Fibonacci sphere or a circle by default)."""
    dims = np.asarray(coefficients).ndim - 2
    fit_normals = fixedfunction.sphere_normals(dims) if normals is None else np.asarray(normals, np.float64)
    points = np.broadcast_to(np.asarray(position, np.float64), fit_normals.shape)
    return fixedfunction.fit_lights(lpv_shading(coefficients, points, fit_normals), fit_normals, count)
