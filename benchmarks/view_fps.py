"""The 3D view's frame time, read back or drawn straight from the GL backend's textures.

    .venv/bin/python benchmarks/view_fps.py [--cells 64] [--size 1280x800] [--iterations 16]
        [--frames 40] [--repeat 1] [--json FILE]

A benchmark, not a test. It writes the Cornell box lit by the view's point light
(``cornell(n, lamps=False)``, as ``builtin:cornell-bounce`` but ``--cells`` a side) as a
scene file and runs the real window (``flowlight view``, GL backend on the window's
context) for ``--frames`` frames in each of these, interleaved, ``--repeat`` rounds:

- ``paused``: the light held (the window alone, drawing the still volume);
- ``readback pixel``, ``readback fixed-function``: ``--display readback``, the light read
  back and uploaded each frame (the baseline);
- ``resident pixel``, ``resident fixed-function``: ``--display auto``, drawn from the
  backend's textures.

It prints one JSON line per run and a Markdown table of the medians: the frame by the
window's own timer (the first five frames left out), the last frame's light time and
the mean read-out and draw time (the window's clock around them, without waiting for
the GPU: the draw's own GPU work may land in the swap, the frame time holds it all). The load average is printed with it, since the machine
is shared. Without a ``DISPLAY`` it starts a private Xvfb. docs/view.md has the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flowlight.io.builtins import cornell
from flowlight.io.scenefiles import save_scene

RUNS = {
    "paused": ("auto", "pixel", True),
    "readback pixel": ("readback", "pixel", False),
    "resident pixel": ("auto", "pixel", False),
    "readback fixed-function": ("readback", "fixed-function", False),
    "resident fixed-function": ("auto", "fixed-function", False),
}


def run_window(env, cwd: Path, scene: Path, args, kind: str) -> dict:
    """One window run; its exit report."""
    display, mode, paused = RUNS[kind]
    script = cwd / "script.json"
    script.write_text(json.dumps([{"set": {"paused": paused}}]))
    command = [sys.executable, "-m", "flowlight.apps.view", str(scene), "--backend", "gl", "--display", display,
               "--mode", mode, "--iterations", str(args.iterations), "--frames", str(args.frames), "--size", args.size,
               "--script", str(script), "--report"]
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=cwd)
    if done.returncode:
        raise SystemExit(f"view_fps: the window failed ({kind}): {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cells", type=int, default=64)
    p.add_argument("--size", default="1280x800")
    p.add_argument("--iterations", type=int, default=16)
    p.add_argument("--frames", type=int, default=40)
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--json", help="also write the runs and the medians to this file")
    args = p.parse_args(argv)
    server = None
    env = dict(os.environ)
    runs = []
    load = [os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene = tmp / f"cornell-bounce-{args.cells}.npz"
        save_scene(scene, cornell(args.cells, lamps=False).replace(name=f"cornell-bounce-{args.cells}"))
        if not env.get("DISPLAY"):
            n = next(i for i in range(90, 200) if not Path(f"/tmp/.X{i}-lock").exists())
            server = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            while not Path(f"/tmp/.X11-unix/X{n}").exists():
                time.sleep(0.05)
            env["DISPLAY"] = f":{n}"
        try:
            for _ in range(args.repeat):
                for kind in RUNS:
                    report = run_window(env, tmp, scene, args, kind)
                    row = {"run": kind, "display": report["display"], "mode": report["mode"],
                           "ms_per_frame": report["ms_per_frame"], "light_ms": report["light_ms"],
                           "draw_ms": report["draw_ms"], "draw_ms_mean": report["draw_ms_mean"], "frames": report["frames"], "cells": report["cells"]}
                    runs.append(row)
                    print(json.dumps(row), flush=True)
        finally:
            if server is not None:
                server.terminate()
                server.wait()
    load.append(os.getloadavg())

    def median(kind, key):
        return statistics.median(r[key] for r in runs if r["run"] == kind)

    table = [{"run": kind, **{key: median(kind, key) for key in ("ms_per_frame", "light_ms", "draw_ms_mean")}} for kind in RUNS]
    print(f"\n{args.cells}^3 cells, {args.size} window, {args.iterations} iterations per frame, {args.frames} frames a run, "
          f"median of {args.repeat}; load average {load[0][0]:.1f} before, {load[1][0]:.1f} after (1 min)\n")
    print("| run | frame ms | light ms (last frame) | read-out and draw ms (mean) |")
    print("| --- | --- | --- | --- |")
    for t in table:
        print(f"| {t['run']} | {t['ms_per_frame']:.1f} | {t['light_ms']:.1f} | {t['draw_ms_mean']:.1f} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "table": table, "load": load}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
