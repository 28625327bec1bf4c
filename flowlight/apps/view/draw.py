"""Drawing the 3D scene into the view's rectangle of the window, on the window's own GL
context, through the one 3D draw (:class:`flowlight.render.drawer.MeshDrawer`: the
renderer's programs, uniforms, volume upload and meshes, the same draw as ``flowlight
render``'s; docs/render.md).

This module owns :class:`SceneDrawer`, the drawer on the window's context (the wall
meshes uploaded once, each object's mesh again when it moves, one draw per frame straight
into the window's framebuffer; ``flowlight render`` draws into its own framebuffer and
reads it back, which a window cannot afford each frame), and :class:`ResidentDisplay`.

The volume comes one of two ways. Read back (``--display readback``, and always on
numpy): ``total_light()`` as an array, uploaded as the renderer's atlas after each
change, the fixed-function walls' colours and the exposure sampled on the host. Resident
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

from flowlight.render import Renderer
from flowlight.render.drawer import DeviceVolume, MeshDrawer
from flowlight.render.probes import VolumeProbes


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
    renderer too."""

    def __init__(self, ctx, walls, renderer: Renderer | None = None):
        super().__init__(renderer or Renderer(ctx), walls)

    def release(self) -> None:
        super().release()
        self.renderer.release()


__all__ = ["DeviceVolume", "ResidentDisplay", "SceneDrawer"]
