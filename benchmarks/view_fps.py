"""The 3D view's frame time by the window's own timer: running against paused (issue 17),
drawn straight from the GL backend's textures (resident) against read back; where a
frame's time goes (``--table parts``) and issue 24's targets (``--table targets``).

    .venv/bin/python benchmarks/view_fps.py [--table fps|parts|targets|engines] [--cells 64] [--size 1280x800]
        [--iterations 8] [--frames 60] [--repeat 1] [--backend ENGINE] [--runs paused,resident,readback,...]
        [--json benchmarks/view_fps.json --doc docs/view.md] | --from-json FILE

``--backend``: the view's engine (``gl`` for the fps table by default; for parts and
targets the window's own default, ``auto``, which chooses by a trial as the window opens).

``--table parts`` (docs/view.md, ``benchmarks/view_parts.json``): where a frame goes on
this machine. The view at ``--size`` with the light and the sphere moving, ``--timing``
(each part waits for the GPU, so it holds its own GPU work), at render scale 1 and 0.5,
on builtin:cornell-bounce (24^3) and the ``--cells`` Cornell box: the report's parts (the
light, the read-out, the 3D view, imgui's controls and draw, the swap); the 3D view's
draw on a headless context with parts of its per-pixel program taken away
(:func:`flowlight.apps.view.speed.draw_costs`); and the simplest frame a window has
here, cleared and swapped with nothing drawn (:func:`~flowlight.apps.view.speed.bare_window`),
at ``--size`` and at half its sides.

``--table engines`` (docs/benchmarks.md, ``benchmarks/view_engines.json``): issue 24's item 4,
the light on the GL engine (resident: drawn from its textures) against OpenCL (read back
and uploaded), each round alternating them: the view on builtin:cornell-bounce with the
light and the sphere moving at render scale 0.5, and the paint demo on builtin:room
painting (both windows' ``--backend auto`` too, which chooses by a trial at the start), all with
``--timing``; the frame and its parts per engine.

``--table targets`` (docs/benchmarks.md and docs/view.md, ``benchmarks/view_targets.json``):
issue 24's window targets, each run against its baseline in the same run: the view at
``--size`` on builtin:cornell-bounce and on the ``--cells`` Cornell box, the light and the
sphere moving, at the automatic render scale (the default) and at scale 1; the paint demo
at ``--size`` painting (builtin:room, a wall stroke every frame); and the bare window's
rate, the limit.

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
from flowlight.apps.view import speed
from flowlight.io.builtins import cornell
from flowlight.io.scenefiles import save_scene
from flowlight.model.errors import FlowlightError

PROGRAM = ".venv/bin/python benchmarks/view_fps.py"
TARGET = 1.5
"""Issue 17: the simulation may add at most 50% to the frame."""
TARGET_FPS = {"view 24": 30.0, "view 64": 15.0, "paint": 30.0}
"""Issue 24: the frame rates to reach at 1280 x 800."""
PARTS = ("light", "iterations", "read-out", "window clear", "display", "3D view", "controls", "imgui draw", "swap", "events", "imgui wait", "screenshot")
"""The windows' parts of a frame (flowlight.apps.pacing.FrameParts), in the order of a frame: the
view's light, read-out and 3D view, the paint demo's iterations and display, then both windows' own."""
ENGINES = ("gl", "opencl")
"""``--table engines``: the engines of the light compared, alternated in each round."""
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
    parser.add_argument("--backend", default=None, help="the view's engine: gl, opencl, numpy or auto (default: gl for the "
                        "fps table, auto, the window's own default, for parts and targets)")
    parser.add_argument("--runs", type=_runs, default=list(RUNS), help=f"which runs, comma separated (default all: {', '.join(RUNS)})")
    parser.add_argument("--table", choices=("fps", "parts", "targets", "engines"), default="fps",
                        help="fps: issue 17's runs (default); parts: where a frame goes; targets: issue 24's window targets; "
                        "engines: the light on gl against opencl in both windows")
    add_output_arguments(parser, "benchmarks/view_fps.json")
    return parser


def render_any(document: dict) -> str:
    """The table of a document of any ``--table``."""
    table = document.get("table", "fps")
    renders = {"fps": render, "parts": render_parts, "targets": render_targets, "engines": render_engines}
    return renders[table](document)


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render_any)
    words = measurement_words(parser, args)
    check_doc(args)
    if args.backend is None:
        args.backend = "auto" if args.table in ("parts", "targets") else "gl"
    if args.table == "engines":
        return measure_engines(args, words)
    if args.table != "fps":
        return measure_speed(args, words)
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


