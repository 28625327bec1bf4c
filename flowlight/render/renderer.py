"""The GL renderer: programs, uploads and draws on one moderngl context (DESIGN.md
"Sampling the volume", "Fixed-function emulation"; docs/render.md).

- ``mode="pixel"``: every fragment samples the volume with the normal rule at its own
  surface point (``shaders/render/pixel.frag`` with ``shaders/render/sample_volume.glsl``):
  ``colour = albedo * (Ss + F (Sn - Ss)) + emission``.
- ``mode="fixed-function"``: the programs of
  :data:`~flowlight.render.drawer.FIXED_FUNCTION`. The walls get one
  colour per vertex, sampled on the host
  (:func:`flowlight.render.surfaces.static_vertex_colours`) and interpolated across each
  triangle (Gouraud); a dynamic object is lit by at most eight directional lights and an
  ambient colour, evaluated per vertex in ``shaders/render/ff_object.vert``. The fragment
  shader (``shaders/render/ff.frag``) reads no volume.
- the lpv model (``coefficients`` given): per pixel, ``shaders/render/lpv_pixel.frag``
  reads the coefficients (``shaders/render/sample_lpv.glsl``) and shades with
  ``albedo * E(n) / pi + emission``, no fudge factor; in fixed-function mode the walls'
  vertex colours are that shading on the host
  (:func:`flowlight.light.lpv_sampling.lpv_vertex_colours`) and the objects' lights are
  fitted to it (:func:`flowlight.light.lpv_sampling.lpv_lights`), drawn by the same
  fixed-function programs.
- A 2D scene is drawn as its light field, sampled bilinearly per pixel, with the walls'
  outlines and the objects' outlines on top.

A 3D picture is drawn by the one 3D draw, :class:`~flowlight.render.drawer.MeshDrawer`
(the view's too), into a framebuffer of its own and read back. The programs come from the
context's one cache (:func:`flowlight.backends.gl.context.program`). The tone map is
:func:`flowlight.io.images.tone_map`'s, done in the fragment shader.
Every fragment shader also writes its surface point, object id, normal and primitive id
(``shaders/render/outputs.glsl``), so that tests can redo any pixel on the host.
"""

from __future__ import annotations

import contextlib
import functools

import numpy as np

from flowlight.backends.gl import context as gl_context
from flowlight.io.images import WALL_COLOUR
from flowlight.light import fixedfunction
from flowlight.light.lpv_sampling import shading_weights
from flowlight.model.atlas import atlas_columns, to_atlas
from flowlight.model.errors import FlowlightError
from flowlight.render.camera import Camera
from flowlight.render.drawer import BACKGROUND, FIXED_FUNCTION, MeshDrawer
from flowlight.render.meshes import wall_outlines
from flowlight.render.probes import bind_volume, set_uniform
from flowlight.render.surfaces import Surfaces, as_rgb, outline_2d

WALL_LINE_COLOUR = (0.92, 0.92, 0.88)  # display space, 2D outlines
OBJECT_LINE_COLOUR = (1.0, 0.8, 0.2)
GLSL_VERSION = "#version 430"


def _gl():
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a dependency
        raise FlowlightError(f"render: moderngl is not available ({exc})") from None
    return moderngl


def create_context():
    """A headless OpenGL 4.3+ context through EGL (Mesa llvmpipe on a machine without a GPU)."""
    from flowlight.backends.gl import create_context as create_headless

    return create_headless(require=430)


def _current(method):
    """Run a Renderer method with its context current (only the outermost call enters)."""

    @functools.wraps(method)
    def run(self, *args, **kwargs):
        with self.current():
            return method(self, *args, **kwargs)

    return run


