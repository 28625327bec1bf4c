"""Which work-group size is fastest for the OpenCL backend's flow kernel (PoCL CPU).

    .venv/bin/python benchmarks/local_size_sweep.py

Each case runs every candidate in turn, several rounds interleaved, and keeps each
candidate's best time, so that a noisy shared machine affects them alike.
"""

import time

import numpy as np

from flowlight import FlowConfig
from flowlight.backends.opencl import OpenCLBackend, OpenCLOptions
from flowlight.apps.bench import bench_scene

CASES = [((1024, 1024), 4, 1), ((1024, 1024), 8, 1), ((128, 128, 128), 6, 1), ((128, 128, 128), 26, 1), ((128, 128, 128), 6, 3)]
CANDIDATES = {2: [(16, 1), (32, 1), (64, 1), (128, 1), (256, 1), (1024, 1), (32, 4)],
              3: [(16, 1, 1), (32, 1, 1), (64, 1, 1), (128, 1, 1), (128, 2, 1), (32, 4, 1), (16, 4, 4)]}


def main(rounds=4, iterations=30):
    for shape, kernel, channels in CASES:
        scene = bench_scene(shape, channels)
        config = FlowConfig(dims=len(shape), channels=channels, kernel=kernel)
        backends = {}
        for local in CANDIDATES[len(shape)]:
            b = OpenCLBackend(scene, config, OpenCLOptions(local_size=local))
            b.write_light(np.ones(shape + (channels,), np.float32))
            b.step(2)
            b.finish()
            backends[local] = b
        best = {local: float("inf") for local in backends}
        for _ in range(rounds):
            for local, b in backends.items():
                t = time.perf_counter()
                b.step(iterations)
                b.finish()
                best[local] = min(best[local], (time.perf_counter() - t) / iterations)
        fastest = min(best.values())
        print(f"{'x'.join(map(str, shape))} k{kernel} C{channels}: " + ", ".join(
            f"{local}: {best[local] * 1e3:.2f} ms ({fastest / best[local]:.0%})" for local in best))
        for b in backends.values():
            b.release()


if __name__ == "__main__":
    main()
