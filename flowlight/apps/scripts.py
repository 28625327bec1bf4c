"""Scripted windows: the JSON scripts that the paint demo and the 3D view play, one
action a frame (``--script``), for tests and for recording a lecture. This module reads
and checks a script's shape and plays the actions every window shares (``key``,
``wait``, ``screenshot``, ``quit``); each window's own actions are its player's
:meth:`ScriptPlayer.apply`.

May import: :mod:`flowlight.model` (its errors).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

from flowlight.model.errors import FlowlightError


def write_state(path: Path, state: dict) -> str | None:
    """Replace ``path`` by ``state`` as JSON, atomically: a reader sees the last frame's
    state or the one before, never half of one (a window's ``--state`` file). The
    temporary file beside it has a name of its own, made exclusively (never an existing
    file or a link followed), and is removed where the write fails: nothing is left
    behind. Not flushed to the disk: it is a frame's state, written every frame. None,
    or the OS error's words when the write failed."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, part = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".part")
    except OSError as exc:
        return f"{path}: {exc.strerror or exc}"
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(json.dumps(state))
        os.replace(part, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(part)
        return f"{path}: {exc.strerror or exc}"
    return None


def read_actions(path, fields: set[str]) -> list[dict]:
    """The actions of the JSON script at ``path``: a list of objects, each with fields
    from ``fields`` only; anything else is a :class:`FlowlightError` naming the file."""
    path = Path(path)
    try:
        actions = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FlowlightError(f"{path}: not a readable JSON script ({exc})") from None
    if not isinstance(actions, list) or not all(isinstance(a, dict) for a in actions):
        raise FlowlightError(f"{path}: a script is a JSON list of objects")
    for i, action in enumerate(actions):
        unknown = set(action) - fields
        if unknown:
            raise FlowlightError(f"{path}: action {i} has unknown field(s) {', '.join(sorted(unknown))}")
    return actions


class ScriptPlayer:
    """Plays a script's actions, one per frame (a ``wait`` holds it for that many frames).
    A window's player says what its own fields do in :meth:`apply`."""

    screenshot_name = "screenshot.png"
    """Where F12 in a script saves its screenshot."""

    def __init__(self, actions: list[dict]):
        self.actions = list(actions)
        self.wait = 0

    def busy(self) -> bool:
        """Actions or waiting frames are left."""
        return bool(self.actions) or self.wait > 0

    def step(self, session, window) -> None:
        """This frame's action, through ``session`` and ``window`` (what has
        ``request_screenshot`` and ``finish``)."""
        if self.wait > 0:
            self.wait -= 1
            return
        if not self.actions:
            return
        action = self.actions.pop(0)
        self.apply(action, session, window)
        if "wait" in action:
            self.wait = int(action["wait"])
        if "screenshot" in action:
            window.request_screenshot(Path(action["screenshot"]))
        if action.get("quit"):
            window.finish()

    def press(self, action: dict, session, window) -> None:
        """The ``key`` field: F12 a screenshot, F11 full screen or back, as the key
        does, Esc quits, anything else the session's shortcut of that name."""
        if "key" not in action:
            return
        key = str(action["key"]).lower()
        if key == "f12":
            window.request_screenshot(Path(self.screenshot_name))
        elif key == "f11":
            window.toggle_fullscreen()
        elif key == "esc":
            window.finish()
        elif not session.press(key):
            raise FlowlightError(f"script: key {key!r} is not a shortcut")

    def apply(self, action: dict, session, window) -> None:
        """The window's own fields of ``action`` (the key included, where it comes)."""
        raise NotImplementedError
