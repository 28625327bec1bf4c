"""The resident frame of the OpenCL backend, :class:`OpenCLFrame`: docs/bounce.md's
frame computed in device memory (``kernels/frame.cl``).

Made by :meth:`OpenCLBackend.resident_frame`. At set-up it uploads the static scene
once (the transmittance without objects T0, the scene's own emission, the albedo) and
hands the backend two buffers of its own making: the transmittance the flow reads,
which the ``objects`` kernel rewrites each frame from T0 and the objects, and the
dense emission, which the ``emission`` kernels assemble each frame (the direct light of
every exposed face by the exact traversal, its bounce gathered into the open cell in
front, the further bounces) and ``scratch_add`` completes.

Only the cells that can have an exposed face trace light: the cells in front of the
static scene's exposed faces, listed once at set-up (``emission_exposed``, one
work-item each, what it reads of the static scene packed side by side:
:func:`listed_cells`), and the box around the objects, the only cells whose exposure objects
(which only lower T) can change (``emission`` with a box). Without further bounces any
other cell's emission is E_scene, frame after frame, so ``emission`` rewrites only the
box of this frame and the last, and ``scratch_restore`` last frame's scratchpad cells.
Per frame the host sends only
:mod:`flowlight.model.frame`'s records: a few dozen bytes per light and object and per
scratchpad cell, through the backend's one transfer function, ``to_device``.

For the renderer, ``direct_cells`` traces every open cell's centre to the lights into a
buffer kept until the lights or objects move (after the objects alone, again only at the
cells whose paths can cross what they rewrote); ``display_light`` adds the flow's light
to it in float32, channel-last, and reads the sum back once. Given the cells the caller
samples (``wanted``: the view's, :mod:`flowlight.apps.view.sampled`) it traces only those,
the others getting the flow's light alone; which cells hold current direct light
(``_known``) is kept, so that a cell sampled again after a while is traced again.
"""

from __future__ import annotations

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.faces import exposed_faces, face_slots
from flowlight.model.frame import LIGHT_WIDTH, OBJECT_WIDTH, exposed_cells, frame_defines, object_bounds
from flowlight.model.scene import Scene
from flowlight.backends.base import ResidentFrame
from flowlight.backends.clear import clear_distance
from flowlight.backends.opencl.program import build_program

try:
    import pyopencl as cl
    import pyopencl.cltypes  # noqa: F401 - cl.cltypes, the int4 of the objects' box
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None


TRACE = {"TRACE_NONE": 0, "TRACE_ALL": 1, "TRACE_MOVED": 2}
"""``direct_cells``'s ``trace`` (kernels/frame.cl, passed as #defines): keep the direct light,
trace it all, trace it where a path can cross the cells the objects rewrote."""
TRACE_NONE, TRACE_ALL, TRACE_MOVED = TRACE.values()
JUMP_MAX = 32  # the longest jump of kernels/frame_traverse.cl, in cells (flowlight.backends.clear)


class FrameHost:
    """What :class:`OpenCLFrame` uses of the backend it runs on besides ``adopt`` and
    ``detach`` (the flow's and the lpv's OpenCL backends): the one transfer function, the
    context and queue, the grid, a stand-in buffer and the current light buffer. The
    backend keeps ``_to_device(array, old=)``, ``_context``, ``_queue``, ``_grid_xyz``,
    ``_dummy`` and its ping-pong pair ``_buffers`` / ``_current``."""

    def to_device(self, array: np.ndarray, old=None):
        """The backend's one host-to-device transfer (its ``_to_device``), into ``old``
        when its size matches, else a new read-only buffer."""
        return self._to_device(array, old=old)

    @property
    def context(self):
        """The ``pyopencl.Context`` the backend's buffers live in."""
        return self._context

    @property
    def queue(self):
        """The backend's one in-order command queue (a frame's kernels run on it)."""
        return self._queue

    @property
    def grid_xyz(self) -> tuple[int, ...]:
        """The grid in OpenCL's (x, y[, z]) order."""
        return self._grid_xyz

    @property
    def dummy(self):
        """A 16-byte read-only buffer that stands in for an absent field."""
        return self._dummy

    def light_buffer(self):
        """The device buffer that holds the current light (padded planar; the lpv's:
        its coefficients)."""
        return self._buffers[self._current]


