"""The classroom paint demo's frame time and its parts, by the demo's own frame timer.

    .venv/bin/python benchmarks/paint_fps.py [--backend gl,opencl,auto] [--scene bench|room] [--painting]
        [--sizes 640x400,1280x800] [--cells 256] [--iterations 16] [--frames 120] [--repeat 1] [--json FILE]
        [--against DIR]

A benchmark, not a test. On ``--scene bench`` (the default: a ``--cells`` square scene,
two rooms, a door, three lamps) or ``room`` (the demo's builtin:room, 96 x 48), with
``--painting`` a wall stroke every frame (the scene changes as when a class paints),
for each window size and each ``--backend`` named (a comma list: the engines are
alternated, A B A B, in each round, so the machine's load falls on all alike), it runs
the real window three times for ``--frames`` frames:

- ``paused``: the simulation paused: the window alone, drawing the still light;
- ``running``: ``--iterations`` iterations per frame: the frame as a class sees it;
- ``timed``: the same with ``--timing``, which waits for the GPU after each part so
  that the report's parts hold their GPU work: the iterations (the light, read back
  where the engine is not the window's GL), the display of the canvases, imgui's
  controls, imgui's draw and the swap.

The medians of the ``--repeat`` rounds are printed, one JSON line per run and a Markdown
table with the target of issue 16 (the running frame at most 1.3 times the paused
frame) and issue 24's 30 fps; ``auto``'s rows say what its trial chose and measured. The
load average is printed with it, since the machine is shared. Without a ``DISPLAY`` it
starts a private Xvfb. ``--against DIR`` runs every window a second time from another
checkout of flowlight (``git worktree add DIR COMMIT``: its ``flowlight`` first on
``PYTHONPATH``), right after this one's, so that a change and its baseline are measured in
one run, alternated; its rows are marked ``(DIR)``. docs/paint.md has the figures.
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
from flowlight.io.files import atomic_path

TARGET = 1.3
"""Issue 16's target: the frame with the GL backend at most 1.3 x the paused window's, at 1280 x 800."""
TARGET_FPS = 30.0
"""Issue 24's target: the paint demo at 30 frames a second at 1280 x 800, painting."""
PARTS = ("iterations", "display", "controls", "imgui draw", "swap")
"""The timed run's parts in the table (flowlight.apps.pacing.FrameParts, the window's marks)."""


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


def script(frames: int, painting: bool, paused: bool) -> list[dict]:
    """The run's script: paused or not, with ``painting`` a wall stroke every frame
    (flowlight.apps.view.speed.paint_script, issue 24's paint target)."""
    from flowlight.apps.view.speed import paint_script

    return ([{"set": {"paused": True}}] if paused else []) + (paint_script(frames) if painting else [])


