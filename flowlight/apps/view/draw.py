"""Drawing the 3D scene into the view's rectangle of the window, on the window's own GL
context, through the one 3D draw (:class:`flowlight.render.drawer.MeshDrawer`: the
renderer's programs, uniforms, volume upload and meshes, the same draw as ``flowlight
render``'s; docs/render.md).

This module owns :class:`SceneDrawer`, the drawer on the window's context (the wall
meshes uploaded once, each object's mesh again when it moves, one draw per frame straight
into the window's framebuffer; ``flowlight render`` draws into its own framebuffer and
reads it back, which a window cannot afford each frame), :class:`ResidentDisplay`, and
:class:`ScaledView`: the 3D view drawn at a render scale (a fraction of the view's pixels,
:class:`flowlight.apps.pacing.RenderScale`) into a framebuffer of its own and scaled up
into the view's rectangle (``render/upscale.frag``; at scale 1 drawn straight into the
window, each pixel the one the view drew before render scales).

The volume comes one of two ways. Read back (``--display readback``, and always on
numpy): ``total_light(np.float32)`` as an array (on OpenCL traced only at the cells
the picture samples, :mod:`flowlight.apps.view.sampled`), uploaded as the renderer's
atlas after each change, the fixed-function walls' colours and the exposure sampled on the host. Resident
(:class:`ResidentDisplay`, the GL backend on the window's context): the backend draws
the same atlas texture on the device each changed frame
(:meth:`~flowlight.light.dynamic.DynamicSimulation.total_light_texture`), and a
:class:`~flowlight.render.drawer.DeviceVolume` stands for it: the few values the host
needs (the exposure's wall vertices, the sphere's eight shell points) are sampled there
and read back (:class:`~flowlight.render.probes.VolumeProbes`), the walls' vertex colours
go straight into their vertex buffer; no grid crosses. The lpv model's coefficients are
drawn the same way (``set_volume(coefficients=...)``).
"""

from __future__ import annotations

import math

from flowlight.render import Renderer
from flowlight.render.drawer import DeviceVolume, MeshDrawer
from flowlight.render.probes import VolumeProbes


def drawn_on_device(backend: str, session) -> bool:
    """Whether :class:`ResidentDisplay` can draw ``session``'s light from its engine's
    textures: the flow (not the lpv's coefficients) on the GL engine's device frame, not
    cascades (drawn from the host). The window's display and the engine trial ask this."""
    dyn = session.dyn
    return (backend == "gl" and dyn.path == "device" and not session.sim.variant.coefficients
            and not getattr(dyn, "cascaded", False))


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


class SceneDrawer(MeshDrawer):
    """The one 3D draw on the window's context (``renderer``, given: a headless
    context's, :mod:`flowlight.apps.view.offscreen`); :meth:`release` releases the
    renderer too. ``pixel_walls``: the walls drawn per pixel, the session's merged
    faces (:func:`flowlight.apps.view.walls.merged_walls`; None: ``walls``)."""

    def __init__(self, ctx, walls, renderer: Renderer | None = None, pixel_walls=None):
        super().__init__(renderer or Renderer(ctx), walls, pixel_walls)

    def show(self, session, volume) -> None:
        """What ``session.volume()`` gave, ``volume``, as the light drawn: the lpv's
        coefficients where the session has them (apps.view.models), else ``volume``."""
        if session.coefficients is not None:
            self.set_volume(coefficients=session.coefficients)
        else:
            self.set_volume(volume)

    def release(self) -> None:
        super().release()
        self.renderer.release()


class ScaledView:
    """The 3D view at a render scale: ``drawer``'s picture drawn into a framebuffer of
    its own, the view's size times the scale (each side rounded up), then scaled up into
    the view's rectangle of the framebuffer bound before (the window's), bilinear; at
    scale 1 straight into that rectangle. Either way with the display colour alone
    (``outputs=1``: a window has one attachment)."""

    def __init__(self, drawer: MeshDrawer):
        self.drawer, self.ctx = drawer, drawer.ctx
        self.size = (0, 0)
        self._made: list = []
        self.texture = self.framebuffer = None
        with drawer.renderer.current():
            self.program = drawer.renderer.program("render/field2d.vert", "render/upscale.frag")
            self.triangle = self.ctx.vertex_array(self.program, [])

    @staticmethod
    def scaled(rect, scale: float) -> tuple[int, int]:
        """The picture's size for a view ``rect`` (x, y, w, h) at ``scale``: each side
        times the scale, rounded up, at least one pixel."""
        return tuple(max(1, math.ceil(int(side) * float(scale) - 1e-9)) for side in rect[2:])

    def _target(self, size) -> None:
        if size == self.size:
            return
        self._release_target()
        import moderngl

        self.texture = self.ctx.texture(size, 4)
        depth = self.ctx.depth_renderbuffer(size)
        self.framebuffer = self.ctx.framebuffer(color_attachments=[self.texture], depth_attachment=depth)
        self._made, self.size = [self.framebuffer, depth, self.texture], size
        self.texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.texture.repeat_x = self.texture.repeat_y = False

    def draw(self, rect, scale: float, *args, after=None, **kwargs) -> None:
        """Draw the 3D view (``drawer.draw``'s arguments after the viewport) for the
        view rectangle ``rect`` (x, y, w, h: GL pixels, y from the bottom) at ``scale``.
        At scale 1 (every side its own size) the drawer draws straight into the bound
        framebuffer, as the view did before render scales: a copy costs llvmpipe
        about a quarter of the picture's own draw (docs/view.md, "Speed"). ``after``
        (a callable taking the viewport drawn) draws over the picture before it is
        scaled up, against its depth (the wall outlines, :mod:`flowlight.apps.view.outline`)."""
        import moderngl

        x, y, w, h = (int(v) for v in rect)
        size = self.scaled(rect, scale)
        if size == (w, h):
            self.drawer.draw((x, y, w, h), *args, outputs=1, **kwargs)
            if after is not None:
                with self.drawer.renderer.current():
                    after((x, y, w, h))
            return
        with self.drawer.renderer.current():
            previous = self.ctx.fbo
            self._target(size)
            self.framebuffer.use()
            try:
                self.drawer.draw((0, 0, *size), *args, outputs=1, **kwargs)
                if after is not None:
                    after((0, 0, *size))
            finally:
                self.drawer.renderer.restore(previous)  # the window's screen (a headless context: the renderer's scratch)
            self.ctx.viewport = self.ctx.scissor = (x, y, w, h)
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            self.texture.use(0)
            self.program["u_picture"].value = 0
            self.program["u_rect"].value = (float(x), float(y), float(w), float(h))
            self.triangle.render(moderngl.TRIANGLES, vertices=3)
            self.ctx.scissor = None

    def _release_target(self) -> None:
        for obj in self._made:
            obj.release()
        self._made, self.size, self.texture, self.framebuffer = [], (0, 0), None, None

    def release(self) -> None:
        with self.drawer.renderer.current():
            self._release_target()
            self.triangle.release()


__all__ = ["DeviceVolume", "ResidentDisplay", "ScaledView", "SceneDrawer"]
