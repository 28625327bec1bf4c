"""The lpv's resident frame on OpenCL, :class:`OpenCLLpvFrame`: the flow's device frame
(:class:`~flowlight.backends.opencl.frame.OpenCLFrame`, ``kernels/frame.cl``: the objects
into T, the direct light of every exposed face by the exact traversal, its bounce into
the isotropic emission E, the scratchpad), then the lpv's injection on the device
(``kernels/lpv_frame.cl``: each lit face's b = albedo * r again, its directional part
D, the lpv's further bounce, and J = (K0 E, K1 D)), which the lpv iteration reads.

Made by :meth:`OpenCLLpvBackend.resident_frame`, float32 only. The flow's kernels run
as they do for the flow, without further bounces and recording each face's received
light (``RECORD_FACES``); the lpv's further bounce (DESIGN.md "The lit frame": what
its iteration carries from the open cell into the wall) is added by ``inject``, to E
in place: every cell with an exposed face is written again each frame by the flow's
kernels (the listed exposed cells, the objects' box), so E never takes it twice.

Under the geometry volume (``occlusion="geometry"``) Phi is rebuilt on the device from
the device's T each time the objects are written into it
(:meth:`OpenCLLpvBackend.build_geometry`, ``kernels/lpv_geometry.cl``: face differences,
corners, Phi, in DESIGN.md's order), and the accumulated frame starts from V = J
(:meth:`OpenCLLpvFrame.start`).
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.opencl.frame import OpenCLFrame
from flowlight.backends.opencl.program import build_program
from flowlight.model.scene import Scene

import pyopencl as cl


class OpenCLLpvFrame(OpenCLFrame):
    """The lpv's frame on the OpenCL lpv backend's device (see the module)."""

    def __init__(self, backend, scene: Scene, *, further_bounces: bool = False):
        cells, channels, dims = scene.cells, scene.channels, scene.dims
        ctx = backend.context
        self.injection_buffer = cl.Buffer(ctx, cl.mem_flags.READ_WRITE, size=cells * channels * (dims + 1) * 4)
        """J, planar (C, d + 1) x cells, float32: the lpv backend reads it (adopt)."""
        self._directional = cl.Buffer(ctx, cl.mem_flags.READ_WRITE, size=cells * channels * dims * 4)
        super().__init__(backend, scene, further_bounces=False, record_faces=True)
        self.lpv_further = further_bounces
        """Whether the lit faces cast the lpv's further bounce (the flow's kernels never do here)."""
        defines = {"DIMS": dims, "CHANNELS": channels, "HALO": backend.config.halo}
        if scene.albedo is not None:
            defines["ALBEDO"] = True
        if further_bounces:
            defines["FURTHER"] = True
        self._k_inject = cl.Kernel(build_program(ctx, defines, "lpv_frame.cl"), "inject")
        self._weights = [np.float32(backend.config.weight(name)) for name in ("K0", "K1", "Y0", "c00", "c0a")]

    def display_light(self, wanted=None):
        """None: the lpv's light is its coefficients, not C planes of light to sum with
        the direct light (the caller sums :meth:`direct_cells` with the backend's
        read-out on the host)."""
        return None

    def _run_objects(self, region) -> None:
        """The flow's frame writes the objects into T; under the geometry volume Phi is
        then rebuilt from that T on the device, over the whole grid (three passes, each a
        few operations a cell)."""
        super()._run_objects(region)
        if self.backend.geometry:
            self.backend.build_geometry()

    def assemble(self) -> None:
        """The flow's emission pass (E, each face's received light), then the lpv's
        injection J into the buffer the iteration reads."""
        super().assemble()
        b = self.backend
        coefficients = b.light_buffer() if self.lpv_further else b.dummy
        self._k_inject.set_args(self._transmittance, self._emission, self._faces, self._albedo or b.dummy, coefficients,
                                self._directional, self.injection_buffer, *self._dims, *self._weights)
        cl.enqueue_nd_range_kernel(self._queue, self._k_inject, self._grid_xyz, None)

    def start(self) -> int:
        """The accumulated frame's start on the device; returns the iterations that the
        frame runs before its N (DESIGN.md "The accumulated frame" step 3): the cell rule
        sets the coefficients dark, 1 (the first iteration makes J); the geometry volume
        sets V = J, 0."""
        self.backend.note_frame_write()
        if self.backend.geometry:
            self.backend.start_from_injection()
            return 0
        self.backend.clear()
        return 1

    def read_injection(self) -> np.ndarray:
        """J of the frame, ``grid + (C, d + 1)`` float32 (tests)."""
        c, m = self.scene.channels, self.scene.dims + 1
        planes = self._read_planes(self.injection_buffer, c * m).reshape((c, m) + self.scene.shape)
        return np.ascontiguousarray(np.moveaxis(planes, (0, 1), (-2, -1)))

    def read_directional(self) -> np.ndarray:
        """D of the frame's lit faces, ``grid + (C, d)`` float32 (numpy axis order)."""
        c, d = self.scene.channels, self.scene.dims
        planes = self._read_planes(self._directional, c * d).reshape((c, d) + self.scene.shape)
        return np.ascontiguousarray(np.moveaxis(planes, (0, 1), (-2, -1)))

    def read_geometry(self) -> np.ndarray:
        """Phi of the frame's T, ``(2d,) + grid`` float32, the face offsets in the rule's
        order (tests); a FlowlightError under the cell rule."""
        return self.backend.read_face_transmission()

    def release(self) -> None:
        super().release()  # the backend releases T, J and E (detach)
        if self._directional is not None:
            self._directional.release()
            self._directional = None
