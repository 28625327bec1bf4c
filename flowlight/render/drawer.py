"""The one 3D draw with meshes kept across frames: :class:`MeshDrawer`, on a
:class:`~flowlight.render.renderer.Renderer`'s context (DESIGN.md "Sampling the volume",
"Fixed-function emulation"; docs/render.md).

``flowlight render`` (:meth:`Renderer.draw_3d <flowlight.render.renderer.Renderer.draw_3d>`:
one frame into its own framebuffer, read back) and ``flowlight view``
(:class:`flowlight.apps.view.draw.SceneDrawer`: a frame each redraw, straight into the
window) draw through it. The walls are uploaded once; each object's mesh is made when it
is new or moved and kept while it stays; a mesh keeps a vertex array per program that
drew it. One draw, into a viewport of the bound framebuffer: the objects per pixel or
with their eight lights (fixed-function), the walls per pixel or with vertex colours,
apart, and an object in an overlay's colours per vertex.

The volume is one of three (:meth:`MeshDrawer.set_volume`), each with its per-pixel
program and its walls' vertex colours:

- the flow's light as an array: uploaded as the renderer's atlas texture
  (``render/pixel.frag``; the next array of the grid written into the same texture), the vertex colours
  :func:`~flowlight.render.surfaces.static_vertex_colours` on the host;
- a :class:`DeviceVolume`: the same atlas texture made on the device (the view's
  resident display), the vertex colours sampled there straight into their vertex buffer
  (:class:`~flowlight.render.probes.VolumeProbes`);
- the lpv model's coefficients: one texture per channel (``render/lpv_pixel.frag``),
  the vertex colours :func:`~flowlight.light.lpv_sampling.lpv_vertex_colours`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.light import fixedfunction
from flowlight.light.lpv_sampling import lpv_vertex_colours
from flowlight.io.tone import TONE_CODES, Tone
from flowlight.model.errors import FlowlightError
from flowlight.render.probes import VolumeProbes, bind_volume, set_uniform
from flowlight.render.surfaces import Surfaces, object_surfaces, static_vertex_colours

BACKGROUND = (0.0, 0.0, 0.0)

# The fixed-function mode's programs, (vertex, fragment, defines): what the drawer draws
# with, and what the tests hold to the mode's limits (no volume read, eight lights).
FIXED_FUNCTION = {
    "static": ("render/ff_static.vert", "render/ff.frag", {}),
    "object": ("render/ff_object.vert", "render/ff.frag", {"MAX_LIGHTS": fixedfunction.MAX_LIGHTS}),
}

# the vertex attributes a mesh keeps, by the Surfaces field each comes from
_ATTRIBUTES = {"in_position": "positions", "in_normal": "normals", "in_albedo": "albedo", "in_emission": "emission"}


def set_tone(program, tone: Tone) -> None:
    """The tone curve's uniforms (``render/tonemap.glsl``) of a program that has them."""
    set_uniform(program, "u_tone", tone.code)
    set_uniform(program, "u_tone_stops", float(tone.stops))


@dataclass(frozen=True)
class DeviceVolume:
    """The light volume of one frame on the device, in the renderer's atlas layout
    (valid until the next frame draws it again): what the view's session and the drawer
    take in place of the read-back array."""

    texture: object
    grid: tuple
    """(nx, ny, nz)."""
    columns: int
    probes: VolumeProbes

    @property
    def volume(self) -> tuple:
        return self.texture, self.grid, self.columns

    def vertex_colours(self, surfaces, fudge: float, keep: bool = True) -> np.ndarray:
        """``static_vertex_colours`` on the device, read back: (n, 3) float32;
        ``keep``: ``surfaces`` stay uploaded (long-lived ones; an object's mesh is not)."""
        return self.probes.colours(self.volume, surfaces, fudge, keep)

    def write_vertex_colours(self, surfaces, fudge: float, into) -> None:
        """The same into the buffer ``into``, nothing read back."""
        self.probes.write_colours(self.volume, surfaces, fudge, into)

    def sample(self, points, normals, fudge: float) -> np.ndarray:
        """The normal rule at a few points, read back: (n, 3) float32."""
        return self.probes.sample(self.volume, points, normals, fudge)


