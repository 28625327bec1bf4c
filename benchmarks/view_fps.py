"""The 3D view's frame time by the window's own timer, running against paused (issue 17).

    .venv/bin/python benchmarks/view_fps.py [--cells 64] [--size 1280x800] [--iterations 8]
        [--frames 60] [--repeat 1] [--backend gl] [--json benchmarks/view_fps.json --doc docs/view.md]
        | --from-json FILE

A benchmark, not a test. The Cornell box without lamps at ``--cells``^3
(``cornell(n, lamps=False)``, saved as a scene file) in the real window (``flowlight
view``, its scripted mode, ``--report``) under Xvfb, llvmpipe, for ``--frames`` frames,
twice, the runs interleaved over ``--repeat`` rounds:

- ``paused``: the simulation paused, the light orbiting and the sphere moved every frame
  all the same: the window's own cost (its draw, imgui, the swap);
- ``running``: the same script running, ``--iterations`` iterations a frame: one moving
  light (the orbit, O) and one moving object (the sphere, a new position every frame).

The frame time is the report's ``ms_per_frame`` (the window's frame timer, its first five
frames left out); the medians go in a table with issue 17's target: the simulation may add
at most 50% to the frame (running / paused <= 1.5). The load average at the start and end
is recorded, since the machine is shared. Without a ``DISPLAY`` it starts a private Xvfb.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flowlight.apps.benchdoc import (
    add_output_arguments,
    check_doc,
    from_json,
    full_command,
    load_line,
    machine_state,
    measurement_words,
    write_json,
    write_section,
)
from flowlight.io.builtins import cornell
from flowlight.io.scenefiles import save_scene
from flowlight.model.errors import FlowlightError

PROGRAM = ".venv/bin/python benchmarks/view_fps.py"
TARGET = 1.5
"""Issue 17: the simulation may add at most 50% to the frame."""


def script(n: int, frames: int, paused: bool) -> list[dict]:
    """The light orbits (O) and the sphere moves to a new place every frame, along a
    small circle on the floor; ``paused`` holds the light (the sphere still moves)."""
    actions = [{"set": {"orbit": True, "paused": paused}}]
    for i in range(frames):
        angle = 2 * math.pi * i / 120
        actions.append({"sphere": [n / 3 + 0.1 * n * math.cos(angle), n * 0.72, n * 0.42 + 0.1 * n * math.sin(angle)]})
    return actions


def start_display(env: dict):
    """A private Xvfb (``-displayfd``: it picks a free display number itself)."""
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip() if select.select([pipe], [], [], 120)[0] else ""
    if not number:
        server.kill()
        raise FlowlightError("Xvfb did not start")
    env["DISPLAY"] = f":{number}"
    return server


def run_window(env, folder: Path, scene: Path, args, kind: str) -> dict:
    """One window run; its exit report."""
    path = folder / f"{kind}.json"
    path.write_text(json.dumps(script(args.cells, args.frames, kind == "paused")))
    command = [sys.executable, "-m", "flowlight.apps.view", str(scene), "--backend", args.backend, "--iterations", str(args.iterations),
               "--size", args.size, "--script", str(path), "--report"]
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=folder)
    if done.returncode:
        raise FlowlightError(f"the window failed ({kind}): {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def render(document: dict) -> str:
    machine = document["machine"]
    rows = document["runs"]
    lines = [
        f"Run {document['date_utc']} UTC, {machine['platform']}, {machine['cpu_count']} CPUs, a shared machine "
        f"(other sessions running); {load_line(machine)}",
        f"The Cornell box at {document['cells']}^3 cells, window {document['size']}, backend {rows[0]['backend']} "
        f"({rows[0]['path']} frame), {document['iterations']} iterations a frame, the light orbiting and the sphere moved "
        f"every frame, {document['frames']} frames a run, median of {document['repeat']}.",
        "",
        "| run | ms per frame | fps | light ms (last frame) | draw ms (last frame) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for kind in ("paused", "running"):
        ms = statistics.median(r["ms_per_frame"] for r in rows if r["run"] == kind)
        light = statistics.median(r["light_ms"] for r in rows if r["run"] == kind)
        draw = statistics.median(r["draw_ms"] for r in rows if r["run"] == kind)
        light_cell = "paused" if kind == "paused" else f"{light:.1f}"  # paused: the last computed frame's, before the pause
        lines.append(f"| {kind} | {ms:.1f} | {1e3 / ms:.1f} | {light_cell} | {draw:.1f} |")
    paused = statistics.median(r["ms_per_frame"] for r in rows if r["run"] == "paused")
    running = statistics.median(r["ms_per_frame"] for r in rows if r["run"] == "running")
    ratio = running / paused
    verdict = "meets" if ratio <= TARGET else "misses"
    lines += ["", f"Running / paused: {ratio:.2f}; the target (issue 17) is at most {TARGET}: this run {verdict} it. "
              "The draw's time includes reading the light back and uploading it, which the moved sphere asks for every "
              "frame, paused or not; the rest of a frame is the window's own (imgui, the swap, Xvfb)."]
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="view_fps.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cells", type=int, default=64)
    parser.add_argument("--size", default="1280x800")
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--backend", default="gl")
    add_output_arguments(parser, "benchmarks/view_fps.json")
    return parser


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    check_doc(args)
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    env = dict(os.environ)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scene = folder / f"cornell{args.cells}.npz"
        save_scene(scene, cornell(args.cells, lamps=False).replace(name=f"cornell-{args.cells}"))
        server = None if env.get("DISPLAY") else start_display(env)
        try:
            for _ in range(args.repeat):
                for kind in ("paused", "running"):
                    report = run_window(env, folder, scene, args, kind)
                    row = {"run": kind, **{k: report[k] for k in ("ms_per_frame", "fps", "light_ms", "draw_ms", "frames", "backend", "path")}}
                    runs.append(row)
                    print(json.dumps(row), flush=True)
        finally:
            if server is not None:
                server.terminate()
                server.wait()
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(command=full_command(PROGRAM, words, args.json, args.doc), date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                    machine=machine, cells=args.cells, size=args.size, iterations=args.iterations, frames=args.frames,
                    repeat=args.repeat, runs=runs)
    if args.json:
        write_json(args.json, document)
        print(f"wrote {args.json}")
    if args.doc:
        write_section(args.doc, args.json, PROGRAM, words, render(document))
    print(render(document), end="")
    return 0


def main(argv=None) -> int:
    try:
        return run(_parser().parse_args(argv))
    except FlowlightError as exc:
        print(f"view_fps.py: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
