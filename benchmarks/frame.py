"""The frame of a dynamic scene, per part, today's host path beside the resident
device path (flowlight.light.dynamic), every backend, in one run.

    .venv/bin/python benchmarks/frame.py [--sizes 2d-256 2d-1024 3d-32 3d-64 3d-128]
        [--backends numpy opencl gl] [--iterations 16] [--frames 3] [--quick]
        [--lpv-sizes 2d-256 3d-32 3d-64] [--lpv-steps 8] [--lpv-only]
        [--json benchmarks/frame.json --doc docs/benchmarks.md] | --from-json FILE

The scene: the Cornell box (3D, ``cornell(n, lamps=False)``) or its 2D slice, lit by
one point light moved every frame and a sphere moved every frame, 16 iterations a
frame. Each part is timed with a wait after it (best of ``--frames`` frames after one
warm-up frame): objects (written into T), direct light, emission (the device fuses the
direct light into it), upload (the host path's scene upload), iterations, and display
(the read back of the light: numpy and OpenCL; GL hands its texture to a display in
its own context instead, ``GLBackend.light_view``, so its display is 0 here). GL runs
unpacked (``pack="off"``), the layout with a resident frame.

The lpv section: the same scene and motion on ``Simulation(model="lpv")`` at its
authors' operating point, ``scheme="accumulate"`` with ``--lpv-steps`` propagation steps
a frame from each frame's own injection (8, Kaplanyan and Dachsbacher's for 32^3
cascades), the device frame (``kernels/lpv_frame.cl``, ``shaders/lpv/frame_injection.frag``
after the flow's frame) beside the host path, at ``--lpv-sizes`` (``--lpv-sizes none``:
no lpv rows; ``--lpv-only``: no flow rows, docs/benchmarks.md's ``frame_lpv`` section).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flowlight import Scene, Simulation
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
from flowlight.backends import get_backend
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight
from flowlight.light.dynamic import PARTS, DynamicSimulation
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError
from flowlight.model.objects import Sphere

PROGRAM = ".venv/bin/python benchmarks/frame.py"
SIZES = ["2d-256", "2d-1024", "3d-32", "3d-64", "3d-128"]
LPV_SIZES = ["2d-256", "3d-32", "3d-64"]
COLUMNS = PARTS + ("display",)


def frame_scene(size: str) -> Scene:
    dims, n = size.split("-")
    n = int(n)
    box = cornell(n, lamps=False) if dims == "3d" else cornell(max(n // 16, 12), lamps=False)
    if dims == "3d":
        return box
    # 2D: the middle z slice of a small box, scaled up to n x n by repeating cells
    k = -(-n // box.shape[1])
    mid = box.shape[0] // 2
    t = np.kron(box.transmittance[mid], np.ones((k, k), np.float32))[:n, :n]
    t[[0, -1], :] = 0.0
    t[:, [0, -1]] = 0.0
    albedo = np.kron(box.albedo[mid], np.ones((k, k, 1), np.float32))[:n, :n]
    albedo[t > 0] = 0.0
    return Scene(transmittance=t, emission=np.zeros((n, n, 3), np.float32), albedo=albedo)


def _moving(scene: Scene, r: int):
    n = scene.shape[-1]
    c = [n / 2 + 0.37 * r, n * 0.15 + 0.21 * r] + ([n / 2] if scene.dims == 3 else [])
    s = [n / 3 + 0.29 * r, n * 0.6] + ([n / 2] if scene.dims == 3 else [])
    power = 50.0 * n * n if scene.dims == 3 else 20.0 * n
    return [PointLight(tuple(c), intensity=power)], [Sphere(tuple(s), n / 10, opacity=0.8)]


def _device_of(backend) -> str | None:
    """The OpenCL device or the GL renderer a backend runs on (None: numpy)."""
    if backend.name == "gl":
        return f"gl: {backend.ctx.info['GL_RENDERER']}"
    if backend.name == "opencl":
        return backend.describe().split(" (local size")[0]
    return None


def measure(size: str, backend: str, path: str, iterations: int, frames: int, model: str = "flow",
            scheme: str = "carry") -> dict:
    scene = frame_scene(size)
    options = None
    if backend == "gl" and model == "flow":
        from flowlight.backends.gl import GLOptions

        options = GLOptions(pack="off")
    sim = Simulation(scene, backend=backend, options=options, model=model)
    try:
        lights, objects = _moving(scene, 0)
        dyn = DynamicSimulation(sim, lights, objects, path=path, scheme=scheme)
        best = None
        for r in range(frames + 1):
            lights, objects = _moving(scene, r + 1)
            dyn.frame(iterations, lights=lights, objects=objects, timed=True)
            parts = dict(dyn.timings)
            start = time.perf_counter()
            if backend != "gl":
                sim.backend.read_light()
            parts["display"] = time.perf_counter() - start
            parts["frame"] = sum(parts.values())
            if r and (best is None or parts["frame"] < best["frame"]):
                best = parts
        device = _device_of(sim.backend)
        dyn.release()
    finally:
        sim.release()
    row = dict(size=size, backend=backend, path=dyn.path, cells=scene.cells, **best)
    if device:
        row["device"] = device  # which OpenCL device or GL renderer: a GPU run says so
    return row


def run_all(sizes, backends, iterations: int, frames: int, log=print, model: str = "flow",
            scheme: str = "carry") -> list[dict]:
    rows = []
    for size in sizes:
        for backend in backends:
            try:
                get_backend(backend)
            except BackendUnavailableError as exc:
                log(f"{backend}: skipped ({exc})")
                continue
            for path in (("host",) if backend == "numpy" else ("host", "device")):
                try:
                    row = measure(size, backend, path, iterations, frames, model, scheme)
                except (BackendUnavailableError, ResourceLimitError) as exc:
                    log(f"{size} {backend} {path} {model}: skipped ({exc})")
                    continue
                rows.append(row)
                log(f"{size} {backend} {path} {model}: frame {row['frame'] * 1e3:.1f} ms", flush=True)
    return rows


def _verdicts(rows) -> list[str]:
    by = {(r["size"], r["backend"], r["path"]): r for r in rows}
    out = []
    d = by.get(("3d-64", "opencl", "device"))
    if d:
        ratio = d["frame"] / d["iterations"]
        out.append(f"- OpenCL 64^3, whole frame against its iterations alone: {ratio:.2f}x "
                   f"(target at most 3x), {d['frame'] * 1e3:.1f} ms (target at most 33 ms): "
                   f"{'met' if ratio <= 3 and d['frame'] <= 0.033 else 'not met'}")
    for size, backend in (("3d-64", "opencl"), ("3d-128", "opencl"), ("3d-64", "gl"), ("3d-128", "gl")):
        d = by.get((size, backend, "device"))
        if d:  # issue 24: the whole frame within 1.5x of its iterations
            ratio = d["frame"] / d["iterations"]
            out.append(f"- {backend} {size.replace('3d-', '')}^3, whole frame against its iterations: {ratio:.2f}x "
                       f"(issue 24's target at most 1.5x: {'met' if ratio <= 1.5 else 'not met'})")
    for size, backend, target in (("3d-128", "opencl", 10), ("3d-64", "gl", 5), ("3d-64", "opencl", None)):
        h, d = by.get((size, backend, "host")), by.get((size, backend, "device"))
        if h and d:
            gain = h["frame"] / d["frame"]
            verdict = f" (target at least {target}x: {'met' if gain >= target else 'not met'})" if target else ""
            out.append(f"- {backend} {size.replace('3d-', '')}^3: the device frame is {gain:.1f}x faster than today's{verdict}")
    return out


def _device_line(rows) -> list[str]:
    """The devices the rows ran on, once each (JSONs before the field have none)."""
    seen = list(dict.fromkeys(r["device"] for r in rows if r.get("device")))
    return [f"Devices: {'; '.join(seen)}."] if seen else []


def _table(rows) -> list[str]:
    lines = ["| grid | backend | path | " + " | ".join(f"{c} ms" for c in COLUMNS) + " | frame ms |",
             "|---|---|---|" + "---|" * (len(COLUMNS) + 1)]
    for r in rows:
        cells = " | ".join(f"{r[c] * 1e3:.1f}" for c in COLUMNS)
        lines.append(f"| {r['size']} | {r['backend']} | {r['path']} | {cells} | {r['frame'] * 1e3:.1f} |")
    return lines


def _lpv_lines(lpv: dict | None) -> list[str]:
    """The lpv section: its table and each device frame against the host path's."""
    if not lpv or not lpv["rows"]:
        return []
    rows = lpv["rows"]
    lines = ["", f"The lpv at its authors' operating point (`model=\"lpv\"`, `scheme=\"accumulate\"`: "
                 f"{lpv['steps']} propagation steps a frame from the frame's own injection, {lpv['steps'] + 1} "
                 "iterations), the same scene and motion:", "", *_table(rows), ""]
    by = {(r["size"], r["backend"], r["path"]): r for r in rows}
    for r in rows:
        host = by.get((r["size"], r["backend"], "host"))
        if r["path"] == "device" and host:
            lines.append(f"- lpv {r['backend']} {r['size']}: the device frame {r['frame'] * 1e3:.1f} ms against the host "
                         f"path's {host['frame'] * 1e3:.1f} ms, {host['frame'] / r['frame']:.1f}x faster")
    return lines


