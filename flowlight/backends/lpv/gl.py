"""The LPV in GLSL fragment shaders through moderngl (Mesa llvmpipe on EGL in CI):
``shaders/lpv/iterate.frag`` over one rectangle, ping-ponging two texture sets.

One RGBA32F texture per channel holds a cell's coefficients (3D: v0, vx, vy, vz; 2D:
v0, vx, vy and an unused 0); a 3D volume lies on the plain sliced atlas of DESIGN.md
(:mod:`flowlight.model.atlas`). The transmittance, axis transmittance and injection J
are textures too, written through :meth:`GLLpvBackend._to_device` only. Float32 only.

With ``occlusion="geometry"`` (DESIGN.md "Occlusion, the geometry volume") the shader is
built with ``GEOMETRY`` and reads the faces' ``Phi`` from one RGBA texture in 2D (the four
faces in the rule's order) or two in 3D (faces 0..3, then 4 and 5 in r, g), on the same
atlas as the cells: the host's :func:`flowlight.model.geometry.transmission_for` of the
transmittance, uploaded with it; a resident frame draws them on the device instead
(:mod:`flowlight.backends.lpv.gl_geometry`). Under the cell rule they do not exist.

It has a resident frame (:meth:`GLLpvBackend.resident_frame`,
:class:`~flowlight.backends.lpv.gl_frame.GLLpvFrame`), which draws the transmittance and
J textures this backend then reads; the members it uses are declared below ("for the
resident frame").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flowlight.backends.gl.context import REQUIRED_GL, create_context, null_framebuffer, program
from flowlight.backends.lpv import register_lpv
from flowlight.backends.lpv.base import LpvBackend
from flowlight.backends.lpv.gl_geometry import GLGeometry
from flowlight.model.atlas import atlas_shape, from_atlas, to_atlas
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig
from flowlight.model.scene import Scene

import moderngl


@dataclass(frozen=True)
class GLLpvOptions:
    """Options of the GL LPV backend."""

    context: Any = None
    """A moderngl context (GL >= 4.0) to run in, shared between backends (the tests'
    session fixture); None makes a headless EGL context for this backend."""

    def __post_init__(self):
        if self.context is not None and not isinstance(self.context, moderngl.Context):
            raise FlowlightError(f"context: {self.context!r} is not a moderngl.Context")


@register_lpv
class GLLpvBackend(LpvBackend):
    """DESIGN.md's LPV rule in GLSL, one fragment per cell."""

    name = "gl"
    options_type = GLLpvOptions
    occlusions = ("cell", "geometry")

    def __init__(self, scene: Scene, config: LpvConfig, options: GLLpvOptions | None = None):
        super().__init__(scene, config, options)
        options = self.options
        if config.precision != "float32":
            raise BackendUnavailableError("precision: the gl backend computes in float32; use numpy or opencl for float64")
        self._owns_context = options.context is None
        self.ctx = create_context() if self._owns_context else options.context
        self._objects: list = []
        if self.ctx.version_code < REQUIRED_GL:
            raise BackendUnavailableError(f"context: OpenGL {self.ctx.version_code / 100:.1f} is too old, the lpv shader needs 4.0")
        if scene.dims == 3:
            height, width, cols = atlas_shape(scene.shape)
        else:
            (height, width), cols = scene.shape, 1
        if max(height, width) > self.ctx.info["GL_MAX_TEXTURE_SIZE"]:
            raise ResourceLimitError(f"scene: a {width}x{height} texture is beyond this GL's limit")
        self._size, self._cols = (width, height), cols
        with self.ctx:
            self._pairs = [[self._texture(4) for _ in range(scene.channels)] for _ in range(2)]
            self._fbos = [self._keep(self.ctx.framebuffer(color_attachments=textures)) for textures in self._pairs]
            defines = {"DIMS": scene.dims, "CHANNELS": scene.channels, "COLS": cols}
            if config.boundary == "clamp":
                defines["BOUNDARY_CLAMP"] = 1
            if scene.axis_transmittance is not None:
                defines["AXIS"] = 1
            self._geometry = config.occlusion == "geometry"
            if self._geometry:
                defines["GEOMETRY"] = 1
            self._program = program(self.ctx, "lpv/cover.vert", "lpv/iterate.frag", defines)
            quad = np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32)
            self._vbo = self._keep(self.ctx.buffer(quad.tobytes()))
            self._vao = self._keep(self.ctx.vertex_array(self._program, [(self._vbo, "2f", "in_position")]))
            self._set_rule()
            self._current = 0
            self._transmittance = self._axis = None
            self._injection: list = []
            self._phi = [self._texture(4) for _ in range(scene.dims - 1)] if self._geometry else []
            self._builder = self._copy = None  # the device's Phi builder (GLGeometry) and J copy: on first use
            self._upload({"transmittance", "axis_transmittance", "emission"})
            self._write_planar(np.zeros((scene.channels, config.coefficients) + scene.shape, np.float32))
            null_framebuffer(self.ctx).use()

    # ------------------------------------------------------------------ helpers
    def _keep(self, obj):
        self._objects.append(obj)
        return obj

    def _set(self, name: str, value) -> None:
        if name in self._program:
            self._program[name].value = value

    def _set_rule(self) -> None:
        """The grid, the sky and the five weights (the config's ``faces``): set before every
        run of iterations, as the program is shared by every backend of its defines on a
        context (a centre and an exact backend side by side must not read each other's)."""
        nx, ny, nz = (tuple(reversed(self.scene.shape)) + (1,))[:3]
        self._set("grid", (nx, ny, nz))
        sky = self.config.sky_coefficient()
        sky = [float(v) for v in sky] if sky is not None else [0.0] * self.scene.channels
        self._set("sky_u0", tuple((sky + [0.0, 0.0, 0.0])[:3]))
        for name in ("c00", "c0a", "ca0", "caa", "ctt"):
            self._set(name, float(self.config.weight(name)))

    def _texture(self, components: int):
        texture = self._keep(self.ctx.texture(self._size, components, dtype="f4"))
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return texture

    def _layout(self, volume: np.ndarray) -> np.ndarray:
        """grid + (k,) -> the texture's (height, width, k) rows, float32."""
        volume = np.ascontiguousarray(volume, np.float32)
        return to_atlas(volume, self._cols) if self.scene.dims == 3 else volume

    def _to_device(self, texture, volume: np.ndarray) -> None:
        """Every host-to-device copy of this backend goes through here."""
        texture.write(np.ascontiguousarray(self._layout(volume), np.float32).tobytes())

    def _rgba(self, planar_channel: np.ndarray) -> np.ndarray:
        """(m,) + grid -> grid + (4,), unused components 0."""
        out = np.zeros(self.scene.shape + (4,), np.float32)
        out[..., : planar_channel.shape[0]] = np.moveaxis(planar_channel, 0, -1)
        return out

    # ------------------------------------------------------------------ interface
    def _upload(self, fields: set[str]) -> None:
        scene = self.scene
        with self.ctx:
            if "transmittance" in fields:
                if self._transmittance is None:
                    self._transmittance = self._texture(1)
                self._to_device(self._transmittance, scene.transmittance[..., None])
                if self._geometry:
                    self._upload_phi(transmission_for(scene.transmittance, np.float32))
            if "axis_transmittance" in fields and scene.axis_transmittance is not None:
                if self._axis is None:
                    self._axis = self._texture(4)
                a = np.zeros(scene.shape + (4,), np.float32)
                a[..., : scene.dims] = scene.axis_transmittance
                self._to_device(self._axis, a)
            if "emission" in fields:
                j = self.injection()
                if not self._injection:
                    self._injection = [self._texture(4) for _ in range(scene.channels)]
                for ch, texture in enumerate(self._injection):
                    self._to_device(texture, self._rgba(j[ch]))

    def _upload_phi(self, phi: np.ndarray) -> None:
        """``Phi``, ``(2d,) + grid``, into the geometry textures: four faces a texture."""
        faces = np.zeros((4 * len(self._phi),) + self.scene.shape, np.float32)
        faces[: len(phi)] = phi
        for i, texture in enumerate(self._phi):
            self._to_device(texture, np.moveaxis(faces[4 * i : 4 * i + 4], 0, -1))

    def _step(self, n: int) -> None:
        channels = self.scene.channels
        with self.ctx:
            self._set_rule()
            self._set("transmittance", 2 * channels)
            self._transmittance.use(2 * channels)
            if self._axis is not None:
                self._set("axis", 2 * channels + 1)
                self._axis.use(2 * channels + 1)
            for i, texture in enumerate(self._phi):
                self._set(f"phi_{i}", 2 * channels + 2 + i)
                texture.use(2 * channels + 2 + i)
            for ch in range(channels):
                self._set(f"injection_{ch}", channels + ch)
                self._injection[ch].use(channels + ch)
                self._set(f"light_{ch}", ch)
            for _ in range(n):
                src = self._pairs[self._current]
                for ch, texture in enumerate(src):
                    texture.use(ch)
                fbo = self._fbos[1 - self._current]
                fbo.use()
                self.ctx.viewport = (0, 0) + self._size
                self._vao.render(moderngl.TRIANGLE_STRIP)
                self._current = 1 - self._current
            null_framebuffer(self.ctx).use()

    def finish(self) -> None:
        self.ctx.finish()

    def _read_planar(self, previous: bool) -> np.ndarray:
        textures = self._pairs[1 - self._current if previous else self._current]
        m = self.config.coefficients
        out = []
        with self.ctx:
            for texture in textures:
                width, height = self._size
                rows = np.frombuffer(texture.read(), np.float32).reshape(height, width, 4)
                volume = from_atlas(rows, self.scene.shape, self._cols) if self.scene.dims == 3 else rows
                out.append(np.moveaxis(volume[..., :m], -1, 0))
        return np.stack(out).astype(np.float32)

    def _write_planar(self, planar: np.ndarray) -> None:
        with self.ctx:
            for pair in self._pairs:
                for ch, texture in enumerate(pair):
                    self._to_device(texture, self._rgba(planar[ch]))

    def describe(self) -> str:
        return f"gl lpv: {self.ctx.info.get('GL_RENDERER', 'unknown renderer')}"

    # ------------------------------------------------------------------ the resident frame
    def resident_frame(self, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        """A :class:`~flowlight.backends.lpv.gl_frame.GLLpvFrame` for ``scene``."""
        from flowlight.backends.lpv.gl_frame import GLLpvFrame

        self._refuse_while_resident("resident_frame")
        if record_faces:
            raise FlowlightError("record_faces: the GL resident frame does not record faces (the OpenCL one does)")
        return GLLpvFrame(self, scene, further_bounces=further_bounces)

    def no_resident_frame(self) -> str | None:
        return None

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the coefficient textures: the plain sliced atlas."""
        return self._size

    @property
    def cols(self) -> int:
        """Tile columns of the atlas (1 in 2D)."""
        return self._cols

    def light_textures(self) -> list:
        """The current coefficient textures, one RGBA per channel (valid until the next step)."""
        return list(self._pairs[self._current])

    def clear(self) -> None:
        """The coefficients dark in both texture sets, on the device (the accumulated
        frame's start)."""
        with self.ctx:
            for fbo in self._fbos:
                fbo.clear(0.0, 0.0, 0.0, 0.0)
            null_framebuffer(self.ctx).use()

    def start_from_injection(self) -> None:
        """The coefficients set to J in both texture sets, on the device (the accumulated
        frame's start under the geometry volume)."""
        with self.ctx:
            copy = program(self.ctx, "lpv/cover.vert", "lpv/copy.frag", {"CHANNELS": self.scene.channels})
            if self._copy is None:
                self._copy = self._keep(self.ctx.vertex_array(copy, [(self._vbo, "2f", "in_position")]))
            for ch, texture in enumerate(self._injection):
                copy[f"source_{ch}"].value = ch
                texture.use(ch)
            for fbo in self._fbos:
                fbo.use()
                self.ctx.viewport = (0, 0) + self._size
                self._copy.render(moderngl.TRIANGLE_STRIP)
            null_framebuffer(self.ctx).use()

    def build_geometry(self) -> None:
        """Phi rebuilt on the device from the transmittance texture the backend reads
        (the resident frame's, when its objects moved): :class:`GLGeometry`'s passes."""
        self._require_geometry("build_geometry", "geometry volume")
        with self.ctx:
            self._geometry_builder().build(self._transmittance)
            null_framebuffer(self.ctx).use()

    def _geometry_builder(self) -> GLGeometry:
        if self._builder is None:
            self._builder = self._keep(GLGeometry(self.ctx, self.scene.shape, self._cols, self._phi))
        return self._builder

    def read_face_transmission(self) -> np.ndarray:
        """Phi as the shader reads it, ``(2d,) + grid`` float32 (tests; a FlowlightError
        under the cell rule)."""
        self._require_geometry("read_face_transmission", "Phi")
        width, height = self._size
        with self.ctx:
            rows = [np.frombuffer(t.read(), np.float32).reshape(height, width, 4) for t in self._phi]
        faces = [from_atlas(r, self.scene.shape, self._cols) if self.scene.dims == 3 else r for r in rows]
        return np.moveaxis(np.concatenate(faces, axis=-1), -1, 0)[: 2 * self.scene.dims].copy()

    def adopt(self, frame, scene: Scene, transmittance, injection: list) -> None:
        """The resident ``frame``'s textures become the lpv's T (read as ``.x``) and J
        (one per channel); the backend owns and releases them from now on."""
        if self._geometry:
            with self.ctx:
                self._geometry_builder()  # its textures now: a grid beyond the GL's limit is refused here
        for texture in [self._transmittance, *self._injection]:
            self._objects.remove(texture)
            texture.release()
        self.resident = frame
        self.note_frame_write()
        self._transmittance, self._injection = transmittance, list(injection)
        self._objects += [transmittance, *injection]
        self.scene = scene

    def detach(self) -> None:
        """Back to the backend's own scene after a resident frame: uploaded again."""
        self.resident = None
        self.note_frame_write()
        with self.ctx:
            for texture in [self._transmittance, *self._injection]:
                self._objects.remove(texture)
                texture.release()
            self._transmittance, self._injection = None, []
            self._upload({"transmittance", "emission"})

    def release(self) -> None:
        self.resident = None
        for obj in reversed(getattr(self, "_objects", [])):
            obj.release()
        self._objects = []
        if getattr(self, "_owns_context", False) and getattr(self, "ctx", None) is not None:
            self.ctx.release()
            self.ctx = None