# ------------------------------------------------------------------ issue 24: parts and targets
def _scenes(folder: Path, cells: int) -> list[tuple[str, str, int]]:
    """(label, scene argument, cells a side): builtin:cornell-bounce and the Cornell box at ``cells``."""
    path = folder / f"cornell{cells}.npz"
    save_scene(path, cornell(cells, lamps=False).replace(name=f"cornell-{cells}"))
    return [("view 24", "builtin:cornell-bounce", 24), (f"view {cells}", str(path), cells)]


def _view_row(report: dict, **fields) -> dict:
    keep = ("ms_per_frame", "fps", "fps_shown", "render_scale", "view_pixels", "view", "parts_ms", "backend", "path", "display", "frames")
    return {**fields, **{k: report[k] for k in keep}}


def measure_speed(args: argparse.Namespace, words: list[str]) -> int:
    """``--table parts`` or ``--table targets`` (see the module), written and rendered."""
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    env, rows = dict(os.environ), []
    size = f"{args.size[0]}x{args.size[1]}" if isinstance(args.size, tuple) else args.size
    w, h = (int(v) for v in size.split("x"))
    common = ["--backend", args.backend, "--iterations", str(args.iterations), "--size", size]
    with tempfile.TemporaryDirectory() as tmp, a_display(env):
        folder = Path(tmp)
        scenes = _scenes(folder, args.cells)
        for _ in range(args.repeat):
            for label, scene, n in scenes:
                scales = ("1", "0.5") if args.table == "parts" else ("1", "auto")
                for scale in scales:
                    extra = [*common, "--render-scale", scale] + (["--timing"] if args.table == "parts" else [])
                    rows.append(_view_row(speed.window_run(env, folder, scene, n, args.frames, extra), run=label, scale=scale))
                    print(json.dumps(rows[-1]), flush=True)
            if args.table == "targets":
                report = speed.paint_run(env, folder, args.frames, ["--backend", "auto", "--size", size])
                rows.append({"run": "paint", "scale": "", "ms_per_frame": report["ms_per_frame"], "fps": report["fps"],
                             "fps_shown": report["fps_shown"], "backend": report["backend"], "display": report["display"]})
                print(json.dumps(rows[-1]), flush=True)
            for bare in ([size] if args.table == "targets" else [size, f"{w // 2}x{h // 2}"]):
                ms = speed.bare_run(env, folder, bare, max(30, args.frames))
                rows.append({"run": "bare window", "size": bare, "ms_per_frame": ms, "fps": 1e3 / ms})
                print(json.dumps(rows[-1]), flush=True)
    costs = []
    if args.table == "parts":
        from flowlight.io.builtins import builtin_scene

        for label, _, n in scenes:
            first = next(r for r in rows if r["run"] == label and r["scale"] == "1")
            scene = builtin_scene("cornell-bounce") if n == 24 else cornell(n, lamps=False)
            costs.append({"run": label, **speed.draw_costs(scene, (int(first["view"][2]), int(first["view"][3])))})
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(command=full_command(PROGRAM, words, args.json, args.doc), table=args.table,
                    date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), machine=machine, cells=args.cells, size=size,
                    iterations=args.iterations, frames=args.frames, repeat=args.repeat, runs=rows, draw_costs=costs)
    body = render_any(document)
    publish(args, document, PROGRAM, words, body)
    print(body, end="")
    return 0


def measure_engines(args: argparse.Namespace, words: list[str]) -> int:
    """``--table engines`` (see the module), written and rendered."""
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    env, rows = dict(os.environ), []
    size = f"{args.size[0]}x{args.size[1]}" if isinstance(args.size, tuple) else args.size
    with tempfile.TemporaryDirectory() as tmp, a_display(env):
        folder = Path(tmp)
        for _ in range(args.repeat):
            for engine in (*ENGINES, "auto"):
                extra = ["--backend", engine, "--iterations", str(args.iterations), "--size", size, "--render-scale", "0.5", "--timing"]
                report = speed.window_run(env, folder, "builtin:cornell-bounce", 24, args.frames, extra)
                rows.append(_view_row(report, run=f"view 24 {engine}", scale="0.5", engine=report.get("engine"), load=os.getloadavg()[0]))
                print(json.dumps(rows[-1]), flush=True)
            for engine in (*ENGINES, "auto"):
                report = speed.paint_run(env, folder, args.frames, ["--backend", engine, "--size", size, "--timing"])
                rows.append({"run": f"paint {engine}", "ms_per_frame": report["ms_per_frame"], "fps": report["fps"],
                             "parts_ms": report["parts_ms"], "backend": report["backend"], "display": report["display"],
                             "engine": report["engine"], "load": os.getloadavg()[0]})
                print(json.dumps(rows[-1]), flush=True)
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(command=full_command(PROGRAM, words, args.json, args.doc), table="engines",
                    date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), machine=machine, size=size,
                    iterations=args.iterations, frames=args.frames, repeat=args.repeat, runs=rows)
    body = render_any(document)
    publish(args, document, PROGRAM, words, body)
    print(body, end="")
    return 0


