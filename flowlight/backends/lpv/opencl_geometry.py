"""The lpv's geometry volume built on an OpenCL device (``kernels/lpv_geometry.cl``):
DESIGN.md's "Occlusion, the geometry volume" steps 1 to 3 from a transmittance buffer
already on the device (the resident frame's, its objects written in), in the rule's
order, so that Phi is the host builder's
(:func:`flowlight.model.geometry.transmission_for`) bit for bit given the same T.

:class:`OpenCLGeometry` holds the two intermediate buffers (the face differences, the
corner potentials) and the three kernels; :meth:`OpenCLGeometry.build` queues them.
float32, the resident frame's precision (a float64 lpv has no resident frame and takes
the host's Phi).
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.opencl.program import build_program
from flowlight.model.geometry import weights

import pyopencl as cl


class OpenCLGeometry:
    """Phi from T on one device, for a grid of ``shape`` (numpy axis order)."""

    def __init__(self, context, queue, shape: tuple[int, ...]):
        dims = len(shape)
        # each axis's faces: one more plane than cells along it, a zero face more each side along the others
        faces = sum(int(np.prod([m + 1 if j == k else m + 2 for j, m in enumerate(shape)])) for k in range(dims))
        corners = int(np.prod([n + 1 for n in shape]))
        self._queue = queue
        self._cells = tuple(reversed(shape))  # (x, y[, z])
        self._corners = tuple(n + 1 for n in self._cells)
        self._dims = tuple(np.int32(n) for n in (self._cells + (1,))[:3])
        self._delta = cl.Buffer(context, cl.mem_flags.READ_WRITE, size=faces * 4)
        cl.enqueue_fill_buffer(queue, self._delta, np.float32(0), 0, faces * 4)  # the padding faces, never written
        self._volume = cl.Buffer(context, cl.mem_flags.READ_WRITE, size=(dims + 1) * corners * 4)
        program = build_program(context, {"DIMS": dims}, "lpv_geometry.cl")
        self._kernels = [cl.Kernel(program, name) for name in ("face_differences", "geometry_volume", "face_transmission")]
        self._weights = weights(dims, np.float32)

    def build(self, transmittance, phi) -> None:
        """Queue the three passes: Phi (planar ``(2d,) + grid`` float32, the face offsets
        in the rule's order) into ``phi`` from ``transmittance`` (planar, unpadded, float32)."""
        differences, volume, transmission = self._kernels
        differences.set_args(transmittance, self._delta, *self._dims)
        cl.enqueue_nd_range_kernel(self._queue, differences, self._corners, None)
        volume.set_args(self._delta, self._volume, *self._dims, *self._weights)
        cl.enqueue_nd_range_kernel(self._queue, volume, self._corners, None)
        transmission.set_args(self._volume, phi, *self._dims)
        cl.enqueue_nd_range_kernel(self._queue, transmission, self._cells, None)

    def release(self) -> None:
        for buf in (self._delta, self._volume):
            if buf is not None:
                buf.release()
        self._delta = self._volume = None
