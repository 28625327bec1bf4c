"""The 3D view (``flowlight view``): a live window onto a dynamic 3D scene, its light
flowing while a point light and the objects (spheres, boxes) move, drawn per pixel or
fixed-function.

The modules, bottom up: ``objects`` (a sphere or box as the view adds, moves, picks and
saves it), ``overlays`` (the slice view, the eight-light arrows and the error overlay on
the selected object: their keys, measures and drawing), ``session`` (the scene's dynamic
simulation, the light, the objects, the camera, the settings and every key's action),
``saved`` (the view state saved on quit and restored at the next start), ``draw`` (the
renderer's programs on the window's context, the resident display), ``offscreen`` (that
drawing on a headless context, without a window), ``script`` (the scripted mode's
format, loader and player), ``window`` (the imgui + moderngl window: drawing and
input), ``cli`` (the command line and the runner). docs/view.md says what is there and
what is not yet.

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
