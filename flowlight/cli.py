"""The ``flowlight`` command (also ``python -m flowlight``).

Bad input of any kind ends with one line, ``flowlight: error: ...``, and exit status 2;
no output file is left half-written (every file is written atomically).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .backends import backend_names
from .builtins import BUILTINS
from .config import PRECISIONS
from .errors import FlowlightError

DEFAULT_BACKEND = "numpy"


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def _float(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _exposure(text):
    return text if text == "auto" else _float(text)


def add_flow_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the iteration, shared by the commands that run one."""
    p.add_argument("--backend", default=DEFAULT_BACKEND, choices=backend_names(), help="engine (default %(default)s)")
    p.add_argument("--kernel", type=int, choices=(4, 8, 6, 18, 26), help="neighbourhood: 4 or 8 in 2D, 6, 18 or 26 in 3D (default 4 / 6)")
    p.add_argument("--precision", default="float32", choices=PRECISIONS, help="working precision and storage (default %(default)s)")
    p.add_argument("--boundary", default="dark", help="dark, clamp or sky:R,G,B (default %(default)s)")
    p.add_argument("--self-weight", type=_float, default=0.0, help="centre weight sw in [0, 1) (default 0)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="flowlight", description="Cheap and dirty irradiance volumes: light that flows through a grid.")
    parser.add_argument("--version", action="version", version=f"flowlight {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scene and write its light", description="Run the iteration on a scene.")
    run.add_argument("scene", help="an image path, a scene file (.npz), a folder of slices, or builtin:NAME")
    add_flow_arguments(run)
    stop = run.add_mutually_exclusive_group()
    stop.add_argument("--iterations", type=_positive_int, help="run exactly N iterations")
    stop.add_argument("--tolerance", type=_positive_float, help="run until the estimated error is below TOL (default 1e-3)")
    run.add_argument("--max-iterations", type=_positive_int, default=200_000, help="cap for --tolerance (default %(default)s)")
    run.add_argument("--intensity", type=_float, default=1.0, help="scale of painted lights (default 1)")
    run.add_argument("--channels", type=int, choices=(1, 3), help="force grey (1) or RGB (3)")
    run.add_argument("--out", type=Path, help="write the light: FILE.exr or FILE.npy")
    run.add_argument("--png", type=Path, help="write a tone-mapped preview: FILE.png")
    run.add_argument("--exposure", type=_exposure, default="auto", help="preview exposure in stops, or auto (default)")

    sub.add_parser("scenes", help="list the built-in scenes")

    demo = sub.add_parser("demo", help="run every built-in scene, writing images (make run)")
    demo.add_argument("--out", type=Path, default=Path("out"), help="folder for the images (default %(default)s)")
    demo.add_argument("--backend", default=DEFAULT_BACKEND, choices=backend_names())
    demo.add_argument("--tolerance", type=_positive_float, default=1e-3)

    from . import study

    st = sub.add_parser("study", help="measure the trade: speed against accuracy, written as a report")
    study.add_arguments(st)

    from . import bench, paint, render

    render.add_arguments(sub.add_parser("render", help="draw a scene lit by its light volume, per pixel or fixed-function"))
    b = sub.add_parser("bench", help="measure cells per second against the bandwidth floor")
    bench.add_arguments(b)
    paint.add_arguments(sub.add_parser("paint", help="the classroom demo: paint walls and lights, watch the light flow (docs/paint.md)"))
    return parser


def _progress_bar(total: int, label: str):
    """A tqdm bar on a terminal, nothing otherwise. Returns (callback, close)."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit="it", leave=False, dynamic_ncols=True)

    def update(done, _total):
        bar.update(done - bar.n)

    return update, bar.close


def _run_one(source, args, out: Path | None, png: Path | None) -> str:
    from .images import preview, write_image
    from .sceneio import describe_source, load_scene, save_light
    from .simulation import Simulation

    for path, allowed in ((out, (".exr", ".npy")), (png, (".png",))):
        if path is not None and path.suffix.lower() not in allowed:
            raise FlowlightError(f"{path}: expected a file ending in {' or '.join(allowed)}")
        if path is not None and not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise FlowlightError(f"{path}: folder {path.parent} does not exist")
    scene = load_scene(source, intensity=getattr(args, "intensity", 1.0), channels=getattr(args, "channels", None))
    label = describe_source(source)
    with Simulation(
        scene,
        backend=args.backend,
        kernel=getattr(args, "kernel", None),
        precision=getattr(args, "precision", "float32"),
        boundary=getattr(args, "boundary", "dark"),
        self_weight=getattr(args, "self_weight", 0.0),
    ) as sim:
        iterations = getattr(args, "iterations", None)
        total = iterations if iterations is not None else args.max_iterations
        update, close = _progress_bar(total, label)
        try:
            if iterations is not None:
                result = sim.run(iterations, progress=update)
            else:
                result = sim.run_to(args.tolerance or 1e-3, args.max_iterations, progress=update)
        finally:
            close()
        light = sim.light
    if out is not None:
        save_light(out, light)
    if png is not None:
        write_image(png, preview(light, scene.transmittance, scene.dense_emission(), exposure=getattr(args, "exposure", "auto")))
    return result.summary(label)


def _cmd_run(args) -> int:
    print(_run_one(args.scene, args, args.out, args.png))
    return 0


def _cmd_scenes(args) -> int:
    width = max(map(len, BUILTINS))
    for name, (_, text) in BUILTINS.items():
        print(f"builtin:{name:<{width}}  {text}")
    return 0


def _cmd_demo(args) -> int:
    args.out.mkdir(parents=True, exist_ok=True)
    args.max_iterations = 200_000
    for name in BUILTINS:
        if name == "cornell-bounce":
            continue  # no emitters of its own: it is lit by direct lights (flowlight render --point-light)
        line = _run_one(f"builtin:{name}", args, args.out / f"{name}.exr", args.out / f"{name}.png")
        print(f"{line} -> {args.out / name}.exr, .png")
    return 0


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    from . import bench, paint, render, study

    commands = {"run": _cmd_run, "scenes": _cmd_scenes, "demo": _cmd_demo, "study": study.run, "bench": bench.run, "paint": paint.run, "render": render.run}
    try:
        return commands[args.command](args)
    except FlowlightError as exc:
        print(f"flowlight: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print("flowlight: error: out of memory (the grid is too large for this machine)", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"flowlight: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flowlight: interrupted; no output file was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
