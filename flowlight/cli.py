"""The ``flowlight`` command (also ``python -m flowlight``): it parses the command line
and calls the command's own module; it does no work of its own.

Bad input of any kind ends with one line, ``flowlight: error: ...``, and exit status 2;
no output file is left half-written (every file is written atomically).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from flowlight import render, study
from flowlight.apps import bench, paint, view
from flowlight.apps import run as run_commands
from flowlight.apps.command import run_command
from flowlight.arguments import exposure, number, positive_number, whole_number
from flowlight.backends import backend_names
from flowlight.io.scenefiles import DEFAULT_INTENSITY
from flowlight.io.files import one_line
from flowlight.io.tone import DEFAULT_TONE, TONES
from flowlight.model.config import ALL_KERNELS, PRECISIONS, kernel_choices
from flowlight.solve.simulation import MODELS
from flowlight.version import __version__

DEFAULT_BACKEND = "numpy"


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message):
        command = self.prog.partition(" ")[2]  # "flowlight run" -> "run"
        self.exit(2, f"flowlight: error: {command + ': ' if command else ''}{one_line(message)}\n")


def add_flow_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the iteration, shared by the commands that run one."""
    p.add_argument("--backend", default=DEFAULT_BACKEND, choices=backend_names(), help="engine (default %(default)s)")
    p.add_argument("--kernel", type=int, choices=ALL_KERNELS, help=f"neighbourhood: {kernel_choices()} (default 4 / 6)")
    p.add_argument("--precision", default="float32", choices=PRECISIONS, help="working precision and storage (default %(default)s)")
    p.add_argument("--boundary", default="dark", help="dark, clamp or sky:R,G,B (default %(default)s)")
    p.add_argument("--self-weight", type=number, default=0.0, help="centre weight sw in [0, 1) (default 0)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="flowlight", description="Cheap and dirty irradiance volumes: light that flows through a grid.")
    parser.add_argument("--version", action="version", version=f"flowlight {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scene and write its light", description="Run the iteration on a scene.")
    run.add_argument("scene", help="an image path, a scene file (.npz), a folder of slices, or builtin:NAME")
    add_flow_arguments(run)
    run.add_argument("--model", default="flow", choices=MODELS, help="flow (default) or lpv: light propagation volumes (docs/lpv.md)")
    stop = run.add_mutually_exclusive_group()
    stop.add_argument("--iterations", type=whole_number, help="run exactly N iterations")
    stop.add_argument("--tolerance", type=positive_number, help="run until the estimated error is below TOL (default 1e-3)")
    run.add_argument("--max-iterations", type=whole_number, default=200_000, help="cap for --tolerance (default %(default)s)")
    run.add_argument("--intensity", type=number, default=None, help=f"scale of painted lights (default {DEFAULT_INTENSITY:g}, as flowlight paint's; no effect on built-in scenes and scene files)")
    run.add_argument("--channels", type=int, choices=(1, 3), help="force grey (1) or RGB (3)")
    run.add_argument("--out", type=Path, help="write the light: FILE.exr or FILE.npy")
    run.add_argument("--png", type=Path, help="write a tone-mapped preview: FILE.png")
    run.add_argument("--exposure", type=exposure, default="auto", help="preview exposure in stops, or auto (default)")
    run.add_argument("--tone", choices=TONES, default=DEFAULT_TONE, help="the preview's tone curve: log (default: a dim room beside a bright one) or linear (1 - exp(-x))")

    sub.add_parser("scenes", help="list the built-in scenes")

    demo = sub.add_parser("demo", help="run every built-in scene, writing images (make run)")
    demo.add_argument("--out", type=Path, default=Path("out"), help="folder for the images (default %(default)s)")
    demo.add_argument("--backend", default=DEFAULT_BACKEND, choices=backend_names())
    demo.add_argument("--tolerance", type=positive_number, default=1e-3)

    st = sub.add_parser("study", help="measure the trade: speed against accuracy, written as a report")
    study.add_arguments(st)

    render.add_arguments(sub.add_parser("render", help="draw a scene lit by its light volume, per pixel or fixed-function"))
    b = sub.add_parser("bench", help="measure cells per second against the bandwidth floor")
    bench.add_arguments(b)
    paint.add_arguments(sub.add_parser("paint", help="the classroom demo: paint walls and lights, watch the light flow (docs/paint.md)"))
    view.add_arguments(sub.add_parser("view", help="a live 3D window: a light and a sphere move, the light flows (docs/view.md)"))
    return parser


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    commands = {"run": run_commands.run, "scenes": run_commands.scenes, "demo": run_commands.demo, "study": study.run, "bench": bench.run, "paint": paint.run, "render": render.run, "view": view.run}
    return run_command(commands[args.command], args)


if __name__ == "__main__":
    sys.exit(main())
