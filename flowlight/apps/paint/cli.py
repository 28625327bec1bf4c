"""The classroom paint demo's command line: ``flowlight paint`` and ``python -m flowlight.apps.paint``.

This module owns the ``paint`` subcommand's options (:func:`add_arguments`, with the
shared value types of :mod:`flowlight.arguments`), their checks before a window opens
(:func:`run`), opening the window with hello_imgui's runner (:func:`run_window`) and the
stand-alone entry point (:func:`main`).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys

from flowlight.apps.paint.model import DEFAULT_INTENSITY
from flowlight.apps.paint.script import SCRIPT_FORMAT, load_script
from flowlight.apps.paint.session import BOUNDARIES, PaintSession, Settings, opening_painting
from flowlight.apps.paint.window import PaintWindow
from flowlight.apps.desktop import run_window as open_window
from flowlight.arguments import number, positive_number, whole_number, window_size
from flowlight.io.scenefiles import check_intensity
from flowlight.model.errors import FlowlightError


def run_window(args) -> int:
    """Open the window on the painting ``args`` name (else the autosave, else room) and
    run it until it quits."""
    painting, restored_from, note = opening_painting(args.scene, args.intensity, args.fresh)

    def make_session(backend, options):
        session = PaintSession(painting, backend, options, Settings(iterations_per_frame=args.iterations, boundary=args.boundary, kernel=args.kernel))
        session.restored_from = restored_from
        if restored_from is not None:
            session.status = f"restored the autosaved painting {restored_from}"
        elif note:
            session.status = note
        return session

    window = PaintWindow(make_session, args)
    return open_window(window, title="paint", size=args.size, font_scale=args.font_scale, fullscreen=args.fullscreen)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``paint`` subcommand's options."""
    p.add_argument("scene", nargs="?", help="room, maze, empty, builtin:NAME or a painted image "
                   "(default: the autosaved painting, else room)")
    p.add_argument("--backend", default="auto", help="auto (gl on the window's context when built, else numpy), gl or numpy")
    p.add_argument("--intensity", type=number, default=None, help=f"lamp intensity (default: the image's, else {DEFAULT_INTENSITY:g})")
    p.add_argument("--iterations", type=whole_number, default=16, help="iterations per frame (default 16)")
    p.add_argument("--kernel", type=int, choices=(4, 8), default=4)
    p.add_argument("--boundary", choices=BOUNDARIES, default="dark")
    p.add_argument("--size", type=functools.partial(window_size, smallest=200), default=(1280, 800),
                   help="window size WIDTHxHEIGHT, at least 200x200 (default 1280x800)")
    p.add_argument("--font-scale", type=positive_number, default=1.6, help="UI scale for the back of the room at 1280x800; "
                   "the text grows and shrinks with the window from there (default 1.6)")
    p.add_argument("--fullscreen", action="store_true", help="start full screen (F11 toggles)")
    p.add_argument("--display", choices=("auto", "readback"), default="auto",
                   help="auto: with the GL backend on the window's context, draw its light textures directly (no read back); "
                   "readback: read the light back every frame and draw that, as the numpy path does")
    p.add_argument("--timing", action="store_true", help="wait for the GPU after each part of a frame, so that --report's "
                   "parts_ms (iterations, display) include their GPU work (a little slower)")
    p.add_argument("--fresh", action="store_true", help="ignore the autosave and start from room")
    p.add_argument("--script", help="play a JSON script of strokes, keys and waits (docs/paint.md)")
    p.add_argument("--frames", type=whole_number, default=0, help="quit after N frames (or when the script ends, if later)")
    p.add_argument("--stay", action="store_true", help="keep the window open when the script ends")
    p.add_argument("--screenshot", help="write the window as PNG when quitting")
    p.add_argument("--report", action="store_true", help="print JSON lines: at the third frame and at exit (frame rate by "
                   "the demo's own frame timer, canvas rectangles, the message shown, the autosave restored)")
    p.add_argument("--state", metavar="FILE", help="write the window's state as JSON to FILE at every frame (frame counter, "
                   "pointer, undo depth, painting checksum, last key), for programs that drive the window")


def run(args) -> int:
    """Run the ``paint`` subcommand."""
    if args.backend not in ("auto", "gl", "numpy"):
        raise FlowlightError(f"backend: {args.backend!r} is not auto, gl or numpy")
    if args.iterations < 1:
        raise FlowlightError(f"iterations: {args.iterations} is not positive")
    if args.intensity is not None:
        args.intensity = check_intensity(args.intensity)  # the one check, as flowlight run's
    if args.script:
        load_script(args.script)  # a bad script fails before a window opens
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise FlowlightError("paint: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight paint")
    return run_window(args)


def main(argv=None) -> int:
    """``python -m flowlight.apps.paint``: the ``paint`` subcommand on its own."""
    parser = argparse.ArgumentParser(prog="flowlight paint", description="The classroom paint demo: paint walls and lights, watch the light flow.",
                                     epilog=SCRIPT_FORMAT, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except FlowlightError as exc:
        print(f"flowlight paint: error: {exc}", file=sys.stderr)
        return 2
