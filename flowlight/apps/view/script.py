"""The 3D view's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame, as the
paint demo's), :func:`load_script`, which reads and checks a script before any window
opens, and :class:`ViewScriptPlayer`, which plays it one action per frame through the same
calls as the keys and the mouse: :meth:`ViewSession.press`, the session's moves and the
window's ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

from pathlib import Path

from flowlight.apps.scripts import ScriptPlayer, read_actions
from flowlight.apps.view.session import MODES, WALLS, Settings
from flowlight.model.config import KERNELS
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


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`)."""
    path = Path(path)
    actions = read_actions(path, FIELDS)
    for i, action in enumerate(actions):
        unknown = set(action.get("set", {})) - SETTABLE
        if unknown:
            raise FlowlightError(f"{path}: action {i} sets no such control(s) {', '.join(sorted(unknown))} (controls: {', '.join(sorted(SETTABLE))})")
        if action.get("set", {}).get("mode", MODES[0]) not in MODES:
            raise FlowlightError(f"{path}: action {i}: mode {action['set']['mode']!r} is not one of {', '.join(MODES)}")
        if action.get("set", {}).get("walls", WALLS[0]) not in WALLS:
            raise FlowlightError(f"{path}: action {i}: walls {action['set']['walls']!r} is not one of {', '.join(WALLS)}")
        if action.get("set", {}).get("kernel", KERNELS[3][0]) not in KERNELS[3]:
            raise FlowlightError(f"{path}: action {i}: kernel {action['set']['kernel']!r} is not one of {', '.join(map(str, KERNELS[3]))}")
        for name in ("light", "object"):
            if name in action and not (isinstance(action[name], list) and len(action[name]) == 3):
                raise FlowlightError(f"{path}: action {i}: {name} is not [x, y, z]")
        if "click" in action and not (isinstance(action["click"], list) and len(action["click"]) == 2):
            raise FlowlightError(f"{path}: action {i}: click is not [x, y]")
        if "select" in action and not (action["select"] is None or (isinstance(action["select"], int) and action["select"] >= 0)):
            raise FlowlightError(f"{path}: action {i}: select is not an object's index (0, 1, ...) or null")
        if "camera" in action:
            Camera.parse(action["camera"])
    return actions


class ViewScriptPlayer(ScriptPlayer):
    """Plays a view script: the shared actions (:class:`flowlight.apps.scripts.ScriptPlayer`)
    and the view's own (controls, the light, the objects, the camera)."""

    screenshot_name = "view-screenshot.png"

    def press(self, action: dict, session, window) -> None:
        """The shared keys, and F11: full screen or back, as the key does."""
        if str(action.get("key", "")).lower() == "f11":
            window.toggle_fullscreen()
        else:
            super().press(action, session, window)

    def apply(self, action: dict, session, window) -> None:
        """Through ``session`` (a :class:`ViewSession`)."""
        self.press(action, session, window)
        if "set" in action:
            defaults = Settings()
            for name, value in action["set"].items():
                if name == "kernel":  # a new simulation, as K makes
                    if value != session.settings.kernel:
                        session.set_kernel(int(value))
                    continue
                setattr(session.settings, name, type(getattr(defaults, name))(value))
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