def render_engines(document: dict) -> str:
    """The light on each engine, both windows: the parts (ms, medians) by run."""
    rows = document["runs"]
    runs = list(dict.fromkeys(r["run"] for r in rows))
    names = [p for p in PARTS if any(p in r.get("parts_ms", {}) for r in rows)]

    def label(run):
        first = next(r for r in rows if r["run"] == run)
        how = "resident" if first["display"] in ("resident", "backend") else "read back"
        return f"{run.replace(' auto', ' auto: ' + first['backend'])} ({how})"

    header = [f"Run {document['date_utc']} UTC, {document['machine']['platform']}, {document['machine']['cpu_count']} CPUs; "
              f"{load_line(document['machine'])}",
              f"Window {document['size']}, {document['frames']} frames a run, median of {document['repeat']}, the engines alternated "
              f"in each round; the view on builtin:cornell-bounce (24^3), the light orbiting and the sphere moved every frame, "
              f"render scale 0.5, {document['iterations']} iterations a frame; the paint demo on builtin:room, a wall stroke every "
              "frame, 16 iterations a frame. Each part waits for the GPU (`--timing`).", ""]
    lines = header + ["| part, ms | " + " | ".join(label(run) for run in runs) + " |", "| --- |" + " ---: |" * len(runs)]
    for name in names:
        parted = [{**r, "v": r["parts_ms"][name]} for r in rows if name in r.get("parts_ms", {})]
        cells = [_med(parted, "v", run=run) for run in runs]
        lines.append(f"| {name} | " + " | ".join("" if c is None else f"{c:.1f}" for c in cells) + " |")
    lines.append("| **frame** | " + " | ".join(f"**{_med(rows, run=run):.1f}**" for run in runs) + " |")
    for run, window in (("view 24 auto", "view's"), ("paint auto", "paint demo's")):
        trials = [r["engine"] for r in rows if r["run"] == run and r.get("engine")]
        if trials:
            lines += ["", f"The {window} `--backend auto` trial at each start (a frame's light, median of three, ms): "
                      + "; ".join(", ".join(f"{k} {v:.1f}" for k, v in t["ms"].items()) + f" (chose {t['backend']})" for t in trials) + "."]
    return "\n".join(lines) + "\n"


def _med(rows, key="ms_per_frame", **match):
    picked = [r[key] for r in rows if all(r.get(k) == v for k, v in match.items())]
    return statistics.median(picked) if picked else None


def _header(document: dict) -> list[str]:
    machine = document["machine"]
    return [f"Run {document['date_utc']} UTC, {machine['platform']}, {machine['cpu_count']} CPUs; {load_line(machine)}",
            f"Window {document['size']}, the light orbiting and the sphere moved every frame, {document['iterations']} iterations "
            f"a frame, {document['frames']} frames a run, median of {document['repeat']}.", ""]