class Renderer:
    """Programs and uploads on one GL context (its own headless one, or the one passed
    in, such as the classroom demo's window). Programs are compiled once per context and
    specialisation, in the context's one cache. Each public method makes the context
    current for its duration (``with ctx:``, once at the outermost call: moderngl's
    ``with`` leaves no context current on exit, as the GL backend's calls do too); a draw
    binds the previously bound framebuffer again when it ends."""

    def __init__(self, ctx=None):
        self._owns_context = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        self._depth = 0
        with self.ctx:
            self._init_gl()

    @contextlib.contextmanager
    def current(self):
        """The context current for a block, entered at the outermost block or method
        only (a nested ``with ctx`` would leave none current when it ends): for code
        that draws with this renderer's programs (flowlight.render.probes, the view)."""
        if self._depth:
            yield
            return
        self._depth += 1
        try:
            with self.ctx:
                yield
        finally:
            self._depth -= 1

    def _init_gl(self):
        # a headless EGL context has no complete default framebuffer, and a draw, even
        # a transform feedback one with rasterisation off, needs one bound
        self.scratch = self.ctx.simple_framebuffer((1, 1))
        """A 1x1 framebuffer to bind for a draw that rasterises nothing (transform feedback)."""

    @_current
    def program(self, vertex: str, fragment: str | None = None, defines: dict | None = None, varyings=()):
        """The program of ``shaders/`` stages under ``#version 430``, from the context's
        one program cache (:func:`flowlight.backends.gl.context.program`: shared with
        everything else that draws on this context, released with it)."""
        return gl_context.program(self.ctx, vertex, fragment, defines, varyings=varyings, version=GLSL_VERSION)

    def fixed_function_program(self, kind: str, varyings=()):
        """The fixed-function program ``kind`` (``static`` or ``object``, see
        :data:`FIXED_FUNCTION`), the one the mode draws with; with ``varyings``, its
        vertex stage alone, read back by transform feedback."""
        vertex, fragment, defines = FIXED_FUNCTION[kind]
        return self.program(vertex, None if varyings else fragment, defines, varyings)

    # -- uploads: one place where arrays go to the device
    @_current
    def upload_volume(self, light, transmittance=None, emission=None, *, into=None):
        """The light as one RGBA32F texture: a 2D field as is, a 3D volume as the DESIGN
        atlas (no gutters); alpha is the wall mask (solid and not emitting). ``into``: a
        texture this made before (the caller's, kept instead of released), written again
        where its size is the atlas's (no new texture a frame), else left alone (still the
        caller's to release) and a new one made. Returns
        (texture, grid (nx, ny, nz), columns)."""
        light = np.asarray(light)
        if light.ndim not in (3, 4):
            raise FlowlightError(f"light: expected a 2D or 3D field with channels, got shape {light.shape}")
        if not np.isfinite(light).all():
            raise FlowlightError("light: has Inf or NaN values")
        rgba = np.empty(light.shape[:-1] + (4,), np.float32)
        rgba[..., :3] = as_rgb(light)
        if transmittance is not None:
            wall = np.asarray(transmittance) == 0
            if emission is not None:
                wall &= ~np.asarray(emission).any(axis=-1)
            rgba[..., 3] = wall
        else:
            rgba[..., 3] = 0.0
        return self._texture(rgba, into)

    @_current
    def upload_coefficients(self, coefficients):
        """The lpv model's coefficients (grid + (C, d + 1), C 1 or 3) as one RGBA32F
        texture per channel, texel (v0, vx, vy[, vz]), laid out as :meth:`upload_volume`
        lays out the light. Returns (textures, grid (nx, ny, nz), columns)."""
        coefficients = np.asarray(coefficients)
        dims = coefficients.ndim - 2
        if dims not in (2, 3) or coefficients.shape[-1] != dims + 1 or coefficients.shape[-2] not in (1, 3):
            raise FlowlightError(f"coefficients: expected grid + (1 or 3, d + 1) of a 2D or 3D volume, got shape {coefficients.shape}")
        if not np.isfinite(coefficients).all():
            raise FlowlightError("coefficients: have Inf or NaN values")
        textures = []
        for channel in range(coefficients.shape[-2]):
            rgba = np.zeros(coefficients.shape[:-2] + (4,), np.float32)
            rgba[..., : dims + 1] = coefficients[..., channel, :]
            texture, grid, columns = self._texture(rgba)
            textures.append(texture)
        return textures, grid, columns

    def _texture(self, rgba, into=None):
        """One RGBA32F texture of ``rgba`` (grid + (4,)): a 2D field as is, a 3D volume as
        the DESIGN atlas; nearest filtering (cells are read with texelFetch). ``into``
        (a texture of the atlas's size, four float32 components) is written instead."""
        if rgba.ndim == 4:
            nz, ny, nx = rgba.shape[:3]
            columns = atlas_columns(nz)
            image = to_atlas(rgba, columns)
        else:
            (ny, nx), nz, columns = rgba.shape[:2], 1, 1
            image = rgba
        size = (image.shape[1], image.shape[0])
        image = np.ascontiguousarray(image)
        if into is not None and into.size == size and into.components == 4 and into.dtype == "f4":
            into.write(image)
            return into, (nx, ny, nz), columns
        limit = self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384)
        if max(size) > limit:
            raise FlowlightError(f"light: the atlas is {size[0]}x{size[1]}, over this GL's {limit} texels")
        texture = self.ctx.texture(size, 4, image, dtype="f4")
        moderngl = _gl()
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return texture, (nx, ny, nz), columns

    def lpv_program(self, vertex: str, coefficients):
        """The lpv per-pixel program (``render/lpv_pixel.frag``) with ``vertex`` for
        ``coefficients`` (grid + (C, d + 1))."""
        coefficients = np.asarray(coefficients)
        return self.program(vertex, "render/lpv_pixel.frag", defines={"DIMS": coefficients.ndim - 2, "CHANNELS": coefficients.shape[-2]})

    @staticmethod
    def bind_coefficients(program, textures, grid, columns, dims: int = 3) -> None:
        """The lpv model's coefficient textures (:meth:`upload_coefficients`) bound for a
        program with ``render/lpv_pixel.frag`` (units 1, 2, 3), its uniforms set for a
        ``dims``-dimensional volume."""
        for unit, (name, texture) in enumerate(zip(("u_lpv_red", "u_lpv_green", "u_lpv_blue"), textures), start=1):
            texture.use(unit)
            program[name].value = unit
        r0, r1 = shading_weights(dims)
        set_uniform(program, "u_lpv_r0", float(np.float32(r0)))
        set_uniform(program, "u_lpv_r1", float(np.float32(r1)))
        set_uniform(program, "u_grid", grid)
        set_uniform(program, "u_columns", columns)

    def _buffer(self, array, dtype="f4"):
        return self.ctx.buffer(np.ascontiguousarray(array, dtype=dtype).tobytes())

    def _vao(self, program, arrays: dict, triangles=None):
        """A vertex array from named float32 attribute arrays (only those the program uses)."""
        content, buffers = [], []
        for name, array in arrays.items():
            if name not in program:
                continue
            array = np.asarray(array, np.float32)
            buf = self._buffer(array)
            buffers.append(buf)
            content.append((buf, f"{array.shape[1]}f", name))
        index = self._buffer(triangles, "i4") if triangles is not None else None
        if index is not None:
            buffers.append(index)
        vao = self.ctx.vertex_array(program, content, index_buffer=index, index_element_size=4)
        return vao, buffers

    def _framebuffer(self, size):
        textures = [self.ctx.texture(size, 4, dtype="f4") for _ in range(4)]
        depth = self.ctx.depth_renderbuffer(size)
        return self.ctx.framebuffer(color_attachments=textures, depth_attachment=depth), textures + [depth]

    def restore(self, previous):
        """Bind back what was bound before a draw (the window's screen when a context is
        passed in), so the caller's state survives and our framebuffer is unbound."""
        (previous if previous is not None else self.scratch).use()

    @staticmethod
    def _read(fbo, size):
        out = []
        for attachment in range(4):
            data = np.frombuffer(fbo.read(attachment=attachment, components=4, dtype="f4"), np.float32)
            out.append(np.flipud(data.reshape(size[1], size[0], 4)).copy())  # row 0 at the top
        return out

    # -- sampling points (tests, cross-checks)
    @_current
    def sample_points(self, light, points, normals=None, fudge: float = 1.0) -> np.ndarray:
        """The GLSL sampler (``render/sample_volume.glsl``) at ``points`` (n, d), with the normal
        rule when ``normals`` are given; read back by transform feedback: (n, 3) float32."""
        light = np.asarray(light)
        dims = light.ndim - 1
        points = np.asarray(points, np.float32).reshape(-1, dims)
        if normals is None:  # fudge 0: Ss + 0 (Sn - Ss) is Ss exactly
            normals, fudge = np.zeros_like(points), 0.0
        normals = np.asarray(normals, np.float32).reshape(-1, dims)
        program = self.program("render/sample_probe.vert", defines={"DIMS": dims}, varyings=("out_value",))
        texture, grid, columns = self.upload_volume(light)
        vao, buffers = self._vao(program, {"in_point": points, "in_normal": normals})
        result = self.ctx.buffer(reserve=max(1, len(points)) * 12)
        try:
            bind_volume(program, (texture, grid, columns), fudge)
            self.scratch.use()
            vao.transform(result, mode=_gl().POINTS, vertices=len(points))
            return np.frombuffer(result.read(), np.float32).reshape(-1, 3)[: len(points)].copy()
        finally:
            for obj in buffers + [vao, result, texture]:
                obj.release()

    @_current
    def ff_object_colours(self, lights, surfaces: Surfaces) -> np.ndarray:
        """The fixed-function vertex shader's colours at the object's vertices, read back
        by transform feedback: (n, 3) float32."""
        program = self.fixed_function_program("object", varyings=("v_colour",))
        vao, buffers = self._vao(program, {"in_position": surfaces.positions, "in_normal": surfaces.normals})
        result = self.ctx.buffer(reserve=len(surfaces.positions) * 12)
        try:
            self.set_lights(program, lights, surfaces.albedo[0])
            self.scratch.use()
            vao.transform(result, mode=_gl().POINTS, vertices=len(surfaces.positions))
            return np.frombuffer(result.read(), np.float32).reshape(-1, 3).copy()
        finally:
            for obj in buffers + [vao, result]:
                obj.release()

    @_current
    def pixel_colours_at_vertices(self, light, surfaces: Surfaces, fudge: float = 1.0, coefficients=None) -> np.ndarray:
        """The per-pixel fragment shader evaluated exactly at each vertex (each vertex
        drawn as a one-pixel point, ``render/probe.vert``): (n, 3) float32 linear. With
        ``coefficients`` (the lpv model; ``light`` and ``fudge`` unused), the lpv one."""
        n = len(surfaces.positions)
        width = min(n, 1024)
        size = (width, -(-n // width))
        lpv_textures = []
        if coefficients is not None:
            lpv_textures, grid, columns = self.upload_coefficients(coefficients)
            program = self.lpv_program("render/probe.vert", coefficients)
            self.bind_coefficients(program, lpv_textures, grid, columns, np.ndim(coefficients) - 2)
            texture = None
        else:
            program = self.program("render/probe.vert", "render/pixel.frag", defines={"DIMS": 3})
            texture, grid, columns = self.upload_volume(light)
        vao, buffers = self._vao(
            program,
            {"in_position": surfaces.positions, "in_normal": surfaces.normals, "in_albedo": surfaces.albedo, "in_emission": surfaces.emission},
        )
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        try:
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            self.ctx.disable(_gl().DEPTH_TEST | _gl().CULL_FACE)
            if texture is not None:
                bind_volume(program, (texture, grid, columns), fudge)
            set_uniform(program, "u_exposure", 0.0)
            set_uniform(program, "u_object_id", 0.0)
            set_uniform(program, "u_probe_size", size)
            vao.render(mode=_gl().POINTS, vertices=n)  # no index buffer use: one point per vertex
            linear = np.frombuffer(fbo.read(attachment=1, components=4, dtype="f4"), np.float32).reshape(size[1], size[0], 4)
            return linear.reshape(-1, 4)[:n, :3].copy()
        finally:
            self.restore(previous)  # never release the bound framebuffer
            for obj in buffers + attachments + [vao, fbo] + ([texture] if texture is not None else []) + lpv_textures:
                obj.release()

    def set_lights(self, program, lights, albedo) -> None:
        """Set a fixed-function object program's uniforms (``fixed_function_program("object")``)
        to ``lights`` (a :class:`~flowlight.light.fixedfunction.LightSet`: at most
        eight directional lights and an ambient colour, grey or RGB) and the object's
        ``albedo`` (RGB); more than eight lights, or directions not (k, 3), are a
        :class:`FlowlightError`."""
        directions = np.asarray(lights.directions, np.float64)
        if len(directions) > fixedfunction.MAX_LIGHTS:
            raise FlowlightError(f"lights: {len(directions)} directional lights; fixed-function hardware has at most {fixedfunction.MAX_LIGHTS}")
        if directions.ndim != 2 or (len(directions) and directions.shape[1] != 3):
            raise FlowlightError(f"lights: directions of shape {directions.shape} are not (k, 3)")
        k = len(directions)
        d = np.zeros((fixedfunction.MAX_LIGHTS, 3), np.float32)
        c = np.zeros((fixedfunction.MAX_LIGHTS, 3), np.float32)
        d[:k] = directions
        c[:k] = as_rgb(np.asarray(lights.colours, np.float64).reshape(k, -1)) if k else 0.0
        set_uniform(program, "u_light_count", k)
        program["u_light_directions"].write(d.tobytes())
        program["u_light_colours"].write(c.tobytes())
        set_uniform(program, "u_ambient", tuple(float(v) for v in as_rgb(np.asarray(lights.ambient, np.float64).reshape(1, -1))[0]))
        set_uniform(program, "u_albedo", tuple(float(v) for v in albedo))

    # -- whole images
    @_current
    def draw_3d(self, light, walls: Surfaces, objects: list, mode: str, camera: Camera, size, fudge: float, exposure: float, light_sets=None, coefficients=None):
        """Render walls and objects (their :class:`Surfaces`) through the one 3D draw
        (:class:`~flowlight.render.drawer.MeshDrawer`) into a framebuffer of ``size``;
        returns the four attachments (h, w, 4) float32, row 0 at the top: display,
        linear, position + id, normal + primitive id (alpha 0 where nothing was drawn).
        With ``coefficients`` (grid + (C, 4)) the lpv model is drawn (``light`` and
        ``fudge`` unused; ``light_sets`` fitted to its shading)."""
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        drawer = MeshDrawer(self, walls)
        try:
            drawer.set_volume(light if coefficients is None else None, coefficients=coefficients)
            drawer.set_surfaces(objects)
            fbo.use()
            drawer.draw((0, 0, *size), camera, mode, fudge, exposure, light_sets=light_sets, alpha=0.0)
            return self._read(fbo, size)
        finally:
            self.restore(previous)  # never release the bound framebuffer
            drawer.release()
            for obj in attachments + [fbo]:
                obj.release()

    @_current
    def draw_2d(self, light, scene, objects: list, size, exposure: float):
        """The 2D view: the field, the walls' outlines, the objects' outlines."""
        moderngl = _gl()
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        released = list(attachments)
        try:
            fbo.use()
            fbo.clear(*BACKGROUND, 0.0, depth=1.0)
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            field_program = self.program("render/field2d.vert", "render/field2d.frag", defines={"DIMS": 2})
            texture, grid, columns = self.upload_volume(light, scene.transmittance, scene.dense_emission())
            released.append(texture)
            bind_volume(field_program, (texture, grid, columns))
            set_uniform(field_program, "u_exposure", float(exposure))
            set_uniform(field_program, "u_viewport", (float(size[0]), float(size[1])))
            set_uniform(field_program, "u_wall_colour", tuple(float(v) for v in WALL_COLOUR))
            set_uniform(field_program, "u_object_id", 0.0)
            vao = self.ctx.vertex_array(field_program, [])
            released.append(vao)
            vao.render(moderngl.TRIANGLES, vertices=3)
            lines = self.program("render/lines.vert", "render/lines.frag")
            set_uniform(lines, "u_grid_size", (float(grid[0]), float(grid[1])))
            outlines = [(wall_outlines(scene.transmittance).reshape(-1, 2), WALL_LINE_COLOUR, 1.0)]
            for object_id, obj in enumerate(objects, start=2):
                outlines.append((outline_2d(obj), OBJECT_LINE_COLOUR, float(object_id)))
            for points, colour, object_id in outlines:
                if len(points) == 0:
                    continue
                set_uniform(lines, "u_colour", colour)
                set_uniform(lines, "u_object_id", object_id)
                vao, buffers = self._vao(lines, {"in_point": points})
                released += buffers + [vao]
                vao.render(moderngl.LINES)
            return self._read(fbo, size)
        finally:
            self.restore(previous)  # never release the bound framebuffer
            for obj in released + [fbo]:
                obj.release()

    def release(self):
        """Release what this renderer made, and its context with the context's programs
        if it made the context; a context passed in keeps its programs (others on it
        share them) until it is released."""
        with self.current():
            self.scratch.release()
        if self._owns_context:
            gl_context.release(self.ctx)


_DEFAULT: Renderer | None = None


def default_renderer() -> Renderer:
    """One renderer on a headless context, made on first use and kept."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Renderer()
    return _DEFAULT
