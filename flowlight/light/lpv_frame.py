"""The lit frame of the second model (DESIGN.md, "Light propagation volumes",
"The lit frame"): what :class:`~flowlight.light.frame.LitSimulation` gives an lpv
simulation instead of the flow's isotropic emission.

- **Bounce**: each lit wall face casts ``b = albedo * received`` (docs/bounce.md) as a
  clamped-cosine lobe about its normal: b in the emission (the isotropic part, J0) and
  the directional part D of :func:`flowlight.model.lpv.directional_from_faces`
  (:func:`face_values`, :func:`frame_injection`).
- **Further bounces**: a face casts back what the lpv iteration would carry from the open
  cell o into the wall, ``albedo * Y0 * max(0, c00 u0 - n_a c0a u_a)`` (u = V(o), a the
  world axis of the normal n, n_a its sign): the v0 the wall absorbs, as the flow's
  ``albedo * wn * L(o)`` is the light it absorbs; isotropic light gives the flow's share
  ``L(o) / 6`` (3D), ``L(o) / 4`` (2D). Clamped at 0 (the two-band lobe of light leaving
  the wall can dip below zero there).
- **Direct light** at an open cell, for the renderer (:func:`direct_coefficients`): each
  light's direct light phi (:func:`flowlight.light.direct.direct_light`) as a beam
  travelling from the light through the cell centre (a sun: along its direction),
  projected onto the basis with the mean intensity phi, the flow's reading:
  ``v0 = K0 phi``, ``v = (Y1 / Y0^2) phi w``, w the unit direction of travel. A wall facing
  the light then shades ``3 phi`` (3D), a wall beside the beam ``phi``, one facing away
  ``-phi`` before the renderer's clamp: the two-band projection of a beam.

Everything here is host work in float64, once per frame; the iterations are the
backends' (bit for bit given the same injection).

Layer: :mod:`flowlight.light`; imports :mod:`flowlight.model`.
"""

from __future__ import annotations

import numpy as np

from flowlight.light.direct import DirectionalLight, direct_light
from flowlight.light.traversal import Faces
from flowlight.model.lpv import constants, directional_from_faces
from flowlight.model.scene import Scene


def face_values(scene: Scene, faces: Faces, received: np.ndarray, coefficients: np.ndarray | None = None,
                face_rule: str = "centre") -> np.ndarray:
    """b per exposed face, (n, C) float64: ``albedo(s) * received`` plus, with the
    volume's ``coefficients`` (grid + (C, d + 1)), the further bounce of the module
    under the lpv's ``face_rule`` (its config's ``faces``)."""
    n = len(faces.solid)
    if scene.albedo is None or not n:
        return np.zeros((n, scene.channels))
    albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)[faces.solid]
    b = albedo * received
    if coefficients is not None:
        b = b + albedo * feedback(scene, faces, coefficients, face_rule)
    return b


def feedback(scene: Scene, faces: Faces, coefficients: np.ndarray, face_rule: str = "centre") -> np.ndarray:
    """(n, C): the mean intensity ``Y0 * max(0, c00 u0 - n_a c0a u_a)`` the iteration
    carries from each face's open cell into its wall (before the albedo), with the
    weights of ``face_rule``."""
    dims = scene.dims
    c = constants(dims, face_rule)
    v = np.asarray(coefficients, np.float64).reshape(scene.cells, scene.channels, dims + 1)[faces.open]
    normals = np.asarray(faces.normals, np.float64).reshape(-1, dims)
    axis = np.argmax(np.abs(normals), axis=1)  # world axis of each face's normal
    sign = normals[np.arange(len(axis)), axis]
    along = v[np.arange(len(axis)), :, 1 + axis]  # (n, C): u_a
    return c["Y0"] * np.maximum(0.0, c["c00"] * v[..., 0] - (sign * c["c0a"])[:, None] * along)


def frame_injection(scene: Scene, faces: Faces, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(bounce emission grid + (C,), directional D grid + (C, d)), both float64, of the
    faces' values ``b``: each face's b added to its open cell's emission, and D of
    :func:`~flowlight.model.lpv.directional_from_faces`."""
    emission = np.zeros((scene.cells, scene.channels))
    if len(faces.solid):
        np.add.at(emission, faces.open, b)
    directional = directional_from_faces(scene.shape, scene.channels, faces.open, faces.normals, b)
    return emission.reshape(scene.shape + (scene.channels,)), directional


def direct_coefficients(scene: Scene, lights, faces: Faces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(coefficients grid + (C, d + 1), cells grid + (C,), received (n, C)), float64: the
    direct light of every open cell as beams (the module's rule), its mean intensity
    (:func:`~flowlight.light.direct.direct_light`'s cells) and what the faces receive
    (its ``received``, summed over the lights in their order as it sums them)."""
    dims, channels = scene.dims, scene.channels
    c = constants(dims)
    beam = c["Y1"] / c["Y0"] ** 2
    centres = (np.indices(scene.shape).reshape(dims, -1).T[:, ::-1] + 0.5).astype(np.float64)  # (x, y[, z])
    out = np.zeros((scene.cells, channels, dims + 1))
    cells = np.zeros((scene.cells, channels))
    received = np.zeros((len(faces.solid), channels))
    for light in lights:
        phi, got = direct_light(scene, [light], faces)
        phi = phi.reshape(scene.cells, channels)
        cells += phi
        received += got
        if isinstance(light, DirectionalLight):
            d = np.asarray(light.direction, np.float64)
            w = np.broadcast_to(d / np.linalg.norm(d), centres.shape)
        else:
            delta = centres - np.asarray(light.position, np.float64)
            r = np.sqrt((delta**2).sum(axis=1))
            with np.errstate(divide="ignore", invalid="ignore"):
                w = np.where(r[:, None] > 0, delta / r[:, None], 0.0)
        out[..., 0] += c["K0"] * phi
        out[..., 1:] += beam * phi[:, :, None] * w[:, None, :]
    return out.reshape(scene.shape + (channels, dims + 1)), cells.reshape(scene.shape + (channels,)), received
