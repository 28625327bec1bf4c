"""The LPV on OpenCL: ``kernels/lpv.cl`` through PyOpenCL (PoCL's CPU device by default),
with the flow backend's options, device set-up (:func:`~flowlight.backends.opencl.device.open_device`)
and build path (:func:`~flowlight.backends.opencl.program.build_program`).

Two planar padded coefficient buffers (one plane per channel and coefficient, a halo
holding the dark or sky value), ``step(n)`` queues n launches swapping the pair; the
transmittance, axis transmittance and the injection J (computed on the host,
:func:`flowlight.model.lpv.injection`) are uploaded through :meth:`_to_device` only.
With ``occlusion="geometry"`` the geometry volume's face transmission Phi
(:func:`flowlight.model.geometry.transmission_for`, the host's builder) goes up with
every transmittance, and ``lpv.cl`` is built with ``GEOMETRY``; under the cell rule
nothing of it is held or computed.

In float32 it has a resident frame (:meth:`OpenCLLpvBackend.resident_frame`,
:class:`~flowlight.backends.lpv.opencl_frame.OpenCLLpvFrame`): the flow's frame kernels
and the lpv's injection on the device, whose transmittance and J this backend then reads
(under the geometry volume the frame has Phi rebuilt on the device from its T,
:meth:`OpenCLLpvBackend.build_geometry`); the members it uses are declared below ("for
the resident frame").
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.lpv import register_lpv
from flowlight.backends.lpv.base import LpvBackend
from flowlight.backends.lpv.opencl_geometry import OpenCLGeometry
from flowlight.backends.opencl.backend import OpenCLOptions
from flowlight.backends.opencl.device import open_device, work_group
from flowlight.backends.opencl.frame import FrameHost
from flowlight.backends.opencl.program import build_program
from flowlight.model.config import interior, padded_shape
from flowlight.model.errors import FlowlightError
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig
from flowlight.model.scene import Scene

import pyopencl as cl


@register_lpv
class OpenCLLpvBackend(FrameHost, LpvBackend):
    """DESIGN.md's LPV rule on an OpenCL device."""

    name = "opencl"
    occlusions = ("cell", "geometry")

    def __init__(self, scene: Scene, config: LpvConfig, options: OpenCLOptions | None = None):
        options = OpenCLOptions() if options is None else options
        if not isinstance(options, OpenCLOptions):
            raise FlowlightError(f"options: expected OpenCLOptions, got {type(options).__name__}")
        super().__init__(scene, config, options)
        self._device, self._context, self._queue = open_device(options, config.precision)
        self._real = config.compute_dtype
        grid = scene.shape
        self._grid_xyz = tuple(reversed(grid))
        self._planes = scene.channels * config.coefficients
        self._padded = (self._planes,) + padded_shape(grid, config.halo)
        self._interior = (slice(None),) + interior(grid, config.halo)
        self._local = work_group(options.local_size, self._grid_xyz, self._device)
        self._buffers = [self._to_device(self._padded_planar(None), writable=True) for _ in range(2)]
        self._current = 0
        self._dummy = cl.Buffer(self._context, cl.mem_flags.READ_ONLY, size=16)
        self._transmittance = self._axis = self._injection = self._frame_emission = None
        self._phi = self._builder = None
        """Phi, planar (2d,) + grid (occlusion="geometry" only): the host's upload, or built
        on the device (build_geometry, by its OpenCLGeometry builder)."""
        self._upload({"transmittance", "axis_transmittance", "emission"})

    # ------------------------------------------------------------------ transfer
    def _to_device(self, array: np.ndarray, writable: bool = False, old=None):
        """Every host-to-device copy of this backend goes through here: floating arrays in
        the compute dtype (whole numbers as they are), into ``old`` when its size matches."""
        array = np.asarray(array)
        array = np.ascontiguousarray(array, self._real if array.dtype.kind == "f" else array.dtype)
        if old is not None and old.size == array.nbytes:
            cl.enqueue_copy(self._queue, old, array)
            return old
        flags = (cl.mem_flags.READ_WRITE if writable else cl.mem_flags.READ_ONLY) | cl.mem_flags.COPY_HOST_PTR
        return cl.Buffer(self._context, flags, hostbuf=array)

    def _padded_planar(self, planar: np.ndarray | None) -> np.ndarray:
        """Planar coefficients (C, d + 1) + grid (None: zero) with the halo's boundary value."""
        out = np.zeros(self._padded, self._real)
        sky = self.config.sky_coefficient()
        if sky is not None:
            m = self.config.coefficients
            for ch, value in enumerate(sky):
                out[ch * m] = value
            out[self._interior] = 0
        if planar is not None:
            out[self._interior] = planar.reshape((self._planes,) + self.scene.shape)
        return out

    def _upload(self, fields: set[str]) -> None:
        scene = self.scene
        if "transmittance" in fields:
            self._transmittance = self._to_device(scene.transmittance)
            if self.geometry:
                self._phi = self._to_device(transmission_for(scene.transmittance, self._real), old=self._phi)
        if "axis_transmittance" in fields:
            a = scene.axis_transmittance
            self._axis = None if a is None else self._to_device(np.moveaxis(a, -1, 0))
        if "emission" in fields:
            self._injection = self._to_device(self.injection())
        self._bind()

    def _bind(self) -> None:
        config = self.config
        defines: dict[str, object] = {"DIMS": config.dims, "CHANNELS": config.channels, "HALO": config.halo}
        if config.boundary == "clamp":
            defines["BOUNDARY_CLAMP"] = True
        if self.scene.axis_transmittance is not None:
            defines["AXIS"] = True
        if config.precision == "float64":
            defines["USE_DOUBLE"] = True
        if self.geometry:
            defines["GEOMETRY"] = True
        program = build_program(self._context, defines, "lpv.cl")
        nx, ny, nz = (self._grid_xyz + (1,))[:3]
        self._start = cl.Kernel(program, "lpv_start")
        weights = [config.weight(n) for n in ("c00", "c0a", "ca0", "caa", "ctt")]
        axis = self._axis if self._axis is not None else self._dummy
        self._kernels = []
        for i in range(2):
            kernel = cl.Kernel(program, "lpv")
            kernel.set_args(self._buffers[i], self._buffers[1 - i], self._transmittance, axis, self._injection,
                            self._phi if self.geometry else self._dummy, np.int32(nx), np.int32(ny), np.int32(nz), *weights)
            self._kernels.append(kernel)

    @property
    def geometry(self) -> bool:
        """Whether the lpv runs the geometry volume (``occlusion="geometry"``)."""
        return self.config.occlusion == "geometry"

    # ------------------------------------------------------------------ iteration
    def _step(self, n: int) -> None:
        for _ in range(n):
            cl.enqueue_nd_range_kernel(self._queue, self._kernels[self._current], self._grid_xyz, self._local)
            self._current = 1 - self._current

    def finish(self) -> None:
        self._queue.finish()

    def _read_planar(self, previous: bool) -> np.ndarray:
        buf = self._buffers[1 - self._current if previous else self._current]
        host = np.empty(self._padded, self._real)
        cl.enqueue_copy(self._queue, host, buf)
        m = self.config.coefficients
        return host[self._interior].reshape((self.scene.channels, m) + self.scene.shape)

    def _write_planar(self, planar: np.ndarray) -> None:
        host = self._padded_planar(planar)
        for buf in self._buffers:
            cl.enqueue_copy(self._queue, buf, host)
        self._queue.finish()

    def describe(self) -> str:
        return f"opencl lpv: {self._device.name.strip()}"

    def release(self) -> None:
        self.resident = None  # a frame released after this has nothing to give back
        for buf in [*getattr(self, "_buffers", []), getattr(self, "_transmittance", None), getattr(self, "_axis", None),
                    getattr(self, "_injection", None), getattr(self, "_frame_emission", None), getattr(self, "_phi", None)]:
            if buf is not None:
                buf.release()
        self._buffers = []
        self._transmittance = self._axis = self._injection = self._frame_emission = self._phi = None
        if getattr(self, "_builder", None) is not None:
            self._builder.release()
            self._builder = None

    # ------------------------------------------------------------------ the resident frame
    def clear(self) -> None:
        """The coefficients dark in the grid's cells of both buffers, on the device (the
        halo keeps its boundary value): the accumulated frame's start."""
        if self.config.sky is None:  # the halo holds 0 (dark) or is never read (clamp): all of it
            for buf in self._buffers:
                cl.enqueue_fill_buffer(self._queue, buf, self._real.type(0), 0, buf.size)
        else:
            self._run_start(load=False)

    def start_from_injection(self) -> None:
        """V = J in the grid's cells of both buffers, on the device (the halo keeps its
        boundary value): the accumulated frame's start under the geometry volume."""
        self._run_start(load=True)

    def _run_start(self, load: bool) -> None:
        nx, ny, nz = (self._grid_xyz + (1,))[:3]
        for buf in self._buffers:
            self._start.set_args(buf, self._injection, np.int32(load), np.int32(nx), np.int32(ny), np.int32(nz))
            cl.enqueue_nd_range_kernel(self._queue, self._start, self._grid_xyz, None)

    def build_geometry(self) -> None:
        """Phi rebuilt on the device from the transmittance buffer the backend reads (the
        resident frame's, when its objects moved): :class:`OpenCLGeometry`'s passes."""
        self._require_geometry("build_geometry", "geometry volume")
        if self.config.precision != "float32":
            raise FlowlightError(f"build_geometry: the device builds Phi in float32 (the resident frame's precision); "
                                 f"this lpv is {self.config.precision} and takes the host's Phi")
        if self._builder is None:
            self._builder = OpenCLGeometry(self._context, self._queue, self.scene.shape)
        self._builder.build(self._transmittance, self._phi)

    def read_face_transmission(self) -> np.ndarray:
        """Phi as the kernel reads it, ``(2d,) + grid`` in the compute dtype (tests; a
        FlowlightError under the cell rule)."""
        self._require_geometry("read_face_transmission", "Phi")
        host = np.empty((2 * self.scene.dims,) + self.scene.shape, self._real)
        cl.enqueue_copy(self._queue, host, self._phi)
        return host

    def resident_frame(self, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        """An :class:`~flowlight.backends.lpv.opencl_frame.OpenCLLpvFrame` for ``scene``
        (float32; None in float64, :meth:`no_resident_frame`)."""
        from flowlight.backends.lpv.opencl_frame import OpenCLLpvFrame

        if self.no_resident_frame() is not None:
            return None
        self._refuse_while_resident("resident_frame")
        if "axis_transmittance" in self._check_edit(scene):
            self.scene = scene
            self._upload({"axis_transmittance"})
        return OpenCLLpvFrame(self, scene, further_bounces=further_bounces)

    def no_resident_frame(self) -> str | None:
        if self.config.precision == "float64":
            return ("float64: the resident frame computes the direct light in float32, a float64 run "
                    "keeps the host's float64 frame")
        return None

    def adopt(self, frame, scene: Scene, transmittance, emission) -> None:
        """The resident ``frame``'s device buffers become the lpv's T and J (its
        ``injection_buffer``); the backend owns and releases them, and ``emission`` (the
        frame's isotropic E), from now on. Phi stays the backend's, rebuilt from that T
        by the frame (:meth:`build_geometry`)."""
        for buf in (self._transmittance, self._injection):
            if buf is not None:
                buf.release()
        self.resident = frame
        self.note_frame_write()
        self._transmittance, self._injection, self._frame_emission = transmittance, frame.injection_buffer, emission
        self.scene = scene
        self._bind()

    def detach(self) -> None:
        """Back to the backend's own scene after a resident frame: uploaded again."""
        for buf in (self._transmittance, self._injection, self._frame_emission):
            buf.release()
        self.resident = None
        self._transmittance = self._injection = self._frame_emission = None
        self._upload({"transmittance", "emission"})
