"""The OpenCL backend itself, :class:`OpenCLBackend`, and its options.

How it works (docs/opencl.md has the measurements):

- the light lives in two planar, padded device buffers (one plane per channel, a
  one-cell halo that holds the ``dark`` or sky value); ``step(n)`` queues n launches
  of the ``flow`` kernel, swapping the pair, and reads nothing back;
- each scene's program is specialised with ``#define``s (dimension, kernel, channels,
  boundary kind, axis transmittance, centre weight, dense or sparse emission, storage)
  and compiled once per context and specialisation for the process
  (:func:`~flowlight.backends.opencl.program.build_program`);
- sparse emitters are handled by a second tiny kernel after ``flow``: ``emit_add``
  adds E at the listed cells (the same single rounding as the dense ``T * G + E``),
  and with half storage, where ``T * G`` is already rounded to half, ``emit``
  recomputes the listed cells with E added;
- every host-to-device transfer goes through one function,
  :meth:`OpenCLBackend.to_device` (the resident frame's transfers too).

The device is chosen in :mod:`~flowlight.backends.opencl.device`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flowlight.model.config import FlowConfig, interior, neighbour_list, padded_shape
from flowlight.model.errors import FlowlightError, ResourceLimitError
from flowlight.model.scene import Scene
from flowlight.backends import register
from flowlight.backends.base import Backend, PingPongReads
from flowlight.backends.opencl.device import open_device, work_group
from flowlight.backends.opencl.frame import FrameHost
from flowlight.backends.opencl.program import build_program

try:
    import pyopencl as cl
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None

# Dense emission is uploaded (and read every iteration) only where at least this share
# of the cells emit; fewer emitters go to the emit kernel (same result, less traffic).
DENSE_EMISSION_SHARE = 1 / 8


@dataclass(frozen=True)
class OpenCLOptions:
    """Options of the OpenCL backend, validated on creation."""

    device: str | None = None
    """Which device, in :func:`~flowlight.backends.opencl.device.select_device`'s syntax
    (``"0:0"``, ``"pocl"``, ``"cpu"``); None reads ``FLOWLIGHT_OPENCL_DEVICE``, and where that is unset too, takes the first
    PoCL CPU device (else the first CPU device, else the first device)."""
    local_size: tuple[int, ...] | None = None
    """Work-group size of the flow kernel, one entry per grid axis in (x, y[, z]) order,
    each dividing the grid along that axis; None picks up to 128 along x and up to 256
    work-items in all (e.g. (128, 2, 1)), which measured fastest on PoCL (docs/opencl.md)."""
    context: Any = None
    """An existing ``pyopencl.Context`` to run in (its first device), shared between
    backends (the tests' session fixture); None creates one for the selected device."""

    def __post_init__(self):
        if self.device is not None and (not isinstance(self.device, str) or not self.device.strip()):
            raise FlowlightError(f"device: {self.device!r} is not a device text such as '0:0', 'pocl' or 'cpu'")
        if self.local_size is not None:
            try:
                size = tuple(int(n) for n in self.local_size)
            except (TypeError, ValueError):
                raise FlowlightError(f"local_size: {self.local_size!r} is not a tuple of integers") from None
            if not 2 <= len(size) <= 3 or min(size) < 1:
                raise FlowlightError(f"local_size: {self.local_size!r} needs 2 or 3 positive sizes, (x, y[, z])")
            object.__setattr__(self, "local_size", size)
        if self.context is not None and (cl is None or not isinstance(self.context, cl.Context)):
            raise FlowlightError(f"context: {self.context!r} is not a pyopencl.Context")


@register
class OpenCLBackend(FrameHost, PingPongReads, Backend):
    """DESIGN.md's iteration on an OpenCL device (PoCL's CPU device by default)."""

    name = "opencl"
    options_type = OpenCLOptions

    def __init__(self, scene: Scene, config: FlowConfig, options: OpenCLOptions | None = None):
        super().__init__(scene, config, options)
        options = self.options
        self._device, self._context, self._queue = open_device(options, config.precision)
        device = self._device
        self._real = config.compute_dtype
        self._store = config.storage_dtype
        grid = scene.shape
        self._grid_xyz = tuple(reversed(grid))  # OpenCL's (x, y[, z])
        self._padded = (scene.channels,) + padded_shape(grid, config.halo)
        plane = int(np.prod(self._padded[1:]))
        if plane > 2**31 - 1:
            raise ResourceLimitError(f"scene: {grid} with its halo is beyond the kernel's int32 addressing")
        nbytes = int(np.prod(self._padded)) * self._store.itemsize
        if nbytes > device.max_mem_alloc_size:
            raise ResourceLimitError(
                f"scene: a light buffer of {nbytes / 2**20:.0f} MiB is more than {device.name.strip()} "
                f"allocates at once ({device.max_mem_alloc_size / 2**20:.0f} MiB)"
            )
        self._local = work_group(options.local_size, self._grid_xyz, device)
        self._interior = (slice(None),) + interior(grid, config.halo)
        self._halo_value = self._halo()
        empty = self._padded_light(np.zeros(grid + (scene.channels,), self._store))
        self._buffers = [self._to_device(empty, writable=True) for _ in range(2)]
        self._current = 0
        self._dummy = cl.Buffer(self._context, cl.mem_flags.READ_ONLY, size=16)  # stands in for absent fields
        self._transmittance = self._axis = self._emission = None
        self._emit_cells = self._emit_colours = None
        self._emit_count = 0
        self._defines_now: dict | None = None
        self._bound: tuple | None = None
        self._upload(scene, {"transmittance", "axis_transmittance", "emission"})

    # ------------------------------------------------------------------ specialisation
    def _halo(self):
        """What the padded light buffers' halo holds: the sky for BOUNDARY_HALO, else 0."""
        sky = self.config.sky
        if sky is not None and self.config.precision != "float16":
            return np.asarray(sky, self._real)
        return None

    def _dense(self, scene: Scene) -> bool:
        if self.resident is not None:
            return True  # the resident frame writes a dense emission on the device
        if scene.is_sparse:
            return False
        return scene.emitter_count >= scene.cells * DENSE_EMISSION_SHARE

    def _defines(self, scene: Scene) -> dict[str, object]:
        config = self.config
        defines: dict[str, object] = {"DIMS": config.dims, "KERNEL": config.kernel, "CHANNELS": config.channels,
                                      "HALO": config.halo}
        defines.update(neighbour_list(config.offsets))
        if config.boundary == "clamp":
            defines["BOUNDARY_CLAMP"] = True
        elif config.sky is not None and config.precision == "float16":
            defines["BOUNDARY_SKY"] = True
        else:
            defines["BOUNDARY_HALO"] = True
        if scene.axis_transmittance is not None:
            defines["AXIS"] = True
        if config.self_weight > 0:
            defines["CENTRE_WEIGHT"] = True
        if self._dense(scene):
            defines["DENSE_EMISSION"] = True
        if config.precision == "float16":
            defines["STORAGE_HALF"] = True
        if config.precision == "float64":
            defines["USE_DOUBLE"] = True
        return defines

    def _bind(self, defines: dict[str, object]) -> None:
        """(Re)build the kernels for a specialisation and set their arguments once: one
        flow kernel per direction of the ping-pong pair."""
        program = build_program(self._context, defines)
        real = self._real.type
        nx, ny, nz = (self._grid_xyz + (1,))[:3]
        sky = self.config.sky or ()
        sky = [real(v) for v in sky] + [real(0)] * (3 - len(sky))
        wc = self.config.centre_weight if self.config.self_weight > 0 else real(0)
        axis = self._axis if self._axis is not None else self._dummy
        emission = self._emission if self._emission is not None else self._dummy
        common = [self._transmittance, axis, np.int32(nx), np.int32(ny), np.int32(nz),
                  real(self.config.neighbour_weight), real(wc), *sky]
        self._flow = []
        self._emit = []
        for k in range(2):
            src, dst = self._buffers[k], self._buffers[1 - k]
            flow = cl.Kernel(program, "flow")
            flow.set_args(src, dst, *common, emission)
            self._flow.append(flow)
            if self._emit_count and self.config.precision == "float16":
                emit = cl.Kernel(program, "emit")
                emit.set_args(src, dst, *common, self._emit_cells, self._emit_colours, np.int32(self._emit_count))
                self._emit.append(emit)
            elif self._emit_count:
                emit = cl.Kernel(program, "emit_add")
                emit.set_args(dst, self._emit_cells, self._emit_colours, np.int32(nx), np.int32(ny), np.int32(nz),
                              np.int32(self._emit_count))
                self._emit.append(emit)
        self._defines_now = defines

    # ------------------------------------------------------------------ transfer
    def _to_device(self, array: np.ndarray, old=None, writable: bool = False):
        """Host to device, the one place the OpenCL backend transfers anything (scene
        fields, emitter lists, the light): copies into ``old`` when the size matches,
        else into a new buffer, read-only to the kernels unless ``writable``. Returns
        the buffer."""
        array = np.ascontiguousarray(array)
        if old is not None and old.size == array.nbytes:
            cl.enqueue_copy(self._queue, old, array)
            return old
        access = cl.mem_flags.READ_WRITE if writable else cl.mem_flags.READ_ONLY
        return cl.Buffer(self._context, access | cl.mem_flags.COPY_HOST_PTR, hostbuf=array)

    def _upload(self, scene: Scene, fields: set[str]) -> None:
        """The changed ``fields`` of ``scene`` to the device, and the kernels they need:
        the one place a scene is uploaded (at set-up and by :meth:`update_scene`)."""
        real = self._real
        if "transmittance" in fields:
            self._transmittance = self._to_device(scene.transmittance.astype(real), self._transmittance)
        if "axis_transmittance" in fields:
            a = scene.axis_transmittance
            self._axis = None if a is None else self._to_device(np.moveaxis(a, -1, 0).astype(real), self._axis)
        if "emission" in fields:
            if self._dense(scene):
                self._emission = self._to_device(np.moveaxis(scene.emission, -1, 0).astype(real), self._emission)
                self._emit_count = 0
                self._emit_cells = self._emit_colours = None
            else:
                self._emission = None
                cells, colours = scene.sparse_emitters()
                self._emit_count = len(cells)
                if self._emit_count:
                    flat = np.ravel_multi_index(tuple(cells.T), scene.shape).astype(np.int32)
                    self._emit_cells = self._to_device(flat, self._emit_cells)
                    self._emit_colours = self._to_device(colours.astype(real), self._emit_colours)
        self.scene = scene
        # Rebind the kernels only when the specialisation or a buffer changed; the
        # program itself is compiled once per specialisation (build_program).
        defines = self._defines(scene)
        bound = (self._transmittance, self._axis, self._emission, self._emit_cells, self._emit_colours, self._emit_count)
        if defines != self._defines_now or bound != self._bound:
            self._bind(defines)
            self._bound = bound

    def _padded_light(self, light: np.ndarray) -> np.ndarray:
        """grid + (C,) light to the padded planar layout of the device buffers."""
        out = np.zeros(self._padded, self._store)
        if self._halo_value is not None:
            out[...] = self._halo_value.astype(self._store).reshape((-1,) + (1,) * self.config.dims)
        out[self._interior] = np.moveaxis(light, -1, 0).astype(self._store)
        return out

    def _read(self, buf) -> np.ndarray:
        host = np.empty(self._padded, self._store)
        cl.enqueue_copy(self._queue, host, buf)  # blocking: waits for the queued steps
        planes = host[self._interior]
        out = np.empty(planes.shape[1:] + planes.shape[:1], self._store)
        for c, plane in enumerate(planes):  # a plane at a time: faster than numpy's transposing copy (128^3, 3 channels: 7 against 11 ms)
            out[..., c] = plane
        return out

    # ------------------------------------------------------------------ the interface
    def step(self, n: int = 1) -> None:
        queue, global_size, local = self._queue, self._grid_xyz, self._local
        emit_size = (-(-self._emit_count // 64) * 64,)
        for _ in range(int(n)):
            cl.enqueue_nd_range_kernel(queue, self._flow[self._current], global_size, local)
            if self._emit:
                cl.enqueue_nd_range_kernel(queue, self._emit[self._current], emit_size, (64,))
            self._current = 1 - self._current
        self.iterations += int(n)

    def finish(self) -> None:
        """Wait until every queued iteration has run (for timing)."""
        self._queue.finish()

    def write_light(self, light: np.ndarray) -> None:
        light = self._check_light(light)
        padded = self._padded_light(light)
        for buf in self._buffers:
            self._to_device(padded, buf)
        self._queue.finish()

    def update_scene(self, scene: Scene) -> None:
        self._refuse_while_resident()
        changed = self._check_edit(scene)
        if self._dense(scene) != self._dense(self.scene):
            changed.add("emission")
        if changed:
            self._upload(scene, changed)
        else:
            self.scene = scene

    # ------------------------------------------------------------------ resident frame
    def resident_frame(self, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        """An :class:`~flowlight.backends.opencl.frame.OpenCLFrame` for ``scene``, in
        float32 and float16 storage (the frame computes in float32 either way and the
        flow reads its float32 emission); None in float64 (:meth:`no_resident_frame`)."""
        from flowlight.backends.opencl.frame import OpenCLFrame

        if self.no_resident_frame() is not None:
            return None
        self._refuse_while_resident("resident_frame")
        if "axis_transmittance" in self._check_edit(scene):
            self._upload(scene, {"axis_transmittance"})
        return OpenCLFrame(self, scene, further_bounces=further_bounces, record_faces=record_faces)

    def no_resident_frame(self) -> str | None:
        if self.config.precision == "float64":
            # A float32 frame would feed a float64 run light good to ~1e-5 (tests/test_frame.py's
            # tolerance), undoing what float64 is for (references, studies): the host's is float64.
            return ("float64: the resident frame computes the direct light in float32, a float64 run "
                    "keeps the host's float64 frame")
        return None

    # ------------------------------------------------------------------ for the resident frame
    # What OpenCLFrame (backends/opencl/frame.py) uses of this backend: FrameHost's
    # members (the one transfer function, the context and queue, the grid, the light
    # buffer), and these.
    @property
    def padded_shape(self) -> tuple[int, ...]:
        """``(C,) + (n + 2 for n in grid)``: the light buffers' planar layout with its halo."""
        return self._padded

    def adopt(self, frame, scene: Scene, transmittance, emission) -> None:
        """The resident ``frame``'s device buffers become the flow's T and dense E (the
        backend owns and releases them from now on)."""
        for buf in (self._transmittance, self._emission, self._emit_cells, self._emit_colours):
            if buf is not None:
                buf.release()
        self.resident = frame
        self.note_frame_write()
        self._transmittance, self._emission = transmittance, emission
        self._emit_cells = self._emit_colours = None
        self._emit_count = 0
        self.scene = scene
        self._bind(self._defines(scene))
        self._bound = (self._transmittance, self._axis, self._emission, None, None, 0)

    def detach(self) -> None:
        """Back to the backend's own scene after a resident frame: uploaded again."""
        for buf in (self._transmittance, self._emission):
            buf.release()
        self.resident = None
        self._transmittance = self._emission = None
        self._upload(self.scene, {"transmittance", "emission"})

    def release(self) -> None:
        self.resident = None  # a frame released after this has nothing to give back
        if self._queue is not None:
            self._queue.finish()
        for buf in [*self._buffers, self._transmittance, self._axis, self._emission,
                    self._emit_cells, self._emit_colours, self._dummy]:
            if buf is not None:
                buf.release()
        self._buffers = []
        self._transmittance = self._axis = self._emission = self._emit_cells = self._emit_colours = None
        self._dummy = None
        self._flow = self._emit = []
        self._queue = None

    @property
    def specialisation(self) -> dict[str, object]:
        """The #defines the running kernels were built with (a copy; empty before the first build)."""
        return dict(self._defines_now or {})

    def describe(self) -> str:
        platform = self._device.platform.name.strip()
        return f"opencl: {platform} / {self._device.name.strip()} (local size {self._local})"
