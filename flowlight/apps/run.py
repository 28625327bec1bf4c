"""The commands that run a scene: ``flowlight run``, ``flowlight demo`` (``make run``) and
``flowlight scenes``. The command line (:mod:`flowlight.cli`) parses; this runs.

May import: the layers below the apps.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from flowlight.apps.progress import IterationProgress, ToleranceProgress
from flowlight.io.builtins import BUILTINS
from flowlight.io.files import all_or_nothing
from flowlight.io.images import preview, write_image
from flowlight.io.scenefiles import (
    DEFAULT_INTENSITY,
    LOAD_BYTES_PER_CELL,
    check_intensity,
    describe_source,
    load_scene,
    save_light,
    scene_header,
)
from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError
from flowlight.model.limits import check_fits, simulation_bytes
from flowlight.solve.simulation import Simulation


NO_LIGHT = "this scene has no light (no emitter, or intensity 0): its light is 0 everywhere"


def warn(message: str) -> None:
    """One line on stderr: ``flowlight: warning: ...``."""
    print(f"flowlight: warning: {message}", file=sys.stderr, flush=True)


def _painted(source) -> bool:
    """Whether a scene source is painted (an image or slices), where --intensity applies."""
    text = str(source)
    return not text.startswith("builtin:") and Path(text).suffix.lower() != ".npz"


def _run_with_progress(sim: Simulation, label: str, iterations: int | None, tolerance: float | None, total: int):
    """``sim.run(iterations)`` or ``sim.run_to(tolerance, total)``, with its progress on
    stderr where that is a terminal (:mod:`flowlight.apps.progress`)."""
    if not sys.stderr.isatty():
        if iterations is not None:
            return sim.run(iterations)
        return sim.run_to(tolerance, total)
    if iterations is not None:
        shown = IterationProgress(label, iterations)
        update = shown.update
    else:
        shown = ToleranceProgress(label, tolerance)

        def update(done, _total):
            # run_to has just measured the residual at ``done``: reading the estimate
            # here reads nothing back from the backend again
            shown.update(done, sim.estimated_error, sim.contraction)

    try:
        if iterations is not None:
            return sim.run(iterations, progress=update)
        return sim.run_to(tolerance, total, progress=update)
    finally:
        shown.close()


def run_one(source, args, out: Path | None, png: Path | None) -> str:
    for path, allowed in ((out, (".exr", ".npy")), (png, (".png",))):
        if path is not None and path.suffix.lower() not in allowed:
            raise FlowlightError(f"{path}: expected a file ending in {' or '.join(allowed)}")
        if path is not None and not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise FlowlightError(f"{path}: folder {path.parent} does not exist")
    given = getattr(args, "intensity", None)
    intensity = check_intensity(DEFAULT_INTENSITY if given is None else given)
    if given is not None and not _painted(source):
        warn(f"--intensity has no effect on {source}: it scales painted lights only (a scene file or a built-in scene holds its own emission)")
    channels = getattr(args, "channels", None)
    check_grid_fits(source, args, channels)
    scene = load_scene(source, intensity=intensity, channels=channels)
    label = describe_source(source)
    with Simulation(
        scene,
        backend=args.backend,
        kernel=getattr(args, "kernel", None),
        precision=getattr(args, "precision", "float32"),
        boundary=getattr(args, "boundary", "dark"),
        self_weight=getattr(args, "self_weight", 0.0),
        model=getattr(args, "model", "flow"),
    ) as sim:
        iterations = getattr(args, "iterations", None)
        total = iterations if iterations is not None else args.max_iterations
        if iterations is None:
            warning = sim.budget_warning(args.tolerance or 1e-3, args.max_iterations)
            if warning:
                warn(warning)
        tolerance = None if iterations is not None else (args.tolerance or 1e-3)
        result = _run_with_progress(sim, label, iterations, tolerance, total)
        light = sim.light
    if scene.emitter_count == 0:
        result = dataclasses.replace(result, note=NO_LIGHT)  # not "a fixed point of float32"
    # Everything that can fail is computed first; then the outputs are written as one
    # set: both replaced, or neither (flowlight.io.files.all_or_nothing).
    display = None
    if png is not None:
        display = preview(light, scene.transmittance, scene.dense_emission(), exposure=getattr(args, "exposure", "auto"))
    with all_or_nothing():
        if out is not None:
            save_light(out, light)
        if display is not None:
            write_image(png, display)
    return result.summary(label)


def check_grid_fits(source, args, channels=None) -> None:
    """Refuse, from the scene's headers alone, a grid whose loading and simulation would
    not fit in memory: before any pixel is decoded or any grid-sized array is made."""
    shape, most_channels = scene_header(source, channels)
    config = FlowConfig(
        dims=len(shape), channels=most_channels, kernel=getattr(args, "kernel", None),
        precision=getattr(args, "precision", "float32"),
    )
    needed = simulation_bytes(shape, most_channels, config.kernel, config.compute_dtype.itemsize, False)
    if not str(source).startswith("builtin:"):
        needed += int(np.prod(shape, dtype=np.float64)) * (4 * most_channels + LOAD_BYTES_PER_CELL)
    check_fits(needed, f"{describe_source(source)}: a {'x'.join(map(str, shape))} grid with {most_channels} channel(s)")


def run(args) -> int:
    print(run_one(args.scene, args, args.out, args.png))
    return 0


def scenes(args) -> int:
    width = max(map(len, BUILTINS))
    for name, (_, text) in BUILTINS.items():
        print(f"builtin:{name:<{width}}  {text}")
    return 0


def demo(args) -> int:
    args.out.mkdir(parents=True, exist_ok=True)
    args.max_iterations = 200_000
    for name in BUILTINS:
        if name == "cornell-bounce":
            continue  # no emitters of its own: it is lit by direct lights (flowlight render --point-light)
        line = run_one(f"builtin:{name}", args, args.out / f"{name}.exr", args.out / f"{name}.png")
        print(f"{line} -> {args.out / name}.exr, .png")
    return 0
