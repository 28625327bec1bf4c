"""Drawing the 3D scene into the view's rectangle of the window, on the window's own GL
context, with the renderer's programs (:class:`flowlight.render.Renderer`: the same
shaders, uniforms and volume upload as ``flowlight render``; docs/render.md).

This module owns :class:`SceneDrawer`: the wall meshes uploaded once, each object's mesh
(sphere or box) again when it moves, the light volume, and one draw per frame in either
mode straight into the window's framebuffer (``flowlight render`` draws into its own
framebuffer and reads it back; a window cannot afford that each frame): the objects per
pixel or with their eight lights, the walls per pixel or with vertex colours, apart, and
an object in an overlay's colours per vertex (:mod:`flowlight.apps.view.overlays`).

The volume comes one of two ways. Read back (``--display readback``, and always on
numpy): ``total_light()`` as an array, uploaded as the renderer's atlas after each
change, the fixed-function walls' colours and the exposure sampled on the host. Resident
(:class:`ResidentDisplay`, the GL backend on the window's context): the backend draws
the same atlas texture on the device each changed frame
(:meth:`~flowlight.light.dynamic.DynamicSimulation.total_light_texture`), and a
:class:`DeviceVolume` stands for it: the few values the host needs (the exposure's wall
vertices, the sphere's eight shell points) are sampled there and read back
(:class:`~flowlight.render.probes.VolumeProbes`), the walls' vertex colours go straight
into their vertex buffer; no grid crosses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from flowlight.render import Renderer
from flowlight.render.probes import VolumeProbes
from flowlight.render.renderer import FIXED_FUNCTION
from flowlight.render.surfaces import object_surfaces, static_vertex_colours

BACKGROUND = (0.0, 0.0, 0.0)
DISPLAYS = ("auto", "readback")
"""``--display``: ``auto`` draws from the GL backend's textures where the frame is
resident on the window's context; ``readback`` reads the light back each changed frame
(the baseline)."""


@dataclass(frozen=True)
class DeviceVolume:
    """The light volume of one frame on the device, in the renderer's atlas layout
    (valid until the next frame draws it again): what the session and the drawer take
    in place of the read-back array."""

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


class ResidentDisplay:
    """The view's light drawn from the GL backend's textures (see the module): made
    with the drawer and the session's :class:`~flowlight.light.dynamic.DynamicSimulation`."""

    name = "resident"

    def __init__(self, drawer: "SceneDrawer", dyn):
        self.dyn = dyn
        self.probes = VolumeProbes(drawer.renderer)

    def update(self) -> DeviceVolume:
        """Draw this frame's total light into the atlas texture, on the device."""
        texture, grid, columns = self.dyn.total_light_texture()
        return DeviceVolume(texture, tuple(grid), int(columns), self.probes)

    def release(self) -> None:
        self.probes.release()


class _Mesh(NamedTuple):
    """One object's mesh on the context: its surfaces, vertex buffers and vertex arrays
    (per pixel, fixed-function, and coloured per vertex for an overlay)."""

    surfaces: object
    parts: dict
    pixel: object
    ff: object
    colours: object
    coloured: object
    made: list