class OpenCLFrame(ResidentFrame):
    """docs/bounce.md's frame on the OpenCL backend's device (see the module)."""

    def __init__(self, backend, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        super().__init__(backend, scene, further_bounces=further_bounces, record_faces=record_faces)
        b = self.backend
        if b.config.precision not in ("float32", "float16"):
            raise FlowlightError(
                f"precision: the resident frame computes in float32 (float32 or float16 storage), "
                f"this simulation is {b.config.precision}"
            )
        self._queue = b.queue
        self._grid_xyz = b.grid_xyz
        shape, channels = scene.shape, scene.channels
        self._n = scene.cells
        planar = lambda a: np.ascontiguousarray(np.moveaxis(np.asarray(a, np.float32), -1, 0))  # noqa: E731
        self._base = b.to_device(scene.transmittance.astype(np.float32))
        self._scene_emission = b.to_device(planar(scene.dense_emission()))
        self._albedo = None if scene.albedo is None else b.to_device(planar(scene.albedo))
        # the cells in front of the static scene's exposed faces, once: the only ones
        # that trace direct light, besides the box around the objects (assemble)
        exposed = exposed_cells(scene.transmittance) if scene.albedo is not None else np.zeros(0, np.int32)
        self._exposed = b.to_device(exposed) if len(exposed) else None
        # what they read of the static scene, packed side by side (listed_cells)
        self._listed = {k: b.to_device(v) for k, v in listed_cells(scene, exposed).items()} if len(exposed) else {}
        self._nexposed = len(exposed)
        # how far each cell's surroundings are clear of the static scene's absorbing cells:
        # the traversal jumps across clear cells (frame_traverse.cl), a jump costing the
        # same however long, so longer than GL's (whose jump sums its steps)
        self._clear = b.to_device(clear_distance(scene.transmittance, cap=JUMP_MAX))
        mf = cl.mem_flags
        ctx = b.context
        cells = self._n * 4
        self._tau = cl.Buffer(ctx, mf.READ_WRITE, size=cells)
        transmittance = cl.Buffer(ctx, mf.READ_WRITE, size=cells)
        emission = cl.Buffer(ctx, mf.READ_WRITE, size=cells * channels)
        self._faces = cl.Buffer(ctx, mf.READ_WRITE, size=cells * channels * 2 * scene.dims) if record_faces else None
        self._cells = self._shown = None
        self._retrace = TRACE_ALL  # what the direct light in _cells needs: TRACE_* (kernels/frame.cl direct_cells)
        self._moved = None  # with TRACE_MOVED: the cells whose T the objects rewrote since, per numpy axis
        self._known = None  # the cells whose _cells is current up to _retrace (bool, grid); None: all of them
        self._wanted = None  # direct_cells' wanted codes on the device (uchar, one a cell)
        self._lights = self._objects = self._scratch_cells = self._scratch_colours = None
        self._nlights = self._nobjects = self._nscratch = 0
        self._object_rows = np.zeros((0, OBJECT_WIDTH), np.float32)
        self._light_rows = None
        self._object_bounds = None
        defines = {"DIMS": scene.dims, "CHANNELS": channels, "HALO": b.config.halo, **frame_defines(), **TRACE}
        if scene.albedo is not None:
            defines["ALBEDO"] = True
        if further_bounces:
            defines["FURTHER"] = True
        if record_faces:
            defines["RECORD_FACES"] = True
        program = build_program(ctx, defines, "frame.cl")
        self._k_objects = cl.Kernel(program, "objects")
        self._k_emission = cl.Kernel(program, "emission")
        self._k_exposed = cl.Kernel(program, "emission_exposed")
        self._k_scratch = cl.Kernel(program, "scratch_add")
        self._k_restore = cl.Kernel(program, "scratch_restore")
        self._k_cells = cl.Kernel(program, "direct_cells")
        nx, ny, nz = (self._grid_xyz + (1,))[:3]
        self._dims = np.int32(nx), np.int32(ny), np.int32(nz)
        # float16 storage: the further bounces read the light widened to float32 first
        # (kernels/frame_half.cl, exact), so that frame.cl reads float32 either way
        self._widened = self._k_widen = None
        if further_bounces and b.config.precision == "float16":
            values = int(np.prod(b.padded_shape))
            self._widened = cl.Buffer(ctx, mf.READ_WRITE, size=values * 4)
            self._k_widen = cl.Kernel(build_program(ctx, {}, "frame_half.cl"), "widen")
            self._widen_count = np.int32(values)
        b.adopt(self, scene, transmittance, emission)
        self._transmittance, self._emission = transmittance, emission
        self._whole = tuple((0, n) for n in shape)
        self._stale = self._whole  # the emission cells that the next assemble must write
        self._run_objects(self._whole)  # T = T0 and tau, once
        self._queue.finish()

    # ------------------------------------------------------------------ records in
    def _put(self, array: np.ndarray, old):
        """A record array to the device through the backend's one transfer function
        (None for no rows); the old buffer is reused when the size matches."""
        if not len(array):
            if old is not None:
                old.release()
            return None
        new = self.backend.to_device(np.ascontiguousarray(array), old)
        if old is not None and new is not old:
            old.release()
        return new

    def set_lights(self, records: np.ndarray) -> None:
        records = np.asarray(records, np.float32).reshape(-1, LIGHT_WIDTH)
        if self._nlights == len(records) and self._light_rows is not None and np.array_equal(records, self._light_rows):
            return
        self._lights = self._put(records, self._lights)
        self._nlights = len(records)
        self._light_rows, self._retrace = records.copy(), TRACE_ALL

    def set_objects(self, records: np.ndarray, objects) -> None:
        records = np.asarray(records, np.float32).reshape(-1, OBJECT_WIDTH)
        if np.array_equal(records, self._object_rows):
            return
        bounds = object_bounds(list(objects), self.scene.shape)
        region = _union(self._object_bounds, bounds)
        self._objects = self._put(records, self._objects)
        self._nobjects = len(records)
        self._object_rows, self._object_bounds = records.copy(), bounds
        if region is not None and self._retrace != TRACE_ALL:  # only the paths that can cross what was rewritten
            self._moved, self._retrace = _union(self._moved if self._retrace == TRACE_MOVED else None, region), TRACE_MOVED
        if region is not None:
            self._run_objects(region)

    def set_scratch(self, cells: np.ndarray, colours: np.ndarray) -> None:
        if self._nscratch and not self.further_bounces:  # last frame's cells: E_scene again (assemble)
            self._k_restore.set_args(self._emission, self._scene_emission, self._scratch_cells,
                                     np.int32(self._nscratch), np.int32(self._n))
            cl.enqueue_nd_range_kernel(self._queue, self._k_restore, (-(-self._nscratch // 64) * 64,), (64,))
            self.backend.note_frame_write()
        self._scratch_cells = self._put(np.asarray(cells, np.int32), self._scratch_cells)
        self._scratch_colours = self._put(np.asarray(colours, np.float32), self._scratch_colours)
        self._nscratch = len(cells)

    # ------------------------------------------------------------------ kernels
    def _run(self, kernel, region) -> None:
        """``kernel`` over the cells ``region`` (per numpy axis (first, stop))."""
        region = list(region)[::-1]  # numpy axis order -> (x, y[, z])
        offset = tuple(first for first, _ in region)
        size = tuple(stop - first for first, stop in region)
        cl.enqueue_nd_range_kernel(self._queue, kernel, size, None, global_work_offset=offset)

    def _run_objects(self, region) -> None:
        self.backend.note_frame_write()
        dummy = self.backend.dummy
        self._k_objects.set_args(self._base, self._transmittance, self._tau, self._objects or dummy,
                                 np.int32(self._nobjects), *self._dims)
        self._run(self._k_objects, region)

    def assemble(self) -> None:
        b = self.backend
        b.note_frame_write()
        dummy = b.dummy
        light = b.light_buffer() if self.further_bounces else dummy
        if self._k_widen is not None:
            self._k_widen.set_args(light, self._widened, self._widen_count)
            cl.enqueue_nd_range_kernel(self._queue, self._k_widen, (-(-int(self._widen_count) // 64) * 64,), (64,))
            light = self._widened
        box = self._box()
        args = (self._transmittance, self._tau, self._scene_emission, self._albedo or dummy,
                self._lights or dummy, np.int32(self._nlights), light,
                np.float32(b.config.neighbour_weight if self.further_bounces else 0.0),
                self._emission, self._faces or dummy, *self._dims, self._clear, *_int4(box, self.scene.dims))
        # Without further bounces a cell with no exposed face holds E_scene, frame
        # after frame: only the box (now and last frame) is written again, besides the
        # exposed cells and last frame's scratchpad (set_scratch). Further bounces
        # read the light everywhere: every cell, every frame.
        region = self._whole if self.further_bounces else _union(self._stale, box)
        self._stale = box
        if region is not None:
            self._k_emission.set_args(*args)
            self._run(self._k_emission, region)
        if self._nexposed:
            listed = self._listed
            self._k_exposed.set_args(*args, self._exposed, listed["slots"], listed["own"], listed["first"],
                                     listed["face_albedo"], np.int32(self._nexposed))
            cl.enqueue_nd_range_kernel(self._queue, self._k_exposed, (-(-self._nexposed // 64) * 64,), (64,))
        if self._nscratch:
            self._k_scratch.set_args(self._emission, self._scratch_cells, self._scratch_colours,
                                     np.int32(self._nscratch), np.int32(self._n))
            cl.enqueue_nd_range_kernel(self._queue, self._k_scratch, (-(-self._nscratch // 64) * 64,), (64,))

    def _box(self):
        """The cells, per numpy axis as (first, stop), whose exposure the objects can
        have changed: the cells they touch now grown by one (a face needs both its
        cells); None without objects."""
        if self._object_bounds is None:
            return None
        return tuple((max(first - 1, 0), min(stop + 1, n)) for (first, stop), n in zip(self._object_bounds, self.scene.shape))

    def finish(self) -> None:
        self._queue.finish()

    # ------------------------------------------------------------------ reads
    def _read_planes(self, buf, planes: int) -> np.ndarray:
        host = np.empty((planes, self._n), np.float32)
        cl.enqueue_copy(self._queue, host, buf)
        return host

    def read_emission(self) -> np.ndarray:
        c = self.scene.channels
        return np.ascontiguousarray(np.moveaxis(self._read_planes(self._emission, c), 0, -1)).reshape(self.scene.shape + (c,))

    def read_transmittance(self) -> np.ndarray:
        return self._read_planes(self._transmittance, 1).reshape(self.scene.shape)

    def read_faces(self) -> np.ndarray:
        if self._faces is None:
            raise FlowlightError("record_faces: this resident frame was made without record_faces=True")
        c, d = self.scene.channels, self.scene.dims
        return self._read_planes(self._faces, 2 * d * c).reshape((2 * d, c) + self.scene.shape)

    def _direct(self, show, wanted=None) -> None:
        """Queue ``direct_cells``: the direct light traced into ``_cells`` as far as the
        lights or objects moved since (``_retrace``: all of it, or only where a path can
        cross the cells the objects rewrote, ``_moved``), and with ``show`` (a buffer) the
        flow's light plus it into ``show``, channel-last. ``wanted`` (bool, grid): only
        those cells, and any of them not current (``_known``) traced whatever moved;
        None: every cell."""
        c, b = self.scene.channels, self.backend
        if self._cells is None:
            self._cells = cl.Buffer(b.context, cl.mem_flags.READ_WRITE, size=self._n * c * 4)
            self._retrace, self._known = TRACE_ALL, None
        if wanted is None:
            if self._known is not None:  # some cells went stale while only others were sampled
                self._retrace, self._moved = TRACE_ALL, None
            if self._retrace == TRACE_NONE and show is None:
                return
            codes = None
        else:
            wanted = np.asarray(wanted, bool).reshape(-1)
            if wanted.size != self._n:
                raise FlowlightError(f"wanted: {wanted.size} cells, the grid has {self._n}")
            codes = wanted.astype(np.uint8)
            if self._known is not None and self._retrace != TRACE_ALL:
                codes[wanted & ~self._known] = 2  # sampled now, stale since it was not
            self._wanted = self._put(codes, self._wanted)
        self._k_cells.set_args(self._transmittance, self._tau, self._lights or b.dummy, np.int32(self._nlights), self._cells,
                               *self._dims, self._clear, *_int4(self._box(), self.scene.dims),
                               np.int32(self._retrace), *_int4(self._moved if self._retrace == TRACE_MOVED else None, self.scene.dims),
                               np.int32(show is not None), b.dummy if show is None else b.light_buffer(), b.dummy if show is None else show,
                               np.int32(codes is not None), b.dummy if codes is None else self._wanted)
        cl.enqueue_nd_range_kernel(self._queue, self._k_cells, self._grid_xyz, None)
        if codes is None:
            self._known = None
        elif self._retrace != TRACE_NONE or self._known is not None:
            # current now: the sampled cells, and with nothing moved those current before
            self._known = wanted.copy() if self._retrace != TRACE_NONE else (self._known | wanted)
        self._retrace, self._moved = TRACE_NONE, None

    def direct_cells(self) -> np.ndarray:
        c = self.scene.channels
        self._direct(None)
        return np.ascontiguousarray(np.moveaxis(self._read_planes(self._cells, c), 0, -1)).reshape(self.scene.shape + (c,))

    def display_light(self, wanted=None):
        c, b = self.scene.channels, self.backend
        if b.config.precision != "float32":
            return None  # float16 storage: the caller sums on the host
        if self._shown is None:
            self._shown = cl.Buffer(b.context, cl.mem_flags.READ_WRITE, size=self._n * c * 4)
        self._direct(self._shown, wanted)
        host = np.empty(self.scene.shape + (c,), np.float32)
        cl.enqueue_copy(self._queue, host, self._shown)  # blocking: waits for the kernel
        return host

    def release(self) -> None:
        b = self.backend
        if b.resident is self:
            b.detach()
        for buf in (self._base, self._scene_emission, self._albedo, self._exposed, *self._listed.values(), self._clear, self._tau, self._faces, self._cells, self._shown,
                    self._wanted, self._lights, self._objects, self._scratch_cells, self._scratch_colours, self._widened):
            if buf is not None:
                buf.release()
        self._base = self._scene_emission = self._albedo = self._exposed = self._clear = None
        self._listed = {}
        self._tau = self._faces = self._cells = self._shown = self._wanted = None
        self._known = None
        self._lights = self._objects = self._scratch_cells = self._scratch_colours = self._widened = None


def listed_cells(scene: Scene, cells: np.ndarray) -> dict[str, np.ndarray]:
    """What ``emission_exposed`` reads of the static scene at the listed cells ``cells``
    (flat indices of open cells, increasing), packed side by side, made once:
    ``slots`` (uint8, one a cell) which of its faces are exposed, bit ``2 * axis``
    (numpy axis order) where the neighbour one up that axis is solid (T == 0), bit
    ``2 * axis + 1`` where the one below is (``emission_at``'s slots: the faces' normals
    point down, then up, each axis; :func:`flowlight.model.faces.face_slots` of the
    scene's :func:`~flowlight.model.faces.exposed_faces`); ``own`` (float32 (cells, C)) its E_scene;
    ``first`` (int32) its first face's row of ``face_albedo`` (float32 (faces, C)), the
    albedo of each exposed face's solid cell in slot order."""
    cells = np.asarray(cells, np.int64)
    faces = exposed_faces(scene.transmittance)
    row = np.searchsorted(cells, faces.open)  # each face's open cell's place in the list
    listed = row < len(cells)
    listed[listed] = cells[row[listed]] == faces.open[listed]
    row, slot, solid = row[listed], face_slots(faces)[listed], faces.solid[listed]
    order = np.lexsort((slot, row))  # cell by cell, slots in order
    row, slot, solid = row[order], slot[order], solid[order]
    slots = np.zeros(len(cells), np.uint8)
    np.bitwise_or.at(slots, row, (1 << slot).astype(np.uint8))
    counts = np.bincount(row, minlength=len(cells))
    channels = scene.channels
    albedo = np.asarray(scene.albedo, np.float32).reshape(-1, channels)
    return {
        "slots": slots,
        "own": np.ascontiguousarray(scene.dense_emission().astype(np.float32).reshape(-1, channels)[cells]),
        "first": (np.cumsum(counts) - counts).astype(np.int32),
        "face_albedo": np.ascontiguousarray(albedo[solid]),
    }


def _union(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return tuple((min(x[0], y[0]), max(x[1], y[1])) for x, y in zip(a, b))


def _int4(box, dims: int):
    """A box (per numpy axis (first, stop), or None: empty) as two int4 (x y z)."""
    lo, hi = [0] * 4, [0] * 4
    if box is not None:
        for k, (first, stop) in enumerate(box[::-1]):
            lo[k], hi[k] = first, stop
        if dims == 2:
            lo[2], hi[2] = 0, 1
    return cl.cltypes.make_int4(*lo), cl.cltypes.make_int4(*hi)
