"""The cost of one paint-demo edit, ``Simulation.set_scene``, with the light kept on the
backend beside the read-back that every edit made before (``sim.light``, then the edit).

    .venv/bin/python benchmarks/edit_cost.py [--backends numpy,opencl,gl] [--cells 256]
        [--edits 60] [--iterations 16] [--repeat 3]

A benchmark, not a test. It paints a ``--cells`` square painting as the paint demo's
(walls, a door, three lamps; 3 channels, sparse lamps, :meth:`Painting.scene`) and, for
each backend, makes ``--edits`` edits (a wall dab drawn, then rubbed out), each after
``--iterations`` iterations and a ``finish`` (so that the edit's time holds no queued
iterations), timing the edit alone: ``kept`` is ``set_scene``; ``readback`` reads the
light first, as ``set_scene`` itself did before. The two are interleaved in ``--repeat``
rounds; the medians per edit are printed with the load average (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

from flowlight.apps.benchdoc import script_main
from flowlight.apps.paint import Painting
from flowlight.solve.simulation import Simulation


def painting(n: int) -> Painting:
    p = Painting.blank((n, n))
    px = p.pixels
    px[0, :] = px[-1, :] = px[:, 0] = px[:, -1] = 0
    px[:, n // 2 : n // 2 + 2] = 0
    px[n // 2 : n // 2 + n // 8, n // 2 : n // 2 + 2] = 255  # the door
    for y, x, c in ((n // 5, n // 5, (255, 200, 120)), (3 * n // 4, n // 6, (120, 160, 255)), (n // 3, 3 * n // 4, (255, 90, 60))):
        px[y : y + 3, x : x + 3] = c
    return p


def edited_scenes(n: int):
    """Two scenes, the painting and the painting with a wall dab: edits alternate them."""
    p = painting(n)
    plain = p.scene()
    p.pixels[n // 3 : n // 3 + 4, n // 4 : n // 4 + 4] = 0
    return plain, p.scene()


def time_edits(backend: str, kind: str, scenes, count: int, iterations: int) -> list[float]:
    sim = Simulation(scenes[0], backend=backend)
    try:
        seconds = []
        for k in range(count):
            sim.step(iterations)
            sim.backend.finish()
            start = time.perf_counter()
            if kind == "readback":
                sim.light  # what set_scene read before its edit
            sim.set_scene(scenes[(k + 1) % 2])
            seconds.append(time.perf_counter() - start)
        return seconds
    finally:
        sim.release()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--backends", default="numpy,opencl,gl")
    p.add_argument("--cells", type=int, default=256)
    p.add_argument("--edits", type=int, default=60)
    p.add_argument("--iterations", type=int, default=16)
    p.add_argument("--repeat", type=int, default=3)
    return p


def run(args: argparse.Namespace) -> int:
    scenes = edited_scenes(args.cells)
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"| backend | {args.cells}^2 edit, light kept (ms) | with the read-back before (ms) | ratio |")
    print("| --- | --- | --- | --- |")
    for backend in args.backends.split(","):
        runs = {"kept": [], "readback": []}
        for _ in range(args.repeat):
            for kind in runs:
                runs[kind] += time_edits(backend, kind, scenes, args.edits, args.iterations)
        kept, readback = (1e3 * statistics.median(runs[k]) for k in ("kept", "readback"))
        print(json.dumps({"backend": backend, "cells": args.cells, "kept_ms": kept, "readback_ms": readback}))
        print(f"| {backend} | {kept:.3f} | {readback:.3f} | {readback / kept:.2f} |")
    return 0


main = script_main(run, _parser, "edit_cost.py")

if __name__ == "__main__":
    raise SystemExit(main())
