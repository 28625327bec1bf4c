"""Meshes from the grid, for drawing.

- :func:`wall_mesh`: the exposed faces of solid cells (3D) as a triangle mesh, with face
  normals pointing into the open cell; coplanar faces merged into larger rectangles
  (greedy meshing) when ``merge`` is set. Positions in (x, y, z) cell units: cell
  ``[k, j, i]`` spans x in [i, i+1], y in [j, j+1], z in [k, k+1].
- :func:`wall_outlines`: in 2D, the edges between solid and open cells as line segments,
  merged along straight runs.

Layer: :mod:`flowlight.render`; imports only :mod:`flowlight.model`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.errors import FlowlightError


@dataclass
class Mesh:
    """Triangles: ``positions`` (n, 3) x, y, z; ``normals`` (n, 3); ``triangles`` (m, 3)."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray

    @property
    def quads(self) -> int:
        return len(self.triangles) // 2


def rectangles(mask: np.ndarray, merge: bool = True) -> list:
    """Cover the True cells of a 2D mask greedily with rectangles (row, column, rows,
    columns): each row's runs from the left, each grown down while the whole run below
    is still True (``merge=False``: one a cell)."""
    if not merge:
        return [(r, c, 1, 1) for r, c in zip(*np.nonzero(mask))]
    todo = mask.copy()
    out = []
    rows, cols = todo.shape
    for r in range(rows):
        c = 0
        while True:
            ahead = np.flatnonzero(todo[r, c:])
            if not ahead.size:
                break
            c += int(ahead[0])
            gap = np.flatnonzero(~todo[r, c:])
            w = int(gap[0]) if gap.size else cols - c
            h = 1
            while r + h < rows and todo[r + h, c : c + w].all():
                h += 1
            todo[r : r + h, c : c + w] = False
            out.append((r, c, h, w))
            c += w
    return out


def wall_mesh(transmittance: np.ndarray, merge: bool = True) -> Mesh:
    """The faces between solid (T = 0) and open (T > 0) cells of a 3D grid."""
    t = np.asarray(transmittance)
    if t.ndim != 3:
        raise FlowlightError(f"transmittance: wall_mesh takes a 3D grid, not shape {t.shape}")
    solid = t == 0
    positions, normals, triangles = [], [], []
    for axis in range(3):  # numpy axis: 0 z, 1 y, 2 x
        for side in (-1, 1):
            # faces of solid cells whose neighbour along `axis` on `side` is open
            neighbour_open = np.zeros_like(solid)
            src = [slice(None)] * 3
            dst = [slice(None)] * 3
            if side == 1:
                src[axis], dst[axis] = slice(1, None), slice(None, -1)
            else:
                src[axis], dst[axis] = slice(None, -1), slice(1, None)
            neighbour_open[tuple(dst)] = ~solid[tuple(src)]
            faces = solid & neighbour_open
            others = [a for a in range(3) if a != axis]
            for layer in range(t.shape[axis]):
                plane = np.take(faces, layer, axis=axis)  # indexed by the two other axes
                if not plane.any():
                    continue
                for r0, c0, h, w in rectangles(plane, merge):
                    offset = layer + (1 if side == 1 else 0)
                    corners = []
                    for dr, dc in ((0, 0), (h, 0), (h, w), (0, w)):
                        cell = [0.0, 0.0, 0.0]
                        cell[axis] = offset
                        cell[others[0]] = r0 + dr
                        cell[others[1]] = c0 + dc
                        corners.append(cell[::-1])  # numpy (z, y, x) -> (x, y, z)
                    n = [0.0, 0.0, 0.0]
                    n[axis] = float(side)
                    n = n[::-1]
                    base = len(positions)
                    positions.extend(corners)
                    normals.extend([n] * 4)
                    tri = [(0, 1, 2), (0, 2, 3)]
                    # wind counter-clockwise seen from the open side
                    p = np.array(corners)
                    if np.dot(np.cross(p[1] - p[0], p[2] - p[0]), n) < 0:
                        tri = [(0, 2, 1), (0, 3, 2)]
                    triangles.extend([(base + a, base + b, base + c) for a, b, c in tri])
    return Mesh(
        np.array(positions, np.float32).reshape(-1, 3),
        np.array(normals, np.float32).reshape(-1, 3),
        np.array(triangles, np.int32).reshape(-1, 3),
    )


def _runs(flags: np.ndarray):
    """(start, end) of each run of True in a 1D boolean array, end exclusive."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    change = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(change[::2], change[1::2])]


def wall_outlines(transmittance: np.ndarray) -> np.ndarray:
    """Line segments (n, 2, 2) of (x, y) points between solid and open cells of a 2D grid,
    merged along straight runs."""
    t = np.asarray(transmittance)
    if t.ndim != 2:
        raise FlowlightError(f"transmittance: wall_outlines takes a 2D grid, not shape {t.shape}")
    solid = np.pad(t == 0, 1, constant_values=False)
    segments = []
    ny, nx = t.shape
    # horizontal edges at y = j (between rows j-1 and j)
    edge = solid[:-1, 1:-1] != solid[1:, 1:-1]  # (ny + 1, nx)
    edge[0] = edge[-1] = False  # the grid's own border is not a wall outline
    for j in range(ny + 1):
        segments.extend(((start, j), (end, j)) for start, end in _runs(edge[j]))
    edge = solid[1:-1, :-1] != solid[1:-1, 1:]  # (ny, nx + 1)
    edge[:, 0] = edge[:, -1] = False
    for i in range(nx + 1):
        segments.extend(((i, start), (i, end)) for start, end in _runs(edge[:, i]))
    return np.array(segments, np.float32).reshape(-1, 2, 2)
