"""The resident frame of the GL backend, :class:`GLFrame`: docs/bounce.md's frame in
fragment shaders on the atlas (``shaders/flow/frame*.frag``, the same rules as
``kernels/frame.cl``).

Made by :meth:`GLBackend.resident_frame` (unpacked layouts only, float32 or half
storage, any column phases: a packed scene, four grey cells a texel, has none, and the
frame falls back to the host). At set-up the
static scene goes up once (T0, the scene's emission, the albedo, as texture sets of
the backend's layout); the backend's own transmittance set becomes the target of the
objects pass and a new dense emission set the target of the emission pass, which the
flow then reads. Per frame only :mod:`flowlight.model.frame`'s records cross, as two
small uniform buffers and the scratchpad's points, through ``GLBackend.to_device``.
"""

from __future__ import annotations

import numpy as np

from flowlight.model.atlas import atlas_columns
from flowlight.model.errors import FlowlightError
from flowlight.model.frame import LIGHT_WIDTH, OBJECT_WIDTH, frame_defines, object_bounds
from flowlight.model.scene import Scene
from flowlight.backends.base import ResidentFrame
from flowlight.backends.clear import clear_distance
from flowlight.backends.gl import context
from flowlight.backends.gl.layout import join_columns
from flowlight.backends.gl.pingpong import texture_set

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None

MAX_LIGHTS = 16
MAX_OBJECTS = 16


def bind_fields(program, fields: dict, lights, nlights: int) -> None:
    """Bind a frame pass's inputs: each field's texture set (name -> textures, sampler
    ``name_k`` for texture k) to consecutive texture units, the lights' uniform buffer
    to the block ``Lights`` and their count to ``nlights`` (where the program has them)."""
    unit = 0
    for name, textures in fields.items():
        for k, texture in enumerate(textures):
            key = f"{name}_{k}"
            if key in program:
                program[key].value = unit
                texture.use(location=unit)
            unit += 1
    if "Lights" in program:
        program["Lights"].binding = 0
        lights.bind_to_uniform_block(0)
    if "nlights" in program:
        program["nlights"].value = nlights


