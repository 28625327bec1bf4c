"""The GL backend itself, :class:`GLBackend`: DESIGN.md's iteration as fragment-shader
ping-pong through moderngl (the package docstring says how it works).

It owns the set-up (layout, read mode and the texture limit), the shader's
specialisation and the iteration's texture-unit table (the one source of the shader's
binding points), the one host-to-device function (:meth:`GLBackend.to_device`, its frame's too), the
step, the read back and the release. The context, the program cache and the
``#version`` line are :mod:`~flowlight.backends.gl.context`'s; where cells lie on the
textures is :mod:`~flowlight.backends.gl.layout`'s; the two light texture sets are
:mod:`~flowlight.backends.gl.pingpong`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.atlas import to_atlas
from flowlight.model.config import FlowConfig
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError
from flowlight.model.scene import Scene
from flowlight.backends import register
from flowlight.backends.base import Backend
from flowlight.backends.gl import context
from flowlight.backends.gl.context import IMAGE_LOAD_GL, REQUIRED_GL, create_context
from flowlight.backends.gl.layout import Layout, join_columns, split_columns
from flowlight.backends.gl.options import AUTO_PACK_MIN_NX, AUTO_TEXELS, GLOptions
from flowlight.backends.gl.pingpong import PingPong, texture_set

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None


# Texture (texelFetch) or image (imageLoad) units of the iteration pass: field f's
# texel columns of phase k at unit f * phases + k. The one table: the shader's binding
# points (U<f><k> in flow/iterate.frag) are #defined from it.
_FIELDS = ("light", "transmittance", "axis_z", "axis_y", "axis_x", "emission")


def _unit(name: str, phase: int, phases: int) -> int:
    return _FIELDS.index(name) * phases + phase


@dataclass(frozen=True)
class LightView:
    """The GL backend's current light for a display in the same context
    (:meth:`GLBackend.light_view`): its ``textures`` (one per column phase), where cells
    lie on them (``layout``), the ``channels`` and the ``defines`` that
    ``shaders/flow/display.glsl`` needs."""

    textures: tuple
    layout: Layout
    channels: int
    defines: dict


@register
class GLBackend(Backend):
    """DESIGN.md's iteration in GLSL fragment shaders, through moderngl."""

    name = "gl"
    options_type = GLOptions

    def __init__(self, scene: Scene, config: FlowConfig, options: GLOptions | None = None):
        super().__init__(scene, config, options)
        options = self.options
        if config.precision == "float64":
            raise BackendUnavailableError(
                "precision: the gl backend computes in float32 (float32 or float16 storage); use numpy for float64"
            )
        if options.pack == "on" and scene.channels != 1:
            raise FlowlightError(f"pack: 'on' packs 1-channel scenes only, this one has {scene.channels} channels")
        self._owns_context = options.context is None
        self._objects: list = []  # GL objects this backend made and releases
        self._fields: dict[str, tuple] = {}  # field texture pairs by name
        self._light = self._program = self._vao = None
        self._points, self._points_vaos, self._emission_fbos = [], [], []
        self.ctx = create_context() if self._owns_context else options.context
        try:
            with self.ctx:
                self._setup(scene, config, options)
        except Exception:
            self.release()
            raise

    # ------------------------------------------------------------------ set-up
    def _setup(self, scene: Scene, config: FlowConfig, options: GLOptions) -> None:
        ctx = self.ctx
        if ctx.version_code < REQUIRED_GL:
            raise BackendUnavailableError(
                f"context: OpenGL {ctx.version_code / 100:.1f} is too old, the gl backend needs 4.0 (for precise)"
            )
        nx = scene.shape[-1]
        if options.pack == "auto":
            packed = scene.channels == 1 and nx >= AUTO_PACK_MIN_NX
        else:
            packed = options.pack == "on"
        if options.texels is None:
            phases = AUTO_TEXELS[scene.dims]
        else:
            phases = options.texels
        self.layout = layout = Layout.of(scene.shape, packed, phases, config.halo)
        limit = int(ctx.info["GL_MAX_TEXTURE_SIZE"])
        width, height = layout.half_size
        if max(width, height) > limit:
            what = f"the atlas of a {'x'.join(map(str, scene.shape))} volume" if scene.dims == 3 else "the texture"
            raise ResourceLimitError(
                f"grid: {what} would be {width}x{height} texels, beyond this renderer's GL_MAX_TEXTURE_SIZE {limit}"
            )
        self._half = config.precision == "float16"
        # what the gutter texels hold: the edge cells for clamp, else 0 (every pass redraws them)
        self._gutter = "edge" if config.boundary == "clamp" else "zero"
        if options.read == "auto":
            self._image_load = ctx.version_code >= IMAGE_LOAD_GL
        else:
            self._image_load = options.read == "image_load"
            if self._image_load and ctx.version_code < IMAGE_LOAD_GL:
                raise BackendUnavailableError(
                    f"read: image_load needs OpenGL 4.3 here, this context has {ctx.version_code / 100:.1f}"
                )
        self._components = layout.components(scene.channels)
        self._light = PingPong(ctx, layout.half_size, self._components, "f2" if self._half else "f4", layout.phases)
        self._cover = self._to_device(layout.cover())
        self._objects.append(self._cover)
        self._renderer = ctx.info["GL_RENDERER"]
        self._upload(scene, {"transmittance", "axis_transmittance", "emission"})
        self._write_light(np.zeros(scene.shape + (scene.channels,), np.float32))

    def defines(self, scene: Scene) -> dict:
        """The ``#define``s of the flow's programs for ``scene`` (the frame's build on them)."""
        config, layout = self.config, self.layout
        nz, ny, nx = layout.volume
        defines = {
            "DIMS": scene.dims,
            "TILE_W": layout.tile_w,
            "NY": ny,
            "NZ": nz,
            "COLS": layout.cols,
            "TILE_PAD": layout.tile_pad,
            "PHASES": layout.phases,
            "CHANNELS": scene.channels,
            f"BOUNDARY_{config.boundary_name.upper()}": True,
        }
        if layout.packed:
            defines["PACKED"] = True
            defines["LAST_LANE"] = (nx - 1) % 4
        # offsets in config order, written (dx, dy, dz) for the shader
        terms = " ".join(
            f"X({k}, ivec3({o[-1]}, {o[-2]}, {o[0] if scene.dims == 3 else 0}))" for k, o in enumerate(config.offsets)
        )
        defines["NEIGHBOURHOOD(X)"] = terms
        if scene.axis_transmittance is not None:
            defines["AXIS"] = True
        if config.self_weight > 0:
            defines["CENTRE_WEIGHT"] = True
        if self._dense_emission(scene):
            defines["DENSE_EMISSION"] = True
        if self._half:
            defines["HALF_STORAGE"] = True
        light_format = ("r", "rgba")[self._components == 4] + ("16f" if self._half else "32f")
        defines["LIGHT_FORMAT"] = light_format
        defines["FIELD_FORMAT"] = "rgba32f" if layout.packed else "r32f"
        defines["EMISSION_FORMAT"] = "rgba32f" if self._components == 4 else "r32f"
        if self._image_load:
            defines["IMAGE_LOAD"] = True
        # the unit table, as the shader's literal binding points U<field><phase>
        for f, name in enumerate(_FIELDS):
            for k in range(layout.phases):
                defines[f"U{f}{k}"] = _unit(name, k, layout.phases)
        return defines

    def _use_points(self, scene: Scene) -> bool:
        """Whether the emitters are drawn as points (else read from a texture)."""
        choice = self.options.emission
        if choice == "auto":
            texels = self.layout.size[0] * self.layout.size[1]
            return len(scene.sparse_emitters()[0]) * 8 < texels
        return choice == "points"

    def _dense_emission(self, scene: Scene) -> bool:
        # With half storage the additive point pass would round twice (T * G to half,
        # then + E): there the points are drawn once into a float32 emission texture.
        return not self._points_mode or self._half

    def _specialise(self, scene: Scene) -> None:
        """(Re)build the iteration and point programs for what ``scene`` uses."""
        defines = self.defines(scene)
        program = context.program(self.ctx, "flow/cover.vert", "flow/iterate.frag", defines)
        if program is not self._program:
            if self._vao is not None:
                self._vao.release()
            self._program = program
            self._vao = self.ctx.vertex_array(program, [(self._cover, "2f", "in_position")])
        self._point_program = context.program(self.ctx, "flow/emitters.vert", "flow/emitters.frag", defines)

    def _set_uniforms(self) -> None:
        # Programs are shared between backends of the same specialisation: their
        # uniforms are set again before every step.
        program = self._program
        if not self._image_load:
            phases = self.layout.phases
            for name in _FIELDS:
                for k in range(phases):
                    if f"{name}_{k}" in program:
                        program[f"{name}_{k}"].value = _unit(name, k, phases)
        program["wn"].value = float(self.config.neighbour_weight)
        if "wc" in program:
            program["wc"].value = float(self.config.centre_weight)
        if "sky" in program:
            sky = self.config.sky or (0.0,) * self.scene.channels
            if self.layout.packed:
                program["sky"].value = (sky[0],) * 4
            elif self.scene.channels == 3:
                program["sky"].value = tuple(sky) + (0.0,)
            else:
                program["sky"].value = sky[0]
        self._point_program["texture_size"].value = tuple(float(v) for v in self.layout.half_size)

    # ------------------------------------------------------------------ transfer
    def _to_device(self, data: np.ndarray, into: tuple | None = None):
        """Host to device, the one place the GL backend transfers anything. A texture
        image ``(height, width, components)`` goes, as its texel columns of each phase,
        into the texture set ``into`` (of the image's dtype), or into a new float32 set;
        any other array (vertices, the emitters' points, records) into the buffer
        ``into`` or a new one.
        Returns what holds it now."""
        data = np.ascontiguousarray(data)
        if data.ndim != 3:
            if into is not None:  # a buffer of the same size (the resident frame's records)
                into.write(data.tobytes())
                return into
            return self.ctx.buffer(data.tobytes())
        layout = self.layout
        if into is None:
            data = data.astype(np.float32, copy=False)
            into = texture_set(self.ctx, layout.half_size, data.shape[-1], "f4", layout.phases)
        for texture, part in zip(into, split_columns(data, layout.phases)):
            texture.write(part.tobytes())
        return into

    def _upload(self, scene: Scene, fields: set[str]) -> None:
        """The changed ``fields`` of ``scene`` to the device, and the programs it needs:
        the one place a scene is uploaded (at set-up and by :meth:`update_scene`)."""
        layout = self.layout
        self.scene = scene
        if "transmittance" in fields:
            self._set_field("transmittance", layout.to_texels(scene.transmittance[..., None]))
        if "axis_transmittance" in fields:
            for name in ("axis_z", "axis_y", "axis_x"):
                self._release_field(name)
            a = scene.axis_transmittance
            if a is not None:
                names = ("axis_z", "axis_y", "axis_x")[-scene.dims :]
                for k, name in enumerate(names):
                    self._set_field(name, layout.to_texels(a[..., k : k + 1]))
        if "emission" in fields:
            self._points_mode = self._use_points(scene)
        self._specialise(scene)
        if "emission" not in fields:
            return
        for obj in self._points_vaos + self._points + self._emission_fbos:
            if obj is not None:
                obj.release()
        self._points, self._points_vaos, self._emission_fbos = [], [], []
        self._release_field("emission")
        if not self._points_mode:
            self._set_field("emission", layout.to_texels(scene.dense_emission()))
            return
        for points in self._emitter_points(scene):
            if len(points):
                buffer = self._to_device(points)
                self._points.append(buffer)
                self._points_vaos.append(
                    self.ctx.vertex_array(self._point_program, [(buffer, "2i 4f", "in_texel", "in_colour")])
                )
            else:
                self._points_vaos.append(None)
        if self._half:
            # float16: the points drawn once into a float32 emission texture, which the
            # pass reads (adding them after the half store would round twice)
            textures = self._set_field("emission", np.zeros(layout.size[::-1] + (self._components,), np.float32))
            self._emission_fbos = [self.ctx.framebuffer(color_attachments=[t]) for t in textures]
            self._set_uniforms()
            outer = self.ctx.fbo
            self._draw_points(self._emission_fbos)
            self._restore_framebuffer(outer)

    def _emitter_points(self, scene: Scene) -> list[np.ndarray]:
        """One point per texel with emission: its lanes (packed) or channels, 0
        elsewhere, and with clamp the gutter texels that repeat an emitting edge cell;
        one list per texture of the set (the texel columns of each phase)."""
        image = self.layout.to_texels(scene.dense_emission(), self._gutter)
        out = []
        for part in split_columns(image, self.layout.phases):
            rows, cols = np.nonzero(part.any(axis=-1))
            data = np.zeros(len(rows), dtype=[("texel", "i4", 2), ("colour", "f4", 4)])
            data["texel"] = np.stack([cols, rows], axis=1)
            data["colour"][:, : part.shape[-1]] = part[rows, cols]
            out.append(data)
        return out

    def _set_field(self, name: str, image: np.ndarray) -> tuple:
        """Field ``name`` from a texture image, in new float32 textures."""
        self._release_field(name)
        self._fields[name] = textures = self._to_device(image)
        return textures

    def _release_field(self, name: str) -> None:
        for texture in self._fields.pop(name, ()):
            texture.release()

    def _draw_points(self, framebuffers) -> None:
        """Add the emitters' points into the framebuffers of the phases (0, 1, ...)."""
        ctx = self.ctx
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        ctx.blend_equation = moderngl.FUNC_ADD
        for framebuffer, vao in zip(framebuffers, self._points_vaos):
            if vao is not None:
                framebuffer.use()
                vao.render(moderngl.POINTS)
        ctx.disable(moderngl.BLEND)

    def _write_light(self, light: np.ndarray) -> None:
        """Both textures sets of the pair hold ``light`` (so the residual is 0)."""
        image = self.layout.to_texels(light.astype(self.config.storage_dtype), self._gutter)
        for textures in self._light.textures:
            self._to_device(image, textures)

    def _read(self, textures) -> np.ndarray:
        dtype = self.config.storage_dtype
        width, height = self.layout.half_size
        parts = (np.frombuffer(t.read(), dtype).reshape((height, width, self._components)) for t in textures)
        return self.layout.from_texels(join_columns(*parts), self.scene.channels)

    def step(self, n: int = 1) -> None:
        """Queue n iterations (the GPU may still be working when this returns;
        :meth:`read_light` and :meth:`finish` wait for it)."""
        n = int(n)
        if n <= 0:
            return
        ctx = self.ctx
        with ctx:
            ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            self._set_uniforms()
            image_load = self._image_load
            phases = self.layout.phases
            for name, pair in self._fields.items():
                for k, texture in enumerate(pair):
                    if image_load:
                        texture.bind_to_image(_unit(name, k, phases), read=True, write=False)
                    else:
                        texture.use(location=_unit(name, k, phases))
            sparse_pass = bool(self._points) and not self._half
            light = self._light
            outer = ctx.fbo
            for _ in range(n):
                light.target.use()
                for k, texture in enumerate(light.source):
                    if image_load:
                        texture.bind_to_image(k, read=True, write=False)
                    else:
                        texture.use(location=k)
                self._vao.render(moderngl.TRIANGLES)
                if sparse_pass:
                    self._draw_points(light.target_parts)
                light.swap()
            self._restore_framebuffer(outer)
        self.iterations += n

    def _restore_framebuffer(self, outer) -> None:
        # Leave the framebuffer the caller had bound (a demo's window), or the default
        # one: moderngl rebinds the last framebuffer used when a context is entered,
        # which must not be one of ours after release().
        if outer is None or context.released(outer) or self._light.owns(outer) or any(outer is f for f in self._emission_fbos):
            outer = context.null_framebuffer(self.ctx)
        outer.use()

    def finish(self) -> None:
        """Wait until every queued iteration is done."""
        with self.ctx:
            self.ctx.finish()

    def read_light(self) -> np.ndarray:
        with self.ctx:
            return self._read(self._light.source)

    def read_previous(self) -> np.ndarray:
        with self.ctx:
            return self._read(self._light.previous)

    def read_atlas(self) -> np.ndarray:
        """The light of a 3D volume as DESIGN.md's plain atlas image ``(rows * ny,
        cols * nx, C)``, ``cols = flowlight.model.atlas.atlas_columns(nz)``, unused tiles 0:
        the texture's tiles without their gutters and gutter tiles, laid out again."""
        light = self.read_light()
        return to_atlas(light) if self.scene.dims == 3 else light

    def write_light(self, light: np.ndarray) -> None:
        light = self._check_light(light)
        with self.ctx:
            self._write_light(light)

    def update_scene(self, scene: Scene) -> None:
        self._refuse_while_resident()
        changed = self._check_edit(scene)
        with self.ctx:
            self._upload(scene, changed)

    # ------------------------------------------------------------------ resident frame
    def resident_frame(self, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        """A :class:`~flowlight.backends.gl.frame.GLFrame` for ``scene``, on every
        unpacked layout: two or four texels a fragment, float32 or half storage (the
        frame's fields are float32 textures either way, and the flow reads its float32
        emission texture as it reads the half storage's own), emitters as points or a
        texture (the frame draws a dense emission). None for a packed layout, four grey
        cells a texel (:meth:`no_resident_frame`): every frame pass computes one cell a
        texel, and packing them would mean four lanes in the objects, faces and cells
        passes, the traversal addressing lanes, and the scratchpad's points per lane;
        ``GLOptions(pack="off")`` has a resident frame."""
        from flowlight.backends.gl.frame import GLFrame

        if self.no_resident_frame() is not None:
            return None
        self._refuse_while_resident("resident_frame")
        changed = self._check_edit(scene)
        if "axis_transmittance" in changed:
            with self.ctx:
                self._upload(scene, {"axis_transmittance"})
        return GLFrame(self, scene, further_bounces=further_bounces, record_faces=record_faces)

    def no_resident_frame(self) -> str | None:
        if self.layout.packed:
            return ("the packed GL layout (4 grey cells a texel): the frame's passes compute one cell "
                    "a texel; GLOptions(pack='off') has a resident frame")
        return None

    # ------------------------------------------------------------------ for the resident frame
    # What GLFrame (backends/gl/frame.py) uses of this backend, declared here: the one
    # transfer function, the field texture sets, the programs' defines and the shared
    # pieces of the pass (the cover quad, the point program, the framebuffer rule).
    def to_device(self, data: np.ndarray, into: tuple | None = None):
        """The backend's one host-to-device transfer (:meth:`_to_device`)."""
        return self._to_device(data, into)

    @property
    def components(self) -> int:
        """Texel components of the light and emission textures (1, or 4: RGB(A) or a packed texel)."""
        return self._components

    @property
    def cover(self):
        """The buffer of the two triangles that cover the target (``2f in_position``)."""
        return self._cover

    @property
    def point_program(self):
        """The emitters' point program (``2i in_texel, 4f in_colour``): adds colours at texels."""
        return self._point_program

    def field(self, name: str) -> tuple:
        """The texture set (one per column phase) of field ``name`` (:data:`_FIELDS`)."""
        return self._fields[name]

    def restore_framebuffer(self, outer) -> None:
        """Bind ``outer`` again after a pass (a caller's framebuffer, or the default one)."""
        self._restore_framebuffer(outer)

    def adopt(self, frame, scene: Scene, emission: tuple) -> None:
        """The resident ``frame`` renders this backend's transmittance set and the dense
        emission set ``emission`` (which the backend owns and releases from now on)."""
        for obj in self._points_vaos + self._points + self._emission_fbos:
            if obj is not None:
                obj.release()
        self._points, self._points_vaos, self._emission_fbos = [], [], []
        self._release_field("emission")
        self._fields["emission"] = emission
        self._points_mode = False
        self.resident = frame
        self.note_frame_write()
        self.scene = scene
        self._specialise(scene)

    def detach(self) -> None:
        """Back to the backend's own scene after a resident frame: uploaded again."""
        self.resident = None
        self.note_frame_write()
        self._upload(self.scene, {"transmittance", "emission"})

    def light_view(self) -> "LightView":
        """The light as it is now, for a display that shares this backend's context
        (the paint demo's window, the renderer): the current texture set, no read back.
        A display's shader includes ``flow/display.glsl`` built with
        ``LightView.defines`` and calls ``light_at(ivec3 cell)``, with ``textures[k]``
        bound to the sampler ``light_k`` (``shaders/flow/display_slice.frag`` draws one
        slice so). Valid until the next :meth:`step` (the pair swaps)."""
        defines = {k: v for k, v in self.defines(self.scene).items() if not k.startswith("U")}
        return LightView(self._light.source, self.layout, self.scene.channels, defines)

    def release(self) -> None:
        ctx = self.ctx
        if ctx is None:
            return
        with ctx:
            for obj in [self._vao] + self._points_vaos + self._points + self._emission_fbos:
                if obj is not None:
                    obj.release()
            for pair in self._fields.values():
                for texture in pair:
                    texture.release()
            if self._light is not None:
                self._light.release()
            for obj in self._objects:
                obj.release()
        self._vao = self._light = None
        self._points, self._points_vaos, self._emission_fbos = [], [], []
        self._objects, self._fields = [], {}
        if self._owns_context:
            ctx.release()
        self.ctx = None

    def describe(self) -> str:
        layout = self.layout
        storage = "half" if self._half else "float32"
        packing = "4 cells/texel" if layout.packed else "1 cell/texel"
        packing += f", {layout.phases} texels/fragment"
        packing += ", emitters as points" if self._points_mode else ", emission texture"
        packing += ", imageLoad" if self._image_load else ", texelFetch"
        where = f", atlas {layout.cols}x{layout.rows} tiles" if self.scene.dims == 3 else ""
        width, height = layout.half_size
        return f"gl: {self._renderer}, {layout.phases}x {width}x{height} {storage} textures, {packing}{where}"
