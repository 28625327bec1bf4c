"""How far each cell's surroundings are clear, for the resident frames' traversal
(``kernels/frame_traverse.cl``, ``shaders/flow/frame.glsl``): where the cells ahead of a path add
no optical depth (T == 1), the traversal goes straight to the crossing that leaves them,
the same float32 values as stepping cell by cell (docs/bounce.md, "The frame on the
device"). Made once per resident frame, for the static scene, by :func:`clear_distance`.

Layer: :mod:`flowlight.backends`; imports only numpy.
"""

from __future__ import annotations

import numpy as np

CLEAR_MAX = 16  # the longest jump, in cells (a uint8 per cell): GL's, whose jump sums its steps;
# OpenCL's costs the same however long and asks for more (opencl/frame.py's JUMP_MAX)


def clear_distance(transmittance: np.ndarray, cap: int = CLEAR_MAX) -> np.ndarray:
    """uint8 (2**dims, cells): for each octant a path can move in (bit 0 set: +x, bit 1:
    +y, bit 2: +z) and each cell (numpy order, flattened), how many cells k from it on in
    that octant are clear: every cell c' with ``0 <= (c' - c) * sign < k`` along each axis
    has T == 1 (optical depth 0), capped at ``cap`` (0: the cell itself absorbs). Outside
    the grid counts as clear (no path leaves it). Made once, for the static scene:
    objects only change T in their box, which the kernels take as well."""
    t = np.asarray(transmittance, np.float32)
    dims = t.ndim
    out = np.empty((2**dims, t.size), np.uint8)
    for octant in range(2**dims):
        reached = t != np.float32(1.0)
        distance = np.full(t.shape, cap, np.uint8)
        distance[reached] = 0
        for k in range(1, cap):
            grown = reached.copy()
            for axis in range(dims):  # one cell further along each axis in turn: a cube
                ahead, here = [slice(None)] * dims, [slice(None)] * dims
                if octant >> (dims - 1 - axis) & 1:  # this axis goes up: c sees c + 1
                    here[axis], ahead[axis] = slice(None, -1), slice(1, None)
                else:
                    here[axis], ahead[axis] = slice(1, None), slice(None, -1)
                grown[tuple(here)] |= grown[tuple(ahead)].copy()
            distance[grown & ~reached] = k
            if (grown == reached).all():
                break
            reached = grown
        out[octant] = distance.ravel()
    return out
