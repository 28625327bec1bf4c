"""A physically based reference on the same grid: what the cheap and dirty flow approximates.

The fluence at a point is the light arriving there from all directions (DESIGN.md's
"light that flows through a point"). Here it is computed from the scene's emitters
directly, with no scattering, by marching rays from every emitter to every cell:

- each emitter cell is a uniform area (2D) or volume (3D) source, sampled by ``s^d``
  points at the centres of an ``s x s (x s)`` subdivision of the cell, each carrying
  ``E / s^d``;
- a point source of power P at distance r gives fluence ``P / (2 pi r)`` in 2D (the
  light spreads over a circle) and ``P / (4 pi r^2)`` in 3D (over a sphere);
- along the segment from the source point to the centre of the target cell, every cell
  it crosses keeps a share of the light: a length l (in cell units) inside a cell of
  transmittance T passes ``T**l`` (Beer-Lambert with optical depth ``-ln T`` per cell;
  T = 0 blocks). The emitter's own cell is not counted (the light starts inside it,
  also for a lamp set in a wall); the target cell is, up to its centre;
- the optical depth is exact: a grid traversal (Amanatides and Woo) finds every cell a
  segment crosses and the length inside it.

Only the source sampling approximates; it converges as ``s`` grows (penumbrae sharpen),
and :func:`convergence_check` measures the change when ``s`` doubles, which the study
reports and the tests bound.
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.light.direct import direct_light
from flowlight.light.traversal import exposed_faces, optical_depth, optical_depths
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene

def fluence(scene: Scene, *, source_samples: int = 4) -> np.ndarray:
    """The physical fluence at every cell centre, float64, shape ``grid + (C,)``."""
    if source_samples < 1:
        raise FlowlightError(f"source_samples: {source_samples} is below 1")
    dims = scene.dims
    shape = np.array(scene.shape)
    tau = optical_depth(scene.transmittance).astype(np.float64).ravel()
    centres = (np.indices(scene.shape).reshape(dims, -1).T + 0.5).astype(np.float64)
    cells, colours = scene.sparse_emitters()
    out = np.zeros((centres.shape[0], scene.channels))
    s = source_samples
    sub = (np.indices((s,) * dims).reshape(dims, -1).T + 0.5) / s  # offsets inside a cell
    for cell, colour in zip(cells, colours.astype(np.float64)):
        for offset in sub:
            p = cell + offset
            r = np.sqrt(((centres - p) ** 2).sum(axis=1))
            depth = optical_depths(tau, shape, p, centres)
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                spread = 1.0 / (2 * math.pi * r) if dims == 2 else 1.0 / (4 * math.pi * r * r)
                weight = np.where(r > 0, spread * np.exp(-depth), 0.0)
            out += weight[:, None] * (colour[None, :] / len(sub))
    return out.reshape(scene.shape + (scene.channels,))


def convergence_check(scene: Scene, *, source_samples: int = 4) -> float:
    """The relative max change of the fluence over open non-emitter cells when the
    source samples per axis are doubled: how converged ``fluence`` is (the traversal
    itself is exact)."""
    coarse = fluence(scene, source_samples=source_samples)
    fine = fluence(scene, source_samples=source_samples * 2)
    mask = (scene.transmittance > 0) & ~scene.dense_emission().any(axis=-1)
    if not mask.any():
        return 0.0
    return float(np.abs(fine[mask] - coarse[mask]).max() / np.abs(fine[mask]).max())


def bounce_fluence(scene: Scene, lights, faces=None, face_samples: int = 1) -> np.ndarray:
    """The physical fluence of one diffuse bounce at every cell centre (grid + (C,)).

    Each exposed face of a solid cell, lit by the direct lights (the rule of
    :mod:`flowlight.light.direct`: the light received on the face, cosine included), re-emits
    ``P = albedo * received`` (per unit face area; a face is one cell across) as a
    Lambertian surface: a point source at the face's centre of intensity
    ``P cos(theta) / pi`` in 3D (``P cos(theta) / 2`` in 2D), theta from the face's
    normal, giving fluence ``I / r^2`` (3D) or ``I / r`` (2D), times the transmittance of
    the path (the face's own wall cell not counted). Add the direct light of the cells
    (:func:`flowlight.light.direct.direct_light`) for direct plus one bounce.

    ``face_samples`` s > 1 splits each face into s^(d-1) equal parts, each such a source
    of ``P / s^(d-1)`` at its centre (the face's P unchanged: received at the face's
    centre): one point a face is far from converged in the cells right in front of a
    wall (measured on the 16^3 Cornell box: splitting into 3 x 3 changes the fluence by
    39% max, 17% L2; docs/study.md, "Two models").
    """
    if int(face_samples) != face_samples or face_samples < 1:
        raise FlowlightError(f"face_samples: {face_samples} is not a whole number >= 1")
    face_samples = int(face_samples)
    faces = exposed_faces(scene.transmittance) if faces is None else faces
    out = np.zeros((scene.cells, scene.channels))
    if scene.albedo is None or not len(faces.solid):
        return out.reshape(scene.shape + (scene.channels,))
    _, received = direct_light(scene, lights, faces, cells=False)
    albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)
    power = albedo[faces.solid] * received  # (faces, C)
    dims = scene.dims
    shape = np.array(scene.shape)
    tau = optical_depth(scene.transmittance).astype(np.float64).ravel()
    targets = (np.indices(scene.shape).reshape(dims, -1).T + 0.5).astype(np.float64)  # numpy order
    open_ = scene.transmittance.ravel() > 0
    targets_open = targets[open_]
    lambert = np.pi if dims == 3 else 2.0
    offsets = (np.arange(face_samples) + 0.5) / face_samples - 0.5  # along each tangent axis
    share = 1.0 / face_samples ** (dims - 1)
    rows_open = np.nonzero(open_)[0]
    for f in np.nonzero(power.any(axis=1))[0]:
        normal = faces.normals[f][::-1]  # (x, y[, z]) -> numpy order
        tangents = [k for k in range(dims) if normal[k] == 0]
        for shift in np.array(np.meshgrid(*[offsets] * (dims - 1), indexing="ij")).reshape(dims - 1, -1).T:
            centre = faces.centres[f][::-1].astype(np.float64).copy()
            centre[tangents] += shift
            delta = targets_open - centre
            r = np.sqrt((delta**2).sum(axis=1))
            cos = np.maximum(0.0, (delta @ normal) / np.maximum(r, 1e-12))
            lit = cos > 0
            if not lit.any():
                continue
            depth = optical_depths(tau, shape, centre, targets_open[lit], np.full(int(lit.sum()), faces.solid[f]), count_start=True)
            spread = 1.0 / (r[lit] ** 2) if dims == 3 else 1.0 / r[lit]
            weight = cos[lit] / lambert * spread * np.exp(-depth)
            if face_samples > 1:
                weight = weight * share
            out[rows_open[lit]] += weight[:, None] * power[f][None, :]
    return out.reshape(scene.shape + (scene.channels,))
