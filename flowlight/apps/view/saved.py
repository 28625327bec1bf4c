"""The 3D view's saved state: what a class left on screen, back at the next start.

This module owns the view state file of a scene (:func:`state_path`: one JSON file per
scene under the user's config folder), what it holds (:func:`view_state`: the camera,
the light, the objects and the selection, and the settings mode, walls, fudge, iterations
per frame, kernel and exposure), writing it atomically on quit (:func:`save`, through
:mod:`flowlight.io.files`) and putting it back into a session at the start
(:func:`restore`, :func:`restore_saved`). A file that cannot be read, is not the
format, or was saved for another grid is reported in one line and ignored: never fatal.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from pathlib import Path

from flowlight.apps.view import objects as view_objects
from flowlight.apps.view.session import Settings
from flowlight.io.files import atomic_path
from flowlight.io.jsonfile import JsonFileError, read_json
from flowlight.model.errors import FlowlightError
from flowlight.render.camera import Camera

STATE_ENV = "FLOWLIGHT_STATE_DIR"
"""Where set, the view states live in its ``view/`` folder (as the paint demo's
autosave lives there): for tests and for a class's own machine."""
FORMAT = "flowlight-view-state"
VERSION = 1
CAMERA_REACH = 64.0
"""The farthest a saved camera may be (distance, target), in grid sides; the view zooms to 8."""
MAX_STATE_BYTES = 2**20
"""The largest view state read (one camera, one light, eight objects: about 2 KB)."""


def state_folder() -> Path:
    """``$FLOWLIGHT_STATE_DIR/view``, else ``$XDG_CONFIG_HOME/flowlight/view``, else
    ``~/.config/flowlight/view``."""
    if os.environ.get(STATE_ENV):
        return Path(os.environ[STATE_ENV]) / "view"
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "flowlight" / "view"


def scene_key(source: str) -> str:
    """The file name (without ``.json``) of a scene's view state: ``builtin-NAME`` for a
    built-in; for a file or folder its name and a hash of its absolute path, so that two
    scenes called alike in different folders keep their own states."""
    if source.startswith("builtin:"):
        return "builtin-" + re.sub(r"[^A-Za-z0-9_.-]", "_", source[len("builtin:"):])
    path = Path(source).expanduser().resolve()
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", path.name)[:60] or "scene"
    return f"{stem}-{hashlib.sha1(str(path).encode('utf-8')).hexdigest()[:10]}"


def state_path(source: str) -> Path:
    """Where the view state of the scene ``source`` is kept."""
    return state_folder() / f"{scene_key(source)}.json"


def view_state(session) -> dict:
    """What is saved of ``session`` (a :class:`~flowlight.apps.view.session.ViewSession`),
    as plain data."""
    s, c = session.settings, session.camera
    return {
        "format": FORMAT,
        "version": VERSION,
        "cells": list(session.scene.shape),
        "camera": c.as_data(),
        "light": [float(v) for v in session.light.position],
        "objects": [view_objects.as_data(o) for o in session.objects],
        "selected": session.selected,
        "settings": {"mode": s.mode, "walls": s.walls, "fudge": s.fudge, "iterations_per_frame": s.iterations_per_frame,
                     "kernel": s.kernel, "exposure": s.exposure, "auto_exposure": s.auto_exposure},
    }


def save(session, path) -> None:
    """Write ``session``'s :func:`view_state` to ``path`` atomically (the folder made
    if need be); a failure is a :class:`FlowlightError` naming ``path``."""
    path = Path(path)
    text = json.dumps(view_state(session), indent=1)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FlowlightError(f"{path.parent}: {exc.strerror or exc}") from None
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
        if tmp.read_text(encoding="utf-8") != text:
            raise FlowlightError(f"{path}: what was written does not read back")


