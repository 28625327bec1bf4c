"""The 3D view's scripted mode: the script format, its loader and its player.

This module owns :data:`SCRIPT_FORMAT` (a JSON list of actions, one per frame, as the
paint demo's), :func:`load_script`, which reads and checks a script before any window
opens, and :class:`ViewScriptPlayer`, which plays it one action per frame through the same
calls as the keys and the mouse: :meth:`ViewSession.press`, the session's moves and the
window's ``request_screenshot`` and ``finish``.
"""

from __future__ import annotations

from pathlib import Path

from flowlight.apps.scripts import CONTROLS, FILE, SHARED, ScriptPlayer, Value, nullable, numbers, read_actions, whole
from flowlight.apps.view.objects import MAX_OBJECTS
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
           "lag": true, "kernel": 18}}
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
Every value is checked before the window opens: N at most 1,000,000 frames, positions
within +-1e6, each control as Settings.checked takes it.
"""

SETTABLE = {"mode", "fudge", "iterations_per_frame", "paused", "exposure", "auto_exposure", "orbit",
            "walls", "slices", "slice", "arrows", "errors", "lag", "kernel"}  # walls to lag: the overlays


SCHEMA = {
    **SHARED,
    "set": CONTROLS,
    "light": numbers(3, names="[x, y, z]"),
    "object": numbers(3, names="[x, y, z]"),
    "select": Value(f"an object's index (0, 1, ...) or null, at most {MAX_OBJECTS - 1}", nullable(whole(0, MAX_OBJECTS - 1)).test),
    "click": numbers(2, names="[x, y]"),
    "camera": Value('"yaw,pitch,distance[,tx,ty,tz]" (a string)',  # Camera.parse names what is wrong in one
                    lambda v: isinstance(v, str) and Camera.parse(v) is not None),
    "orbit": numbers(2, -3600.0, 3600.0, "[dyaw, dpitch]"),
    "probe": FILE,
}
"""What each action's value must be (:class:`flowlight.apps.scripts.Value`); a ``set``
action's controls as :meth:`Settings.checked` takes them."""
FIELDS = set(SCHEMA)


def _control(name: str, value) -> None:
    if name not in SETTABLE:
        raise FlowlightError(f"sets no such control {name!r} (controls: {', '.join(sorted(SETTABLE))})")
    Settings.checked(name, value)


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`): every action's values by
    :data:`SCHEMA`, the controls a ``set`` sets as :meth:`Settings.checked` takes them;
    the first problem is a :class:`FlowlightError` in one line naming the file, the
    action and the value."""
    return read_actions(path, SCHEMA, _control)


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

