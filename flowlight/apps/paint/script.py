"""The paint demo's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame),
:func:`load_script`, which reads and checks a script before any window opens, and
:class:`PaintScriptPlayer`, which plays it one action per frame through the same calls as
the mouse and keys: the session's strokes and :meth:`~PaintSession.press`, and the
window's own ``cell_at``, ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

from flowlight.apps.scripts import ScriptPlayer, read_actions
from flowlight.apps.paint.session import TOOLS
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
"""

FIELDS = {"stroke", "drag", "key", "wait", "set", "save", "load", "screenshot", "quit", "tool", "size", "occlusion", "colour"}


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`)."""
    return read_actions(path, FIELDS)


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
                    if value not in TOOLS:
                        raise FlowlightError(f"script: tool {value!r} is not one of {', '.join(TOOLS)}")
                    s.tool = value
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
                    session.painting.intensity = float(value)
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
