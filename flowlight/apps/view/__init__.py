"""The 3D view (``flowlight view``): a live window onto a dynamic 3D scene, its light
flowing while a point light and a sphere move, drawn per pixel or fixed-function.

The modules, bottom up: ``overlays`` (the slice view, the eight-light arrows and the
error overlay: their keys, measures and drawing), ``session`` (the scene's dynamic
simulation, the light, the sphere, the camera, the settings and every key's action),
``draw`` (the renderer's programs on the window's context), ``offscreen`` (that drawing
on a headless context, without a window), ``script`` (the scripted mode's format,
loader and player), ``window`` (the imgui + moderngl window: drawing and input), ``cli``
(the command line and the runner). docs/view.md says what is there and what is not yet.

May import: the layers below the apps (model, io, backends, solve, light, render,
resources, arguments).
"""

from flowlight.apps.view.cli import add_arguments, main, opening_scene, run, run_window
from flowlight.apps.view.script import SCRIPT_FORMAT, ViewScriptPlayer, load_script
from flowlight.apps.view.session import SHORTCUTS, Settings, ViewSession, shell_lights

__all__ = [
    "SCRIPT_FORMAT", "SHORTCUTS", "ViewScriptPlayer", "Settings", "ViewSession", "add_arguments", "load_script", "main",
    "opening_scene", "run", "run_window", "shell_lights",
]