class _FlowVolume:
    """The flow's light as the renderer's atlas texture: an array uploaded (and owned
    here; into ``into``, the previous volume's texture, where it is the atlas's size) or
    a :class:`DeviceVolume`'s (its frame owns it)."""

    def __init__(self, renderer, light, into=None):
        self.source, self.renderer = light, renderer
        if isinstance(light, DeviceVolume):
            (self.texture, self.grid, self.columns), self.owned = light.volume, []
            return
        if np.ndim(light) != 4:
            raise FlowlightError(f"light: the 3D draw takes grid + (C,) of a 3D volume, got shape {np.shape(light)}")
        self.texture, self.grid, self.columns = renderer.upload_volume(light, into=into)
        self.owned = [self.texture]

    def kept_texture(self):
        """The texture uploaded here, for the next array to be written into; None for a
        :class:`DeviceVolume`'s (not ours to write)."""
        return self.texture if self.owned else None

    def pixel_program(self, vertex: str, outputs: int = 4):
        defines = {"DIMS": 3} if outputs == 4 else {"DIMS": 3, "OUTPUTS": outputs}
        return self.renderer.program(vertex, "render/pixel.frag", defines=defines)

    def bind(self, program, fudge: float) -> None:
        bind_volume(program, (self.texture, self.grid, self.columns), fudge)

    def write_colours(self, surfaces: Surfaces, fudge: float, into) -> None:
        if isinstance(self.source, DeviceVolume):
            self.source.write_vertex_colours(surfaces, fudge, into)
        else:
            into.write(np.ascontiguousarray(static_vertex_colours(self.source, surfaces, fudge), np.float32).tobytes())


class _LpvVolume:
    """The lpv model's coefficients (grid + (C, 4)), one texture per channel, owned."""

    def __init__(self, renderer, coefficients):
        coefficients = np.asarray(coefficients)
        if coefficients.ndim != 5:
            raise FlowlightError(f"coefficients: the 3D draw takes grid + (C, 4) of a 3D volume, got shape {coefficients.shape}")
        self.source, self.renderer = coefficients, renderer
        self.owned, self.grid, self.columns = renderer.upload_coefficients(coefficients)

    def pixel_program(self, vertex: str, outputs: int = 4):  # all four: the lpv's program is the renderer's
        return self.renderer.lpv_program(vertex, self.source)

    def bind(self, program, fudge: float) -> None:  # no fudge: the lpv reads its light straight
        self.renderer.bind_coefficients(program, self.owned, self.grid, self.columns)

    def write_colours(self, surfaces: Surfaces, fudge: float, into) -> None:
        into.write(np.ascontiguousarray(lpv_vertex_colours(self.source, surfaces), np.float32).tobytes())


class Mesh:
    """One set of surfaces on the context, kept: ``parts`` (the vertex buffers by
    attribute name), the index buffer, ``colours`` (one RGB per vertex: the walls'
    fixed-function colours, an object's overlay) and a vertex array for each program
    that drew it. Surfaces without triangles make no buffers and draw nothing."""

    def __init__(self, ctx, surfaces: Surfaces):
        self.ctx, self.surfaces = ctx, surfaces
        self.parts, self._vaos, self.index, self.colours = {}, {}, None, None
        if len(surfaces.triangles) == 0:
            return
        for name, field in _ATTRIBUTES.items():
            self.parts[name] = ctx.buffer(np.ascontiguousarray(getattr(surfaces, field), np.float32).tobytes())
        self.index = ctx.buffer(np.ascontiguousarray(surfaces.triangles, np.int32).tobytes())
        self.colours = ctx.buffer(reserve=len(surfaces.positions) * 12)

    def render(self, program, mode) -> None:
        """Draw the triangles with ``program`` (its vertex array made on first use)."""
        if self.index is None:
            return
        entry = self._vaos.get(id(program))
        if entry is None:  # the entry holds the program: its id is not reused while kept
            parts = dict(self.parts, in_colour=self.colours)
            content = [(buffer, "3f", name) for name, buffer in parts.items() if name in program]
            entry = (program, self.ctx.vertex_array(program, content, index_buffer=self.index, index_element_size=4))
            self._vaos[id(program)] = entry
        entry[1].render(mode)

    @property
    def programs(self) -> int:
        """How many programs have drawn this mesh (each keeps its vertex array)."""
        return len(self._vaos)

    def release(self) -> None:
        made = [vao for _, vao in self._vaos.values()] + list(self.parts.values()) + [self.index, self.colours]
        for obj in made:
            if obj is not None:
                obj.release()
        self.parts, self._vaos, self.index, self.colours = {}, {}, None, None


