"""The 3D view's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame, as the
paint demo's), :func:`load_script`, which reads and checks a script before any window
opens, and :class:`ScriptPlayer`, which plays it one action per frame through the same
calls as the keys and the mouse: :meth:`ViewSession.press`, the session's moves and the
window's ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

import json
from pathlib import Path

from flowlight.apps.view.session import MODES, Settings
from flowlight.model.errors import FlowlightError
from flowlight.render.camera import Camera

SCRIPT_FORMAT = """\
A script is a JSON list of actions, run one per frame, in order:
  {"key": "m"}                      a shortcut, as named on screen (lower case: "left",
                                    "shift+pageup", "space", "[", ...)
  {"wait": N}                       let N frames run
  {"set": {"mode": "fixed-function", "fudge": 0.8, "iterations_per_frame": 32,
           "paused": true, "exposure": -3, "auto_exposure": false, "orbit": false}}
  {"light": [x, y, z]}              put the point light there (cells)
  {"sphere": [x, y, z]}             put the sphere's centre there
  {"camera": "yaw,pitch,distance[,tx,ty,tz]"}   as flowlight render's --camera
  {"orbit": [dyaw, dpitch]}         turn the camera (degrees), as a mouse drag does
  {"screenshot": "file.png"}  {"quit": true}
"""

FIELDS = {"key", "wait", "set", "light", "sphere", "camera", "orbit", "screenshot", "quit"}
SETTABLE = {"mode", "fudge", "iterations_per_frame", "paused", "exposure", "auto_exposure", "orbit"}


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`)."""
    path = Path(path)
    try:
        actions = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FlowlightError(f"{path}: not a readable JSON script ({exc})") from None
    if not isinstance(actions, list) or not all(isinstance(a, dict) for a in actions):
        raise FlowlightError(f"{path}: a script is a JSON list of objects")
    for i, action in enumerate(actions):
        unknown = set(action) - FIELDS
        if unknown:
            raise FlowlightError(f"{path}: action {i} has unknown field(s) {', '.join(sorted(unknown))}")
        unknown = set(action.get("set", {})) - SETTABLE
        if unknown:
            raise FlowlightError(f"{path}: action {i} sets no such control(s) {', '.join(sorted(unknown))} (controls: {', '.join(sorted(SETTABLE))})")
        if action.get("set", {}).get("mode", MODES[0]) not in MODES:
            raise FlowlightError(f"{path}: action {i}: mode {action['set']['mode']!r} is not one of {', '.join(MODES)}")
        for name in ("light", "sphere"):
            if name in action and not (isinstance(action[name], list) and len(action[name]) == 3):
                raise FlowlightError(f"{path}: action {i}: {name} is not [x, y, z]")
        if "camera" in action:
            Camera.parse(action["camera"])
    return actions


class ScriptPlayer:
    """Plays a script's actions, one per frame (a ``wait`` holds it for that many frames)."""

    def __init__(self, actions: list[dict]):
        self.actions = list(actions)
        self.wait = 0

    def busy(self) -> bool:
        """Actions or waiting frames are left."""
        return bool(self.actions) or self.wait > 0

    def step(self, session, window) -> None:
        """This frame's action, through ``session`` (a :class:`ViewSession`) and
        ``window`` (what has ``request_screenshot`` and ``finish``)."""
        if self.wait > 0:
            self.wait -= 1
            return
        if not self.actions:
            return
        action = self.actions.pop(0)
        if "key" in action:
            key = str(action["key"]).lower()
            if key == "f12":
                window.request_screenshot(Path("view-screenshot.png"))
            elif key == "esc":
                window.finish()
            elif not session.press(key):
                raise FlowlightError(f"script: key {key!r} is not a shortcut")
        if "set" in action:
            defaults = Settings()
            for name, value in action["set"].items():
                setattr(session.settings, name, type(getattr(defaults, name))(value))
            session.refresh()
        if "light" in action:
            session.move_light([float(v) - p for v, p in zip(action["light"], session.light.position)])
        if "sphere" in action:
            session.move_sphere([float(v) - p for v, p in zip(action["sphere"], session.sphere.centre)])
        if "camera" in action:
            session.camera = Camera.parse(action["camera"])
        if "orbit" in action:
            dyaw, dpitch = (float(v) for v in action["orbit"])
            session.orbit_camera(yaw=dyaw, pitch=dpitch)
        if "wait" in action:
            self.wait = int(action["wait"])
        if "screenshot" in action:
            window.request_screenshot(Path(action["screenshot"]))
        if action.get("quit"):
            window.finish()
