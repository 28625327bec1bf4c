"""A light and a sphere moving through the Cornell box, every frame on the device.

The talk's claim, shown: lights and objects move, and the volume keeps up with a few
iterations a frame. A point light crosses the box under the ceiling from the red wall
to the green one while a solid sphere rises through the middle the other way; each
frame hands the backend only their records (``DynamicSimulation``, docs/bounce.md),
and the device writes the sphere into the transmittance, traces the direct light of
every wall face, gathers its bounce and iterates. Run:

    .venv/bin/python demos/moving_light.py [--out out/moving-light.gif] [--frames 200]
        [--size 64] [--iterations 16] [--backend auto|opencl|gl|numpy] [--every 4]

``auto`` times a few frames on each backend with a resident frame and keeps the
fastest. The frame rate printed is that of the frames alone (each ended by a wait for
the device; one warm-up frame before them, not counted); every ``--every``-th frame is also read back and drawn (the middle z
slice of the direct plus indirect light) into the animated GIF (OpenImageIO), which is
not counted. It checks what it shows: the light's side of the box is the brighter one
at the start and at the end, and the bounced light takes the colour of the wall the
light is near (more red than green at the start, more green than red at the end).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import flowlight as fl
from flowlight.backends import get_backend
from flowlight.io.builtins import cornell
from flowlight.io.images import auto_exposure, preview
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import DynamicSimulation
from flowlight.model.errors import BackendUnavailableError
from flowlight.model.objects import Sphere

DEVICE_BACKENDS = ("opencl", "gl")


def scene_at(n: int, t: float):
    """The light and the sphere at time t in [0, 1] (x, y, z cell units; y = 1 is
    under the ceiling, the floor at y = n - 1)."""
    light = PointLight((n * (0.2 + 0.6 * t), n * 0.2, n / 2 - 0.3), intensity=50.0 * n * n)
    sphere = Sphere((n * (0.6 - 0.3 * t), n * (0.75 - 0.25 * t), n / 2), n / 8, opacity=1.0)
    return [light], [sphere]


def simulation(scene, backend: str):
    options = None
    if backend == "gl":
        from flowlight.backends.gl import GLOptions

        options = GLOptions(pack="off")  # the layout with a resident frame
    return fl.Simulation(scene, backend=backend, options=options)


def seconds_per_frame(scene, backend: str, iterations: int, frames: int = 3) -> float:
    """The best of a few frames (after one), each ended by a wait."""
    sim = simulation(scene, backend)
    try:
        dyn = DynamicSimulation(sim, *scene_at(scene.shape[0], 0.0))
        best = np.inf
        for k in range(frames + 1):
            start = time.perf_counter()
            dyn.frame(iterations, timed=True, **dict(zip(("lights", "objects"), scene_at(scene.shape[0], k / 50))))
            if k:
                best = min(best, time.perf_counter() - start)
        dyn.release()
    finally:
        sim.release()
    return best


def fastest_backend(scene, iterations: int) -> tuple[str, dict]:
    """The device backend whose frame is fastest here, and every trial's seconds."""
    trials = {}
    for name in DEVICE_BACKENDS:
        try:
            get_backend(name)
            trials[name] = seconds_per_frame(scene, name, iterations)
        except BackendUnavailableError as exc:
            print(f"moving light: {name} skipped ({exc})")
    if not trials:
        return "numpy", trials
    return min(trials, key=trials.get), trials


def device_name(backend) -> str:
    """The backend and the device it runs on, in a few words."""
    if backend.name == "gl":
        return f"gl: {backend.ctx.info['GL_RENDERER']}"
    return backend.describe().split(" (local size")[0]


