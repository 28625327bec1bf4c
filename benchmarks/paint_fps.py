"""Frames per second of the classroom paint demo, by the demo's own frame timer.

    .venv/bin/python benchmarks/paint_fps.py [--backend auto|gl|numpy] [--cells 256]
        [--iterations 16] [--frames 120] [--size 1280x800]

A benchmark, not a test: it paints a 256 x 256 scene (two rooms, a door, three lamps),
runs the real window for ``--frames`` frames at ``--iterations`` per frame, and prints the
demo's ``--report`` line (the frame rate leaves out the first frames, which compile
shaders). Without a ``DISPLAY`` it starts a private Xvfb. The target is 30 fps on
llvmpipe with the GL backend; see docs/paint.md for measured figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flowlight.apps.paint import Painting

def scene_image(folder: Path, n: int) -> Path:
    painting = Painting.blank((n, n))
    px = painting.pixels
    px[0, :] = px[-1, :] = px[:, 0] = px[:, -1] = 0
    px[:, n // 2 : n // 2 + 2] = 0
    px[n // 2 : n // 2 + n // 8, n // 2 : n // 2 + 2] = 255  # the door
    px[n // 4 : n // 4 + n // 16, n // 4 : n // 3] = 128  # a half-transparent screen
    for y, x, c in ((n // 5, n // 5, (255, 200, 120)), (3 * n // 4, n // 6, (120, 160, 255)), (n // 3, 3 * n // 4, (255, 90, 60))):
        px[y : y + 3, x : x + 3] = c
    path = folder / f"bench{n}.png"
    painting.save(path)
    return path

def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--backend", default="auto")
    p.add_argument("--cells", type=int, default=256)
    p.add_argument("--iterations", type=int, default=16)
    p.add_argument("--frames", type=int, default=120)
    p.add_argument("--size", default="1280x800")
    args = p.parse_args(argv)
    server = None
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env["FLOWLIGHT_STATE_DIR"] = str(tmp / "state")  # leave the user's autosave alone
        if not env.get("DISPLAY"):
            n = next(i for i in range(90, 200) if not Path(f"/tmp/.X{i}-lock").exists())
            server = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            while not Path(f"/tmp/.X11-unix/X{n}").exists():
                time.sleep(0.05)
            env["DISPLAY"] = f":{n}"
        try:
            image = scene_image(tmp, args.cells)
            done = subprocess.run(
                [sys.executable, "-m", "flowlight.apps.paint", str(image), "--backend", args.backend, "--iterations",
                 str(args.iterations), "--frames", str(args.frames), "--size", args.size, "--report"],
                env=env, capture_output=True, text=True, cwd=tmp,
            )
        finally:
            if server is not None:
                server.terminate()
                server.wait()
    if done.returncode:
        print(done.stderr, file=sys.stderr)
        return done.returncode
    report = json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])
    print(json.dumps({k: report[k] for k in ("backend", "cells", "iterations", "frames", "fps", "ms_per_frame")}
                     | {"window": args.size, "iterations_per_frame": args.iterations}))
    return 0

if __name__ == "__main__":
    sys.exit(main())
