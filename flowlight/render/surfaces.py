"""What the 3D view draws, as arrays, and the fixed-function mode's host-side colours.

- :class:`Surfaces`: triangles with everything a mode needs per vertex (positions,
  normals, albedo, emission); :func:`wall_surfaces` makes them from a scene's walls (the
  unmerged faces of :func:`flowlight.render.meshes.wall_mesh`, one quad per cell face,
  each with its solid cell's albedo and emission), :func:`object_surfaces` from a
  dynamic :class:`~flowlight.model.objects.Sphere` or
  :class:`~flowlight.model.objects.Box`; :func:`outline_2d` is a 2D object's outline.
- :func:`static_vertex_colours`: the walls' fixed-function colours, the normal rule
  sampled on the host at each vertex in float32 with the per-pixel shader's operations
  in its order (:func:`flowlight.light.sampling.sample` with ``dtype=float32``), so that
  at every vertex the per-pixel fragment shader gives the same bits.
- :func:`object_lights`, :func:`object_vertex_colours`: an object's eight lights
  (:func:`flowlight.light.fixedfunction.reconstruct`) and the fixed-function equation
  at its vertices on the host.

Positions are (x, y, z) in cell units (DESIGN.md "Sampling the volume").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.light import fixedfunction
from flowlight.light.sampling import sample
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere
from flowlight.render.meshes import wall_mesh

OBJECT_ALBEDO = (0.8, 0.8, 0.8)


@dataclass
class Surfaces:
    """Triangles with everything a mode needs per vertex: (n, 3) float32 arrays and
    (m, 3) int32 triangles."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    albedo: np.ndarray
    emission: np.ndarray


def as_rgb(values) -> np.ndarray:
    """Values with 1 (grey) or 3 (RGB) channels as RGB (..., 3), floats kept in their
    precision."""
    values = np.asarray(values)
    if not np.issubdtype(values.dtype, np.floating):
        values = values.astype(np.float64)
    if values.shape[-1] == 1:
        values = np.repeat(values, 3, axis=-1)
    if values.shape[-1] != 3:
        raise FlowlightError(f"light: {values.shape[-1]} channels; the renderer draws 1 (grey) or 3 (RGB)")
    return values


def wall_surfaces(scene) -> Surfaces:
    """The unmerged wall quads of a 3D scene, each with its solid cell's albedo (1 where
    the scene has none) and emission, as RGB."""
    mesh = wall_mesh(scene.transmittance, merge=False)
    quads = len(mesh.positions) // 4
    corners = mesh.positions.reshape(quads, 4, 3).astype(np.float64)
    normals = mesh.normals.reshape(quads, 4, 3)[:, 0].astype(np.float64)
    # the solid cell lies half a cell behind the face's centre, against the normal
    cell = np.floor(corners.mean(axis=1) - 0.5 * normals).astype(np.int64)
    index = (cell[:, 2], cell[:, 1], cell[:, 0])
    albedo = as_rgb(np.asarray(scene.albedo, np.float64)[index]) if scene.albedo is not None else np.ones((quads, 3))
    emission = as_rgb(np.asarray(scene.dense_emission(), np.float64)[index])
    return Surfaces(
        mesh.positions,
        mesh.normals,
        mesh.triangles,
        np.repeat(albedo, 4, axis=0).astype(np.float32),
        np.repeat(emission, 4, axis=0).astype(np.float32),
    )


