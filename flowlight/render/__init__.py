"""Drawing a scene lit by its light volume (``flowlight render``): per pixel on the GL
renderer, or the fixed-function emulation; and the eight-light error study.

- :mod:`~flowlight.render.compose`: :func:`render` and :class:`Rendering`, the light
  computed here when none is given (:func:`simulate`, :func:`lit_volume`);
- :mod:`~flowlight.render.renderer`: the GL :class:`Renderer` (programs, uploads, draws);
- :mod:`~flowlight.render.drawer`: the one 3D draw with its meshes kept across frames
  (:class:`~flowlight.render.drawer.MeshDrawer`: ``flowlight render``'s and the view's),
  for the flow's light, a volume on the device or the lpv coefficients;
- :mod:`~flowlight.render.probes`: the renderer's sampler at a few points of a volume
  already on the device (transform feedback: the live view's exposure and fixed-function
  colours without reading the volume back);
- :mod:`~flowlight.render.camera`: the orbit :class:`Camera`;
- :mod:`~flowlight.render.surfaces`: what is drawn, per vertex, and the fixed-function
  mode's host-side colours; :mod:`~flowlight.render.meshes`: meshes from the grid;
- :mod:`~flowlight.render.eightlights`: the eight-light error study;
- :mod:`~flowlight.render.cli`: ``flowlight render`` and ``python -m flowlight.render``.

May import: :mod:`flowlight.model`, :mod:`flowlight.io`, :mod:`flowlight.backends`
(the headless GL context), :mod:`flowlight.solve`, :mod:`flowlight.light`,
:mod:`flowlight.resources`, :mod:`flowlight.arguments` (the command line's value types).
"""

from flowlight.render.camera import Camera
from flowlight.render.cli import add_arguments, main, run
from flowlight.render.compose import MODES, Rendering, lit_volume, render, simulate, write_rendering
from flowlight.render.eightlights import eight_light_errors, ff_errors_command
from flowlight.render.renderer import Renderer, default_renderer
from flowlight.render.surfaces import Surfaces, object_lights, object_surfaces, object_vertex_colours, static_vertex_colours, wall_surfaces

__all__ = [
    "MODES",
    "Camera",
    "Renderer",
    "Rendering",
    "Surfaces",
    "add_arguments",
    "default_renderer",
    "eight_light_errors",
    "ff_errors_command",
    "lit_volume",
    "main",
    "object_lights",
    "object_surfaces",
    "object_vertex_colours",
    "render",
    "run",
    "simulate",
    "static_vertex_colours",
    "wall_surfaces",
    "write_rendering",
]