def render_parts(document: dict) -> str:
    """Where a frame goes: the parts by run, the draw's costs, the bare window."""
    rows = document["runs"]
    views = [(r["run"], r["scale"]) for r in rows if r["run"].startswith("view")]
    views = list(dict.fromkeys(views))
    names = [p for p in PARTS if any(p in r.get("parts_ms", {}) for r in rows)]
    engines = "; ".join(f"{run}: {r['backend']} ({'resident' if r['display'] in ('resident', 'backend') else 'read back'})"
                        for run, r in {r["run"]: r for r in rows if r["run"].startswith("view")}.items())
    lines = _header(document) + [
        "Each part waits for the GPU (`--timing`), so it holds its own GPU work (llvmpipe draws on the CPU's cores). "
        f"The light's engine: {engines}.", "",
        "| part, ms | " + " | ".join(f"{run} ({next(r['view_pixels'] for r in rows if (r['run'], r['scale']) == (run, s))[0]} x "
                                       f"{next(r['view_pixels'] for r in rows if (r['run'], r['scale']) == (run, s))[1]} px)"
                                       for run, s in views) + " |",
        "| --- |" + " ---: |" * len(views)]
    for name in names:
        parted = [{**r, "v": r["parts_ms"].get(name, 0.0)} for r in rows if "parts_ms" in r]
        cells = [_med(parted, "v", run=run, scale=s) for run, s in views]
        lines.append(f"| {name} | " + " | ".join(f"{c:.1f}" for c in cells) + " |")
    frame = [_med(rows, run=run, scale=s) for run, s in views]
    lines.append("| **frame** | " + " | ".join(f"**{c:.1f}**" for c in frame) + " |")
    lines += ["", "The 3D view's draw alone, headless (the window's driver, llvmpipe), best of 5, ms:", ""]
    costs = document.get("draw_costs", [])
    if costs:
        keys = [k for k in costs[0] if k not in ("run", "size", "wall_triangles", "merged_triangles")]

        def walls(c):  # a document from before the walls were merged has no merged count
            merged = f", {c['merged_triangles']} merged" if "merged_triangles" in c else ""
            return f"{c['wall_triangles']} wall triangles{merged}"
        lines += ["| draw | " + " | ".join(f"{c['run']} ({c['size'][0]} x {c['size'][1]}, {walls(c)})" for c in costs) + " |",
                  "| --- |" + " ---: |" * len(costs)]
        for key in keys:
            lines.append(f"| {key} | " + " | ".join(f"{c[key]:.1f}" for c in costs) + " |")
    bare = [r for r in rows if r["run"] == "bare window"]
    sizes = list(dict.fromkeys(r["size"] for r in bare))
    lines += ["", "The simplest frame of a window here (hello_imgui's runner: the window cleared and swapped, nothing drawn): "
              + "; ".join(f"{size}: {_med(bare, size=size):.1f} ms ({1e3 / _med(bare, size=size):.1f} fps)" for size in sizes) + "."]
    return "\n".join(lines) + "\n"


def render_targets(document: dict) -> str:
    """Issue 24's window targets: each run's rate against its target and baseline."""
    rows = document["runs"]
    lines = _header(document) + [
        "The rate is the one on screen at the run's end (the window's timer over its last 60 frames: an automatic scale has "
        "settled by then); the mean over the whole run (first five frames left out) beside it.", "",
        "| what | render scale | fps (last 60 frames) | ms per frame | fps (whole run) | target fps | met |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
    for run in dict.fromkeys(r["run"] for r in rows if r["run"] != "bare window"):
        for scale in dict.fromkeys(r["scale"] for r in rows if r["run"] == run):
            fps = _med(rows, "fps_shown", run=run, scale=scale)
            whole = _med(rows, run=run, scale=scale)
            shown = _med(rows, "render_scale", run=run, scale=scale) if run.startswith("view") else None
            label = "" if shown is None else (f"auto ({shown:.2f} at the end)" if scale == "auto" else scale)
            target = TARGET_FPS.get(run, TARGET_FPS["view 64"] if run.startswith("view") else None)
            what = "flowlight paint, builtin:room, painting" if run == "paint" else f"flowlight view, Cornell box {run.split()[1]}^3"
            lines.append(f"| {what} | {label} | {fps:.1f} | {1e3 / fps:.1f} | {1e3 / whole:.1f} | {target:g} | {'yes' if fps >= target else 'no'} |")
    bare = _med(rows, run="bare window")
    lines += ["", f"The limit: the simplest frame of a window at {document['size']} here (cleared and swapped, nothing drawn) "
              f"takes {bare:.1f} ms ({1e3 / bare:.1f} fps): no window frame at this size is faster on this machine, whatever it draws."]
    best = []
    for run in dict.fromkeys(r["run"] for r in rows if r["run"] != "bare window"):
        fps = max(_med(rows, "fps_shown", run=run, scale=scale) for scale in dict.fromkeys(r["scale"] for r in rows if r["run"] == run))
        target = TARGET_FPS.get(run, TARGET_FPS["view 64"])
        best.append(f"{run}: {fps:.1f} of {target:g} fps ({fps / target:.0%} of the target, {fps / (1e3 / bare):.0%} of the bare window's rate)")
    lines.append("How close, the best run of each: " + "; ".join(best) + ".")
    return "\n".join(lines) + "\n"


main = script_main(run, _parser, "view_fps.py")


if __name__ == "__main__":
    raise SystemExit(main())