def render(document: dict) -> str:
    machine = document["machine"]
    lines = [
        f"Run {document['date_utc']} UTC, {machine['platform']}, {machine['cpu_count']} CPUs; "
        f"{str(document['iterations']) + ' iterations a frame, ' if document['rows'] else ''}"
        "one point light and one sphere moved every frame, "
        f"best of {document['frames']} frames after a warm-up; each part timed with a wait after it.",
        load_line(machine),
        *_device_line(document["rows"] + (document.get("lpv") or {}).get("rows", [])),
    ]
    if document["rows"]:
        lines += ["", *_table(document["rows"])]
    verdicts = _verdicts(document["rows"])
    lines += [""] + ["Against the issue's targets, in this run:", ""] + verdicts if verdicts else []
    return "\n".join(lines + _lpv_lines(document.get("lpv"))) + "\n"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="frame.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", default=SIZES, help=f"of {', '.join(SIZES)} (spaces or commas)")
    parser.add_argument("--backends", nargs="+", default=["numpy", "opencl", "gl"])
    parser.add_argument("--iterations", type=int, default=16)
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="2d-256 and 3d-32 only (the lpv at the first of its sizes among them), one frame (a smoke test)")
    parser.add_argument("--lpv-sizes", nargs="+", default=LPV_SIZES,
                        help=f"the lpv section's grids, of {', '.join(SIZES)} ('none': no lpv rows)")
    parser.add_argument("--lpv-steps", type=int, default=8, help="the lpv's propagation steps a frame (accumulated)")
    parser.add_argument("--lpv-only", action="store_true", help="the lpv section alone (no flow rows)")
    add_output_arguments(parser, "frame.json")
    return parser


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    check_doc(args)
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    sizes = [s for word in args.sizes for s in word.split(",") if s]
    backends = [b for word in args.backends for b in word.split(",") if b]
    lpv_sizes = [s for word in args.lpv_sizes for s in word.split(",") if s and s != "none"]
    for option, chosen in (("--sizes", sizes), ("--lpv-sizes", lpv_sizes)):
        if set(chosen) - set(SIZES):
            raise FlowlightError(f"{option}: {', '.join(sorted(set(chosen) - set(SIZES)))} not among {', '.join(SIZES)}")
    if args.lpv_steps < 0:
        raise FlowlightError(f"--lpv-steps: {args.lpv_steps} is negative")
    sizes, frames = (["2d-256", "3d-32"], 1) if args.quick else (sizes, args.frames)
    lpv_sizes = [s for s in lpv_sizes if s in sizes][:1] if args.quick else lpv_sizes  # a smoke test: the lpv at one size
    rows = [] if args.lpv_only else run_all(sizes, backends, args.iterations, frames)
    lpv = dict(steps=args.lpv_steps, scheme="accumulate",
               rows=run_all(lpv_sizes, backends, args.lpv_steps, frames, model="lpv", scheme="accumulate"))
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(
        command=full_command(PROGRAM, words, args.json, args.doc),
        date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        machine=machine,
        iterations=args.iterations,
        frames=frames,
        rows=rows,
        lpv=lpv,
    )
    publish(args, document, PROGRAM, words, render(document))
    if not args.json:
        print(render(document), end="")
    return 0


main = script_main(run, _parser, "frame.py")


if __name__ == "__main__":
    raise SystemExit(main())
