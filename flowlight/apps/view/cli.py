"""The 3D view's command line: ``flowlight view`` and ``python -m flowlight.apps.view``.

This module owns the ``view`` subcommand's own options (:func:`add_arguments`; the
window options every demo takes are :func:`flowlight.apps.desktop.add_window_arguments`),
their checks before a window opens (:func:`run`, through
:func:`~flowlight.apps.desktop.run_window_command`: the script read and the scene loaded first), opening the window with
hello_imgui's runner (:func:`run_window`; :func:`start_session`: the scene's saved view
state restored under the options given, unless ``--fresh``) and the stand-alone entry point (:func:`main`).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys

from flowlight.apps.desktop import add_speed_arguments, add_window_arguments, run_window_command, window_main
from flowlight.apps.desktop import run_window as open_window
from flowlight.apps.run import check_grid_fits
from flowlight.apps.view import saved
from flowlight.apps.view.cascades import check as check_cascades
from flowlight.apps.view.engines import choose_engine
from flowlight.apps.view.models import SCHEMES, VIEW_MODELS
from flowlight.apps.view.script import SCRIPT_FORMAT, load_script
from flowlight.apps.view.session import MODES, WALLS, Settings, ViewSession
from flowlight.apps.view.window import ViewWindow
from flowlight.arguments import whole_number
from flowlight.backends.models import get_model
from flowlight.io.builtins import BUILTINS
from flowlight.io.scenefiles import load_scene
from flowlight.io.tone import TONES
from flowlight.model.config import DEFAULT_KERNEL, KERNELS
from flowlight.model.errors import FlowlightError

DEFAULT_SCENE = "builtin:cornell-bounce"


def scene_source(source: str | None) -> str:
    """``source`` as the view loads it: the default scene where there is none, a
    built-in's bare name as ``builtin:NAME``."""
    source = source or DEFAULT_SCENE
    if source in BUILTINS and not os.path.exists(source):
        source = f"builtin:{source}"
    return source


def opening_scene(source: str | None, args=None):
    """The scene ``source`` names (:func:`scene_source`), checked to be 3D before any
    window opens; a grid too large for memory (or ``FLOWLIGHT_MEMORY_LIMIT``) is refused
    from its headers before it is loaded, by ``flowlight run``'s own check
    (:func:`flowlight.apps.run.check_grid_fits`, with ``args``' kernel where given)."""
    source = scene_source(source)
    check_grid_fits(source, args)
    scene = load_scene(source)
    if scene.dims != 3:
        raise FlowlightError(f"scene: {source} is {scene.dims}D; flowlight view draws 3D scenes (2D ones: flowlight paint)")
    return scene


OPTIONS = {"mode": "mode", "walls": "walls", "kernel": "kernel", "iterations": "iterations_per_frame", "tone": "tone",
           "model": "model", "scheme": "scheme", "cascades": "cascades"}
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
    command line did not give; the one line that says so printed and shown. The engine
    is ``--backend``'s, or under ``auto`` the faster by a trial of the view's frame
    (:mod:`flowlight.apps.view.engines`: :attr:`ViewSession.engine`, said on the status line)."""
    settings = starting_settings(args)
    engine = choose_engine(args.backend, backend, options, scene, settings, resident=args.display != "readback")
    session = ViewSession(scene, engine.backend, engine.options, settings)
    session.engine = engine
    note = saved.restore_saved(session, args.view_state, keep=given_settings(args)) if not args.fresh and args.view_state else ""
    if note:
        print(f"flowlight: {note}", file=sys.stderr, flush=True)
    session.status = "; ".join(part for part in (note, engine.line if args.backend == "auto" else "") if part)
    return session


def run_window(args, scene) -> int:
    """Open the window on ``scene`` and run it until it quits. The view state is saved
    on quit unless ``--fresh``."""
    args.view_state = None if args.fresh else saved.state_path(scene_source(args.scene))
    window = ViewWindow(functools.partial(start_session, args, scene), args, load_script(args.script) if args.script else [])
    return open_window(window, title="view", size=tuple(args.size), font_scale=args.font_scale, fullscreen=args.fullscreen)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``view`` subcommand's options."""
    p.add_argument("scene", nargs="?", help=f"a 3D scene: builtin:NAME (or the bare name), a scene file or a folder of slices (default {DEFAULT_SCENE})")
    p.add_argument("--mode", choices=MODES, default=None, help="the objects' lighting to start with (M toggles; default pixel); "
                   "fixed-function also gives the walls vertex colours unless --walls says otherwise. "
                   "--mode, --walls, --kernel and --iterations, where given, win over the saved view state")
    p.add_argument("--walls", choices=WALLS, default=None, help="the walls' lighting to start with (V toggles): pixel, or "
                   "vertex colours (default: vertex with --mode fixed-function, else pixel)")
    p.add_argument("--kernel", type=int, choices=KERNELS[3], default=None, help="the 3D kernel to start with: "
                   + ", ".join(map(str, KERNELS[3])) + f" neighbours (K cycles them; default {DEFAULT_KERNEL[3]})")
    p.add_argument("--iterations", type=whole_number, default=None, help="iterations per frame to start with (1 to 512; default 8)")
    p.add_argument("--tone", choices=TONES, default=None, help="the tone curve: log (default: a dim room beside a bright one) "
                   "or linear (1 - exp(-x)); T switches")
    p.add_argument("--model", choices=VIEW_MODELS, default=None, help="the model to compute: flow (default) or lpv (light "
                   "propagation volumes, drawn from its coefficients, no fudge factor); P switches, from dark")
    p.add_argument("--scheme", choices=SCHEMES, default=None, help="the lpv's frames: carry (default: the volume carried "
                   "across frames) or accumulate (each frame from its own injection, the lpv's operating point); the flow carries")
    p.add_argument("--cascades", type=whole_number, default=None, metavar="L", help="compute the light with L nested "
                   "grids (cascades, 1 to 8, each twice as coarse) around the scene's centre, the flow only; X outlines their "
                   "boxes (default: one grid)")
    p.add_argument("--fresh", action="store_true", help="start from the scene's defaults, not from the view state saved when "
                   "the view last quit on this scene, and do not save it on quit (without --fresh it is saved on quit)")
    add_speed_arguments(p)
    add_window_arguments(p, "view", script="keys, moves and waits", state="frame counter, mode, light, objects, camera, last key",
                         report="frame rate by the demo's own frame timer, the light's and the draw's times, the view rectangle, the state")


def _checked(args):
    """The view's own checks (the iterations' bounds, the scene loaded and 3D); the window's opening."""
    model = get_model(args.model or "flow")
    if args.scheme is not None and args.scheme not in model.frame_schemes:
        raise FlowlightError(f"scheme: the {model.name} model's frames take {', '.join(model.frame_schemes)}, not {args.scheme} (--model lpv takes it)")
    if args.cascades is not None:
        check_cascades(Settings(cascades=Settings.checked("cascades", args.cascades), model=args.model or "flow"))
    if args.iterations is not None:
        Settings.checked("iterations_per_frame", args.iterations)  # the bounds of the keys, the slider and the saved state
    scene = opening_scene(args.scene, args)
    return lambda: run_window(args, scene)


def run(args) -> int:
    """Run the ``view`` subcommand."""
    return run_window_command(args, "view", load_script, _checked)


def main(argv=None) -> int:
    """``python -m flowlight.apps.view``: the ``view`` subcommand on its own."""
    return window_main(argv, name="view", description="A live window onto a dynamic 3D scene lit by its light volume.",
                       epilog=SCRIPT_FORMAT, add_arguments=add_arguments, run=run)
