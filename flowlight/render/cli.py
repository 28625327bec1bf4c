"""The command line: ``flowlight render SCENE ...`` (:func:`add_arguments`, :func:`run`)
and ``python -m flowlight.render`` (:func:`main`), which also runs the eight-light error
study, ``python -m flowlight.render --ff-errors SCENE ...``
(:func:`flowlight.render.eightlights.ff_errors_command`).

Bad input stops with one line, ``flowlight: error: ...``, and status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from flowlight.arguments import exposure, finite_number, window_size
from flowlight.backends.models import DEFAULT_MODEL, get_model
from flowlight.io.scenefiles import load_scene
from flowlight.light import fixedfunction
from flowlight.light.direct import PointLight
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere
from flowlight.render.compose import MODES, lit_volume, render
from flowlight.render.eightlights import ff_errors_command
from flowlight.solve.simulation import MODELS


def _numbers(count: tuple, what: str):
    """An option's type: ``count`` comma-separated finite numbers."""

    def parse(text: str):
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {what}") from None
        if len(values) not in count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{text!r}: {what}")
        return values

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``flowlight render`` options."""
    parser.add_argument("scene", help="builtin:NAME or a scene file")
    parser.add_argument("--camera", help="orbit camera yaw,pitch,distance[,tx,ty,tz] (degrees, degrees, cells; default 0,12,1.75 x the grid's side)")
    parser.add_argument("--mode", choices=MODES, default="pixel", help="per-pixel lookups, or the fixed-function emulation")
    parser.add_argument("--model", choices=MODELS, default="flow", help="the flow (default) or light propagation volumes (lpv: the irradiance straight from its coefficients)")
    parser.add_argument("--fudge", type=finite_number, default=None, help="the flow's normal-rule fudge factor F (default 1; the lpv model takes none)")
    parser.add_argument("--exposure", type=exposure, default="auto", help="stops, or auto (default)")
    how = parser.add_mutually_exclusive_group()
    how.add_argument("--iterations", type=int, help="run this many iterations")
    how.add_argument("--tolerance", type=finite_number, help="run to this estimated error (default 1e-3)")
    parser.add_argument("--size", type=window_size, default=None, help="WIDTHxHEIGHT pixels (default 512x512; a 2D scene fits inside it, keeping the grid's aspect)")
    parser.add_argument("--sphere", type=_numbers((3, 4), "a sphere is x,y,r (2D) or x,y,z,r (3D)"), action="append", default=[], help="a dynamic sphere x,y[,z],r (repeatable)")
    parser.add_argument("--box", type=_numbers((4, 6), "a box is x0,y0,x1,y1 (2D) or x0,y0,z0,x1,y1,z1 (3D)"), action="append", default=[], help="a dynamic box x0,y0[,z0],x1,y1[,z1] (repeatable)")
    parser.add_argument("--strategy", choices=fixedfunction.STRATEGIES, default="nnls", help="fixed-function light reconstruction (default nnls; the lpv model's lights are always fitted, nnls)")
    parser.add_argument("--lights", type=int, default=fixedfunction.MAX_LIGHTS, help="directional lights per object, 1..8 (default 8)")
    parser.add_argument("--point-light", type=_numbers((4,), "a point light is x,y,z,intensity (cells)"), action="append", default=[],
                        help="light the scene with a white point light x,y,z,intensity (repeatable): its bounce off the walls' albedo flows through the volume, and the image shows direct plus indirect light")
    parser.add_argument("--bounces", action="store_true", help="with --point-light: further bounces (the volume's light cast again by the walls)")
    parser.add_argument("--out", type=Path, default=Path("render.png"), help="image.png (tone mapped) or image.exr (linear); default render.png in the current folder")


def objects_from_args(args) -> list:
    """The ``--sphere`` and ``--box`` options as :class:`~flowlight.model.objects.Sphere`
    and :class:`~flowlight.model.objects.Box` objects."""
    objects = [Sphere(tuple(v[:-1]), v[-1]) for v in args.sphere]
    for v in args.box:
        half = len(v) // 2
        objects.append(Box(tuple(v[:half]), tuple(v[half:])))
    return objects


def run(args) -> int:
    """``flowlight render``: render and write; prints one line."""
    if args.iterations is not None and args.iterations < 0:
        raise FlowlightError(f"iterations: {args.iterations} is negative")
    if args.tolerance is not None and not args.tolerance > 0:
        raise FlowlightError(f"tolerance: {args.tolerance} must be positive")
    model = getattr(args, "model", "flow")
    if get_model(model).coefficients and args.fudge is not None:
        raise FlowlightError("fudge: the lpv model reads the irradiance straight from its coefficients; it takes no fudge factor")
    light = None
    scene = args.scene
    if args.point_light:
        scene = load_scene(args.scene)
        if scene.dims != 3:
            raise FlowlightError("point-light: direct lights light 3D scenes here")
        lights = [PointLight(position=tuple(v[:3]), intensity=float(v[3])) for v in args.point_light]
        light = lit_volume(scene, lights, args.tolerance or 1e-3, further_bounces=args.bounces, model=model)
    result = render(
        scene,
        light,
        mode=args.mode,
        camera=args.camera,
        fudge=1.0 if args.fudge is None else args.fudge,
        exposure=args.exposure,
        size=args.size,
        objects=objects_from_args(args),
        strategy=args.strategy,
        lights_per_object=args.lights,
        iterations=args.iterations,
        tolerance=args.tolerance if args.tolerance is not None else 1e-3,
        out=args.out,
        model=model,
    )
    named = "" if get_model(model) is DEFAULT_MODEL else f"{model} "  # the default model goes unnamed
    print(f"{args.scene}: {named}{result.mode} {result.display.shape[1]}x{result.display.shape[0]}, exposure {result.exposure:+.2f} -> {args.out}")
    return 0


def main(argv=None) -> int:
    """``python -m flowlight.render SCENE ...`` (as ``flowlight render``), or
    ``python -m flowlight.render --ff-errors SCENE [--atlas-dir DIR] [--doc FILE]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if "--ff-errors" in argv:
            parser = argparse.ArgumentParser(prog="python -m flowlight.render --ff-errors")
            parser.add_argument("--ff-errors", dest="scene", required=True, help="builtin:NAME or a scene file")
            parser.add_argument("--atlas-dir", type=Path, help="folder for SCENE-ff-errors-<strategy>.exr")
            parser.add_argument("--png", type=Path, help="a picture of the eight-light max error per cell, per strategy")
            parser.add_argument("--doc", type=Path, help="Markdown file whose ff-errors section is replaced")
            parser.add_argument("--fudge", type=finite_number, default=1.0)
            parser.add_argument("--nnls-stride", type=int, default=2, help="measure nnls at every Nth cell along each axis (default 2)")
            args = parser.parse_args(argv)
            if args.nnls_stride < 1:
                raise FlowlightError(f"nnls-stride: {args.nnls_stride} must be >= 1")
            print(ff_errors_command(args.scene, args.atlas_dir, args.doc, args.fudge, args.nnls_stride, png=args.png))
            return 0
        parser = argparse.ArgumentParser(prog="python -m flowlight.render")
        add_arguments(parser)
        return run(parser.parse_args(argv))
    except FlowlightError as exc:
        print(f"flowlight: error: {exc}", file=sys.stderr)
        return 2
