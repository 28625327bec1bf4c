"""What the lpv's geometry volume costs an iteration: ``occlusion="cell"`` against
``"geometry"`` on one engine, 32^3 and 64^3, in one run.

    .venv/bin/python benchmarks/lpv_occlusion_cost.py --engine gl

The scene: a room of the given size (solid border, a free-standing wall with a
half-transmitting panel, one lamp), one channel, dark boundary, float32. Both rules'
backends are made on one engine (GL: one context) and timed alternately: each round
runs ``--steps`` iterations on each, waiting for the device before and after, and the
best of ``--rounds`` rounds is kept per rule, as wall-clock time and as the process's
CPU time (llvmpipe's and PoCL's threads included), since the machine is shared (compare
the two within one run). The load average (``uptime``'s three figures) is printed at the
start and the end. Under the geometry rule Phi is built once, from the scene's T, when
the scene is uploaded; that is not in the figure (the per-iteration cost only). On a
device engine the rebuild of Phi from T on the device (the engine's ``build_geometry``,
what a resident frame runs when its objects moved) is timed too, best of the rounds.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from flowlight import Scene
from flowlight.backends.lpv import get_lpv_backend
from flowlight.model.lpv import LpvConfig

SIZES = "32,64"
RULES = ("cell", "geometry")


def room(n: int) -> Scene:
    t = np.ones((n,) * 3, np.float32)
    t[0], t[-1], t[:, 0], t[:, -1], t[:, :, 0], t[:, :, -1] = (0.0,) * 6
    t[2:-2, 2:-2, n // 2] = 0.0  # a free-standing wall ...
    t[n // 4 : n // 2, n // 4 : n // 2, n // 2] = 0.5  # ... with a half-transmitting panel
    e = np.zeros((n,) * 3 + (1,), np.float32)
    e[n // 2, n // 2, n // 4] = 100.0
    return Scene(transmittance=t, emission=e)


def options_for(engine: str):
    if engine == "gl":
        from flowlight.backends.gl import create_context
        from flowlight.backends.lpv.gl import GLLpvOptions

        return GLLpvOptions(context=create_context())
    if engine == "opencl":
        import pyopencl as cl

        from flowlight.backends.opencl import OpenCLOptions, select_device

        return OpenCLOptions(context=cl.Context([select_device()]))
    return None


def load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def measure(engine: str, sizes, steps: int, rounds: int, options=None, log=print) -> None:
    """Time both rules at each size (see the module) and ``log`` a line each."""
    for n in sizes:
        scene = room(n)
        backends = {rule: get_lpv_backend(engine)(scene, LpvConfig(3, 1, occlusion=rule), options) for rule in RULES}
        for backend in backends.values():
            backend.step(1)  # compile and warm
            backend.finish()
        best = {what: [float("inf")] * 2 for what in RULES + ("build",)}

        def timed(what, run, count):
            wall, cpu = time.perf_counter(), time.process_time()
            run()
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            best[what] = [min(best[what][0], wall / count), min(best[what][1], cpu / count)]

        for _ in range(rounds):
            for rule, backend in backends.items():
                backend.finish()
                timed(rule, lambda: (backend.step(steps), backend.finish()), steps)
            geometry = backends["geometry"]
            if hasattr(geometry, "build_geometry"):
                timed("build", lambda: (geometry.build_geometry(), geometry.finish()), 1)
        for backend in backends.values():
            backend.release()
        (cell, cell_cpu), (geometry, geometry_cpu), (build, build_cpu) = ((1e3 * w, 1e3 * c) for w, c in best.values())
        log(f"{engine} {n}^3, ms per iteration, wall (CPU): cell {cell:.2f} ({cell_cpu:.2f}), "
            f"geometry {geometry:.2f} ({geometry_cpu:.2f}), {geometry / cell:.2f}x ({geometry_cpu / cell_cpu:.2f}x); "
            f"best of {rounds} rounds of {steps}"
            + (f"; Phi rebuilt on the device: {build:.2f} ms ({build_cpu:.2f})" if build < float("inf") else ""))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", default="gl", choices=("gl", "opencl", "numpy"))
    parser.add_argument("--steps", type=int, default=10, help="iterations a round (default 10)")
    parser.add_argument("--rounds", type=int, default=5, help="rounds, each rule once a round (default 5)")
    parser.add_argument("--sizes", default=SIZES, help=f"edges of the cubic grids, comma separated (default {SIZES})")
    args = parser.parse_args(argv)
    print(f"load average (1, 5, 15 min) at the start: {load()}")
    measure(args.engine, [int(word) for word in args.sizes.split(",")], args.steps, args.rounds, options_for(args.engine))
    print(f"load average (1, 5, 15 min) at the end: {load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
