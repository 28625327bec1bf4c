"""The eight-light error study: how far the fixed-function object lighting (an ambient
colour and at most eight directional lights, :mod:`flowlight.light.fixedfunction`) is
from the normal rule, measured at the open cells of a volume, per strategy and number of
lights; written as EXR atlases, a picture and Markdown tables (docs/render.md).

``python -m flowlight.render --ff-errors SCENE [--atlas-dir DIR] [--png FILE] [--doc FILE]``
runs :func:`ff_errors_command`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from flowlight.io.images import WALL_COLOUR, write_image
from flowlight.io.markdown import replace_section
from flowlight.io.scenefiles import load_scene
from flowlight.light import fixedfunction
from flowlight.model.atlas import atlas_columns, to_atlas
from flowlight.model.errors import FlowlightError
from flowlight.render.compose import check_image_path, simulate


def open_cell_centres(transmittance, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The numpy indices (n, d) and (x, y[, z]) centres (n, d) of the open cells, every
    ``stride``-th cell along each axis."""
    t = np.asarray(transmittance)
    mask = t > 0
    if stride > 1:
        keep = np.zeros_like(mask)
        keep[tuple(slice(None, None, stride) for _ in range(t.ndim))] = True
        mask &= keep
    index = np.argwhere(mask)
    return index, index[:, ::-1] + 0.5


def eight_light_errors(light, transmittance, strategies=fixedfunction.STRATEGIES, counts=range(1, 9), fudge: float = 1.0, nnls_stride: int = 2):
    """The reconstruction's error against the normal rule at the open cells
    (:func:`flowlight.light.fixedfunction.reconstruction_error`), per strategy and number
    of lights. ``corners`` is measured at every open cell (many cells at a time);
    ``nnls`` (a greedy fit per cell, much slower) at every ``nnls_stride``-th cell along
    each axis. Returns {(strategy, count): (index, max, mean)}."""
    results = {}
    for strategy in strategies:
        index, centres = open_cell_centres(transmittance, 1 if strategy == "corners" else nnls_stride)
        for count in counts:
            worst, mean = fixedfunction.reconstruction_error(light, centres, strategy, count, fudge)
            results[(strategy, count)] = (index, worst, mean)
    return results


def error_volume(shape, index, worst, mean) -> np.ndarray:
    """The errors as a volume grid + (2,): channel 0 the max, 1 the mean; cells not
    measured (solid, or skipped by the stride) are 0."""
    vol = np.zeros(tuple(shape) + (2,), np.float32)
    vol[tuple(index.T)] = np.stack([worst, mean], axis=1)
    return vol


def error_table(results, cells: dict) -> str:
    """Markdown: one table per strategy, a row per number of lights."""
    lines = []
    for strategy in sorted({s for s, _ in results}):
        lines += [f"**{strategy}** ({cells[strategy]} open cells measured)", "", "| lights | max error | mean of the per-cell max | mean error | worst cell (z, y, x) |", "|---:|---:|---:|---:|---|"]
        for (s, count), (index, worst, mean) in sorted(results.items()):
            if s != strategy:
                continue
            w = int(np.argmax(worst))
            lines.append(f"| {count} | {worst.max():.4f} | {worst.mean():.4f} | {mean.mean():.4f} | {tuple(int(v) for v in index[w])} |")
        lines.append("")
    return "\n".join(lines)


