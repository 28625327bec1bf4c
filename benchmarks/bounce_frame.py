"""The cost of one frame of direct light + bounce, per part, for the Cornell box.

    .venv/bin/python benchmarks/bounce_frame.py [--sizes 32 64 128] [--backends numpy opencl gl]
                                               [--iterations 16] [--json out/bounce_frame.json]

One frame: the direct light on every exposed face (a point light under the ceiling;
recomputed each frame as if the light moved), the injection into the open cells in
front (bounce emission), the emission upload, and N iterations on the backend. Each
part is timed separately, best of three frames, beside the numpy reference in the same
run. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from flowlight import Simulation
from flowlight.backends import backend_names, get_backend
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight, bounce_emission, direct_light
from flowlight.light.traversal import exposed_faces
from flowlight.model.errors import BackendUnavailableError, ResourceLimitError


def frame_parts(n: int, backend: str, iterations: int, repeats: int = 3) -> dict:
    scene = cornell(n, lamps=False)
    sim = Simulation(scene, backend=backend)
    faces = exposed_faces(scene.transmittance)
    best = {}
    for r in range(repeats):
        light = PointLight(position=(n / 2 + 0.3 * r, 3.0, n / 2), intensity=50.0 * n * n)
        t0 = time.perf_counter()
        _, received = direct_light(scene, [light], faces, cells=False)
        t1 = time.perf_counter()
        emission = (scene.dense_emission() + bounce_emission(scene, faces, received)).astype(np.float32)
        t2 = time.perf_counter()
        sim.set_scene(scene.replace(emission=emission))
        t3 = time.perf_counter()
        sim.step(iterations)
        sim.light  # waits for the device
        t4 = time.perf_counter()
        parts = dict(direct=t1 - t0, inject=t2 - t1, upload=t3 - t2, iterate=t4 - t3, total=t4 - t0)
        best = {k: min(v, best.get(k, np.inf)) for k, v in parts.items()}
    best["faces"] = int(len(faces.solid))
    sim.release()
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--backends", nargs="+", default=["numpy", "opencl", "gl"], choices=backend_names())
    parser.add_argument("--iterations", type=int, default=16)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    rows = []
    print("| backend | grid | faces | direct light ms | injection ms | upload ms | iterations ms | frame ms |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in args.backends:
        try:
            get_backend(name)
        except BackendUnavailableError as exc:  # known, but its package is missing here
            print(f"| {name} | skipped: {exc} | | | | | | |")
            continue
        for n in args.sizes:
            try:
                p = frame_parts(n, name, args.iterations)
            except (BackendUnavailableError, ResourceLimitError) as exc:  # no device or context, a grid too large
                print(f"| {name} | {n}^3 skipped: {exc} | | | | | | |", flush=True)
                continue
            rows.append(dict(backend=name, n=n, **p))
            print(f"| {name} | {n}^3 | {p['faces']} | {p['direct'] * 1e3:.1f} | {p['inject'] * 1e3:.1f} | {p['upload'] * 1e3:.1f} | {p['iterate'] * 1e3:.1f} | {p['total'] * 1e3:.1f} |", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
