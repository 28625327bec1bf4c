"""The 3D view's frame time by the window's own timer: running against paused (issue 17),
drawn straight from the GL backend's textures (resident) against read back; where a
frame's time goes (``--table parts``) and issue 24's targets (``--table targets``).

    .venv/bin/python benchmarks/view_fps.py [--table fps|parts|targets] [--cells 64] [--size 1280x800]
        [--iterations 8] [--frames 60] [--repeat 1] [--backend gl] [--runs paused,resident,readback,...]
        [--json benchmarks/view_fps.json --doc docs/view.md] | --from-json FILE

``--table parts`` and ``--table targets`` are :mod:`view_speed`'s (beside this file).

A benchmark, not a test. The Cornell box without lamps at ``--cells``^3
(``cornell(n, lamps=False)``, as ``builtin:cornell-bounce`` but ``--cells`` a side, saved
as a scene file) in the real window (``flowlight view``, its scripted mode,
``--report``, ``--fresh`` with a state folder of its own) under Xvfb, llvmpipe, for
``--frames`` frames in each of these runs, interleaved over ``--repeat`` rounds (all of
:data:`RUNS` unless ``--runs`` names some):

- ``paused``: the simulation paused, the light orbiting and the sphere moved every frame
  all the same, resident display, per pixel: the window's own cost (its draw, imgui, the
  swap);
- ``resident``: the same script running, ``--iterations`` iterations a frame: one moving
  light (the orbit, O) and one moving object (the sphere, a new position every frame),
  drawn from the backend's textures (``--display auto``, the default), per pixel;
- ``readback``: the same, ``--display readback`` (the light read back and uploaded each
  changed frame: the baseline);
- ``resident fixed-function``, ``readback fixed-function``: those two with
  ``--mode fixed-function`` (the objects' eight lights, the walls' vertex colours).

The frame time is the report's ``ms_per_frame`` (the window's frame timer, its first five
frames left out), with the last frame's light time and the mean read-out and draw time
(the window's clock around them, not waiting for the GPU: the draw's GPU work may land
in the swap; the frame time holds it all). The medians go in a table with issue 17's
target for the default display: the simulation may add at most 50% to the frame
(resident running / paused <= 1.5). The load average at the start and end is recorded,
since the machine is shared. Without a ``DISPLAY`` it starts a private Xvfb.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flowlight.apps.benchdoc import (
    publish,
    script_main,
    add_output_arguments,
    check_doc,
    from_json,
    full_command,
    load_line,
    machine_state,
    measurement_words,
)
from flowlight.apps.desktop import a_display
from flowlight.io.builtins import cornell
from flowlight.io.scenefiles import save_scene
from flowlight.model.errors import FlowlightError

PROGRAM = ".venv/bin/python benchmarks/view_fps.py"
TARGET = 1.5
"""Issue 17: the simulation may add at most 50% to the frame."""
RUNS = {
    "paused": ("auto", "pixel", True),
    "resident": ("auto", "pixel", False),
    "readback": ("readback", "pixel", False),
    "resident fixed-function": ("auto", "fixed-function", False),
    "readback fixed-function": ("readback", "fixed-function", False),
}
"""A run's name -> (``--display``, ``--mode``, paused)."""
RATIO = ("resident", "paused")
"""Issue 17's ratio: the default display running over paused."""


def script(n: int, frames: int, paused: bool) -> list[dict]:
    """The light orbits (O) and the sphere (the selected object) moves to a new place
    every frame, along a small circle on the floor; ``paused`` holds the light (the
    sphere still moves)."""
    actions = [{"set": {"orbit": True, "paused": paused}}]
    for i in range(frames):
        angle = 2 * math.pi * i / 120
        actions.append({"object": [n / 3 + 0.1 * n * math.cos(angle), n * 0.72, n * 0.42 + 0.1 * n * math.sin(angle)]})
    return actions