def _number(value, name: str, low: float = -math.inf, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not low <= value <= high:
        raise FlowlightError(f"{name} {value!r} is not a number in [{low:g}, {high:g}]")
    return float(value)


def _inside(obj, grid):
    """``obj`` where the view could have left it: its centre inside the grid, and no
    larger than the grid (a sphere's radius of 1e300, a box of +-1e300 are refused)."""
    centre, half = view_objects.centre(obj), view_objects.half_size(obj)
    for axis, (c, h, n) in enumerate(zip(centre, half, grid)):
        if not (0.0 <= c <= n and h <= max(grid)):
            raise FlowlightError(f"object {view_objects.as_data(obj)} does not lie in the grid of {grid[0]:g} x {grid[1]:g} x {grid[2]:g} "
                                 f"cells (x, y, z) on axis {'xyz'[axis]}")
    return obj


def _in_reach(camera: Camera, grid) -> Camera:
    """``camera`` where the view's controls could have put it: a yaw of a turn or two,
    a distance and a target within :data:`CAMERA_REACH` grid sides (so no matrix of the
    draw overflows)."""
    reach = CAMERA_REACH * max(grid)
    _number(camera.yaw, "camera yaw", -720.0, 720.0)
    if camera.distance is not None:
        _number(camera.distance, "camera distance", 0.0, reach)
    for v in camera.target or ():
        _number(v, "camera target", -reach, reach)
    return camera


def restore(session, data, keep=()) -> None:
    """Put the saved ``data`` (:func:`view_state`'s) into ``session``: everything is
    checked first, so a bad file changes nothing; a :class:`FlowlightError` says what
    is wrong. The settings named in ``keep`` (the command line's) stay as they are."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise FlowlightError("not a flowlight view state")
    if data.get("version") != VERSION:
        raise FlowlightError(f"version {data.get('version')!r} is not {VERSION}")
    if data.get("cells") != list(session.scene.shape):
        raise FlowlightError(f"saved for a grid of {data.get('cells')} cells, the scene has {list(session.scene.shape)}")
    grid = [float(n) for n in session.scene.shape[::-1]]  # x, y, z
    camera = _in_reach(Camera.from_data(data.get("camera")), grid)
    light = data.get("light")
    if not (isinstance(light, list) and len(light) == 3):
        raise FlowlightError("light is not [x, y, z]")
    light = [_number(v, "light position", 0.0, n) for v, n in zip(light, grid)]  # the view keeps it inside the grid
    saved_objects = data.get("objects")
    if not isinstance(saved_objects, list) or len(saved_objects) > view_objects.MAX_OBJECTS:
        raise FlowlightError(f"objects is not a list of at most {view_objects.MAX_OBJECTS}")
    objects = [_inside(view_objects.from_data(o), grid) for o in saved_objects]
    objects = [view_objects.moved(o, view_objects.centre(o), session.scene.shape) for o in objects]
    selected = data.get("selected")
    if selected is not None and not (isinstance(selected, int) and not isinstance(selected, bool) and 0 <= selected < len(objects)):
        raise FlowlightError(f"selected {selected!r} is no object's index")
    settings = data.get("settings")
    if not isinstance(settings, dict):
        raise FlowlightError("settings is not a JSON object")
    # each setting as the controls take it (Settings.checked: the same bounds as the command line, keys and scripts)
    mode = Settings.checked("mode", settings.get("mode"))
    # walls: saved since the overlays; an older file's fixed-function mode lit the walls with vertex colours too
    walls = Settings.checked("walls", settings.get("walls", "vertex" if mode == "fixed-function" else "pixel"))
    fudge = Settings.checked("fudge", settings.get("fudge"))
    iterations = Settings.checked("iterations_per_frame", settings.get("iterations_per_frame"))
    # kernel: saved since K; an older file keeps the kernel the view started with
    kernel = Settings.checked("kernel", settings.get("kernel", session.settings.kernel))
    exposure = Settings.checked("exposure", settings.get("exposure"))
    auto = Settings.checked("auto_exposure", settings.get("auto_exposure"))
    # all checked: apply (a new kernel first: it rebuilds the simulation, with the old light and objects)
    if kernel != session.settings.kernel and "kernel" not in keep:
        session.set_kernel(kernel)
    s = session.settings
    for name, value in (("mode", mode), ("walls", walls), ("fudge", fudge), ("iterations_per_frame", iterations),
                        ("exposure", exposure), ("auto_exposure", auto)):
        if name not in keep:
            setattr(s, name, value)
    session.camera = camera
    session.move_light([v - p for v, p in zip(light, session.light.position)])
    session.set_objects(objects, selected if objects else None)
    session.refresh()


def restore_saved(session, path, keep=()) -> str:
    """Restore ``session`` from the view state at ``path`` when there is one (the
    settings named in ``keep`` left as they are: :func:`restore`); returns
    the one line to tell the user ("" when there was no file): that it was restored,
    or why it was ignored."""
    path = Path(path)
    if not os.path.lexists(path):
        return ""
    try:
        try:
            data = read_json(path, limit=MAX_STATE_BYTES)
        except JsonFileError as exc:  # a FIFO, a device, too large, too deep, not JSON: named without the path again
            raise FlowlightError(exc.reason) from None
        restore(session, data, keep)
    except FlowlightError as exc:
        return f"view state {path} ignored: {' '.join(str(exc).split())}"
    return f"view state restored from {path} (--fresh starts without it)"


__all__ = ["STATE_ENV", "restore", "restore_saved", "save", "scene_key", "state_folder", "state_path", "view_state"]
