"""Measure the GL backend's variants beside the numpy reference, in one run.

    .venv/bin/python benchmarks/gl_variants.py --json benchmarks/gl_variants.json

For each scene (2D 1024^2 with k4 and k8, 3D 128^3 with k6 on the sliced atlas; 1
channel, dark boundary, a walled room with fog and 16 lamps) it times the numpy
reference and the GL variants: packed or unpacked, emission from a dense texture or
as points, float32 or half storage, imageLoad or texelFetch reads, 2 texels per
fragment unless a label says 4, and the default options. Repetitions are interleaved
(every variant once per round) and the best round is kept, since the CPU is usually
shared with other work; compare the ratios within one run, not across runs.
Beside wall-clock throughput it reports cells per CPU second of the process (llvmpipe's
threads included), which other work on the machine disturbs much less.
Prints a table of cells per second and writes JSON. Ends by checking that every
variant still gives the reference's bits (float16 variants: the reference that stores
half) on a small scene.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numpy as np

from flowlight import FlowConfig, Scene
from flowlight.backends import get_backend
from flowlight.backends.gl import GLOptions, create_context

# (label, options, precision)
VARIANTS = [
    ("packed points f32 imageLoad", dict(pack="on", emission="points", read="image_load", texels=2), "float32"),
    ("packed texture f32 imageLoad", dict(pack="on", emission="texture", read="image_load", texels=2), "float32"),
    ("packed points half imageLoad", dict(pack="on", emission="points", read="image_load", texels=2), "float16"),
    ("packed texture half imageLoad", dict(pack="on", emission="texture", read="image_load", texels=2), "float16"),
    ("unpacked points f32 imageLoad", dict(pack="off", emission="points", read="image_load", texels=2), "float32"),
    ("unpacked texture f32 imageLoad", dict(pack="off", emission="texture", read="image_load", texels=2), "float32"),
    ("unpacked points half imageLoad", dict(pack="off", emission="points", read="image_load", texels=2), "float16"),
    ("packed points f32 texelFetch", dict(pack="on", emission="points", read="texel_fetch", texels=2), "float32"),
    ("unpacked points f32 texelFetch", dict(pack="off", emission="points", read="texel_fetch", texels=2), "float32"),
    ("unpacked texture f32 texelFetch", dict(pack="off", emission="texture", read="texel_fetch", texels=2), "float32"),
    ("packed points f32 imageLoad 4 texels", dict(pack="on", emission="points", read="image_load", texels=4), "float32"),
    ("packed points half imageLoad 4 texels", dict(pack="on", emission="points", read="image_load", texels=4), "float16"),
    ("default, 2 texels/fragment", dict(texels=2), "float32"),
    ("default, 4 texels/fragment", dict(texels=4), "float32"),
    ("default (auto options)", dict(), "float32"),
]


def room(shape, lamps=16, seed=0) -> Scene:
    """A closed room: solid outer walls, a few inner walls with doors, light fog
    (T = 0.999 in open space), ``lamps`` emitters in open cells."""
    rng = np.random.default_rng(seed)
    t = np.full(shape, np.float32(0.999), np.float32)
    for axis in range(t.ndim):
        index = [slice(None)] * t.ndim
        for edge in (0, -1):
            index[axis] = edge
            t[tuple(index)] = 0.0
    nx = shape[-1]
    for x in (nx // 3, 2 * nx // 3):
        t[..., x] = 0.0
        t[..., shape[-2] // 2 : shape[-2] // 2 + max(2, shape[-2] // 10), x] = 0.999  # a door
    open_cells = np.argwhere(t > 0)
    cells = open_cells[rng.choice(len(open_cells), lamps, replace=False)]
    colours = rng.uniform(1.0, 10.0, (lamps, 1)).astype(np.float32)
    return Scene(transmittance=t, emitter_cells=cells, emitter_colours=colours, name="room")


def timed(backend, iterations: int) -> tuple[float, float]:
    """Wall-clock and CPU seconds (this process, all its threads: llvmpipe's too) for
    ``iterations`` steps, after a warm-up, waiting for the GPU."""
    backend.step(2)
    backend.read_light()
    start, cpu = time.perf_counter(), time.process_time()
    backend.step(iterations)
    if hasattr(backend, "finish"):
        backend.finish()
    return time.perf_counter() - start, time.process_time() - cpu


def measure(scenes, repeats: int, ctx) -> list[dict]:
    numpy_backend = get_backend("numpy")
    gl_backend = get_backend("gl")
    results = []
    for label, (shape, kernel, iterations) in scenes.items():
        scene = room(shape)
        best: dict[str, float] = {}
        best_cpu: dict[str, float] = {}
        for _ in range(repeats):
            runs = [("numpy reference", None, "float32")] + VARIANTS
            for name, options, precision in runs:
                config = FlowConfig(dims=scene.dims, channels=1, kernel=kernel, precision=precision)
                if options is None:
                    backend = numpy_backend(scene, config)
                    n = max(2, iterations // 2)
                else:
                    form = scene.as_dense() if options.get("emission") == "texture" else scene
                    backend = gl_backend(form, config, GLOptions(context=ctx, **options))
                    n = iterations
                try:
                    wall, cpu = timed(backend, n)
                finally:
                    backend.release()
                best[name] = max(best.get(name, 0.0), scene.cells * n / wall)
                best_cpu[name] = max(best_cpu.get(name, 0.0), scene.cells * n / max(cpu, 1e-9))
        reference = best["numpy reference"]
        for name, rate in best.items():
            results.append(
                dict(
                    scene=label,
                    variant=name,
                    cells=scene.cells,
                    cells_per_s=rate,
                    ratio_to_numpy=rate / reference,
                    cells_per_cpu_s=best_cpu[name],
                    cpu_ratio_to_numpy=best_cpu[name] / best_cpu["numpy reference"],
                )
            )
    return results


def check_bits(ctx) -> None:
    """Every variant on a small room gives the reference's bits after 7 steps."""
    scene = room((40, 37), lamps=5)
    for name, options, precision in VARIANTS:
        config = FlowConfig(dims=2, channels=1, kernel=8, precision=precision)
        ref = get_backend("numpy")(scene, config)
        ref.step(7)
        with get_backend("gl")(scene, config, GLOptions(context=ctx, **options)) as backend:
            backend.step(7)
            assert backend.read_light().tobytes() == ref.read_light().tobytes(), name


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds, the best kept (default 3)")
    parser.add_argument("--quick", action="store_true", help="small scenes, one round (a smoke test)")
    parser.add_argument("--json", default="gl_variants.json", help="where to write the results")
    args = parser.parse_args(argv)
    if args.quick:
        scenes = {"2d 128^2 k4": ((128, 128), 4, 10), "2d 128^2 k8": ((128, 128), 8, 10), "3d 32^3 k6": ((32, 32, 32), 6, 10)}
        repeats = 1
    else:
        scenes = {
            "2d 1024^2 k4": ((1024, 1024), 4, 20),
            "2d 1024^2 k8": ((1024, 1024), 8, 20),
            "3d 128^3 k6 atlas": ((128, 128, 128), 6, 10),
        }
        repeats = args.repeats
    ctx = create_context()
    renderer = ctx.info["GL_RENDERER"]
    results = measure(scenes, repeats, ctx)
    check_bits(ctx)

    width = max(len(r["variant"]) for r in results)
    print(f"renderer: {renderer}; best of {repeats} interleaved rounds")
    print("G cells per wall-clock second (x numpy), and per CPU second of this process (x numpy)")
    for label in scenes:
        print(f"\n{label}")
        for r in (r for r in results if r["scene"] == label):
            print(
                f"  {r['variant']:<{width}}  {r['cells_per_s'] / 1e9:6.3f} ({r['ratio_to_numpy']:.2f}x)"
                f"   cpu {r['cells_per_cpu_s'] / 1e9:6.3f} ({r['cpu_ratio_to_numpy']:.2f}x)"
            )
    with open(args.json, "w") as out:
        json.dump(
            dict(
                command=" ".join([sys.executable.split("/")[-1]] + sys.argv),
                renderer=renderer,
                machine=platform.processor() or platform.machine(),
                repeats=repeats,
                results=results,
            ),
            out,
            indent=1,
        )
    print(f"\nwrote {args.json}; all variants matched the reference bit for bit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
