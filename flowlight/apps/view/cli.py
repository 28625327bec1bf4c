"""The 3D view's command line: ``flowlight view`` and ``python -m flowlight.apps.view``.

This module owns the ``view`` subcommand's options (:func:`add_arguments`, with the
shared value types of :mod:`flowlight.arguments`), their checks before a window opens
(:func:`run`: the scene is loaded and the script read first), opening the window with
hello_imgui's runner (:func:`run_window`; :func:`start_session`: the scene's saved view
state restored under the options given, unless ``--fresh``) and the stand-alone entry point (:func:`main`).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys

from flowlight.apps.view import saved
from flowlight.apps.view.draw import DISPLAYS
from flowlight.apps.view.script import SCRIPT_FORMAT, load_script
from flowlight.apps.view.session import MODES, WALLS, Settings, ViewSession
from flowlight.apps.view.window import ViewWindow
from flowlight.apps.desktop import run_window as open_window
from flowlight.arguments import positive_number, whole_number, window_size
from flowlight.io.builtins import BUILTINS
from flowlight.io.scenefiles import load_scene
from flowlight.model.config import KERNELS
from flowlight.model.errors import FlowlightError

DEFAULT_SCENE = "builtin:cornell-bounce"


def scene_source(source: str | None) -> str:
    """``source`` as the view loads it: the default scene where there is none, a
    built-in's bare name as ``builtin:NAME``."""
    source = source or DEFAULT_SCENE
    if source in BUILTINS and not os.path.exists(source):
        source = f"builtin:{source}"
    return source


def opening_scene(source: str | None):
    """The scene ``source`` names (:func:`scene_source`), checked to be 3D before any
    window opens."""
    source = scene_source(source)
    scene = load_scene(source)
    if scene.dims != 3:
        raise FlowlightError(f"scene: {source} is {scene.dims}D; flowlight view draws 3D scenes (2D ones: flowlight paint)")
    return scene


OPTIONS = {"mode": "mode", "walls": "walls", "kernel": "kernel", "iterations": "iterations_per_frame"}
"""The options that start a setting: option -> Settings field."""


def starting_settings(args) -> Settings:
    """The settings the command line starts with (the defaults where an option is not
    given): ``--mode fixed-function`` lights the walls with vertex colours too (the
    console's way), unless ``--walls`` is given."""
    given = {field: getattr(args, option) for option, field in OPTIONS.items() if getattr(args, option) is not None}
    if "walls" not in given and given.get("mode") == "fixed-function":
        given["walls"] = "vertex"
    return Settings(**given)


def given_settings(args) -> tuple:
    """The settings the command line gives explicitly: the saved view state leaves
    them as they are (``--mode`` gives the walls too)."""
    given = {field for option, field in OPTIONS.items() if getattr(args, option) is not None}
    return tuple(sorted(given | ({"walls"} if "mode" in given else set())))


def start_session(args, scene, backend, options) -> ViewSession:
    """The window's session on ``scene``: the command line's settings, then (unless
    ``--fresh``) the view state saved at ``args.view_state`` over the settings the
    command line did not give; the one line that says so printed and shown."""
    session = ViewSession(scene, backend, options, starting_settings(args))
    if not args.fresh and args.view_state:
        note = saved.restore_saved(session, args.view_state, keep=given_settings(args))
        if note:
            print(f"flowlight: {note}", file=sys.stderr, flush=True)
            session.status = note
    return session


def run_window(args, scene) -> int:
    """Open the window on ``scene`` and run it until it quits. The view state is saved
    on quit unless ``--fresh``."""
    args.view_state = None if args.fresh else saved.state_path(scene_source(args.scene))
    window = ViewWindow(functools.partial(start_session, args, scene), args)
    return open_window(window, title="view", size=tuple(args.size), font_scale=args.font_scale, fullscreen=args.fullscreen)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``view`` subcommand's options."""
    p.add_argument("scene", nargs="?", help=f"a 3D scene: builtin:NAME (or the bare name), a scene file or a folder of slices (default {DEFAULT_SCENE})")
    p.add_argument("--backend", default="auto", help="auto (gl on the window's context when built, else numpy), gl or numpy")
    p.add_argument("--display", choices=DISPLAYS, default="auto",
                   help="auto: draw straight from the GL backend's textures when it runs on the window's context "
                   "(only sample points read back: the exposure's, the objects' lights); readback: read the light back and upload it each changed frame (the baseline)")
    p.add_argument("--mode", choices=MODES, default=None, help="the objects' lighting to start with (M toggles; default pixel); "
                   "fixed-function also gives the walls vertex colours unless --walls says otherwise. "
                   "--mode, --walls, --kernel and --iterations, where given, win over the saved view state")
    p.add_argument("--walls", choices=WALLS, default=None, help="the walls' lighting to start with (V toggles): pixel, or "
                   "vertex colours (default: vertex with --mode fixed-function, else pixel)")
    p.add_argument("--kernel", type=int, choices=KERNELS[3], default=None, help="the 3D kernel to start with: 6, 18 or 26 "
                   "neighbours (K cycles them; default 6)")
    p.add_argument("--iterations", type=whole_number, default=None, help="iterations per frame to start with (1 to 512; default 8)")
    p.add_argument("--size", type=functools.partial(window_size, smallest=200), default=(1280, 800),
                   help="window size WIDTHxHEIGHT, at least 200x200 (default 1280x800)")
    p.add_argument("--font-scale", type=positive_number, default=1.6, help="UI scale for the back of the room (default 1.6)")
    p.add_argument("--fullscreen", action="store_true", help="start full screen (F11 toggles)")
    p.add_argument("--fresh", action="store_true", help="start from the scene's defaults, not from the view state saved when "
                   "the view last quit on this scene, and do not save it on quit (without --fresh it is saved on quit)")
    p.add_argument("--script", help="play a JSON script of keys, moves and waits (docs/view.md)")
    p.add_argument("--frames", type=whole_number, default=0, help="quit after N frames (or when the script ends, if later)")
    p.add_argument("--stay", action="store_true", help="keep the window open when the script ends")
    p.add_argument("--screenshot", help="write the window as PNG when quitting")
    p.add_argument("--report", action="store_true", help="print JSON lines at the third frame and at exit: frame rate by "
                   "the demo's own frame timer, the light's and the draw's times, the view rectangle, the state")
    p.add_argument("--state", metavar="FILE", help="write the window's state as JSON to FILE at every frame (frame counter, "
                   "mode, light, objects, camera, last key), for programs that drive the window")


def run(args) -> int:
    """Run the ``view`` subcommand."""
    if args.backend not in ("auto", "gl", "numpy"):
        raise FlowlightError(f"backend: {args.backend!r} is not auto, gl or numpy")
    if args.iterations is not None:
        Settings.checked("iterations_per_frame", args.iterations)  # the bounds of the keys, the slider and the saved state
    if args.script:
        load_script(args.script)  # a bad script fails before a window opens
    scene = opening_scene(args.scene)
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise FlowlightError("view: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight view")
    return run_window(args, scene)


def main(argv=None) -> int:
    """``python -m flowlight.apps.view``: the ``view`` subcommand on its own."""
    parser = argparse.ArgumentParser(prog="flowlight view", description="A live window onto a dynamic 3D scene lit by its light volume.",
                                     epilog=SCRIPT_FORMAT, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except FlowlightError as exc:
        print(f"flowlight view: error: {exc}", file=sys.stderr)
        return 2
