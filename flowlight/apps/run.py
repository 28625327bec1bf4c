"""The commands that run a scene: ``flowlight run``, ``flowlight demo`` (``make run``) and
``flowlight scenes``. The command line (:mod:`flowlight.cli`) parses; this runs.

May import: the layers below the apps.
"""

from __future__ import annotations

import dataclasses
import sys
from html import escape
from pathlib import Path

import numpy as np

from flowlight.apps.progress import IterationProgress, ToleranceProgress
from flowlight.io.builtins import BUILTINS
from flowlight.io.files import all_or_nothing, atomic_path
from flowlight.io.images import preview_picture, write_image
from flowlight.io.tone import DEFAULT_TONE
from flowlight.io.scenefiles import (
    DEFAULT_INTENSITY,
    LOAD_BYTES_PER_CELL,
    check_intensity,
    painted_intensity,
    describe_source,
    load_scene,
    save_light,
    scene_header,
)
from flowlight.light.direct import PointLight
from flowlight.light.frame import lit_run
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
    stderr where that is a terminal (:mod:`flowlight.apps.progress`; nothing elsewhere)."""
    if iterations is not None:
        with IterationProgress(label, iterations) as shown:
            return sim.run(iterations, progress=None if shown.disable else shown.progress)
    with ToleranceProgress(label, tolerance) as shown:

        def update(done, _total):
            # run_to has just measured the residual at ``done``: reading the estimate
            # here reads nothing back from the backend again
            shown.progress(done, sim.estimated_error, sim.contraction)

        return sim.run_to(tolerance, total, progress=None if shown.disable else update)


def run_one(source, args, out: Path | None, png: Path | None, lights=()) -> str:
    """Run one scene as ``flowlight run`` does and write its outputs; returns the summary
    line. ``lights`` (direct lights, :mod:`flowlight.light.direct`) add their bounce off
    the walls to the emission and their direct light to the light written, as
    ``flowlight render --point-light`` does."""
    for path, allowed in ((out, (".exr", ".npy")), (png, (".png",))):
        if path is not None and path.suffix.lower() not in allowed:
            raise FlowlightError(f"{path}: expected a file ending in {' or '.join(allowed)}")
        if path is not None and not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise FlowlightError(f"{path}: folder {path.parent} does not exist")
    given = getattr(args, "intensity", None)
    kept = painted_intensity(source) if given is None and _painted(source) and Path(str(source)).is_file() else None
    intensity = check_intensity(given if given is not None else kept if kept is not None else DEFAULT_INTENSITY)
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
        def run(sim):
            return _run_with_progress(sim, label, iterations, tolerance, total)

        if lights:  # the one lit run (the lpv's lit faces with their directional part)
            result, lit = lit_run(sim, lights, run)
            light = lit.total_light().astype(np.float32)
        else:
            result = run(sim)
            light = sim.light
        model = sim.model
    if scene.emitter_count == 0 and not lights:
        result = dataclasses.replace(result, note=NO_LIGHT)  # not "a fixed point of float32"
    # Everything that can fail is computed first; then the outputs are written as one
    # set: both replaced, or neither (flowlight.io.files.all_or_nothing).
    display, attributes = None, {}
    if png is not None:  # annotated: its attributes name the picture's box (io.images.read_picture)
        # the title names the model: "builtin:room (lpv model): light, 64x32 cells"
        display, attributes = preview_picture(light, scene.transmittance, scene.dense_emission(), exposure=getattr(args, "exposure", "auto"),
                                              tone=getattr(args, "tone", DEFAULT_TONE), source=f"{label} ({model} model)")
    with all_or_nothing():
        if out is not None:
            save_light(out, light)
        if display is not None:
            write_image(png, display, attributes=attributes)
    return result.summary(label, model)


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


# The demo's lights for scenes without emitters of their own: the README's picture of
# builtin:cornell-bounce, `flowlight render builtin:cornell-bounce --point-light 12,3,12,3000`.
DEMO_LIGHTS = {"cornell-bounce": (PointLight(position=(12.0, 3.0, 12.0), intensity=3000.0),)}


def demo(args) -> int:
    """Every built-in scene to its steady state, an EXR and a PNG each, and
    ``index.html`` beside them that shows every picture with its summary line."""
    args.out.mkdir(parents=True, exist_ok=True)
    args.max_iterations = 200_000
    shown = []
    for name, (_, text) in BUILTINS.items():
        lights = DEMO_LIGHTS.get(name, ())
        line = run_one(f"builtin:{name}", args, args.out / f"{name}.exr", args.out / f"{name}.png", lights=lights)
        if lights:
            line += "; lit by " + ", ".join(
                f"a point light at {','.join(f'{v:g}' for v in light.position)} of {light.intensity:g} (direct light and its bounce)"
                for light in lights
            )
        print(f"{line} -> {args.out / name}.exr, .png", flush=True)
        shown.append((name, text, line))
    index = args.out / "index.html"
    with atomic_path(index) as tmp:
        tmp.write_text(index_page(shown), encoding="utf-8")
    print(f"demo: every picture with its summary line: {index}")
    return 0


def index_page(shown) -> str:
    """The demo's page: each scene's picture (a relative link, so the folder can move),
    what it is, and its summary line."""
    figures = "\n".join(
        f"""<figure id="{escape(name)}">
  <figcaption><h2>builtin:{escape(name)}</h2><p>{escape(text)}</p></figcaption>
  <a href="{escape(name)}.png"><img src="{escape(name)}.png" alt="the steady-state light of builtin:{escape(name)}"></a>
  <pre>{escape(line, quote=False)}</pre>
  <p>The light itself: <a href="{escape(name)}.exr">{escape(name)}.exr</a> (float EXR; 3D volumes as the sliced atlas).</p>
</figure>"""
        for name, text, line in shown
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>flowlight demo: every built-in scene</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; }}
img {{ max-width: 100%; image-rendering: pixelated; }}
pre {{ white-space: pre-wrap; background: #f4f4f4; padding: 0.5em; }}
figure {{ margin: 0 0 3em 0; }}
</style>
</head>
<body>
<h1>flowlight demo: every built-in scene</h1>
<p>Written by <code>flowlight demo</code> (<code>make run</code>): each scene run to its steady state on the CPU,
its light tone mapped (docs/usage.md, "Outputs"), and the run's summary line. Walls are slate grey-blue;
a 3D scene is shown as its sliced atlas (slice z at column z % cols, row z // cols).</p>
{figures}
</body>
</html>
"""
