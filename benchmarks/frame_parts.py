"""The resident device frame of benchmarks/frame.py (the Cornell box, one point light and
one sphere moved every frame), part by part as ``DynamicSimulation.frame(timed=True)``
runs it, with each part's wall time and the CPU time the process spent in it.

    .venv/bin/python benchmarks/frame_parts.py [--size 3d-64] [--backend opencl] [--frames 15]

On a CPU device (PoCL) the CPU time is the work a part costs, all threads together: on
a loaded machine it moves much less than the wall time, so two checkouts can be
compared on it when the machine is not quiet (run this in each; say the load). It
prints the best frame's wall times (the frame and its ratio to its iterations, as
frame.py's verdict reads it) and the median CPU time of each part. Display is the
read back of the light (``read_light``) on every backend here.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from frame import SIZES, _moving, frame_scene  # noqa: E402

from flowlight import Simulation  # noqa: E402
from flowlight.light.dynamic import DynamicSimulation  # noqa: E402
from flowlight.model.errors import FlowlightError  # noqa: E402

PARTS = ("objects", "emission", "iterations", "display")


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def measure(size: str, backend: str, frames: int, iterations: int = 16) -> dict:
    scene = frame_scene(size)
    options = None
    if backend == "gl":  # unpacked, the layout with a resident frame (as frame.py)
        from flowlight.backends.gl import GLOptions

        options = GLOptions(pack="off")
    sim = Simulation(scene, backend=backend, options=options)
    lights, objects = _moving(scene, 0)
    dyn = DynamicSimulation(sim, lights, objects, path="device")
    engine = dyn.engine
    wall = {p: [] for p in PARTS}
    cpu = {p: [] for p in PARTS}
    for r in range(frames + 1):  # the first frame warms up
        lights, objects = _moving(scene, r + 1)
        steps = {
            "objects": lambda: (dyn.move(lights=lights, objects=objects), engine.set_scratch([], []), engine.finish()),
            "emission": lambda: (engine.assemble(), engine.finish()),
            "iterations": lambda: (sim.step(iterations), engine.finish()),
            "display": lambda: sim.backend.read_light(),
        }
        for part in PARTS:
            c0, w0 = _cpu(), time.perf_counter()
            steps[part]()
            w1, c1 = time.perf_counter(), _cpu()
            if r:
                wall[part].append(w1 - w0)
                cpu[part].append(c1 - c0)
    dyn.release()
    sim.release()
    totals = [sum(wall[p][i] for p in PARTS) for i in range(frames)]
    best = totals.index(min(totals))
    return {
        "frame": totals[best],
        "ratio": totals[best] / wall["iterations"][best],
        "wall": {p: wall[p][best] for p in PARTS},
        "cpu": {p: statistics.median(cpu[p]) for p in PARTS},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="frame_parts.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", default="3d-64", choices=SIZES)
    parser.add_argument("--backend", default="opencl", choices=("opencl", "gl"))
    parser.add_argument("--frames", type=int, default=15)
    args = parser.parse_args(argv)
    if args.frames < 1:
        print("frame_parts.py: error: --frames must be at least 1", file=sys.stderr)
        return 2
    try:
        row = measure(args.size, args.backend, args.frames)
    except FlowlightError as exc:
        print(f"frame_parts.py: error: {exc}", file=sys.stderr)
        return 2
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"{args.size} {args.backend} device, best of {args.frames} frames after a warm-up; load {load}")
    print(f"best frame {row['frame'] * 1e3:.1f} ms, {row['ratio']:.2f}x its iterations: "
          + ", ".join(f"{p} {row['wall'][p] * 1e3:.1f}" for p in PARTS) + " ms")
    print("median CPU time: " + ", ".join(f"{p} {row['cpu'][p] * 1e3:.1f}" for p in PARTS) + " ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
