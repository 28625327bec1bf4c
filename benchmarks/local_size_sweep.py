"""Which work-group size is fastest for the OpenCL backend's flow kernel (PoCL CPU).

    .venv/bin/python benchmarks/local_size_sweep.py --rounds 3 --json benchmarks/local_size_sweep.json --doc docs/opencl.md
    .venv/bin/python benchmarks/local_size_sweep.py --from-json benchmarks/local_size_sweep.json --doc docs/opencl.md

Each case runs every candidate in turn, and the backend's own choice (``local_size=None``),
several rounds interleaved, and keeps each candidate's best time, so that a noisy shared
machine affects them alike. Writes the JSON (with the load average at the start and the
end) and, with ``--doc``, renders it into the doc's section named after the JSON file;
``--from-json`` renders a committed JSON again without measuring.
"""

from __future__ import annotations

import argparse
import re
import time

import numpy as np

from flowlight import FlowConfig
from flowlight.apps.bench import bench_scene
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

PROGRAM = ".venv/bin/python benchmarks/local_size_sweep.py"

CASES = [((1024, 1024), 4, 1), ((1024, 1024), 8, 1), ((128, 128, 128), 6, 1), ((128, 128, 128), 26, 1), ((128, 128, 128), 6, 3)]
QUICK_CASES = [((64, 64), 4, 1), ((16, 16, 16), 6, 1)]
CANDIDATES = {2: [(16, 1), (32, 1), (64, 1), (128, 1), (256, 1), (1024, 1), (32, 4)],
              3: [(16, 1, 1), (32, 1, 1), (64, 1, 1), (128, 1, 1), (128, 2, 1), (32, 4, 1), (16, 4, 4)]}


def _local_of(backend) -> list[int]:
    """The local size a backend chose, from its ``describe()``."""
    found = re.search(r"local size \(([\d, ]+)\)", backend.describe())
    return [int(v) for v in found.group(1).split(",") if v.strip()]


def sweep(cases, rounds: int, iterations: int, log=print) -> tuple[str, list[dict]]:
    """(the device, one entry per case with every candidate's best ms per iteration)."""
    from flowlight.backends.opencl import OpenCLBackend, OpenCLOptions

    out, device = [], ""
    for shape, kernel, channels in cases:
        scene = bench_scene(shape, channels)
        config = FlowConfig(dims=len(shape), channels=channels, kernel=kernel)
        backends = {}
        # the candidates that fit this grid, and the backend's own choice
        for local in [*[c for c in CANDIDATES[len(shape)] if all(n % l == 0 for n, l in zip(shape[::-1], c))], None]:
            b = OpenCLBackend(scene, config, OpenCLOptions(local_size=local))
            b.write_light(np.ones(shape + (channels,), np.float32))
            b.step(2)  # the first launch at a local size compiles
            b.finish()
            backends["default" if local is None else local] = b
        device = backends["default"].describe().split(" (local size")[0].removeprefix("opencl: ")
        default_local = _local_of(backends["default"])
        best = {key: float("inf") for key in backends}
        try:
            for _ in range(rounds):
                for key, b in backends.items():
                    t = time.perf_counter()
                    b.step(iterations)
                    b.finish()
                    best[key] = min(best[key], (time.perf_counter() - t) / iterations)
        finally:
            for b in backends.values():
                b.release()
        fastest = min(best.values())
        entry = dict(
            shape=list(shape), kernel=kernel, channels=channels, default_local_size=default_local,
            candidates=[dict(local_size=default_local if key == "default" else list(key), default=key == "default",
                             seconds_per_iteration=best[key], of_fastest=fastest / best[key]) for key in backends],
        )
        out.append(entry)
        log(f"{_case(entry)}: " + ", ".join(f"{_local(c)}: {c['seconds_per_iteration'] * 1e3:.2f} ms ({c['of_fastest']:.0%})"
                                           for c in entry["candidates"]))
    return device, out


def _case(entry: dict) -> str:
    return f"{'x'.join(map(str, entry['shape']))} k{entry['kernel']} C{entry['channels']}"


def _local(candidate: dict) -> str:
    text = "(" + ", ".join(map(str, candidate["local_size"])) + ")"
    return f"default {text}" if candidate["default"] else text


def render(document: dict) -> str:
    """The Markdown of a sweep JSON: machine and load, each case's candidates, the
    fastest and where the default stands. Nothing is measured."""
    machine = document["machine"]
    lines = [
        f"Run {document['date_utc']} UTC on {document['device']}, {machine['platform']}, {machine['cpu_count']} CPUs; "
        f"best of {document['rounds']} interleaved rounds of {document['iterations']} iterations per candidate.",
        load_line(machine),
        "",
        "| case | local size | ms / iteration | of the fastest |",
        "|---|---|---|---|",
    ]
    summary = []
    for entry in document["cases"]:
        for c in entry["candidates"]:
            lines.append(f"| {_case(entry)} | {_local(c)} | {c['seconds_per_iteration'] * 1e3:.3f} | {c['of_fastest']:.0%} |")
        fastest = max(entry["candidates"], key=lambda c: c["of_fastest"])
        default = next(c for c in entry["candidates"] if c["default"])
        summary.append(f"- {_case(entry)}: fastest {_local(fastest)}; the default {_local(default).removeprefix('default ')} "
                       f"at {default['of_fastest']:.0%} of it")
    return "\n".join(lines + ["", "In this run:", ""] + summary) + "\n"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="local_size_sweep.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=4, help="interleaved rounds, each candidate's best kept (default 4)")
    parser.add_argument("--iterations", type=int, default=30, help="iterations per timed batch (default 30)")
    parser.add_argument("--quick", action="store_true", help="two small cases (a smoke test)")
    add_output_arguments(parser, "local_size_sweep.json")
    return parser


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    check_doc(args)  # a clear error before any timing
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    device, cases = sweep(QUICK_CASES if args.quick else CASES, args.rounds, args.iterations)
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(
        command=full_command(PROGRAM, words, args.json, args.doc),
        date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        device=device,
        machine=machine,
        rounds=args.rounds,
        iterations=args.iterations,
        cases=cases,
    )
    publish(args, document, PROGRAM, words, render(document))
    return 0


main = script_main(run, _parser, "local_size_sweep.py")


if __name__ == "__main__":
    raise SystemExit(main())
