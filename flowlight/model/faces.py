"""The exposed faces of a scene: each face between a solid cell (T == 0) and an open
neighbour (T > 0) along an axis, inside the grid. The one rule, written here:

- :func:`exposed_faces`: every such face (its solid and open cells, its centre, its
  normal from the solid cell into the open one), what the direct light receives and the
  bounce casts from (:mod:`flowlight.light.traversal` hands it on to the light layer);
- :func:`face_slots`: each face's slot at its open cell, ``2 * axis + (side > 0)``
  (numpy axis order; the normal points down, then up, each axis), the device frames'
  slots (``emission_at``; :func:`flowlight.backends.opencl.frame.listed_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Faces:
    """The exposed faces of the solid cells: ``solid`` and ``open`` flat cell indices,
    ``centres`` (n, d) and ``normals`` (n, d) in (x, y[, z]) cell units."""

    solid: np.ndarray
    open: np.ndarray
    centres: np.ndarray
    normals: np.ndarray


def exposed_faces(transmittance: np.ndarray) -> Faces:
    """Every face between a solid cell (T = 0) and an open neighbour along an axis."""
    t = np.asarray(transmittance)
    shape = t.shape
    dims = t.ndim
    solid_cells, open_cells, centres, normals = [], [], [], []
    for axis in range(dims):
        for side in (-1, 1):
            idx = np.argwhere(t == 0)
            nb = idx.copy()
            nb[:, axis] += side
            inside = (nb[:, axis] >= 0) & (nb[:, axis] < shape[axis])
            idx, nb = idx[inside], nb[inside]
            keep = t[tuple(nb.T)] > 0
            idx, nb = idx[keep], nb[keep]
            centre = idx.astype(np.float64) + 0.5
            centre[:, axis] += 0.5 * side
            normal = np.zeros((len(idx), dims))
            normal[:, axis] = side
            solid_cells.append(np.ravel_multi_index(idx.T, shape))
            open_cells.append(np.ravel_multi_index(nb.T, shape))
            centres.append(centre[:, ::-1])  # numpy order -> (x, y[, z])
            normals.append(normal[:, ::-1])
    return Faces(
        np.concatenate(solid_cells).astype(np.int64),
        np.concatenate(open_cells).astype(np.int64),
        np.concatenate(centres).reshape(-1, dims),
        np.concatenate(normals).reshape(-1, dims),
    )


def face_slots(faces: Faces) -> np.ndarray:
    """Each face's slot at its open cell, int64: ``2 * axis + (side > 0)``, ``axis`` in
    numpy order and ``side`` the sign of its normal along it (slot ``2 * axis``: the
    solid cell is the open one's neighbour one up that axis)."""
    normals = np.asarray(faces.normals)[:, ::-1]  # numpy axis order
    axis = np.argmax(np.abs(normals), axis=1)
    side = normals[np.arange(len(axis)), axis]
    return (2 * axis + (side > 0)).astype(np.int64)
