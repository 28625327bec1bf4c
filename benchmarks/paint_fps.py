"""The classroom paint demo's frame time and its parts, by the demo's own frame timer.

    .venv/bin/python benchmarks/paint_fps.py [--backend auto|gl|numpy] [--sizes 640x400,1280x800]
        [--cells 256] [--iterations 16] [--frames 120] [--repeat 1] [--json FILE]

A benchmark, not a test. It paints a 256 x 256 scene (two rooms, a door, three lamps)
and, for each window size, runs the real window three times for ``--frames`` frames:

- ``paused``: the simulation paused: the window alone, drawing the still light;
- ``running``: ``--iterations`` iterations per frame: the frame as a class sees it;
- ``timed``: the same with ``--timing``, which waits for the GPU after each part so
  that the report's parts (iterations, display) hold their GPU work; the rest of that
  frame is the window's own (imgui, the swap).

The runs are interleaved (``--repeat`` rounds) and the medians are printed, one JSON
line per run and a Markdown table with the target of issue 16: the running frame at
most 1.3 times the paused frame. The load average is printed with it, since the machine
is shared. Without a ``DISPLAY`` it starts a private Xvfb. docs/paint.md has the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from flowlight.apps.desktop import a_display
from flowlight.apps.paint import Painting

TARGET = 1.3
"""Issue 16's target: the frame with the GL backend at most 1.3 x the paused window's, at 1280 x 800."""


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


def run_window(env, cwd: Path, image: Path, args, size: str, kind: str) -> dict:
    """One window run; its exit report."""
    command = [sys.executable, "-m", "flowlight.apps.paint", str(image), "--backend", args.backend, "--iterations",
               str(args.iterations), "--frames", str(args.frames), "--size", size, "--report"]
    if kind == "paused":
        script = cwd / "paused.json"
        script.write_text(json.dumps([{"set": {"paused": True}}]))
        command += ["--script", str(script)]
    if kind == "timed":
        command.append("--timing")
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=cwd)
    if done.returncode:
        raise SystemExit(f"paint_fps: the window failed ({kind} {size}): {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--backend", default="auto")
    p.add_argument("--cells", type=int, default=256)
    p.add_argument("--iterations", type=int, default=16)
    p.add_argument("--frames", type=int, default=120)
    p.add_argument("--sizes", default="640x400,1280x800")
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--json", help="also write the runs and the medians to this file")
    args = p.parse_args(argv)
    sizes = args.sizes.split(",")
    env = dict(os.environ)
    runs = []
    load = [os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env["FLOWLIGHT_STATE_DIR"] = str(tmp / "state")  # leave the user's autosave alone
        with a_display(env):
            image = scene_image(tmp, args.cells)
            for _ in range(args.repeat):
                for size in sizes:
                    for kind in ("paused", "running", "timed"):
                        report = run_window(env, tmp, image, args, size, kind)
                        row = {"size": size, "run": kind, "backend": report["backend"], "display": report["display"],
                               "ms_per_frame": report["ms_per_frame"], "parts_ms": report["parts_ms"],
                               "reads": report["reads"], "frames": report["frames"]}
                        runs.append(row)
                        print(json.dumps(row), flush=True)
    load.append(os.getloadavg())

    def median(size, kind, pick):
        return statistics.median(pick(r) for r in runs if r["size"] == size and r["run"] == kind)

    table = []
    for size in sizes:
        paused = median(size, "paused", lambda r: r["ms_per_frame"])
        running = median(size, "running", lambda r: r["ms_per_frame"])
        timed = median(size, "timed", lambda r: r["ms_per_frame"])
        iterations = median(size, "timed", lambda r: r["parts_ms"]["iterations"])
        display = median(size, "timed", lambda r: r["parts_ms"]["display"])
        backend = next(r["backend"] + (" (direct)" if r["display"] == "backend" else "") for r in runs if r["size"] == size)
        table.append({"size": size, "backend": backend, "paused_ms": paused, "running_ms": running, "ratio": running / paused,
                      "timed_ms": timed, "iterations_ms": iterations, "display_ms": display,
                      "window_ms": timed - iterations - display})
    print(f"\n{args.cells} x {args.cells} cells, {args.iterations} iterations per frame, {args.frames} frames a run, "
          f"median of {args.repeat}; load average {load[0][0]:.1f} before, {load[1][0]:.1f} after (1 min)\n")
    print("| window | backend | paused ms | running ms | running / paused | timed: iterations ms | display ms | window ms |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for t in table:
        print(f"| {t['size'].replace('x', ' x ')} | {t['backend']} | {t['paused_ms']:.1f} | {t['running_ms']:.1f} | "
              f"{t['ratio']:.2f} | {t['iterations_ms']:.1f} | {t['display_ms']:.1f} | {t['window_ms']:.1f} |")
    print(f"\ntarget (issue 16): running / paused <= {TARGET} at 1280 x 800 with the GL backend")
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "table": table, "load": load}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
