"""The classroom paint demo (``flowlight paint``): paint walls and lights, watch the light flow.

May import: the layers below the apps (model, io, backends, solve, resources).
"""

from flowlight.apps.paint.window import Painting, PaintSession, PaintWindow, Settings, add_arguments, load_script, main, run

__all__ = ["Painting", "PaintSession", "PaintWindow", "Settings", "add_arguments", "load_script", "main", "run"]
