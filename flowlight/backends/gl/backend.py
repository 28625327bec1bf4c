"""The GL backend: DESIGN.md's iteration as fragment-shader ping-pong (moderngl).

The light lives twice, source and target; each iteration is one pass that draws the
cells of the target while reading the source (:class:`PingPong`), then the two swap.
Each of the two, like every field, is a set of 2 (or 4, :attr:`GLOptions.texels`) float
textures holding the texel columns of each phase x % 2 (or x % 4), and a fragment
computes that many neighbouring texels into as many render targets (llvmpipe's cost
per fragment is paid once for them all). The shader (``shaders/flow/iterate.frag``) is
the rule once, specialised per scene with ``#define``s; it addresses cells exactly with integer coordinates from
``gl_FragCoord`` (``imageLoad`` or ``texelFetch``, :attr:`GLOptions.read`), writes the
boundary rule out, and all its arithmetic is ``precise``, so that in float32 it
agrees with the numpy reference bit for bit.

- Every tile is framed by a one-texel gutter that each pass redraws with the boundary
  value (0 for dark, the nearest edge cell for clamp; with a sky the shader selects
  the sky colour), so that no neighbour address is clamped.
- 3D volumes lie on DESIGN.md's sliced 2D atlas, with a gutter tile before the first
  slice and after the last: the shader turns a texel into (x, y, z) and back to find
  the z neighbours in other tiles. :meth:`GLBackend.read_atlas` gives the plain atlas.
- A 1-channel scene may pack four cells along x into one RGBA texel
  (:attr:`GLOptions.pack`), so that a pass draws a quarter of the fragments.
- Dense emission is read from a texture in the pass; a sparse emitter list is drawn
  as point primitives in a second, additive pass (blend ONE, ONE).
- float16 storage: half-float textures, the shader rounding to nearest even before
  the store (llvmpipe truncates). float64 is not offered.

The default context is a headless EGL context (GL >= 4.0, for ``precise``); pass
``GLOptions(context=...)`` to compute in an existing one, such as a demo's window.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from flowlight import resources
from flowlight.model.atlas import atlas_columns, to_atlas
from flowlight.model.config import FlowConfig
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError
from flowlight.model.scene import Scene
from flowlight.backends import register
from flowlight.backends.base import Backend

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None

REQUIRED_GL = 400  # `precise` needs GLSL 4.00


def glsl_prelude(version_code: int) -> str:
    """The ``#version`` line for a context: 4.30 where it has it, else 4.00 (the
    shaders need only 4.00 unless they read with imageLoad, which needs 4.20)."""
    return "#version 430" if version_code >= 430 else "#version 400"


PACK_CHOICES = ("auto", "on", "off")
EMISSION_CHOICES = ("auto", "texture", "points")
READ_CHOICES = ("auto", "texel_fetch", "image_load")
TEXELS_CHOICES = (None, 2, 4)
IMAGE_LOAD_GL = 430  # imageLoad with layout(binding = ...) under #version 430
# ``pack="auto"`` packs a 1-channel scene at least this many cells wide (docs/gl.md:
# packing pays everywhere it was measured; very narrow rows gain nothing).
AUTO_PACK_MIN_NX = 8
# ``texels=None`` computes this many texels per fragment, by dimensions (docs/gl.md:
# four paid in 2D, 1.0-1.3x; in 3D they measured the same as two).
AUTO_TEXELS = {2: 4, 3: 2}


@dataclass(frozen=True)
class GLOptions:
    """Options of the GL backend, checked when made."""

    context: object | None = None
    """An existing moderngl context (GL >= 4.0) to compute in, such as the classroom
    demo's window; the backend leaves it open. None: the backend creates a headless
    EGL context of its own and releases it in :meth:`GLBackend.release`."""
    pack: str = "auto"
    """``auto``, ``on`` or ``off``: pack four cells along x into one RGBA texel
    (1-channel scenes only). ``auto`` packs a 1-channel scene at least
    ``AUTO_PACK_MIN_NX`` cells wide, where packing was measured to pay (docs/gl.md)."""

    emission: str = "auto"
    """``auto``, ``texture`` or ``points``: read E from a dense texture in the pass, or
    draw the emitters as points in a second, additive pass (same bits). ``auto``
    draws points where emitters are few (fewer than one texel in eight, as the numpy
    reference adds them sparsely), whichever way the scene holds them. With float16
    storage the points are drawn once into a float32 emission texture instead (adding
    after the half store would round twice)."""

    read: str = "auto"
    """``auto``, ``texel_fetch`` or ``image_load``: how the shader reads the light and
    the fields, both exact integer addressing from ``gl_FragCoord``. ``image_load``
    (the textures bound as read-only images) measured about twice as fast as
    ``texelFetch`` on llvmpipe (docs/gl.md); ``auto`` uses it where the context has
    GL >= 4.3, else ``texel_fetch``."""

    texels: int | None = None
    """Texels a fragment computes, 2 or 4 (each field split into as many column
    phases, one render target each); None: the measured choice (docs/gl.md),
    ``AUTO_TEXELS``: four in 2D, two in 3D."""

    def __post_init__(self):
        if self.texels not in TEXELS_CHOICES:
            raise FlowlightError(f"texels: {self.texels!r} is not one of None, 2, 4")
        if self.read not in READ_CHOICES:
            raise FlowlightError(f"read: {self.read!r} is not one of {', '.join(READ_CHOICES)}")
        if self.emission not in EMISSION_CHOICES:
            raise FlowlightError(f"emission: {self.emission!r} is not one of {', '.join(EMISSION_CHOICES)}")
        if self.pack not in PACK_CHOICES:
            raise FlowlightError(f"pack: {self.pack!r} is not one of {', '.join(PACK_CHOICES)}")
        if self.context is not None and not isinstance(self.context, moderngl.Context):
            raise FlowlightError(f"context: {type(self.context).__name__} is not a moderngl.Context")


def create_context(require: int = REQUIRED_GL):
    """A headless EGL context with GL >= ``require`` (400: 4.0), or
    :class:`BackendUnavailableError`. The one place flowlight makes a headless context."""
    try:
        return moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as exc:  # glcontext raises plain Exceptions with the EGL reason
        raise BackendUnavailableError(
            f"gl: cannot create a headless EGL context with OpenGL >= {require // 100}.{require % 100 // 10} "
            f"({' '.join(str(exc).split())}); install Mesa's EGL and llvmpipe, or pass a context in"
        ) from None


# Compiled programs, per context and source text: a test session builds hundreds of
# backends on one context from a few dozen distinct specialisations.
_PROGRAMS: "weakref.WeakKeyDictionary[moderngl.Context, dict]" = weakref.WeakKeyDictionary()


def _program(ctx, vertex: str, fragment: str, defines: dict):
    """The program of two ``shaders/flow/`` stages for ``defines``, cached per context."""
    key = (vertex, fragment, tuple(defines.items()))
    cache = _PROGRAMS.setdefault(ctx, {})
    if key not in cache:
        cache[key] = resources.glsl_program(ctx, vertex, fragment, version=glsl_prelude(ctx.version_code), defines=defines)
    return cache[key]


_NULL_FRAMEBUFFERS: "weakref.WeakKeyDictionary[moderngl.Context, object]" = weakref.WeakKeyDictionary()


def _null_framebuffer(ctx):
    """Framebuffer 0 of ``ctx`` (the window's, or none on a headless context)."""
    if ctx not in _NULL_FRAMEBUFFERS:
        _NULL_FRAMEBUFFERS[ctx] = ctx.detect_framebuffer(0)
    return _NULL_FRAMEBUFFERS[ctx]


@dataclass(frozen=True)
class Layout:
    """Where the cells of a grid lie on a texture: DESIGN.md's sliced atlas with a
    one-texel gutter around every tile, and in 3D a gutter tile before slice 0 and
    after the last (tile t holds slice t - 1; ``cols`` tile columns, ``rows`` rows).
    A tile is ``(ny + 2, tile_w + 2)`` texels; a 2D grid is one tile. When ``packed``,
    four cells along x share an RGBA texel, x padded to ``4 * tile_w`` cells."""

    grid: tuple[int, ...]
    packed: bool
    cols: int
    rows: int
    tile_w: int
    phases: int = 2

    @classmethod
    def of(cls, grid: tuple[int, ...], packed: bool, phases: int = 2) -> "Layout":
        nz, ny, nx = (1,) + grid if len(grid) == 2 else grid
        tiles = 1 if len(grid) == 2 else nz + 2
        cols = atlas_columns(tiles)
        return cls(tuple(grid), packed, cols, -(-tiles // cols), -(-nx // 4) if packed else nx, phases)

    @property
    def volume(self) -> tuple[int, int, int]:
        return (1,) + self.grid if len(self.grid) == 2 else self.grid

    @property
    def tiles(self) -> int:
        """Tiles in use: the slices, and in 3D the two gutter tiles."""
        return 1 if len(self.grid) == 2 else self.volume[0] + 2

    @property
    def tile_pad(self) -> int:
        """Unused texel columns after a tile's east gutter: tile widths are multiples
        of ``phases``, so that a fragment's texels never straddle two tiles."""
        return -(self.tile_w + 2) % self.phases

    @property
    def tile_size(self) -> tuple[int, int]:
        """(width, height) of a tile with its gutter, in texels."""
        return self.tile_w + 2 + self.tile_pad, self.volume[1] + 2

    @property
    def half_size(self) -> tuple[int, int]:
        """(width, height) of each of the ``phases`` textures of a field, texture k
        holding the texel columns x with x % phases == k."""
        width, height = self.size
        return width // self.phases, height

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the texture, in texels."""
        tw, th = self.tile_size
        return self.cols * tw, self.rows * th

    def components(self, channels: int) -> int:
        """Texture components for a field of ``channels`` values per cell."""
        return 4 if self.packed or channels == 3 else 1

    def to_texels(self, field: np.ndarray, gutter: str = "zero") -> np.ndarray:
        """``grid + (C,)`` -> the texture image ``(height, width, components)``.

        ``gutter``: ``zero``, or ``edge`` (the nearest cell, for the clamp boundary;
        also the padding lanes of a packed row)."""
        nz, ny, nx = self.volume
        channels = field.shape[-1]
        vol = field.reshape((nz, ny, nx, channels))
        if not self.packed and channels == 3:
            vol = np.concatenate([vol, np.zeros((nz, ny, nx, 1), field.dtype)], axis=-1)
        mode = dict(mode="edge") if gutter == "edge" else dict(mode="constant", constant_values=0)
        pad = self.tile_pad
        x_pad = (4, 4 * self.tile_w - nx + 4 + 4 * pad) if self.packed else (1, 1 + pad)
        z_pad = (1, 1) if len(self.grid) == 3 else (0, 0)
        vol = np.pad(vol, (z_pad, (1, 1), x_pad, (0, 0)), **mode)
        tiles_z, th = vol.shape[0], vol.shape[1]
        tw = self.tile_size[0]
        vol = vol.reshape((tiles_z, th, tw, -1))
        comps = vol.shape[-1]
        tiles = np.zeros((self.rows * self.cols, th, tw, comps), field.dtype)
        tiles[:tiles_z] = vol
        tiles = tiles.reshape((self.rows, self.cols, th, tw, comps)).swapaxes(1, 2)
        return np.ascontiguousarray(tiles.reshape((self.rows * th, self.cols * tw, comps)))

    def from_texels(self, image: np.ndarray, channels: int) -> np.ndarray:
        """The texture image ``(height, width, components)`` -> ``grid + (C,)``."""
        nz, ny, nx = self.volume
        tw, th = self.tile_size
        comps = image.shape[-1]
        tiles = image.reshape((self.rows, th, self.cols, tw, comps)).swapaxes(1, 2)
        tiles = tiles.reshape((self.rows * self.cols, th, tw, comps))
        first = 0 if len(self.grid) == 2 else 1
        vol = tiles[first : first + nz, 1:-1, 1 : 1 + self.tile_w]
        if self.packed:
            vol = vol.reshape((nz, ny, 4 * self.tile_w, 1))[:, :, :nx]
        else:
            vol = vol[..., :channels]
        return np.ascontiguousarray(vol.reshape(self.grid + (channels,)))

    def cover(self) -> np.ndarray:
        """Two triangles per rectangle, in clip coordinates, covering every texel of
        the tiles in use once: the full tile rows, then the rest of the last row."""
        tw, th = self.tile_size
        width, height = self.size
        full_rows, rest = divmod(self.tiles, self.cols)
        rects = []
        if full_rows:
            rects.append((0, 0, width, full_rows * th))
        if rest:
            rects.append((0, full_rows * th, rest * tw, (full_rows + 1) * th))
        verts = []
        for x0, y0, x1, y1 in rects:
            a, b = 2 * x0 / width - 1, 2 * y0 / height - 1
            c, d = 2 * x1 / width - 1, 2 * y1 / height - 1
            verts += [a, b, c, b, a, d, a, d, c, b, c, d]
        return np.array(verts, np.float32)


def split_columns(image: np.ndarray, phases: int = 2) -> tuple[np.ndarray, ...]:
    """A texture image -> its texel columns of each phase x % phases (the textures)."""
    return tuple(np.ascontiguousarray(image[:, k::phases]) for k in range(phases))


def join_columns(*parts: np.ndarray) -> np.ndarray:
    """The inverse of :func:`split_columns`."""
    n, first = len(parts), parts[0]
    image = np.empty((first.shape[0], n * first.shape[1]) + first.shape[2:], first.dtype)
    for k, part in enumerate(parts):
        image[:, k::n] = part
    return image


def _texture_pair(ctx, size, components, dtype, data=None, phases=2):
    pair = []
    for part in (None,) * phases if data is None else split_columns(data, phases):
        texture = ctx.texture(size, components, None if part is None else part.tobytes(), dtype=dtype)
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        pair.append(texture)
    return tuple(pair)


class PingPong:
    """The light, twice: each pass reads ``source`` and renders ``target``. Each of
    the two is a set of textures (the texel columns of each phase, ``phases`` of them)
    that a pass renders as as many targets."""

    def __init__(self, ctx, size: tuple[int, int], components: int, dtype: str, phases: int = 2):
        self.phases = phases
        self.textures = [_texture_pair(ctx, size, components, dtype, phases=phases) for _ in range(2)]
        self.framebuffers = [ctx.framebuffer(color_attachments=list(pair)) for pair in self.textures]
        # one framebuffer per texture, for the point pass
        self.parts = [tuple(ctx.framebuffer(color_attachments=[t]) for t in pair) for pair in self.textures]
        self.current = 0

    @property
    def source(self):
        """The textures that hold the light now."""
        return self.textures[self.current]

    @property
    def previous(self):
        """The textures that hold the light one iteration before."""
        return self.textures[1 - self.current]

    @property
    def target(self):
        """The framebuffer the next pass renders into (the previous light's textures)."""
        return self.framebuffers[1 - self.current]

    @property
    def target_parts(self):
        """The target's textures one framebuffer each (phase 0, 1, ...)."""
        return self.parts[1 - self.current]

    def swap(self) -> None:
        self.current = 1 - self.current

    def owns(self, framebuffer) -> bool:
        """Whether ``framebuffer`` is one of the pair's."""
        return any(framebuffer is f for f in self.framebuffers) or any(framebuffer is f for p in self.parts for f in p)

    def write(self, image: np.ndarray) -> None:
        for pair in self.textures:
            for texture, part in zip(pair, split_columns(image, self.phases)):
                texture.write(part.tobytes())

    def release(self) -> None:
        for obj in self.framebuffers + [f for p in self.parts for f in p] + [t for p in self.textures for t in p]:
            obj.release()
        self.framebuffers, self.parts, self.textures = [], [], []


# Texture (texelFetch) or image (imageLoad) units of the iteration pass: field f's
# texel columns of phase k at unit f * phases + k. The one table: the shader's binding
# points (U<f><k> in flow/iterate.frag) are #defined from it.
_FIELDS = ("light", "transmittance", "axis_z", "axis_y", "axis_x", "emission")


def _unit(name: str, phase: int, phases: int) -> int:
    return _FIELDS.index(name) * phases + phase


@register
class GLBackend(Backend):
    """DESIGN.md's iteration in GLSL fragment shaders, through moderngl."""

    name = "gl"

    def __init__(self, scene: Scene, config: FlowConfig, options: GLOptions | None = None):
        options = GLOptions() if options is None else options
        if not isinstance(options, GLOptions):
            raise FlowlightError(f"options: the gl backend takes GLOptions, not {type(options).__name__}")
        super().__init__(scene, config, options)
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
        self.layout = layout = Layout.of(scene.shape, packed, phases)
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
        cover = ctx.buffer(layout.cover())
        self._objects.append(cover)
        self._cover = cover
        self._renderer = ctx.info["GL_RENDERER"]
        self._upload(scene, {"transmittance", "axis_transmittance", "emission"})
        self._clear_light()

    def _defines(self, scene: Scene) -> dict:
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
        defines = self._defines(scene)
        program = _program(self.ctx, "flow/cover.vert", "flow/iterate.frag", defines)
        if program is not self._program:
            if self._vao is not None:
                self._vao.release()
            self._program = program
            self._vao = self.ctx.vertex_array(program, [(self._cover, "2f", "in_position")])
        self._point_program = _program(self.ctx, "flow/emitters.vert", "flow/emitters.frag", defines)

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
    def _field_texture(self, name: str, image: np.ndarray):
        """Upload one float32 field image (height, width, components) under ``name``,
        as its textures (the texel columns of each phase)."""
        self._release_field(name)
        image = np.ascontiguousarray(image, np.float32)
        pair = _texture_pair(self.ctx, self.layout.half_size, image.shape[-1], "f4", image, self.layout.phases)
        self._fields[name] = pair
        return pair

    def _release_field(self, name: str) -> None:
        for texture in self._fields.pop(name, ()):
            texture.release()

    def _upload(self, scene: Scene, fields: set[str]) -> None:
        """Host to device: the changed fields of ``scene``, and the programs it needs."""
        layout = self.layout
        self.scene = scene
        if "transmittance" in fields:
            self._field_texture("transmittance", layout.to_texels(scene.transmittance[..., None]))
        if "axis_transmittance" in fields:
            for name in ("axis_z", "axis_y", "axis_x"):
                self._release_field(name)
            a = scene.axis_transmittance
            if a is not None:
                names = ("axis_z", "axis_y", "axis_x")[-scene.dims :]
                for k, name in enumerate(names):
                    self._field_texture(name, layout.to_texels(a[..., k : k + 1]))
        if "emission" in fields:
            self._points_mode = self._use_points(scene)
        self._specialise(scene)
        if "emission" in fields:
            self._upload_emission(scene)

    def _upload_emission(self, scene: Scene) -> None:
        for obj in self._points_vaos + self._points + self._emission_fbos:
            if obj is not None:
                obj.release()
        self._points, self._points_vaos, self._emission_fbos = [], [], []
        self._release_field("emission")
        layout = self.layout
        if not self._points_mode:
            self._field_texture("emission", layout.to_texels(scene.dense_emission()))
            return
        # one point per texel with emission: its lanes (packed) or channels, 0 elsewhere,
        # and with clamp the gutter texels that repeat an emitting edge cell; one list
        # per texture of the set (the texel columns of each phase)
        image = layout.to_texels(scene.dense_emission(), self._gutter)
        for part in split_columns(image, layout.phases):
            rows, cols = np.nonzero(part.any(axis=-1))
            data = np.zeros(len(rows), dtype=[("texel", "i4", 2), ("colour", "f4", 4)])
            data["texel"] = np.stack([cols, rows], axis=1)
            data["colour"][:, : part.shape[-1]] = part[rows, cols]
            if len(rows):
                buffer = self.ctx.buffer(data.tobytes())
                vao = self.ctx.vertex_array(self._point_program, [(buffer, "2i 4f", "in_texel", "in_colour")])
            else:
                buffer = vao = None
            self._points.append(buffer)
            self._points_vaos.append(vao)
        self._points = [b for b in self._points if b is not None]
        if self._half:
            textures = self._field_texture("emission", np.zeros(layout.size[::-1] + (self._components,), np.float32))
            self._emission_fbos = [self.ctx.framebuffer(color_attachments=[t]) for t in textures]
            self._set_uniforms()
            outer = self.ctx.fbo
            self._draw_points(self._emission_fbos)
            self._restore_framebuffer(outer)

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

    def _write_image(self, light: np.ndarray) -> None:
        self._light.write(self.layout.to_texels(light.astype(self.config.storage_dtype), self._gutter))

    def _clear_light(self) -> None:
        shape = self.scene.shape + (self.scene.channels,)
        self._write_image(np.zeros(shape, np.float32))

    def _read(self, pair) -> np.ndarray:
        dtype = self.config.storage_dtype
        width, height = self.layout.half_size
        parts = (np.frombuffer(t.read(), dtype).reshape((height, width, self._components)) for t in pair)
        return self.layout.from_texels(join_columns(*parts), self.scene.channels)

    # ------------------------------------------------------------------ iteration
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
        if outer is None or self._light.owns(outer) or any(outer is f for f in self._emission_fbos):
            outer = _null_framebuffer(self.ctx)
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
            self._write_image(light)

    def update_scene(self, scene: Scene) -> None:
        changed = self._check_edit(scene)
        with self.ctx:
            self._upload(scene, changed)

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