class GLFrame(ResidentFrame):
    """docs/bounce.md's frame on the GL backend (see the module)."""

    def __init__(self, backend, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        super().__init__(backend, scene, further_bounces=further_bounces, record_faces=record_faces)
        b = self.backend
        if record_faces:
            raise FlowlightError("record_faces: the GL resident frame does not record faces (the OpenCL one does)")
        self.ctx = ctx = b.ctx
        layout = b.layout
        self._made: list = []
        with ctx:
            to = lambda field: b.to_device(layout.to_texels(np.asarray(field, np.float32)))  # noqa: E731
            self._base = to(scene.transmittance[..., None])
            self._scene_emission = to(scene.dense_emission())
            self._albedo = None if scene.albedo is None else to(scene.albedo)
            comps = b.components
            self._emission = texture_set(ctx, layout.half_size, comps, "f4", layout.phases)
            self._cells = None
            self._cells_stale = True  # the lights or the objects moved since the cells pass last ran
            self._atlas = None  # total_atlas's texture, framebuffer, program, vertex array
            b.adopt(self, scene, self._emission)
            self._transmittance = b.field("transmittance")
            self._t_fbo = ctx.framebuffer(color_attachments=list(self._transmittance))
            self._e_fbo = ctx.framebuffer(color_attachments=list(self._emission))
            self._e_parts = [ctx.framebuffer(color_attachments=[t]) for t in self._emission]
            self._made += [self._t_fbo, self._e_fbo, *self._e_parts]
            defines = dict(b.defines(scene), MAX_LIGHTS=MAX_LIGHTS, MAX_OBJECTS=MAX_OBJECTS, **frame_defines())
            if scene.albedo is not None:
                defines["ALBEDO"] = True
            if further_bounces:
                defines["FURTHER"] = True
            self._defines = defines
            # the flow's own passes jump across clear cells (frame.glsl's CLEAR)
            clear = clear_distance(scene.transmittance).reshape((-1,) + scene.shape[-2:])  # octants stacked along z
            self._clear = ctx.texture3d(clear.shape[::-1], 1, clear.tobytes(), dtype="u1")
            self._clear.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._made.append(self._clear)
            self._box = None
            traced = dict(defines, CLEAR=True)
            prog = lambda frag: context.program(ctx, "flow/cover.vert", frag, traced)  # noqa: E731
            self._p_objects = prog("flow/frame_objects.frag")
            self._p_emission = prog("flow/frame_emission.frag")
            self._p_cells = prog("flow/frame_cells.frag")
            self._vaos = {p: ctx.vertex_array(p, [(b.cover, "2f", "in_position")])
                          for p in (self._p_objects, self._p_emission, self._p_cells)}
            self._made += list(self._vaos.values())
            self._lights = b.to_device(np.zeros((MAX_LIGHTS, LIGHT_WIDTH), np.float32))
            self._objects = b.to_device(np.zeros((MAX_OBJECTS, OBJECT_WIDTH), np.float32))
            self._made += [self._lights, self._objects]
            self._nlights = self._nobjects = 0
            self._light_rows = None
            self._object_rows = None
            self._points: list = []
            self._run_objects()

    # ------------------------------------------------------------------ records in
    def set_lights(self, records: np.ndarray) -> None:
        records = np.asarray(records, np.float32).reshape(-1, LIGHT_WIDTH)
        if len(records) > MAX_LIGHTS:
            raise FlowlightError(f"lights: {len(records)} is more than the GL resident frame takes ({MAX_LIGHTS})")
        rows = np.zeros((MAX_LIGHTS, LIGHT_WIDTH), np.float32)
        rows[: len(records)] = records
        if self._nlights == len(records) and np.array_equal(rows, self._light_rows):
            return  # the same lights (the view passes them every frame)
        with self.ctx:
            self.backend.to_device(rows, self._lights)
        self._nlights = len(records)
        self._light_rows = rows
        self._cells_stale = True

    def set_objects(self, records: np.ndarray, objects) -> bool:
        """The objects' records into T; False (nothing done) when they are the last ones."""
        records = np.asarray(records, np.float32).reshape(-1, OBJECT_WIDTH)
        if len(records) > MAX_OBJECTS:
            raise FlowlightError(f"objects: {len(records)} is more than the GL resident frame takes ({MAX_OBJECTS})")
        if self._object_rows is not None and np.array_equal(records, self._object_rows):
            return False
        rows = np.zeros((MAX_OBJECTS, OBJECT_WIDTH), np.float32)
        rows[: len(records)] = records
        bounds = object_bounds(list(objects), self.scene.shape)
        self._box = None if bounds is None else tuple(
            (max(first - 1, 0), min(stop + 1, n)) for (first, stop), n in zip(bounds, self.scene.shape))
        with self.ctx:
            self.backend.to_device(rows, self._objects)
            self._nobjects = len(records)
            self._object_rows = records.copy()
            self._run_objects()
        self._cells_stale = True
        return True

    def set_scratch(self, cells: np.ndarray, colours: np.ndarray) -> None:
        """The scratchpad's cells as points on their texels (drawn after the emission)."""
        for _, vao, buffer in self._points:
            vao.release()
            buffer.release()
        self._points = []
        if not len(cells):
            return
        b, layout = self.backend, self.backend.layout
        nz, ny, nx = layout.volume
        cells = np.asarray(cells, np.int64)
        x, y, z = cells % nx, (cells // nx) % ny, cells // (nx * ny)
        if len(layout.grid) == 3:
            t = z + 1
            tw, th = layout.tile_size
            tx, ty = (t % layout.cols) * tw + 1 + x, (t // layout.cols) * th + 1 + y
        else:
            tx, ty = x + 1, y + 1
        with self.ctx:
            for k in range(layout.phases):
                pick = tx % layout.phases == k
                data = np.zeros(int(pick.sum()), dtype=[("texel", "i4", 2), ("colour", "f4", 4)])
                data["texel"] = np.stack([tx[pick] // layout.phases, ty[pick]], axis=1)
                data["colour"][:, : colours.shape[1]] = colours[pick]
                if len(data):
                    buffer = b.to_device(data)
                    vao = self.ctx.vertex_array(b.point_program, [(buffer, "2i 4f", "in_texel", "in_colour")])
                    self._points.append((k, vao, buffer))

    # ------------------------------------------------------------------ passes
    def _bind_fields(self, program, fields: dict) -> None:
        bind_fields(program, fields, self._lights, self._nlights)
        if "clear" in program:  # the unit after the fields'; the objects' box (x y z)
            unit = sum(len(textures) for textures in fields.values())
            program["clear"].value = unit
            self._clear.use(location=unit)
            lo, hi = [0, 0, 0], [0, 0, 0]
            if self._box is not None:
                for k, (first, stop) in enumerate(self._box[::-1]):
                    lo[k], hi[k] = first, stop
                if self.scene.dims == 2:
                    lo[2], hi[2] = 0, 1
            program["box_lo"].value, program["box_hi"].value = tuple(lo), tuple(hi)

    def _draw(self, program, framebuffer, fields: dict) -> None:
        ctx = self.ctx
        outer = ctx.fbo
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self._bind_fields(program, fields)
        framebuffer.use()
        self._vaos[program].render(moderngl.TRIANGLES)
        self.backend.restore_framebuffer(outer)

    def _run_objects(self) -> None:
        self.backend.note_frame_write()
        p = self._p_objects
        p["Objects"].binding = 1
        self._objects.bind_to_uniform_block(1)
        p["nobjects"].value = self._nobjects
        self._draw(p, self._t_fbo, {"base": self._base})

    def assemble(self) -> None:
        b = self.backend
        b.note_frame_write()
        with self.ctx:
            p = self._p_emission
            fields = {"transmittance": self._transmittance, "scene_emission": self._scene_emission}
            if self._albedo is not None:
                fields["albedo"] = self._albedo
            if self.further_bounces:
                fields["light"] = b.light_view().textures
                p["wn"].value = float(b.config.neighbour_weight)
            self._draw(p, self._e_fbo, fields)
            if self._points:
                outer = self.ctx.fbo
                b.point_program["texture_size"].value = tuple(float(v) for v in b.layout.half_size)
                self.ctx.enable(moderngl.BLEND)
                self.ctx.blend_func = moderngl.ONE, moderngl.ONE
                self.ctx.blend_equation = moderngl.FUNC_ADD
                for k, vao, _ in self._points:
                    self._e_parts[k].use()
                    vao.render(moderngl.POINTS)
                self.ctx.disable(moderngl.BLEND)
                b.restore_framebuffer(outer)

    def finish(self) -> None:
        with self.ctx:
            self.ctx.finish()

    # ------------------------------------------------------------------ reads
    def _read_set(self, textures, components: int, channels: int) -> np.ndarray:
        layout = self.backend.layout
        width, height = layout.half_size
        parts = [np.frombuffer(t.read(), np.float32).reshape((height, width, components)) for t in textures]
        return layout.from_texels(join_columns(*parts), channels)

    def read_emission(self) -> np.ndarray:
        with self.ctx:
            return self._read_set(self._emission, self.backend.components, self.scene.channels)

    def read_transmittance(self) -> np.ndarray:
        with self.ctx:
            return self._read_set(self._transmittance, 1, 1)[..., 0]

    def _run_cells(self) -> None:
        """The direct light at the open cells into the cells texture set (no read back),
        drawn again only after the lights or the objects moved: it depends on nothing
        else (the exact traversal through the transmittance), and it is the dearest
        pass of a displayed frame (one traversal per cell and light)."""
        b = self.backend
        if self._cells is None:
            self._cells = texture_set(self.ctx, b.layout.half_size, 4, "f4", b.layout.phases)
            self._cells_fbo = self.ctx.framebuffer(color_attachments=list(self._cells))
            self._made += [self._cells_fbo, *self._cells]
        if self._cells_stale:
            self._draw(self._p_cells, self._cells_fbo, {"transmittance": self._transmittance})
            self._cells_stale = False

    def direct_cells(self) -> np.ndarray:
        with self.ctx:
            self._run_cells()
            return self._read_set(self._cells, 4, 4)[..., : self.scene.channels]

    def total_atlas(self):
        """The light as it is now plus the direct light at the open cells, on the device:
        one RGBA32F texture in DESIGN.md's plain atlas (``atlas_columns(nz)`` tile
        columns, no gutters, grey in r, g and b, alpha 0), the texture that
        ``Renderer.upload_volume(dyn.total_light())`` would make, made by two passes
        (``flow/frame_cells.frag``, ``flow/display_total.frag``) and no transfer.
        Returns (texture, grid (nx, ny, nz), columns); the frame owns the texture
        (one, drawn again at each call) and releases it."""
        b = self.backend
        nz, ny, nx = b.layout.volume
        columns = atlas_columns(nz)
        with self.ctx:
            self._run_cells()
            if self._atlas is None:
                size = (columns * nx, -(-nz // columns) * ny)
                texture = self.ctx.texture(size, 4, dtype="f4")
                texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
                view = b.light_view()
                program = context.program(self.ctx, "flow/cover.vert", "flow/display_total.frag", view.defines)
                quad = b.to_device(np.array([-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1], np.float32))
                vao = self.ctx.vertex_array(program, [(quad, "2f", "in_position")])
                fbo = self.ctx.framebuffer(color_attachments=[texture])
                self._atlas = (texture, fbo, program, vao)
                self._made += [vao, quad, fbo, texture]
            texture, fbo, program, vao = self._atlas
            program["columns"].value = columns
            self._vaos[program] = vao
            self._draw(program, fbo, {"light": b.light_view().textures, "direct": self._cells})
        return texture, (nx, ny, nz), columns

    def release(self) -> None:
        b = self.backend
        if b.ctx is None:
            return
        with self.ctx:
            if b.resident is self:
                b.detach()
            for obj in self._made + [o for _, vao, buffer in self._points for o in (vao, buffer)]:
                obj.release()
            for tex in [*self._base, *self._scene_emission, *(self._albedo or ())]:
                tex.release()
        self._made, self._points = [], []