def run_window(env, cwd: Path, scene: str, args, backend: str, size: str, kind: str, tree: str = "") -> dict:
    """One window run; its exit report."""
    command = [sys.executable, "-m", "flowlight.apps.paint", scene, "--fresh", "--backend", backend, "--iterations",
               str(args.iterations), "--frames", str(args.frames), "--size", size, "--report"]
    actions = script(args.frames, args.painting, kind == "paused")
    if actions:
        path = cwd / "script.json"
        path.write_text(json.dumps(actions))
        command += ["--script", str(path)]
    if kind == "timed":
        command.append("--timing")
    if tree:  # the other checkout's flowlight, first on the path
        env = dict(env, PYTHONPATH=os.pathsep.join(filter(None, (tree, env.get("PYTHONPATH", "")))))
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=cwd)
    if done.returncode:
        raise SystemExit(f"paint_fps: the window failed ({backend} {kind} {size}): {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--backend", default="auto", help="one engine or a comma list, alternated (auto, gl, opencl, numpy)")
    p.add_argument("--scene", choices=("bench", "room"), default="bench")
    p.add_argument("--painting", action="store_true", help="a wall stroke every frame")
    p.add_argument("--cells", type=int, default=256)
    p.add_argument("--iterations", type=int, default=16)
    p.add_argument("--frames", type=int, default=120)
    p.add_argument("--sizes", default="640x400,1280x800")
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--json", help="also write the runs and the medians to this file")
    p.add_argument("--against", help="another checkout of flowlight (a baseline), each window run from it too, alternated")
    args = p.parse_args(argv)
    sizes = args.sizes.split(",")
    trees = ["", str(Path(args.against).resolve())] if args.against else [""]
    backends = [f"{b}@{t}" if t else b for b in args.backend.split(",") for t in trees]
    env = dict(os.environ)
    runs = []
    load = [os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env["FLOWLIGHT_STATE_DIR"] = str(tmp / "state")  # leave the user's autosave alone
        with a_display(env):
            scene = "room" if args.scene == "room" else str(scene_image(tmp, args.cells))
            for _ in range(args.repeat):
                for size in sizes:
                    for kind in ("paused", "running", "timed"):
                        for asked in backends:
                            backend, _, tree = asked.partition("@")
                            report = run_window(env, tmp, scene, args, backend, size, kind, tree)
                            row = {"size": size, "asked": asked, "run": kind, "backend": report["backend"],
                                   "display": report["display"], "ms_per_frame": report["ms_per_frame"],
                                   "parts_ms": report["parts_ms"], "reads": report["reads"], "frames": report["frames"],
                                   "engine": report.get("engine"), "load": os.getloadavg()[0]}
                            runs.append(row)
                            print(json.dumps(row), flush=True)
    load.append(os.getloadavg())

    def median(size, asked, kind, pick):
        return statistics.median(pick(r) for r in runs if r["size"] == size and r["asked"] == asked and r["run"] == kind)

    table = []
    for size in sizes:
        for asked in backends:
            paused = median(size, asked, "paused", lambda r: r["ms_per_frame"])
            running = median(size, asked, "running", lambda r: r["ms_per_frame"])
            timed = median(size, asked, "timed", lambda r: r["ms_per_frame"])
            parts = {name: median(size, asked, "timed", lambda r: r["parts_ms"].get(name, 0.0)) for name in PARTS}
            first = next(r for r in runs if r["size"] == size and r["asked"] == asked and r["run"] == "running")
            engine = first["backend"] + (" (direct)" if first["display"] == "backend" else " (read back)")
            if asked.startswith("auto") and (first.get("engine") or {}).get("ms"):
                engine = f"auto: {engine}, trial " + ", ".join(f"{k} {v:.1f} ms" for k, v in first["engine"]["ms"].items())
            if "@" in asked:
                engine += f" ({asked.partition('@')[2]})"
            table.append({"size": size, "backend": engine, "paused_ms": paused, "running_ms": running, "ratio": running / paused,
                          "fps": 1e3 / running, "timed_ms": timed, "parts_ms": parts})
    what = "builtin:room (96 x 48 cells)" if args.scene == "room" else f"{args.cells} x {args.cells} cells"
    print(f"\n{what}{', a wall stroke every frame' if args.painting else ''}, {args.iterations} iterations per frame, "
          f"{args.frames} frames a run, engines alternated, median of {args.repeat}; "
          f"load average {load[0][0]:.1f} before, {load[1][0]:.1f} after (1 min)\n")
    print("| window | engine | paused ms | running ms | fps | running / paused | timed: " + " ms | ".join(PARTS) + " ms |")
    print("| --- | --- |" + " ---: |" * (4 + len(PARTS)))
    for t in table:
        print(f"| {t['size'].replace('x', ' x ')} | {t['backend']} | {t['paused_ms']:.1f} | {t['running_ms']:.1f} | {t['fps']:.1f} | "
              f"{t['ratio']:.2f} | " + " | ".join(f"{t['parts_ms'][name]:.1f}" for name in PARTS) + " |")
    print(f"\ntargets: running / paused <= {TARGET} at 1280 x 800 with the GL backend (issue 16); "
          f"{TARGET_FPS:g} fps at 1280 x 800 on builtin:room, painting (issue 24)")
    if args.json:
        with atomic_path(args.json) as tmp:  # never a half-written file
            Path(tmp).write_text(json.dumps({"runs": runs, "table": table, "load": load}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
