"""The classroom paint demo (``flowlight paint``): paint walls and lights, watch the light flow.

The modules, bottom up: ``model`` (the painting: cells, strokes, undo/redo, legend
colours), ``session`` (the simulation, settings, steady state, autosave and restore),
``script`` (the scripted mode's format, loader and player), ``window`` (the imgui +
moderngl window: drawing and input), ``cli`` (the command line and the runner).

May import: the layers below the apps (model, io, backends, solve, resources, arguments).
"""

from flowlight.apps.paint.cli import add_arguments, main, run, run_window
from flowlight.apps.paint.model import Painting, lamp_colour, read_intensity, starting_painting
from flowlight.apps.paint.script import SCRIPT_FORMAT, PaintScriptPlayer, load_script
from flowlight.apps.paint.session import PaintSession, Settings, autosave_path, opening_painting
from flowlight.apps.paint.window import PaintWindow

__all__ = [
    "Painting", "PaintSession", "PaintWindow", "SCRIPT_FORMAT", "PaintScriptPlayer", "Settings", "add_arguments",
    "autosave_path", "lamp_colour", "load_script", "main", "opening_painting", "read_intensity", "run",
    "run_window", "starting_painting",
]