class MeshDrawer:
    """The walls and the objects of a 3D scene on ``renderer``'s context, kept as
    meshes (:class:`Mesh`) across frames, drawn with the volume last set.
    ``pixel_walls``: the same walls as fewer, larger faces, drawn where the walls are
    lit per pixel (the view's, :func:`flowlight.apps.view.walls.merged_walls`); the
    vertex colours are always ``walls``'. None: ``walls`` both ways."""

    def __init__(self, renderer, walls: Surfaces, pixel_walls: Surfaces | None = None):
        import moderngl

        self.moderngl = moderngl
        self.renderer, self.ctx, self.walls = renderer, renderer.ctx, walls
        with renderer.current():
            self.static = renderer.fixed_function_program("static")
            vertex, fragment, defines = FIXED_FUNCTION["object"]
            # drawable and read back (the view's probe: what the window drew)
            self.dynamic = renderer.program(vertex, fragment, defines, varyings=("v_colour",))
            self._walls = Mesh(self.ctx, walls)
            self._pixel_walls = self._walls if pixel_walls is None else Mesh(self.ctx, pixel_walls)
        self._meshes: dict = {}  # an object's key -> its Mesh
        self._drawn: list = []  # this frame's objects' keys, in order
        self._volume = None
        self.pixel_override = None
        """A program to draw per pixel with instead of the volume's (a benchmark's
        variant of it, :mod:`flowlight.apps.view.speed`); None: the volume's."""

    # ------------------------------------------------------------------ what is drawn
    def set_volume(self, light=None, *, coefficients=None) -> None:
        """The volume to draw with from now on: ``light`` (the flow's, grid + (C,), or a
        :class:`DeviceVolume`) or ``coefficients`` (the lpv model's, grid + (C, 4)).
        An array after an array is written into the previous one's texture where the
        size is the same (no new texture a frame); what the previous one uploaded and the
        new one does not keep is released."""
        if (light is None) == (coefficients is None):
            raise FlowlightError("volume: give the light or the lpv coefficients, one of them")
        with self.renderer.current():
            if coefficients is None:
                into = self._volume.kept_texture() if isinstance(self._volume, _FlowVolume) else None
                volume = _FlowVolume(self.renderer, light, into=into)
            else:
                volume = _LpvVolume(self.renderer, coefficients)
            self._release_volume(keep=volume.owned)
        self._volume = volume

    def set_objects(self, objects, albedo) -> None:
        """The objects (spheres and boxes) to draw, in order: a mesh is made for each
        one that moved or is new, and released for each one that is gone."""
        self._keep([((type(obj).__name__, repr(obj)), lambda obj=obj: object_surfaces(obj, albedo)) for obj in objects])

    def set_surfaces(self, surfaces: list) -> None:
        """The objects to draw as their :class:`Surfaces`, in order (kept by identity:
        pass the same object again for the same mesh)."""
        self._keep([(("surfaces", id(surf)), lambda surf=surf: surf) for surf in surfaces])

    def _keep(self, keyed: list) -> None:
        keys = [key for key, _ in keyed]
        with self.renderer.current():
            for key in set(self._meshes) - set(keys):
                self._meshes.pop(key).release()
            for key, make in keyed:
                if key not in self._meshes:  # the mesh holds its surfaces: an id key is not reused while kept
                    self._meshes[key] = Mesh(self.ctx, make())
        self._drawn = keys

    def object_mesh(self, index: int):
        """The :class:`Mesh` of the ``index``-th object last set; None where there is
        no such object."""
        return self._meshes[self._drawn[index]] if index is not None and 0 <= index < len(self._drawn) else None

    # ------------------------------------------------------------------ the draw
    def draw(self, viewport, camera, mode: str, fudge: float, exposure: float, light=None, light_sets=None, walls: str | None = None,
             object_colours=None, alpha: float = 1.0, tone: Tone | str = "linear", outputs: int = 4) -> None:
        """Draw walls and objects into ``viewport`` (x, y, w, h; GL pixels, y from the
        bottom) of the bound framebuffer, cleared there to the background with
        ``alpha``, with the volume last set (``light``, where given and not that one's
        source, is set first): the objects in ``mode`` (``pixel``, or fixed-function:
        ``light_sets`` holds each object's lights, in the order the objects were set),
        the walls per pixel or with vertex colours (``walls``: ``pixel`` or ``vertex``;
        None: as ``mode``). ``object_colours`` ({object index: (n, 3) linear, one per
        vertex}) replace those objects' lighting (an overlay). The object id written is
        0 for the walls, 1 + the index for an object. The context is made current once,
        here. ``tone`` is the tone curve (a :class:`flowlight.io.tone.Tone` or a curve's
        name; the ``u_tone`` and ``u_tone_stops`` of ``render/tonemap.glsl``): ``linear``
        as ``flowlight render`` draws, the log curve for the view; an overlay's colours are always shown through the linear curve, the one
        :func:`flowlight.apps.view.overlays.linear_for_display` inverts. ``outputs``: 4, the
        renderer's four attachments (``render/outputs.glsl``), or 1, the display colour
        alone (a window's picture: the per-pixel program then computes nothing else; each
        pixel's display colour is the same)."""
        if light is not None and (self._volume is None or light is not self._volume.source):
            self.set_volume(light)
        if self._volume is None:
            raise FlowlightError("draw: no volume set (MeshDrawer.set_volume)")
        with self.renderer.current():
            self._draw(viewport, camera, mode, fudge, exposure, light_sets, walls or ("pixel" if mode == "pixel" else "vertex"),
                       object_colours or {}, alpha, tone if isinstance(tone, Tone) else Tone(tone), outputs)

    def _draw(self, viewport, camera, mode, fudge, exposure, light_sets, walls, object_colours, alpha, tone, outputs) -> None:
        mgl, ctx, volume = self.moderngl, self.ctx, self._volume
        x, y, w, h = (int(v) for v in viewport)
        if w < 1 or h < 1:
            return
        matrix = camera.view_projection(tuple(volume.grid[::-1]), w / h).T.astype(np.float32).tobytes()  # column-major
        if walls != "pixel" and self._walls.colours is not None:  # before the viewport is set (a transform binds its own target)
            volume.write_colours(self.walls, fudge, self._walls.colours)
        ctx.viewport = (x, y, w, h)
        ctx.scissor = (x, y, w, h)
        ctx.clear(*BACKGROUND, alpha, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.front_face, ctx.cull_face = "ccw", "back"
        try:
            if walls == "pixel" or mode == "pixel":
                p = self.pixel_override or volume.pixel_program("render/pixel.vert", outputs)
                volume.bind(p, fudge)
                set_uniform(p, "u_exposure", float(exposure))
                set_tone(p, tone)
                p["u_view_projection"].write(matrix)
            s = self.static
            s["u_view_projection"].write(matrix)
            set_uniform(s, "u_exposure", float(exposure))
            set_tone(s, tone)
            set_uniform(p if walls == "pixel" else s, "u_object_id", 0.0)
            if walls == "pixel":
                self._pixel_walls.render(p, mgl.TRIANGLES)
            else:
                self._walls.render(s, mgl.TRIANGLES)
            d = self.dynamic
            if mode != "pixel":
                d["u_view_projection"].write(matrix)
                set_uniform(d, "u_exposure", float(exposure))
                set_tone(d, tone)
            lights = list(light_sets or [])
            for i, key in enumerate(self._drawn):
                mesh, object_id = self._meshes[key], float(i + 1)
                if i in object_colours:
                    mesh.colours.write(np.ascontiguousarray(object_colours[i], np.float32).tobytes())
                    set_uniform(s, "u_object_id", object_id)
                    set_uniform(s, "u_tone", TONE_CODES["linear"])  # the overlay's colours: linear_for_display's curve
                    mesh.render(s, mgl.TRIANGLES)
                    set_tone(s, tone)
                elif mode == "pixel":
                    set_uniform(p, "u_object_id", object_id)
                    mesh.render(p, mgl.TRIANGLES)
                elif i < len(lights):
                    set_uniform(d, "u_object_id", object_id)
                    self.renderer.set_lights(d, lights[i], mesh.surfaces.albedo[0])  # its checks: at most eight lights
                    mesh.render(d, mgl.TRIANGLES)
        finally:
            ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
            ctx.scissor = None

    # ------------------------------------------------------------------ the end
    def _release_volume(self, keep=()) -> None:
        """Release what the volume uploaded, but for ``keep`` (what the next one took over)."""
        if self._volume is not None:
            for obj in self._volume.owned:
                if not any(obj is kept for kept in keep):
                    obj.release()
        self._volume = None

    def release(self) -> None:
        """Release the meshes and what the volume uploaded (the programs stay in the
        context's cache; the renderer is the caller's)."""
        with self.renderer.current():
            for mesh in {id(m): m for m in [self._walls, self._pixel_walls, *self._meshes.values()]}.values():
                mesh.release()
            self._release_volume()
        self._meshes, self._drawn = {}, []
