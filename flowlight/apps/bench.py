"""Benchmarks: cells per second of any registered backend, against the memory floor.

Generic over backend *names*: every backend is made with
``get_backend(name)(scene, config)``, stepped, and waited for with its ``finish()``
method where it has one (else a final ``read_light()``), so a new backend joins the
table by being registered, without an edit here.

The floor: one iteration must at least read the light, the transmittance and write the
new light (plus dense emission or axis transmittance where a scene has them); those
bytes divided by a copy bandwidth measured in the same run give the shortest possible
time per iteration, and each result is also given as a percentage of it (above 100%
means the working set stayed in cache).

A backend or case that cannot run here (no device, no package, a precision or size the
backend refuses) is skipped with a line saying which and why, and listed in the JSON.

The command writes the JSON and, with ``--doc``, renders its tables into the doc's
section named after the JSON file (``benchmarks/results.json`` goes between
``<!-- begin: results ...-->`` and ``<!-- end: results -->``); ``--from-json FILE``
renders a committed JSON again without measuring, so that anyone can check that a doc
is its JSON's.

``flowlight bench`` calls :func:`add_arguments` and :func:`run`;
``benchmarks/run_bench.py`` calls them standalone.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np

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
from flowlight.backends import backend_names, get_backend
from flowlight.model.config import DEFAULT_KERNEL, KERNELS, FlowConfig
from flowlight.model.errors import BackendUnavailableError, FlowlightError, ResourceLimitError
from flowlight.model.scene import Scene

# How the docs name this command: from a checkout, the project's virtualenv.
PROGRAM = ".venv/bin/flowlight bench"

FULL_SIZES = ("2d-256", "2d-1024", "2d-4096", "3d-64", "3d-128", "3d-256")
QUICK_SIZES = ("2d-32", "3d-12")


@dataclass
class Result:
    """One backend on one case."""

    backend: str
    device: str
    size: str
    dims: int
    kernel: int
    channels: int
    storage: str
    cells: int
    iterations: int
    seconds_per_iteration: float
    cells_per_second: float
    bytes_per_iteration: int
    floor_seconds_per_iteration: float
    percent_of_floor: float
    speedup_over_numpy: float | None = None


# ------------------------------------------------------------------ the machine
def copy_bandwidth(megabytes: int = 256, repeat: int = 5, log=print) -> tuple[dict[str, float], dict[str, str]]:
    """Bytes per second (read plus write) of the fastest copy seen, by numpy (one core)
    and, where PyOpenCL and a device exist, by an OpenCL copy kernel (every core); and,
    for a copy that could not run here, why (also logged)."""
    n = megabytes * 2**20 // 4
    src = np.ones(n, np.float32)
    dst = np.empty_like(src)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        np.copyto(dst, src)
        best = min(best, time.perf_counter() - t)
    out = {"numpy": 2 * src.nbytes / best}
    skipped = {}
    try:
        out["opencl"] = _opencl_copy_bandwidth(src, repeat)
    except BackendUnavailableError as exc:  # no pyopencl or no device: the numpy copy is the floor
        skipped["opencl"] = str(exc)
        log(f"copy bandwidth: opencl not measured: {exc}")
    return out, skipped


def _opencl_copy_bandwidth(src: np.ndarray, repeat: int) -> float:
    from flowlight.backends.opencl import select_device

    device = select_device()  # BackendUnavailableError without pyopencl or a device
    import pyopencl as cl

    ctx = cl.Context([device])
    queue = cl.CommandQueue(ctx)
    prg = cl.Program(
        ctx, "kernel void copy(global const float4* a, global float4* b) { size_t i = get_global_id(0); b[i] = a[i]; }"
    ).build()
    mf = cl.mem_flags
    a = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=src)
    b = cl.Buffer(ctx, mf.WRITE_ONLY, size=src.nbytes)
    copy = prg.copy
    copy.set_args(a, b)
    size = (src.size // 4,)
    # large groups: PoCL's per-group overhead hides the bandwidth with small ones; a
    # power of two within the device's limit divides the power-of-two size
    local = (min(1024, 1 << (device.max_work_group_size.bit_length() - 1)),)
    cl.enqueue_nd_range_kernel(queue, copy, size, local)
    queue.finish()
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        cl.enqueue_nd_range_kernel(queue, copy, size, local)
        queue.finish()
        best = min(best, time.perf_counter() - t)
    return 2 * src.nbytes / best


# ------------------------------------------------------------------ cases
def parse_size(text: str) -> tuple[int, ...]:
    """``2d-1024`` is a 1024 x 1024 grid, ``3d-128`` a 128^3 volume."""
    try:
        dims, n = text.lower().split("-")
        shape = (int(n),) * {"2d": 2, "3d": 3}[dims]
    except (ValueError, KeyError):
        raise FlowlightError(f"sizes: {text!r} is not like 2d-1024 or 3d-128") from None
    if shape[0] < 3:
        raise FlowlightError(f"sizes: {text!r} is too small (at least 3 cells a side)")
    return shape


def bench_scene(shape: tuple[int, ...], channels: int) -> Scene:
    """A room: open space with 20% transmittance loss in every 8th plane along x and
    a few sparse lamps, so speed does not depend on where light has reached."""
    t = np.ones(shape, np.float32)
    t[..., ::8] = 0.8
    cells = np.array([[n // 4 for n in shape], [n // 2 for n in shape], [3 * n // 4 for n in shape]])
    colours = np.full((3, channels), 4.0, np.float32)
    return Scene(transmittance=t, emitter_cells=cells, emitter_colours=colours, name="bench")


def bytes_per_iteration(scene: Scene, config: FlowConfig) -> int:
    """What one iteration must move at least: read L and write L' (storage type), read
    T (and axis transmittance, dense emission, in the working precision)."""
    store = config.storage_dtype.itemsize
    real = config.compute_dtype.itemsize
    per_cell = 2 * config.channels * store + real
    if scene.axis_transmittance is not None:
        per_cell += config.dims * real
    if not scene.is_sparse:
        per_cell += config.channels * real
    return scene.cells * per_cell


def _finish(backend) -> None:
    finish = getattr(backend, "finish", None)
    if finish is not None:
        finish()
    else:
        backend.read_light()


def time_backend(name: str, scene: Scene, config: FlowConfig, seconds: float, repeat: int, max_iterations: int):
    """(iterations per batch, best seconds per iteration, describe()) of one backend."""
    backend = get_backend(name)(scene, config)
    try:
        # Start from light everywhere (no subnormal wavefront), then warm up: the first
        # launch compiles on OpenCL.
        backend.write_light(np.ones(scene.shape + (scene.channels,), np.float32))
        backend.step(1)
        _finish(backend)
        t = time.perf_counter()
        backend.step(1)
        _finish(backend)
        one = max(time.perf_counter() - t, 1e-6)
        iterations = int(max(1, min(max_iterations, seconds / one)))
        best = float("inf")
        for _ in range(repeat):
            t = time.perf_counter()
            backend.step(iterations)
            _finish(backend)
            best = min(best, (time.perf_counter() - t) / iterations)
        return iterations, best, backend.describe()
    finally:
        backend.release()


def run_cases(args, log=print) -> dict:
    """Every selected case on every selected backend; the JSON document. A backend or
    case that cannot run here is skipped with a line (``skipped ...: why``) and listed
    under ``skipped``."""
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    sizes = args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)
    bandwidth, bandwidth_skipped = copy_bandwidth(megabytes=32 if args.quick else 256, log=log)
    floor_bandwidth = max(bandwidth.values())
    log(f"copy bandwidth: " + ", ".join(f"{k} {v / 1e9:.1f} GB/s" for k, v in bandwidth.items())
        + f"; floor uses {floor_bandwidth / 1e9:.1f} GB/s")
    skipped: list[dict] = []

    def skip(backend: str, case: str, reason: str) -> None:
        skipped.append(dict(backend=backend, case=case, reason=reason))
        log(f"skipped {backend}, {case}: {reason}")

    backends = []
    for name in args.backends:
        try:
            get_backend(name)
        except BackendUnavailableError as exc:  # known, but its package is missing here
            skip(name, "every case", str(exc))
        else:
            backends.append(name)
    log(HEADER)
    seconds = args.seconds if args.seconds is not None else (0.02 if args.quick else 0.5)
    repeat = args.repeat if args.repeat is not None else (1 if args.quick else 3)
    rounds = max(1, args.rounds)
    best: dict[tuple, tuple] = {}  # case + backend -> (seconds per iteration, iterations, device)
    cases = []
    for size in sizes:
        shape = parse_size(size)
        dims = len(shape)
        for kernel in KERNELS[dims]:
            if args.kernels and kernel not in args.kernels:
                continue
            for channels in args.channels:
                for storage in args.storage:
                    cases.append((size, shape, kernel, channels, storage))
    results: list[Result] = []
    for round_ in range(rounds):
        # Whole rounds, not repeats in a row, so that a noisy minute on a shared
        # machine does not decide a case: each keeps its best over the rounds.
        if rounds > 1:
            log(f"round {round_ + 1} of {rounds}")
        results = []
        for size, shape, kernel, channels, storage in cases:
            dims = len(shape)
            scene = bench_scene(shape, channels)
            config = FlowConfig(dims=dims, channels=channels, kernel=kernel, precision=storage)
            nbytes = bytes_per_iteration(scene, config)
            floor = nbytes / floor_bandwidth
            case = f"{size} k{kernel} C{channels} {storage}"
            for name in backends:
                key = (size, kernel, channels, storage, name)
                if name == "numpy" and args.numpy_max_cells and scene.cells > args.numpy_max_cells:
                    if round_ == 0:
                        skip(name, case, f"{scene.cells} cells, more than --numpy-max-cells {args.numpy_max_cells}")
                    continue
                if round_ > 0 and key not in best:
                    continue  # skipped in the first round, and said so there
                try:
                    iterations, per_it, device = time_backend(name, scene, config, seconds, repeat, args.max_iterations)
                except (BackendUnavailableError, ResourceLimitError) as exc:
                    # no device or context, a precision or a grid this backend refuses here
                    skip(name, case, str(exc))
                    continue
                if key not in best or per_it < best[key][0]:
                    best[key] = (per_it, iterations, device)
                per_it, iterations, device = best[key]
                numpy_best = best.get((size, kernel, channels, storage, "numpy"))
                result = Result(
                    backend=name,
                    device=device,
                    size=size,
                    dims=dims,
                    kernel=kernel,
                    channels=channels,
                    storage=storage,
                    cells=scene.cells,
                    iterations=iterations,
                    seconds_per_iteration=per_it,
                    cells_per_second=scene.cells / per_it,
                    bytes_per_iteration=nbytes,
                    floor_seconds_per_iteration=floor,
                    percent_of_floor=100.0 * floor / per_it,
                    speedup_over_numpy=None if numpy_best is None else numpy_best[0] / per_it,
                )
                results.append(result)
                log(_row(result))
    machine["load_average_at_end"] = machine_state()["load_average"]
    machine["copy_bandwidth_bytes_per_second"] = bandwidth
    machine["floor_bandwidth_bytes_per_second"] = floor_bandwidth
    if bandwidth_skipped:
        machine["copy_bandwidth_skipped"] = bandwidth_skipped
    return {
        "command": full_command(PROGRAM, measurement_words(_parser(), args), args.json or None, args.doc),
        "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "rounds": rounds,
        "machine": machine,
        "results": [asdict(r) for r in results],
        "skipped": skipped,
        "targets": targets(results),
    }


# ------------------------------------------------------------------ report
HEADER = f"{'size':>8} {'k':>3} {'C':>2} {'storage':>8} {'backend':>8} {'iters':>6} {'ms/iter':>9} {'Gcells/s':>9} {'% floor':>8} {'x numpy':>8}"


def _row(r: Result) -> str:
    speed = "" if r.speedup_over_numpy is None or r.backend == "numpy" else f"{r.speedup_over_numpy:.1f}"
    return (
        f"{r.size:>8} {r.kernel:>3} {r.channels:>2} {r.storage:>8} {r.backend:>8} {r.iterations:>6} "
        f"{r.seconds_per_iteration * 1e3:>9.3f} {r.cells_per_second / 1e9:>9.3f} {r.percent_of_floor:>7.0f}% {speed:>8}"
    )


def targets(results: list[Result]) -> list[dict]:
    """The project's targets for each non-numpy backend, checked against this run:
    1 channel, k4/k6 at 1024^2 and 128^3: >= 60% of the floor and >= 8x numpy;
    3 channels: >= 60% of their own floor; k8/k18/k26 >= half the cells/s of k4/k6."""
    out = []
    index = {(r.backend, r.size, r.kernel, r.channels, r.storage): r for r in results}
    for r in results:
        if r.backend == "numpy" or r.size not in ("2d-1024", "3d-128"):
            continue
        face = DEFAULT_KERNEL[r.dims]  # k4 / k6: the face kernel the targets are set for
        if r.kernel == face and r.channels == 1:
            out.append(dict(target="1 channel >= 60% of floor", case=_case(r), value=r.percent_of_floor,
                            met=r.percent_of_floor >= 60))
            if r.speedup_over_numpy is not None:
                out.append(dict(target="1 channel >= 8x numpy", case=_case(r), value=r.speedup_over_numpy,
                                met=r.speedup_over_numpy >= 8))
        if r.channels == 3:
            out.append(dict(target="3 channels >= 60% of floor", case=_case(r), value=r.percent_of_floor,
                            met=r.percent_of_floor >= 60))
        if r.kernel != face:
            base = index.get((r.backend, r.size, face, r.channels, r.storage))
            if base is not None:
                ratio = r.cells_per_second / base.cells_per_second
                out.append(dict(target="k8/k18/k26 >= 0.5 of k4/k6 cells/s", case=_case(r), value=ratio,
                                met=ratio >= 0.5))
    return out


def _case(r: Result) -> str:
    return f"{r.backend} {r.size} k{r.kernel} C{r.channels} {r.storage}"


def render_machine(document: dict) -> list[str]:
    """The lines that say when, where and under what load a JSON was measured."""
    machine = document["machine"]
    rounds = document.get("rounds", 1)
    return [
        f"Run {document['date_utc']} UTC on {machine['platform']}, {machine['cpu_count']} CPUs; "
        + (f"{rounds} rounds, each case keeping its best." if rounds > 1 else "one round."),
        load_line(machine),
    ]


def render(document: dict) -> str:
    """The Markdown of a results JSON: machine and load, every case, the targets and the
    verdict per storage type. Everything here is the JSON's; nothing is measured."""
    machine = document["machine"]
    bw = machine["copy_bandwidth_bytes_per_second"]
    lines = render_machine(document) + [
        "Copy bandwidth measured in the run: " + ", ".join(f"{k} {v / 1e9:.1f} GB/s" for k, v in bw.items())
        + f"; the floor uses the fastest, {machine['floor_bandwidth_bytes_per_second'] / 1e9:.1f} GB/s."
    ]
    for name, reason in machine.get("copy_bandwidth_skipped", {}).items():
        lines.append(f"The {name} copy was not measured: {reason}")
    skipped = document.get("skipped", [])
    if skipped:
        lines += ["", "Skipped:", ""] + [f"- {s['backend']}, {s['case']}: {s['reason']}" for s in skipped]
    lines += [
        "",
        "| size | kernel | C | storage | backend | iterations | ms / iteration | G cells/s | % of floor | x numpy |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in document["results"]:
        speed = "" if r["backend"] == "numpy" or r["speedup_over_numpy"] is None else f"{r['speedup_over_numpy']:.1f}"
        lines.append(
            f"| {r['size']} | {r['kernel']} | {r['channels']} | {r['storage']} | {r['backend']} | {r['iterations']} "
            f"| {r['seconds_per_iteration'] * 1e3:.3f} | {r['cells_per_second'] / 1e9:.3f} | {r['percent_of_floor']:.0f}% | {speed} |"
        )
    checks = document["targets"]
    if checks:
        lines += ["", "| target | case | value | met |", "|---|---|---|---|"]
        for t in checks:
            lines.append(f"| {t['target']} | {t['case']} | {t['value']:.2f} | {'yes' if t['met'] else '**no**'} |")
        lines += ["", "Against the targets, this run:", ""]
        for storage in dict.fromkeys(t["case"].split()[-1] for t in checks):
            mine = [t for t in checks if t["case"].split()[-1] == storage]
            missed = [t for t in mine if not t["met"]]
            line = f"- {storage} storage: {len(mine) - len(missed)} of {len(mine)} checks met"
            if missed:
                line += "; missed: " + "; ".join(f"{t['target']}, {t['case']} ({t['value']:.2f})" for t in missed)
            lines.append(line + ".")
    else:
        lines += ["", "No case of this run is one the targets name (2d-1024, 3d-128, a backend besides numpy)."]
    return "\n".join(lines) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``flowlight bench``."""
    csv_ints = lambda text: [int(v) for v in text.split(",") if v]  # noqa: E731
    csv = lambda text: [v.strip() for v in text.split(",") if v.strip()]  # noqa: E731
    parser.add_argument("--quick", action="store_true", help=f"small sizes ({', '.join(QUICK_SIZES)}) for a smoke test")
    parser.add_argument("--backends", type=csv, default=["numpy", "opencl"],
                        help=f"comma-separated backend names (known: {', '.join(backend_names())}); default numpy,opencl")
    parser.add_argument("--sizes", type=csv, default=None,
                        help=f"comma-separated sizes like 2d-1024,3d-128 (default {','.join(FULL_SIZES)})")
    parser.add_argument("--kernels", type=csv_ints, default=None, help="comma-separated kernel sizes (default all)")
    parser.add_argument("--channels", type=csv_ints, default=[1, 3], help="comma-separated channel counts (default 1,3)")
    parser.add_argument("--storage", type=csv, default=["float32", "float16"],
                        help="comma-separated storage precisions (default float32,float16)")
    parser.add_argument("--seconds", type=float, default=None,
                        help="time to aim for per timed batch (default 0.5, quick 0.02): fewer iterations at big sizes")
    parser.add_argument("--repeat", type=int, default=None, help="timed batches per case, best kept (default 3, quick 1)")
    parser.add_argument("--rounds", type=int, default=1,
                        help="run every case this many times over, keeping each case's best (default 1)")
    parser.add_argument("--max-iterations", type=int, default=1000, help="at most this many iterations per batch")
    parser.add_argument("--numpy-max-cells", type=int, default=0,
                        help="skip the numpy reference on grids with more cells than this (0: never skip)")
    add_output_arguments(parser, "flowlight-bench.json",
                         "where to write the JSON results (default flowlight-bench.json here; empty: do not write)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flowlight bench", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return parser


def run(args: argparse.Namespace) -> int:
    """Run the benchmark, print the table, write the JSON and render it into ``--doc``;
    or, with ``--from-json``, only render a JSON. 0 on success."""
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    for name in args.backends:
        if name not in backend_names():
            get_backend(name)  # the error that lists the known names, before any timing
    for storage in args.storage:
        if storage not in ("float32", "float16", "float64"):
            raise FlowlightError(f"storage: {storage!r} is not one of float32, float16, float64")
    check_doc(args)  # a clear error before any timing
    document = run_cases(args)
    for t in document["targets"]:
        print(f"{'met ' if t['met'] else 'MISS'}  {t['target']:<36} {t['case']:<36} {t['value']:.2f}")
    if document["skipped"]:
        print(f"skipped {len(document['skipped'])}: " + "; ".join(f"{s['backend']}, {s['case']}" for s in document["skipped"]))
    if args.json:
        write_json(args.json, document)
        print(f"wrote {args.json}")
        if args.doc:
            write_section(args.doc, args.json, PROGRAM, words, render(document))
    return 0


def main(argv=None) -> int:
    parser = _parser()
    try:
        return run(parser.parse_args(argv))
    except FlowlightError as exc:
        print(f"flowlight bench: {exc}", file=sys.stderr)
        return 2