def run_window(env, folder: Path, scene: Path, args, kind: str) -> dict:
    """One window run; its exit report."""
    display, mode, paused = RUNS[kind]
    path = folder / f"{kind.replace(' ', '-')}.json"
    path.write_text(json.dumps(script(args.cells, args.frames, paused)))
    command = [sys.executable, "-m", "flowlight.apps.view", str(scene), "--backend", args.backend, "--display", display,
               "--mode", mode, "--iterations", str(args.iterations), "--size", args.size, "--script", str(path), "--report", "--fresh"]
    done = subprocess.run(command, env=dict(env, FLOWLIGHT_STATE_DIR=str(folder)), capture_output=True, text=True, cwd=folder)
    if done.returncode:
        raise FlowlightError(f"the window failed ({kind}): {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def _median(rows, kind, key):
    return statistics.median(r[key] for r in rows if r["run"] == kind)


def render(document: dict) -> str:
    machine = document["machine"]
    rows = document["runs"]
    kinds = [kind for kind in RUNS if any(r["run"] == kind for r in rows)]
    lines = [
        f"Run {document['date_utc']} UTC, {machine['platform']}, {machine['cpu_count']} CPUs; "
        f"{load_line(machine)}",
        f"The Cornell box at {document['cells']}^3 cells, window {document['size']}, backend {rows[0]['backend']} "
        f"({rows[0]['path']} frame), {document['iterations']} iterations a frame, the light orbiting and the sphere moved "
        f"every frame, {document['frames']} frames a run, median of {document['repeat']}.",
        "",
        "| run | display | objects | ms per frame | fps | light ms (last frame) | read-out and draw ms (mean) |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for kind in kinds:
        ms = _median(rows, kind, "ms_per_frame")
        light = _median(rows, kind, "light_ms")
        draw = _median(rows, kind, "draw_ms_mean")
        first = next(r for r in rows if r["run"] == kind)
        light_cell = "paused" if RUNS[kind][2] else f"{light:.1f}"  # paused: the last computed frame's, before the pause
        lines.append(f"| {kind} | {first['display']} | {first['mode']} | {ms:.1f} | {1e3 / ms:.1f} | {light_cell} | {draw:.1f} |")
    lines.append("")
    if all(kind in kinds for kind in RATIO):
        ratio = _median(rows, RATIO[0], "ms_per_frame") / _median(rows, RATIO[1], "ms_per_frame")
        verdict = "meets" if ratio <= TARGET else "misses"
        text = (f"Running / paused, the default (resident) display: {ratio:.2f}; the target (issue 17) is at most {TARGET}: "
                f"this run {verdict} it.")
        if "readback" in kinds:
            text += f" Read back, running / paused: {_median(rows, 'readback', 'ms_per_frame') / _median(rows, RATIO[1], 'ms_per_frame'):.2f}."
        lines.append(text + " The read-out and draw time includes, read back, reading the light back and uploading it, "
                     "which the moved sphere asks for every frame, paused or not; the rest of a frame is the window's own "
                     "(imgui, the swap, Xvfb).")
    else:
        lines.append("Issue 17's ratio needs the runs paused and resident; this document has "
                     f"{', '.join(kinds)}.")
    return "\n".join(lines) + "\n"


def _runs(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in RUNS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"runs are some of {', '.join(RUNS)} (comma separated), not {text!r}")
    return names


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="view_fps.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cells", type=int, default=64)
    parser.add_argument("--size", default="1280x800")
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--backend", default="gl")
    parser.add_argument("--runs", type=_runs, default=list(RUNS), help=f"which runs, comma separated (default all: {', '.join(RUNS)})")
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
        with a_display(env):
            for _ in range(args.repeat):
                for kind in [k for k in RUNS if k in args.runs]:
                    report = run_window(env, folder, scene, args, kind)
                    row = {"run": kind, **{k: report[k] for k in ("display", "mode", "ms_per_frame", "fps", "light_ms", "draw_ms",
                                                                 "draw_ms_mean", "frames", "backend", "path")}}
                    runs.append(row)
                    print(json.dumps(row), flush=True)
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(command=full_command(PROGRAM, words, args.json, args.doc), date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                    machine=machine, cells=args.cells, size=args.size, iterations=args.iterations, frames=args.frames,
                    repeat=args.repeat, runs=runs)
    publish(args, document, PROGRAM, words, render(document))
    print(render(document), end="")
    return 0


main = script_main(run, _parser, "view_fps.py")


if __name__ == "__main__":
    raise SystemExit(main())
