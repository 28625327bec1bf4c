"""The classroom paint demo's command line: ``flowlight paint`` and ``python -m flowlight.apps.paint``.

This module owns the ``paint`` subcommand's own options (:func:`add_arguments`; the
window options every demo takes are :func:`flowlight.apps.desktop.add_window_arguments`),
their checks before a window opens (:func:`run`, through
:func:`~flowlight.apps.desktop.run_window_command`), opening the window with
hello_imgui's runner (:func:`run_window`) and the stand-alone entry point (:func:`main`).
"""

from __future__ import annotations

import argparse

from flowlight.apps.desktop import add_window_arguments, run_window_command, window_main
from flowlight.apps.desktop import run_window as open_window
from flowlight.apps.paint.engines import choose_engine
from flowlight.apps.paint.model import DEFAULT_INTENSITY
from flowlight.apps.paint.script import SCRIPT_FORMAT, load_script
from flowlight.apps.paint.session import BOUNDARIES, KERNEL_CHOICES, PAINT_MODELS, PaintSession, Settings, opening_painting
from flowlight.apps.paint.window import PaintWindow
from flowlight.arguments import number, whole_number
from flowlight.io.scenefiles import check_intensity
from flowlight.io.tone import DEFAULT_TONE, TONES
from flowlight.model.config import DEFAULT_KERNEL
from flowlight.model.errors import FlowlightError


def run_window(args) -> int:
    """Open the window on the painting ``args`` name (else the autosave, else room) and
    run it until it quits."""
    painting, restored_from, note = opening_painting(args.scene, args.intensity, args.fresh)

    def make_session(backend, options):
        settings = Settings(iterations_per_frame=args.iterations, boundary=args.boundary, kernel=args.kernel, tone=args.tone, model=args.model)
        engine = choose_engine(args.backend, backend, options, painting, settings, resident=args.display != "readback")
        session = PaintSession(painting, engine.backend, engine.options, settings)
        session.engine = engine
        session.restored_from = restored_from
        said = f"restored the autosaved painting {restored_from}" if restored_from is not None else note
        session.status = "; ".join(part for part in (said, engine.line if args.backend == "auto" else "") if part)
        return session

    window = PaintWindow(make_session, args, load_script(args.script) if args.script else [])
    return open_window(window, title="paint", size=args.size, font_scale=args.font_scale, fullscreen=args.fullscreen)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``paint`` subcommand's options."""
    p.add_argument("scene", nargs="?", help="room, maze, empty, builtin:NAME or a painted image "
                   "(default: the autosaved painting, else room)")
    p.add_argument("--intensity", type=number, default=None, help=f"lamp intensity (default: the image's, else {DEFAULT_INTENSITY:g})")
    p.add_argument("--iterations", type=whole_number, default=16, help="iterations per frame (default 16)")
    p.add_argument("--kernel", type=int, choices=KERNEL_CHOICES, default=DEFAULT_KERNEL[2])
    p.add_argument("--boundary", choices=BOUNDARIES, default="dark")
    p.add_argument("--tone", choices=TONES, default=DEFAULT_TONE, help="the tone curve: log (default: a dim room beside a bright one) "
                   "or linear (1 - exp(-x)); T switches")
    p.add_argument("--model", choices=PAINT_MODELS, default="flow", help="the model: flow (default) or lpv (light propagation "
                   "volumes, 2D: face neighbours, no kernel or self weight); P switches")
    p.add_argument("--timing", action="store_true", help="wait for the GPU after each part of a frame, so that --report's "
                   "parts_ms (iterations, display) include their GPU work (a little slower)")
    p.add_argument("--fresh", action="store_true", help="ignore the autosave and start from room")
    add_window_arguments(p, "paint", script="strokes, keys and waits", text=" at 1280x800; the text grows and shrinks with the window from there",
                         report="frame rate by the demo's own frame timer, canvas rectangles, the message shown, the autosave restored",
                         state="frame counter, pointer, undo depth, painting checksum, last key")


def _checked(args):
    """The paint demo's own checks; the window's opening."""
    if args.iterations < 1:
        raise FlowlightError(f"iterations: {args.iterations} is not positive")
    if args.intensity is not None:
        args.intensity = check_intensity(args.intensity)  # the one check, as flowlight run's
    return lambda: run_window(args)


def run(args) -> int:
    """Run the ``paint`` subcommand."""
    return run_window_command(args, "paint", load_script, _checked)


def main(argv=None) -> int:
    """``python -m flowlight.apps.paint``: the ``paint`` subcommand on its own."""
    return window_main(argv, name="paint", description="The classroom paint demo: paint walls and lights, watch the light flow.",
                       epilog=SCRIPT_FORMAT, add_arguments=add_arguments, run=run)
