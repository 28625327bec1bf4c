"""The 3D view's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame, as the
paint demo's), :func:`load_script`, which reads and checks a script before any window
opens, and :class:`ViewScriptPlayer`, which plays it one action per frame through the same
calls as the keys and the mouse: :meth:`ViewSession.press`, the session's moves and the
window's ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from flowlight.apps.scripts import ScriptPlayer, read_actions
from flowlight.apps.view.session import Settings
from flowlight.model.errors import FlowlightError
from flowlight.render.camera import Camera

SCRIPT_FORMAT = """\
A script is a JSON list of actions, run one per frame, in order:
  {"key": "m"}                      a shortcut, as named on screen (lower case: "left",
                                    "shift+pageup", "space", "[", "tab", "delete",
                                    "f11", ...)
  {"wait": N}                       let N frames run
  {"set": {"mode": "fixed-function", "fudge": 0.8, "iterations_per_frame": 32,
           "paused": true, "exposure": -3, "auto_exposure": false, "orbit": false,
           "walls": "vertex", "slices": true, "slice": 3, "arrows": true, "errors": true,
           "kernel": 18}}
  {"light": [x, y, z]}              put the point light there (cells)
  {"object": [x, y, z]}             put the selected object's centre there
  {"select": N}                     select object N (0 the first; null: none)
  {"click": [x, y]}                 a left click at window pixel (x, y from the top
                                    left): selects the object under it, as the mouse does
  {"camera": "yaw,pitch,distance[,tx,ty,tz]"}   as flowlight render's --camera
  {"orbit": [dyaw, dpitch]}         turn the camera (degrees), as a mouse drag does
  {"probe": "file.npz"}             what the selected object was last drawn with,
                                    fixed-function: its vertex colours read back, the
                                    light set, the volume
  {"screenshot": "file.png"}  {"quit": true}
"""

FIELDS = {"key", "wait", "set", "light", "object", "select", "click", "camera", "orbit", "probe", "screenshot", "quit"}
SETTABLE = {"mode", "fudge", "iterations_per_frame", "paused", "exposure", "auto_exposure", "orbit",
            "walls", "slices", "slice", "arrows", "errors", "kernel"}  # walls to errors: the overlays


def _numbers(value, count: int) -> bool:
    return isinstance(value, list) and len(value) == count and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)


def _whole(value, low: int = 0) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= low


# what each action's value must be: (check, what it is), as the error names it
CHECKS = {
    "key": (lambda v: isinstance(v, str) and v != "", "a shortcut's name (a string)"),
    "wait": (_whole, "a whole number of frames (0, 1, ...)"),
    "set": (lambda v: isinstance(v, dict), "an object of controls"),
    "light": (lambda v: _numbers(v, 3), "[x, y, z] (numbers)"),
    "object": (lambda v: _numbers(v, 3), "[x, y, z] (numbers)"),
    "select": (lambda v: v is None or _whole(v), "an object's index (0, 1, ...) or null"),
    "click": (lambda v: _numbers(v, 2), "[x, y] (numbers)"),
    "camera": (lambda v: isinstance(v, str), '"yaw,pitch,distance[,tx,ty,tz]" (a string)'),
    "orbit": (lambda v: _numbers(v, 2), "[dyaw, dpitch] (numbers)"),
    "probe": (lambda v: isinstance(v, str) and v != "", "a file name"),
    "screenshot": (lambda v: isinstance(v, str) and v != "", "a file name"),
    "quit": (lambda v: isinstance(v, bool), "true or false"),
}


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`): every action's values, the
    controls a ``set`` sets as :meth:`Settings.checked` takes them; the first problem
    is a :class:`FlowlightError` in one line naming the file, the action and the value."""
    path = Path(path)
    actions = read_actions(path, FIELDS)
    for i, action in enumerate(actions):
        for name, value in action.items():
            check, what = CHECKS[name]
            if not check(value):
                raise FlowlightError(f"{path}: action {i}: {name} {json.dumps(value)} is not {what}")
        unknown = set(action.get("set", {})) - SETTABLE
        if unknown:
            raise FlowlightError(f"{path}: action {i} sets no such control(s) {', '.join(sorted(unknown))} (controls: {', '.join(sorted(SETTABLE))})")
        for name, value in action.get("set", {}).items():
            try:
                Settings.checked(name, value)
            except FlowlightError as exc:
                raise FlowlightError(f"{path}: action {i}: {exc}") from None
        if "camera" in action:
            try:
                Camera.parse(action["camera"])
            except FlowlightError as exc:
                raise FlowlightError(f"{path}: action {i}: {exc}") from None
    return actions


class ViewScriptPlayer(ScriptPlayer):
    """Plays a view script: the shared actions (:class:`flowlight.apps.scripts.ScriptPlayer`)
    and the view's own (controls, the light, the objects, the camera)."""

    screenshot_name = "view-screenshot.png"

    def apply(self, action: dict, session, window) -> None:
        """Through ``session`` (a :class:`ViewSession`)."""
        self.press(action, session, window)
        if "set" in action:
            for name, value in action["set"].items():
                value = Settings.checked(name, value)  # load_script checked it already
                if name == "kernel":  # a new simulation, as K makes
                    if value != session.settings.kernel:
                        session.set_kernel(value)
                    continue
                setattr(session.settings, name, value)
            session.refresh()
        if "light" in action:
            session.move_light([float(v) - p for v, p in zip(action["light"], session.light.position)])
        if "select" in action:
            session.select(action["select"])
        if "object" in action:
            if not session.place_object([float(v) for v in action["object"]]):
                raise FlowlightError("script: object: no object is selected")
        if "click" in action:
            window.click([float(v) for v in action["click"]])
        if "camera" in action:
            session.camera = Camera.parse(action["camera"])
        if "orbit" in action:
            dyaw, dpitch = (float(v) for v in action["orbit"])
            session.orbit_camera(yaw=dyaw, pitch=dpitch)
        if "probe" in action:
            window.write_probe(Path(action["probe"]))

