"""Scripted windows: the JSON scripts that the paint demo and the 3D view play, one
action a frame (``--script``), for tests and for recording a lecture. This module reads
and checks a script, every value by one small declarative schema (:class:`Value`,
:data:`SHARED`, each window's own fields beside), and plays the actions every window shares (``key``,
``wait``, ``screenshot``, ``quit``); each window's own actions are its player's
:meth:`ScriptPlayer.apply`.

May import: :mod:`flowlight.model` (its errors), :mod:`flowlight.io` (the bounded JSON reader).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from flowlight.io.jsonfile import read_json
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


# ------------------------------------------------------------------ the schema
MAX_WAIT = 1_000_000
"""The longest ``wait``, frames (about 4.6 hours at 60 frames a second)."""
MAX_COORDINATE = 1e6
"""The farthest a script's point may be, cells or pixels: further is a slip, and its
square would still be exact in float64."""


@dataclass(frozen=True)
class Value:
    """One field's schema: ``what`` it must be (as an error names it) and ``test``, true
    for a value that is that (a test may raise a :class:`FlowlightError` with its own
    reason instead)."""

    what: str
    test: Callable[[object], bool]

    def check(self, name: str, value) -> None:
        """A :class:`FlowlightError` ``NAME VALUE is not WHAT`` unless ``value`` passes."""
        if not self.test(value):
            raise FlowlightError(f"{name} {_shown(value)} is not {self.what}")


def _shown(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(v, low: float, high: float) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and low <= v <= high


def number(low: float, high: float) -> Value:
    """A finite number in [low, high] (a whole number counts)."""
    return Value(f"a number in [{low:g}, {high:g}]", lambda v: _is_number(v, low, high))


def whole(low: int, high: int, unit: str = "") -> Value:
    """A whole number in [low, high] (not a bool, not 2.0)."""
    return Value(f"a whole number{unit} in [{low:,}, {high:,}]",
                 lambda v: isinstance(v, int) and not isinstance(v, bool) and low <= v <= high)


def numbers(count: int, low: float = -MAX_COORDINATE, high: float = MAX_COORDINATE, names: str = "") -> Value:
    """A list of ``count`` finite numbers in [low, high]."""
    return Value(f"{names or f'{count} numbers'} (numbers) within [{low:g}, {high:g}]",
                 lambda v: isinstance(v, list) and len(v) == count and all(_is_number(x, low, high) for x in v))


def points(names: str = "[[x, y], ...]") -> Value:
    """A non-empty list of [x, y] points within +-:data:`MAX_COORDINATE`."""
    pair = numbers(2)
    return Value(f"{names} (one point or more, each within +-{MAX_COORDINATE:g})",
                 lambda v: isinstance(v, list) and len(v) > 0 and all(pair.test(p) for p in v))


def choice(options) -> Value:
    """One of ``options`` (of the same type: 6 is not "6", true is not 1)."""
    options = tuple(options)
    return Value(f"one of {', '.join(json.dumps(o) for o in options)}",
                 lambda v: any(type(v) is type(o) and v == o for o in options))


def nullable(value: Value) -> Value:
    return Value(f"{value.what} or null", lambda v: v is None or value.test(v))


SWITCH = Value("true or false", lambda v: isinstance(v, bool))
TEXT = Value("a non-empty string", lambda v: isinstance(v, str) and v != "")
FILE = Value("a file name (a non-empty string)", lambda v: isinstance(v, str) and v != "" and "\0" not in v)
CONTROLS = Value("an object of controls", lambda v: isinstance(v, dict))

SHARED = {"key": Value("a shortcut's name (a string)", TEXT.test), "wait": whole(0, MAX_WAIT, " of frames"),
          "screenshot": FILE, "quit": SWITCH}
"""The schema of the actions every window plays (:class:`ScriptPlayer`)."""


def read_actions(path, schema: dict[str, Value], control) -> list[dict]:
    """The actions of the JSON script at ``path`` (read by the one bounded reader,
    :func:`flowlight.io.jsonfile.read_json`), every value checked before any window
    opens: a list of objects, each with fields of ``schema`` only, each value as its
    :class:`Value` says; a ``set`` action's controls each through ``control(name,
    value)``, which raises a :class:`FlowlightError` for a bad one. The first problem is
    one line naming the file, the action and the value."""
    path = Path(path)
    actions = read_json(path)  # bounded: a FIFO, a device, a huge or deep file is one line
    if not isinstance(actions, list) or not all(isinstance(a, dict) for a in actions):
        raise FlowlightError(f"{path}: a script is a JSON list of objects")
    for i, action in enumerate(actions):
        unknown = set(action) - set(schema)
        if unknown:
            raise FlowlightError(f"{path}: action {i} has unknown field(s) {', '.join(sorted(unknown))}")
        try:
            for name, value in action.items():
                schema[name].check(name, value)
            for name, value in action.get("set", {}).items():
                control(name, value)
        except FlowlightError as exc:
            raise FlowlightError(f"{path}: action {i}: {exc}") from None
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
        """The ``key`` field: F12 a screenshot (:attr:`screenshot_name`), anything else
        as the keyboard's key does (``window.act``: the status line cleared as it comes,
        unless the key only changes what is shown)."""
        if "key" not in action:
            return
        key = str(action["key"]).lower()
        if key == "f12":
            window.request_screenshot(Path(self.screenshot_name))
        elif not window.act(key):
            raise FlowlightError(f"script: key {key!r} is not a shortcut")

    def apply(self, action: dict, session, window) -> None:
        """The window's own fields of ``action`` (the key included, where it comes)."""
        raise NotImplementedError