def write_gif(path: Path, frames, fps: int) -> None:
    """8-bit RGB frames as one animated GIF (OpenImageIO subimages, as
    flowlight.apps.teach.animate writes them)."""
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(str(path))
    specs = []
    for f in frames:
        spec = oiio.ImageSpec(f.shape[1], f.shape[0], 3, "uint8")
        spec.attribute("FramesPerSecond", oiio.TypeRational, (fps, 1))
        spec.attribute("oiio:LoopCount", 0)
        specs.append(spec)
    if not out.open(str(path), specs):
        raise RuntimeError(out.geterror())
    for i, f in enumerate(frames):
        if i and not out.open(str(path), specs[i], "AppendSubimage"):
            raise RuntimeError(out.geterror())
        if not out.write_image(np.ascontiguousarray(f)):
            raise RuntimeError(out.geterror())
    out.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/moving-light.gif"))
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--size", type=int, default=64, help="the box's cells per side (at least 12)")
    parser.add_argument("--iterations", type=int, default=16, help="iterations per frame")
    parser.add_argument("--backend", default="auto", choices=("auto", *DEVICE_BACKENDS, "numpy"))
    parser.add_argument("--every", type=int, default=4, help="draw every N-th frame into the GIF")
    args = parser.parse_args(argv)
    if args.frames < 2 or args.every < 1:
        parser.error("--frames must be at least 2 and --every at least 1")
    args.out.parent.mkdir(parents=True, exist_ok=True)

    n = args.size
    box = cornell(n, lamps=False)
    backend, trials = (fastest_backend(box, args.iterations) if args.backend == "auto" else (args.backend, {}))
    if trials:
        print("moving light: one frame " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in trials.items())
              + f" -> {backend}")

    sim = simulation(box, backend)
    dyn = DynamicSimulation(sim, *scene_at(n, 0.0))
    dyn.frame(args.iterations, timed=True)  # a warm-up: the first frame builds what the device caches
    mid = n // 2
    drawn, shown, exposure = [], [], None
    spent = 0.0
    for k in range(args.frames):
        lights, objects = scene_at(n, k / (args.frames - 1))
        start = time.perf_counter()
        dyn.frame(args.iterations, lights=lights, objects=objects)
        (dyn.engine or sim.backend).finish()
        spent += time.perf_counter() - start
        if k % args.every == 0 or k == args.frames - 1:
            total = dyn.total_light()[mid]  # the middle z slice, (y, x, 3)
            indirect = sim.light[mid]
            exposure = auto_exposure(total) if exposure is None else exposure  # fixed: frames compare
            drawn.append(preview(total, dyn.transmittance()[mid], exposure=exposure, scale=max(1, 256 // n), title=f"moving light: slice z={mid}, frame {k}"))
            shown.append((total, indirect))
    fps = args.frames / spent
    print(f"moving light: {args.frames} frames of {n}^3, {args.iterations} iterations each, on {dyn.path} "
          f"{device_name(sim.backend)}: {spent / args.frames * 1e3:.1f} ms a frame, "
          f"{fps:.1f} frames/s (drawing the GIF not counted)")
    write_gif(args.out, drawn, fps=12)
    dyn.release()
    sim.release()

    # what the demo claims
    open_cells = box.transmittance[mid] > 0
    halves = (slice(None), slice(0, n // 2)), (slice(None), slice(n - n // 2, None))

    def side_light(total):
        return [float(total[h][open_cells[h]].sum()) for h in halves]

    (first_total, first_indirect), (last_total, last_indirect) = shown[0], shown[-1]
    left, right = side_light(first_total)
    assert left > right, f"at the start the light is near the red wall, yet left {left:.3g} <= right {right:.3g}"
    left, right = side_light(last_total)
    assert right > left, f"at the end the light is near the green wall, yet right {right:.3g} <= left {left:.3g}"
    red, green = first_indirect[open_cells][:, :2].sum(axis=0)
    assert red > green, f"bounce near the red wall: red {red:.3g} <= green {green:.3g}"
    red, green = last_indirect[open_cells][:, :2].sum(axis=0)
    assert green > red, f"bounce near the green wall: green {green:.3g} <= red {red:.3g}"
    print(f"moving light: {len(drawn)} drawn frames -> {args.out}; all claims hold")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
