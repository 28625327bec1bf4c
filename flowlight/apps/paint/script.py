"""The paint demo's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame),
:func:`load_script`, which reads and checks a script before any window opens, and
:class:`PaintScriptPlayer`, which plays it one action per frame through the same calls as
the mouse and keys: the session's strokes and :meth:`~PaintSession.press`, and the
window's own ``cell_at``, ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.apps.paint.session import BOUNDARIES, KERNEL_CHOICES, TOOLS
from flowlight.apps.scripts import (CONTROLS, FILE, SHARED, SWITCH, TEXT, ScriptPlayer, Value, choice, number, numbers,
                                    points, read_actions, whole)
from flowlight.arguments import MAX_EXPOSURE
from flowlight.io.scenefiles import check_intensity
from flowlight.io.tone import TONES
from flowlight.model.errors import FlowlightError

SCRIPT_FORMAT = """\
A script is a JSON list of actions, run one per frame, in order:
  {"stroke": [[x, y], ...], "tool": "wall"|"eraser"|"light", "size": R,
   "occlusion": O, "colour": [r, g, b]}   paint through cell positions (x right, y down)
  {"drag": [[x, y], ...]}                 the same through window pixels (the mouse path)
  {"key": "ctrl+z"}                       a shortcut, as named on screen (lower case)
  {"wait": N}                             let N frames run
  {"set": {"iterations_per_frame": 64, "intensity": 50, ...}}  any control
  {"save": "file.png"}  {"load": "room"|"file.png"}  {"screenshot": "file.png"}
  {"quit": true}
Every value is checked before the window opens: R 0.5 to 32, O and r, g, b 0 to 1,
N at most 1,000,000 frames, points within +-1e6, each control as its keys keep it.
"""

COLOUR = numbers(3, 0.0, 1.0, "[r, g, b]")
OCCLUSION = number(0.0, 1.0)
BRUSH = number(0.5, 32.0)  # the bounds of [ and ]
INTENSITY = Value(f"a number in [0, {float(np.finfo(np.float32).max):g}] (painted lights are held in float32)",
                  lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and check_intensity(v) is not None)
CONTROLS_SCHEMA = {
    "tool": choice(TOOLS), "brush": BRUSH, "occlusion": OCCLUSION, "light_colour": COLOUR,
    "iterations_per_frame": whole(1, 512), "kernel": choice(KERNEL_CHOICES),  # the bounds of Up and Down, the choices of K
    "self_weight": Value("a number in [0, 1)", lambda v: _fraction(v)), "boundary": choice(BOUNDARIES),
    "exposure": number(-MAX_EXPOSURE, MAX_EXPOSURE), "auto_exposure": SWITCH, "tone": choice(TONES), "paused": SWITCH, "compare": SWITCH,
    "intensity": INTENSITY,
}
"""What a ``set`` may set, and what each control must be."""
SCHEMA = {
    **SHARED,
    "stroke": points(), "drag": points("[[x, y], ...] window pixels"), "set": CONTROLS,
    "save": FILE, "load": TEXT, "tool": choice(TOOLS), "size": BRUSH, "occlusion": OCCLUSION, "colour": COLOUR,
}
"""What each action's value must be (:class:`flowlight.apps.scripts.Value`)."""
FIELDS = set(SCHEMA)


def _fraction(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and 0.0 <= v < 1.0


def _control(name: str, value) -> None:
    if name not in CONTROLS_SCHEMA:
        raise FlowlightError(f"no control called {name!r} (controls: {', '.join(sorted(CONTROLS_SCHEMA))})")
    CONTROLS_SCHEMA[name].check(name, value)


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`): every value by
    :data:`SCHEMA` and :data:`CONTROLS_SCHEMA`, before any window opens; the first
    problem is one line naming the file, the action and the value."""
    return read_actions(path, SCHEMA, _control)


class PaintScriptPlayer(ScriptPlayer):
    """Plays a paint script: the shared actions (:class:`flowlight.apps.scripts.ScriptPlayer`)
    and the painting's own (tools, strokes, drags, settings, save and load)."""

    screenshot_name = "paint-screenshot.png"

    def apply(self, action: dict, session, window) -> None:
        """Through ``session`` (a :class:`PaintSession`) and ``window`` (what also has
        ``cell_at``)."""
        s = session.settings
        for field_name in ("tool", "size", "occlusion", "colour"):
            if field_name in action:
                value = action[field_name]
                if field_name == "size":
                    s.brush = float(value)
                elif field_name == "colour":
                    s.light_colour = tuple(float(v) for v in value)
                elif field_name == "tool":
                    s.tool = value  # load_script checked every value
                else:
                    s.occlusion = float(value)
        if "stroke" in action:
            session.stroke([(float(x), float(y)) for x, y in action["stroke"]])
        if "drag" in action:
            for mx, my in action["drag"]:
                cell = window.cell_at(float(mx), float(my))
                if cell is not None:
                    session.stroke_to(*cell)
            session.end_stroke()
        self.press(action, session, window)
        if "set" in action:
            for name, value in action["set"].items():
                if name == "intensity":
                    session.painting.intensity = check_intensity(value)
                    session.painting.version += 1
                elif hasattr(s, name):
                    setattr(s, name, type(getattr(s, name))(value) if not isinstance(getattr(s, name), tuple) else tuple(value))
                    if name in ("kernel", "boundary", "self_weight"):
                        session.rebuild()
                else:
                    raise FlowlightError(f"script: no control called {name!r}")
        if "save" in action:
            session.save(action["save"])
        if "load" in action:
            session.load(action["load"])
