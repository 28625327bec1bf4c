"""Drawing the 3D scene into the view's rectangle of the window, on the window's own GL
context, with the renderer's programs (:class:`flowlight.render.Renderer`: the same
shaders, uniforms and volume upload as ``flowlight render``; docs/render.md).

This module owns :class:`SceneDrawer`: the wall meshes uploaded once, the sphere's mesh
again when it moves, the light volume uploaded once after each change, and one draw per
frame in either mode straight into the window's framebuffer (``flowlight render`` draws
into its own framebuffer and reads it back; a window cannot afford that each frame).
"""

from __future__ import annotations

import numpy as np

from flowlight.render import Renderer
from flowlight.render.renderer import FIXED_FUNCTION
from flowlight.render.surfaces import object_surfaces, static_vertex_colours

BACKGROUND = (0.0, 0.0, 0.0)


class SceneDrawer:
    """The renderer's programs on the window's context, with the meshes kept."""

    def __init__(self, ctx, walls, renderer: Renderer | None = None):
        import moderngl

        self.moderngl = moderngl
        self.ctx = ctx
        self.renderer = renderer or Renderer(ctx)  # given: a headless one, held current (apps.view.offscreen)
        self.walls = walls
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
        self._sphere_key = None
        self._sphere_made: list = []
        self.texture = None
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

    def set_volume(self, light: np.ndarray) -> None:
        """Upload the light volume (grid + (C,)) as the renderer's atlas texture."""
        if self.texture is not None:
            self.texture.release()
        self.texture, self.grid, self.columns = self.renderer.upload_volume(light)

    def set_sphere(self, sphere, albedo) -> None:
        key = (tuple(sphere.centre), sphere.radius)
        if key == self._sphere_key:
            return
        for obj in self._sphere_made:
            obj.release()
        self._sphere_made = []
        surf = object_surfaces(sphere, albedo)
        parts = {}
        for name, array in (("in_position", surf.positions), ("in_normal", surf.normals), ("in_albedo", surf.albedo), ("in_emission", surf.emission)):
            parts[name] = self.ctx.buffer(np.ascontiguousarray(array, np.float32).tobytes())
        index = self.ctx.buffer(np.ascontiguousarray(surf.triangles, np.int32).tobytes())
        self._sphere_made += list(parts.values()) + [index]
        self.sphere_surfaces, self.sphere_parts = surf, parts
        self._sphere_colours = self.ctx.buffer(reserve=len(surf.positions) * 12)
        self._sphere_made.append(self._sphere_colours)
        self.colour_sphere = self._vao(self.static, [(parts["in_position"], "in_position"), (parts["in_normal"], "in_normal"),
                                                     (self._sphere_colours, "in_colour")], index, self._sphere_made)
        self.pixel_sphere = self._vao(self.pixel, [(b, n) for n, b in parts.items()], index, self._sphere_made)
        self.ff_sphere = self._vao(self.dynamic, [(b, n) for n, b in parts.items()], index, self._sphere_made)
        self._sphere_key = key

    # ------------------------------------------------------------------ the draw
    def draw(self, viewport, camera, mode: str, fudge: float, exposure: float, light, light_set=None, walls: str | None = None,
             object_colours=None) -> None:
        """Draw walls and sphere into ``viewport`` (x, y, w, h; GL pixels, y from the
        bottom) of the bound framebuffer, with ``light`` (the volume last set): the
        sphere in ``mode``, the walls per pixel or with vertex colours (``walls``:
        ``pixel`` or ``vertex``; None: as ``mode``). ``object_colours`` (n, 3) linear,
        one per sphere vertex, replace the sphere's lighting (an overlay)."""
        walls = walls or ("pixel" if mode == "pixel" else "vertex")
        mgl, ctx = self.moderngl, self.ctx
        x, y, w, h = (int(v) for v in viewport)
        if w < 1 or h < 1:
            return
        matrix = camera.view_projection(light.shape[:3], w / h).T.astype(np.float32).tobytes()  # column-major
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
                self._wall_colours.write(np.ascontiguousarray(static_vertex_colours(light, self.walls, fudge), np.float32).tobytes())
                self._set(s, "u_object_id", 0.0)
                self.ff_walls.render(mgl.TRIANGLES)
            if object_colours is not None:
                self._sphere_colours.write(np.ascontiguousarray(object_colours, np.float32).tobytes())
                self._set(s, "u_object_id", 1.0)
                self.colour_sphere.render(mgl.TRIANGLES)
            elif mode == "pixel":
                self._set(p, "u_object_id", 1.0)
                self.pixel_sphere.render(mgl.TRIANGLES)
            else:
                d = self.dynamic
                d["u_view_projection"].write(matrix)
                self._set(d, "u_exposure", float(exposure))
                self._set(d, "u_object_id", 1.0)
                # the renderer's own upload of a light set (its checks: at most eight lights)
                self.renderer._set_lights(d, light_set, self.sphere_surfaces.albedo[0])
                self.ff_sphere.render(mgl.TRIANGLES)
        finally:
            ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
            ctx.scissor = None

    @staticmethod
    def _set(program, name, value):
        if name in program:
            program[name].value = value

    def release(self) -> None:
        for obj in self._made + self._sphere_made + ([self.texture] if self.texture is not None else []):
            obj.release()
        self._made, self._sphere_made, self.texture = [], [], None
        self.renderer.release()