class SceneDrawer:
    """The renderer's programs on the window's context, with the meshes kept."""

    def __init__(self, ctx, walls, renderer: Renderer | None = None):
        import moderngl

        self.moderngl = moderngl
        self.ctx = ctx
        self.renderer = renderer or Renderer(ctx)  # given: a headless context's (apps.view.offscreen)
        self.walls = walls
        with self.renderer.current():  # the window's context is current; a headless one is entered once
            self._init_gl(walls)

    def _init_gl(self, walls) -> None:
        self.pixel = self.renderer.program("render/pixel.vert", "render/pixel.frag", defines={"DIMS": 3})
        self.static = self.renderer.fixed_function_program("static")
        vertex, fragment, defines = FIXED_FUNCTION["object"]
        # drawable and read back (overlays.drawn_object_colours: what the window drew)
        self.dynamic = self.renderer.program(vertex, fragment, defines, varyings=("v_colour",))
        self._made = []
        pos, nor = self._buffer(walls.positions), self._buffer(walls.normals)
        alb, emi = self._buffer(walls.albedo), self._buffer(walls.emission)
        self._wall_colours = self._buffer(np.zeros_like(walls.positions))
        index = self._buffer(walls.triangles, "i4")
        self.pixel_walls = self._vao(self.pixel, [(pos, "in_position"), (nor, "in_normal"), (alb, "in_albedo"), (emi, "in_emission")], index)
        self.ff_walls = self._vao(self.static, [(pos, "in_position"), (nor, "in_normal"), (self._wall_colours, "in_colour")], index)
        self._meshes: dict = {}  # an object's (kind, sizes) -> its _Mesh
        self._drawn: list = []  # this frame's objects' keys, in the session's order
        self.texture = None
        self._owns_texture = False
        self.grid = self.columns = None

    # ------------------------------------------------------------------ uploads
    def _buffer(self, array, dtype="f4"):
        buffer = self.ctx.buffer(np.ascontiguousarray(array, dtype=dtype).tobytes())
        self._made.append(buffer)
        return buffer

    def _vao(self, program, parts, index, made=None):
        content = [(buffer, "3f", name) for buffer, name in parts if name in program]
        vao = self.ctx.vertex_array(program, content, index_buffer=index, index_element_size=4)
        (self._made if made is None else made).append(vao)
        return vao

    def set_volume(self, light) -> None:
        """Upload the light volume (grid + (C,)) as the renderer's atlas texture, or
        take a :class:`DeviceVolume`'s texture (not ours: the backend's frame owns it)."""
        if self.texture is not None and self._owns_texture:
            with self.renderer.current():
                self.texture.release()
        if isinstance(light, DeviceVolume):
            (self.texture, self.grid, self.columns), self._owns_texture = light.volume, False
        else:
            (self.texture, self.grid, self.columns), self._owns_texture = self.renderer.upload_volume(light), True

    def set_objects(self, objects, albedo) -> None:
        """The objects (spheres and boxes) to draw, in order: a mesh is made for each
        one that moved or is new, and released for each one that is gone."""
        with self.renderer.current():
            self._set_objects(objects, albedo)

    def _set_objects(self, objects, albedo) -> None:
        keys = [(type(obj).__name__, repr(obj)) for obj in objects]
        for key in set(self._meshes) - set(keys):
            for made in self._meshes.pop(key).made:
                made.release()
        for key, obj in zip(keys, objects):
            if key in self._meshes:
                continue
            surf = object_surfaces(obj, albedo)
            parts, made = {}, []
            for name, array in (("in_position", surf.positions), ("in_normal", surf.normals), ("in_albedo", surf.albedo), ("in_emission", surf.emission)):
                parts[name] = self.ctx.buffer(np.ascontiguousarray(array, np.float32).tobytes())
            index = self.ctx.buffer(np.ascontiguousarray(surf.triangles, np.int32).tobytes())
            colours = self.ctx.buffer(reserve=len(surf.positions) * 12)  # an overlay's colours, one per vertex
            made += list(parts.values()) + [index, colours]
            pixel = self._vao(self.pixel, [(b, n) for n, b in parts.items()], index, made)
            ff = self._vao(self.dynamic, [(b, n) for n, b in parts.items()], index, made)
            coloured = self._vao(self.static, [(parts["in_position"], "in_position"), (parts["in_normal"], "in_normal"), (colours, "in_colour")],
                                 index, made)
            self._meshes[key] = _Mesh(surf, parts, pixel, ff, colours, coloured, made)
        self._drawn = keys

    def object_mesh(self, index: int):
        """The mesh of the ``index``-th object last set (its ``surfaces``, vertex
        buffers ``parts``...); None where there is no such object."""
        return self._meshes[self._drawn[index]] if index is not None and 0 <= index < len(self._drawn) else None

    # ------------------------------------------------------------------ the draw
    def draw(self, viewport, camera, mode: str, fudge: float, exposure: float, light, light_sets=None, walls: str | None = None,
             object_colours=None) -> None:
        """Draw walls and objects into ``viewport`` (x, y, w, h; GL pixels, y from the
        bottom) of the bound framebuffer, with ``light`` (the volume last set): the
        objects in ``mode`` (fixed-function, ``light_sets`` holds each object's lights,
        in the order given to :meth:`set_objects`), the walls per pixel or with vertex
        colours (``walls``: ``pixel`` or ``vertex``; None: as ``mode``).
        ``object_colours`` ({object index: (n, 3) linear, one per vertex}) replace those
        objects' lighting (an overlay). ``light`` is an array or a :class:`DeviceVolume`.
        The context is made current once, here (the window's always is; a headless one
        is entered)."""
        with self.renderer.current():
            self._draw(viewport, camera, mode, fudge, exposure, light, light_sets, walls or ("pixel" if mode == "pixel" else "vertex"),
                       object_colours or {})

    def _draw(self, viewport, camera, mode, fudge, exposure, light, light_sets, walls, object_colours) -> None:
        mgl, ctx = self.moderngl, self.ctx
        x, y, w, h = (int(v) for v in viewport)
        if w < 1 or h < 1:
            return
        matrix = camera.view_projection(tuple(self.grid[::-1]), w / h).T.astype(np.float32).tobytes()  # column-major
        if walls != "pixel":  # the walls' vertex colours, before the viewport is set (a transform binds its own target)
            if isinstance(light, DeviceVolume):
                light.write_vertex_colours(self.walls, fudge, self._wall_colours)
            else:
                self._wall_colours.write(np.ascontiguousarray(static_vertex_colours(light, self.walls, fudge), np.float32).tobytes())
        ctx.viewport = (x, y, w, h)
        ctx.scissor = (x, y, w, h)
        ctx.clear(*BACKGROUND, 1.0, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.front_face, ctx.cull_face = "ccw", "back"
        try:
            if walls == "pixel" or mode == "pixel":
                p = self.pixel
                self.texture.use(0)
                p["u_volume"].value = 0
                self._set(p, "u_grid", self.grid)
                self._set(p, "u_columns", self.columns)
                self._set(p, "u_fudge", float(fudge))
                self._set(p, "u_exposure", float(exposure))
                p["u_view_projection"].write(matrix)
            if walls == "pixel":
                self._set(p, "u_object_id", 0.0)
                self.pixel_walls.render(mgl.TRIANGLES)
            s = self.static
            s["u_view_projection"].write(matrix)
            self._set(s, "u_exposure", float(exposure))
            if walls != "pixel":
                self._set(s, "u_object_id", 0.0)
                self.ff_walls.render(mgl.TRIANGLES)
            d = self.dynamic
            if mode != "pixel":
                d["u_view_projection"].write(matrix)
                self._set(d, "u_exposure", float(exposure))
            lights = list(light_sets or [])
            for i, key in enumerate(self._drawn):
                mesh, object_id = self._meshes[key], float(i + 1)
                if i in object_colours:
                    mesh.colours.write(np.ascontiguousarray(object_colours[i], np.float32).tobytes())
                    self._set(s, "u_object_id", object_id)
                    mesh.coloured.render(mgl.TRIANGLES)
                elif mode == "pixel":
                    self._set(p, "u_object_id", object_id)
                    mesh.pixel.render(mgl.TRIANGLES)
                elif i < len(lights):
                    self._set(d, "u_object_id", object_id)
                    # the renderer's own upload of a light set (its checks: at most eight lights)
                    self.renderer.set_lights(d, lights[i], mesh.surfaces.albedo[0])
                    mesh.ff.render(mgl.TRIANGLES)
        finally:
            ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
            ctx.scissor = None

    @staticmethod
    def _set(program, name, value):
        if name in program:
            program[name].value = value

    def release(self) -> None:
        meshes = [made for mesh in self._meshes.values() for made in mesh.made]
        with self.renderer.current():
            for obj in self._made + meshes + ([self.texture] if self.texture is not None and self._owns_texture else []):
                obj.release()
        self._made, self._meshes, self._drawn, self.texture = [], {}, [], None
        self.renderer.release()