def object_surfaces(obj, albedo=OBJECT_ALBEDO, segments: int = 24) -> Surfaces:
    """A 3D :class:`~flowlight.model.objects.Sphere` (a latitude-longitude mesh) or
    :class:`~flowlight.model.objects.Box` (six quads) with outward normals, wound
    counter-clockwise seen from outside."""
    if isinstance(obj, Sphere):
        if len(obj.centre) != 3:
            raise FlowlightError(f"sphere: centre {obj.centre} is not (x, y, z)")
        if not obj.radius > 0:
            raise FlowlightError(f"sphere: radius {obj.radius} must be positive")
        rings = max(4, segments // 2)
        theta = np.linspace(0.0, np.pi, rings + 1)
        phi = np.linspace(0.0, 2 * np.pi, segments + 1)
        t, p = np.meshgrid(theta, phi, indexing="ij")
        normals = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
        positions = np.asarray(obj.centre, np.float64) + obj.radius * normals
        tris = []
        width = segments + 1
        for r in range(rings):
            for s in range(segments):
                a, b, c, d = r * width + s, r * width + s + 1, (r + 1) * width + s, (r + 1) * width + s + 1
                tris += [(a, c, b), (b, c, d)]
        tris = np.array(tris, np.int32)
        # orient every triangle counter-clockwise seen from outside
        e = np.cross(positions[tris[:, 1]] - positions[tris[:, 0]], positions[tris[:, 2]] - positions[tris[:, 0]])
        outward = positions[tris].mean(axis=1) - np.asarray(obj.centre)
        flip = (e * outward).sum(axis=1) < 0
        tris[flip] = tris[flip][:, ::-1]
        # drop the degenerate triangles at the poles
        area = np.linalg.norm(np.cross(positions[tris[:, 1]] - positions[tris[:, 0]], positions[tris[:, 2]] - positions[tris[:, 0]]), axis=1)
        tris = tris[area > 1e-12 * obj.radius**2]
    elif isinstance(obj, Box):
        low, high = np.asarray(obj.low, np.float64), np.asarray(obj.high, np.float64)
        if low.shape != (3,) or high.shape != (3,):
            raise FlowlightError(f"box: low {obj.low} and high {obj.high} are not (x, y, z)")
        if not (high > low).all():
            raise FlowlightError(f"box: high {obj.high} must exceed low {obj.low} on every axis")
        positions, normals, tris = [], [], []
        for axis in range(3):
            others = [a for a in range(3) if a != axis]
            for side in (-1.0, 1.0):
                quad = []
                for u, v in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    point = np.empty(3)
                    point[axis] = high[axis] if side > 0 else low[axis]
                    point[others[0]] = (low, high)[u][others[0]]
                    point[others[1]] = (low, high)[v][others[1]]
                    quad.append(point)
                n = np.zeros(3)
                n[axis] = side
                base = len(positions)
                positions += quad
                normals += [n] * 4
                q = np.array(quad)
                order = [(0, 1, 2), (0, 2, 3)]
                if np.dot(np.cross(q[1] - q[0], q[2] - q[0]), n) < 0:
                    order = [(0, 2, 1), (0, 3, 2)]
                tris += [(base + a, base + b, base + c) for a, b, c in order]
        positions, normals, tris = np.array(positions), np.array(normals), np.array(tris, np.int32)
    else:
        raise FlowlightError(f"objects: {type(obj).__name__} is not a Sphere or a Box")
    n = len(positions)
    return Surfaces(
        positions.astype(np.float32),
        normals.astype(np.float32),
        tris,
        np.tile(np.asarray(albedo, np.float32), (n, 1)),
        np.zeros((n, 3), np.float32),
    )


def object_centre(obj) -> np.ndarray:
    """The centre (x, y, z) of a sphere or a box, float64."""
    if isinstance(obj, Sphere):
        return np.asarray(obj.centre, np.float64)
    return (np.asarray(obj.low, np.float64) + np.asarray(obj.high, np.float64)) / 2


def outline_2d(obj, segments: int = 48) -> np.ndarray:
    """Line-segment end points (2k, 2) of a 2D object's outline."""
    if isinstance(obj, Sphere):
        if len(obj.centre) != 2:
            raise FlowlightError(f"sphere: centre {obj.centre} is not (x, y) in a 2D scene")
        a = np.linspace(0, 2 * np.pi, segments + 1)
        ring = np.asarray(obj.centre, np.float64) + obj.radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    elif isinstance(obj, Box):
        (x0, y0), (x1, y1) = obj.low, obj.high
        ring = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], np.float64)
    else:
        raise FlowlightError(f"objects: {type(obj).__name__} is not a Sphere or a Box")
    return np.stack([ring[:-1], ring[1:]], axis=1).reshape(-1, 2)


def static_vertex_colours(light, surfaces: Surfaces, fudge: float) -> np.ndarray:
    """Fixed-function static colours: the normal rule sampled on the host at each vertex,
    times the albedo, plus the emission: (n, 3) float32, rounded operation by operation
    as the per-pixel fragment shader (``render/pixel.frag``) rounds them, in its order."""
    lit = as_rgb(sample(light, surfaces.positions, surfaces.normals, fudge, dtype=np.float32))
    return surfaces.albedo * lit + surfaces.emission


def object_lights(light, obj, strategy: str = "nnls", count: int = fixedfunction.MAX_LIGHTS, fudge: float = 1.0):
    """The ambient and at most eight directional lights for an object, reconstructed
    from the volume at its centre."""
    return fixedfunction.reconstruct(light, object_centre(obj), strategy, count, fudge)


def object_vertex_colours(lights, surfaces: Surfaces) -> np.ndarray:
    """The fixed-function equation at the object's vertices on the host: (n, 3) float64."""
    return as_rgb(fixedfunction.evaluate(lights, surfaces.normals.astype(np.float64))) * surfaces.albedo