def error_preview(scene, results, strategies=fixedfunction.STRATEGIES, full_scale: float = 0.5, strides=None) -> np.ndarray:
    """An 8-bit picture of the eight-light max error per cell, one atlas per strategy side
    by side: grey from 0 (black) to ``full_scale`` (white, and above), walls in the wall
    colour. A strategy measured at every ``strides[strategy]``-th cell shows each
    unmeasured open cell with the value of the measured cell at the corner of its
    stride block (nearest below), dark blue where that one is not open. Each cell 4 x 4
    pixels."""
    panels = []
    for strategy in strategies:
        index, worst, mean = results[(strategy, fixedfunction.MAX_LIGHTS)]
        vol = error_volume(scene.shape, index, worst, mean)[..., 0]
        measured = np.zeros(scene.shape, bool)
        measured[tuple(index.T)] = True
        stride = (strides or {}).get(strategy, 1)
        if stride > 1:
            source = tuple((np.indices(scene.shape) // stride) * stride)
            vol = np.where(measured[source], vol[source], 0.0)
            measured = measured[source]
        grey = np.clip(vol / full_scale, 0.0, 1.0)
        rgb = np.repeat(grey[..., None], 3, axis=-1)
        rgb[(np.asarray(scene.transmittance) > 0) & ~measured] = (0.05, 0.05, 0.2)
        rgb[np.asarray(scene.transmittance) == 0] = WALL_COLOUR
        image = to_atlas(rgb) if scene.dims == 3 else rgb
        panels.append(np.pad(image, ((0, 0), (0, 2), (0, 0)), constant_values=1.0))
    image = np.concatenate(panels, axis=1)
    image = np.repeat(np.repeat(image, 4, axis=0), 4, axis=1)
    return np.round(image * 255).astype(np.uint8)


def ff_errors_command(source_name: str, atlas_dir: Path | None, doc: Path | None, fudge: float = 1.0, nnls_stride: int = 2, tolerance: float = 1e-3, png: Path | None = None) -> str:
    """Measure and report; the atlases go to ``atlas_dir`` as
    ``<scene>-ff-errors-<strategy>.exr`` (the 8-light max and mean per cell, channels
    ``max`` and ``mean``, laid out as the DESIGN atlas), a picture of the max errors to
    ``png``, the tables replace section ``ff-errors`` of ``doc`` (:mod:`flowlight.io.markdown`)."""
    if atlas_dir is not None and not Path(atlas_dir).is_dir():
        raise FlowlightError(f"{atlas_dir}: no such folder")
    if png is not None:
        check_image_path(Path(png))
    scene = load_scene(source_name)
    label = scene.name or "scene"
    start = time.perf_counter()
    light = simulate(scene, tolerance=tolerance)
    results = eight_light_errors(light, scene.transmittance, fudge=fudge, nnls_stride=nnls_stride)
    seconds = time.perf_counter() - start
    cells = {s: len(results[(s, 8)][0]) for s in fixedfunction.STRATEGIES}
    if atlas_dir is not None:
        atlas_dir = Path(atlas_dir)
        for strategy in fixedfunction.STRATEGIES:
            index, worst, mean = results[(strategy, 8)]
            vol = error_volume(scene.shape, index, worst, mean)
            pixels = to_atlas(vol, atlas_columns(scene.shape[0])) if scene.dims == 3 else vol
            write_image(
                atlas_dir / f"{label}-ff-errors-{strategy}.exr",
                pixels,
                attributes={"flowlight:shape": ",".join(map(str, scene.shape)), "flowlight:cols": str(atlas_columns(scene.shape[0])) if scene.dims == 3 else "1"},
                channel_names=("max", "mean"),
            )
    if png is not None:
        write_image(png, error_preview(scene, results, strides={"nnls": nnls_stride}))
    text = (
        f"Scene `{source_name}` {'x'.join(map(str, scene.shape))}, light from `Simulation(scene).run_to({tolerance})`, "
        f"fudge {fudge}, errors relative to the largest L(n) at each cell over 96 Fibonacci normals; "
        f"nnls at one cell in {nnls_stride} along each axis; {seconds:.0f} s (2 CPU cores).\n\n" + error_table(results, cells)
    )
    if doc is not None:
        command = f"python -m flowlight.render --ff-errors {source_name} --nnls-stride {nnls_stride}"
        replace_section(doc, "ff-errors", text + "\n", command, source_name)
    return text
