"""Measure the GL backend's variants beside the numpy reference, in one run, and check
every timed configuration's bits against the reference.

    .venv/bin/python benchmarks/gl_variants.py --json benchmarks/gl_variants.json --doc docs/gl.md
    .venv/bin/python benchmarks/gl_variants.py --from-json benchmarks/gl_variants.json --doc docs/gl.md

For each scene (2D 1024^2 with k4 and k8, 3D 128^3 with k6 on the sliced atlas; 1
channel, dark boundary, a walled room with fog and 16 lamps) it times the numpy
reference and the GL variants: packed or unpacked, emission from a dense texture or
as points, float32 or half storage, imageLoad or texelFetch reads, 2 texels per
fragment unless a label says 4, and the default options. Repetitions are interleaved
(every variant once per round) and the best round is kept, since the CPU is usually
shared with other work; compare the ratios within one run, not across runs.
Beside wall-clock throughput it reports cells per CPU second of the process (llvmpipe's
threads included). The load average at the start and the end is recorded.

Every timed GL configuration, in every round, is checked bit for bit: its light after
the round's steps against the numpy reference's after as many steps on the same scene
(float16 variants: the reference that stores half). The verdict per configuration is in
the JSON and the table; the command exits 1 when one differs.

``--doc`` renders the tables into the doc's section named after the JSON file
(``gl_variants``); ``--from-json`` renders a committed JSON again without measuring.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from flowlight import FlowConfig, Scene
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
from flowlight.model.compare import compare
from flowlight.model.errors import BackendUnavailableError, ResourceLimitError

PROGRAM = ".venv/bin/python benchmarks/gl_variants.py"

# (label, options, precision)
VARIANTS = [
    ("packed points f32 imageLoad", dict(pack="on", emission="points", read="image_load", texels=2), "float32"),
    ("packed texture f32 imageLoad", dict(pack="on", emission="texture", read="image_load", texels=2), "float32"),
    ("packed points half imageLoad", dict(pack="on", emission="points", read="image_load", texels=2), "float16"),
    ("packed texture half imageLoad", dict(pack="on", emission="texture", read="image_load", texels=2), "float16"),
    ("unpacked points f32 imageLoad", dict(pack="off", emission="points", read="image_load", texels=2), "float32"),
    ("unpacked texture f32 imageLoad", dict(pack="off", emission="texture", read="image_load", texels=2), "float32"),
    ("unpacked points half imageLoad", dict(pack="off", emission="points", read="image_load", texels=2), "float16"),
    ("packed points f32 texelFetch", dict(pack="on", emission="points", read="texel_fetch", texels=2), "float32"),
    ("unpacked points f32 texelFetch", dict(pack="off", emission="points", read="texel_fetch", texels=2), "float32"),
    ("unpacked texture f32 texelFetch", dict(pack="off", emission="texture", read="texel_fetch", texels=2), "float32"),
    ("packed points f32 imageLoad 4 texels", dict(pack="on", emission="points", read="image_load", texels=4), "float32"),
    ("packed points half imageLoad 4 texels", dict(pack="on", emission="points", read="image_load", texels=4), "float16"),
    ("default, 2 texels/fragment", dict(texels=2), "float32"),
    ("default, 4 texels/fragment", dict(texels=4), "float32"),
    ("default (auto options)", dict(), "float32"),
]
REFERENCE = "numpy reference"
DEFAULT = "default (auto options)"

# label -> (shape, kernel, GL iterations per round)
SCENES = {
    "2d 1024^2 k4": ((1024, 1024), 4, 20),
    "2d 1024^2 k8": ((1024, 1024), 8, 20),
    "3d 128^3 k6 atlas": ((128, 128, 128), 6, 10),
}
QUICK_SCENES = {"2d 128^2 k4": ((128, 128), 4, 10), "2d 128^2 k8": ((128, 128), 8, 10), "3d 32^3 k6": ((32, 32, 32), 6, 10)}

# The project's targets for the default options, against numpy in the same run.
TARGETS = {"2d 1024^2 k4": 1.0, "3d 128^3 k6 atlas": 0.5}

# (what is compared, [(faster if > 1, against), ...]): ratios within one run
COMPARISONS = [
    ("packed over unpacked", [
        ("packed points f32 imageLoad", "unpacked points f32 imageLoad"),
        ("packed texture f32 imageLoad", "unpacked texture f32 imageLoad"),
        ("packed points half imageLoad", "unpacked points half imageLoad"),
        ("packed points f32 texelFetch", "unpacked points f32 texelFetch"),
    ]),
    ("imageLoad over texelFetch", [
        ("packed points f32 imageLoad", "packed points f32 texelFetch"),
        ("unpacked points f32 imageLoad", "unpacked points f32 texelFetch"),
        ("unpacked texture f32 imageLoad", "unpacked texture f32 texelFetch"),
    ]),
    ("points over texture", [
        ("packed points f32 imageLoad", "packed texture f32 imageLoad"),
        ("packed points half imageLoad", "packed texture half imageLoad"),
        ("unpacked points f32 imageLoad", "unpacked texture f32 imageLoad"),
        ("unpacked points f32 texelFetch", "unpacked texture f32 texelFetch"),
    ]),
    ("4 texels/fragment over 2", [
        ("packed points f32 imageLoad 4 texels", "packed points f32 imageLoad"),
        ("packed points half imageLoad 4 texels", "packed points half imageLoad"),
        ("default, 4 texels/fragment", "default, 2 texels/fragment"),
    ]),
    ("half storage over float32", [
        ("packed points half imageLoad", "packed points f32 imageLoad"),
        ("packed texture half imageLoad", "packed texture f32 imageLoad"),
        ("unpacked points half imageLoad", "unpacked points f32 imageLoad"),
        ("packed points half imageLoad 4 texels", "packed points f32 imageLoad 4 texels"),
    ]),
]


def room(shape, lamps=16, seed=0) -> Scene:
    """A closed room: solid outer walls, a few inner walls with doors, light fog
    (T = 0.999 in open space), ``lamps`` emitters in open cells."""
    rng = np.random.default_rng(seed)
    t = np.full(shape, np.float32(0.999), np.float32)
    for axis in range(t.ndim):
        index = [slice(None)] * t.ndim
        for edge in (0, -1):
            index[axis] = edge
            t[tuple(index)] = 0.0
    nx = shape[-1]
    for x in (nx // 3, 2 * nx // 3):
        t[..., x] = 0.0
        t[..., shape[-2] // 2 : shape[-2] // 2 + max(2, shape[-2] // 10), x] = 0.999  # a door
    open_cells = np.argwhere(t > 0)
    cells = open_cells[rng.choice(len(open_cells), lamps, replace=False)]
    colours = rng.uniform(1.0, 10.0, (lamps, 1)).astype(np.float32)
    return Scene(transmittance=t, emitter_cells=cells, emitter_colours=colours, name="room")


WARM_UP = 2


def timed(backend, iterations: int) -> tuple[float, float]:
    """Wall-clock and CPU seconds (this process, all its threads: llvmpipe's too) for
    ``iterations`` steps, after ``WARM_UP`` steps, waiting for the GPU."""
    backend.step(WARM_UP)
    backend.read_light()
    start, cpu = time.perf_counter(), time.process_time()
    backend.step(iterations)
    backend.finish()
    return time.perf_counter() - start, time.process_time() - cpu


def bits_verdict(light: np.ndarray, reference: np.ndarray) -> str | None:
    """None where ``light`` has the reference's bits, else how it differs."""
    if light.shape == reference.shape and light.dtype == reference.dtype and light.tobytes() == reference.tobytes():
        return None
    if light.shape != reference.shape or light.dtype != reference.dtype:
        return f"{light.dtype} {light.shape} against the reference's {reference.dtype} {reference.shape}"
    found = compare(light, reference)
    return str(found) if found.differing else "the bytes differ (signed zeros)"


def measure(scenes: dict, repeats: int, ctx, variants=VARIANTS, log=print) -> tuple[list[dict], list[dict]]:
    """(one row per scene and timed configuration, the configurations skipped)."""
    from flowlight.backends.gl import GLOptions

    numpy_backend = get_backend("numpy")
    gl_backend = get_backend("gl")
    results, skipped = [], []
    for label, (shape, kernel, iterations) in scenes.items():
        scene = room(shape)
        forms = {False: scene, True: scene.as_dense()}
        references: dict[tuple[str, bool], np.ndarray] = {}

        def reference(precision: str, dense: bool) -> np.ndarray:
            """The numpy reference's light after as many steps as a timed GL round."""
            key = (precision, dense)
            if key not in references:
                config = FlowConfig(dims=scene.dims, channels=1, kernel=kernel, precision=precision)
                with numpy_backend(forms[dense], config) as ref:
                    ref.step(WARM_UP + iterations)
                    references[key] = ref.read_light()
            return references[key]

        runs = [(REFERENCE, None, "float32")] + list(variants)
        best: dict[str, float] = {}
        best_cpu: dict[str, float] = {}
        described: dict[str, str] = {}
        differs: dict[str, str] = {}
        checked: dict[str, int] = {}
        refused: dict[str, str] = {}
        steps: dict[str, int] = {}
        for _ in range(repeats):
            for name, options, precision in runs:
                if name in refused:
                    continue
                config = FlowConfig(dims=scene.dims, channels=1, kernel=kernel, precision=precision)
                dense = options is not None and options.get("emission") == "texture"
                try:
                    if options is None:
                        backend = numpy_backend(scene, config)
                        n = max(2, iterations // 2)
                    else:
                        backend = gl_backend(forms[dense], config, GLOptions(context=ctx, **options))
                        n = iterations
                except (BackendUnavailableError, ResourceLimitError) as exc:  # an option this context lacks
                    refused[name] = str(exc)
                    skipped.append(dict(scene=label, variant=name, reason=str(exc)))
                    log(f"skipped {label}, {name}: {exc}")
                    continue
                try:
                    wall, cpu = timed(backend, n)
                    described[name] = backend.describe()
                    if options is not None:
                        verdict = bits_verdict(backend.read_light(), reference(precision, dense))
                        checked[name] = checked.get(name, 0) + 1
                        if verdict is not None and name not in differs:
                            differs[name] = verdict
                            log(f"BITS DIFFER {label}, {name}: {verdict}")
                finally:
                    backend.release()
                steps[name] = n
                best[name] = max(best.get(name, 0.0), scene.cells * n / wall)
                best_cpu[name] = max(best_cpu.get(name, 0.0), scene.cells * n / max(cpu, 1e-9))
        reference_rate, reference_cpu = best[REFERENCE], best_cpu[REFERENCE]
        for name, _, precision in runs:
            if name not in best:
                continue
            if name == REFERENCE:
                bits = "reference"
            else:
                bits = f"differs: {differs[name]}" if name in differs else "match"
            results.append(
                dict(
                    scene=label,
                    variant=name,
                    precision=precision,
                    describe=described[name],
                    cells=scene.cells,
                    iterations_per_round=steps[name],
                    cells_per_s=best[name],
                    ratio_to_numpy=best[name] / reference_rate,
                    cells_per_cpu_s=best_cpu[name],
                    cpu_ratio_to_numpy=best_cpu[name] / reference_cpu,
                    bits=bits,
                    rounds_checked=checked.get(name, 0),
                )
            )
    return results, skipped


# ------------------------------------------------------------------ the doc
def _configuration(row: dict, renderer: str) -> str:
    text = row["describe"]
    return text.removeprefix(f"gl: {renderer}, ")


def _bits(row: dict) -> str:
    if row["bits"] == "reference":
        return "(the reference)"
    if row["bits"] == "match":
        return f"match ({row['rounds_checked']} of {row['rounds_checked']} rounds)"
    return f"**{row['bits']}**"


def render(document: dict) -> str:
    """The Markdown of a gl_variants JSON: machine and load, a table per scene with each
    configuration's bit-for-bit verdict, the spread of one configuration timed under
    several labels, the side-by-side comparisons and the targets. Nothing is measured."""
    machine, renderer, rows = document["machine"], document["renderer"], document["results"]
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    lines = [
        f"Run {document['date_utc']} UTC, renderer {renderer}, on {machine['platform']}, {machine['cpu_count']} CPUs; "
        f"best of {document['repeats']} interleaved rounds (every variant once per round).",
        load_line(machine),
        "Scene: a closed room with two inner walls with doors, fog (T = 0.999), 16 lamps, 1 channel, dark boundary. "
        "G cells per wall-clock second and per CPU second of the process (llvmpipe's threads included), "
        "each with its ratio to the numpy reference in the same run. Bits: the configuration's light after each "
        "round against the numpy reference's after as many steps (half storage: the reference that stores half).",
    ]
    for s in document.get("skipped", []):
        lines.append(f"Skipped {s['scene']}, {s['variant']}: {s['reason']}")
    for scene in scenes:
        mine = [r for r in rows if r["scene"] == scene]
        gl_steps = next((r["iterations_per_round"] for r in mine if r["variant"] != REFERENCE), None)
        lines += [
            "",
            f"**{scene}** ({gl_steps} GL iterations per round)",
            "",
            "| variant | G cells/s | x numpy | G cells per CPU s | x numpy | configuration | bits |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in mine:
            config = "" if r["variant"] == REFERENCE else _configuration(r, renderer)
            lines.append(
                f"| {r['variant']} | {r['cells_per_s'] / 1e9:.3f} | {r['ratio_to_numpy']:.2f} "
                f"| {r['cells_per_cpu_s'] / 1e9:.3f} | {r['cpu_ratio_to_numpy']:.2f} | {config} | {_bits(r)} |"
            )
    lines += ["", "The same configuration timed under several labels (its spread is this run's noise):", ""]
    for scene in scenes:
        groups: dict[tuple, list[dict]] = {}
        for r in rows:
            if r["scene"] == scene and r["variant"] != REFERENCE:
                groups.setdefault((r["describe"], r["precision"]), []).append(r)
        for (describe, _), group in groups.items():
            if len(group) > 1:
                rates = [g["cells_per_s"] for g in group]
                lines.append(
                    f"- {scene}, {_configuration(group[0], renderer)}: "
                    + ", ".join(f"`{g['variant']}`" for g in group)
                    + f": {min(rates) / 1e9:.3f}-{max(rates) / 1e9:.3f} G cells/s, a spread of {max(rates) / min(rates):.2f}x"
                )
    by = {(r["scene"], r["variant"]): r for r in rows}
    lines += [
        "",
        "Side by side (the first variant's cells per second over the second's, same run):",
        "",
        "| comparison | " + " | ".join(scenes) + " |",
        "|---|" + "---|" * len(scenes),
    ]
    summary = []
    for what, pairs in COMPARISONS:
        ratios = []
        for faster, against in pairs:
            cells = []
            for scene in scenes:
                a, b = by.get((scene, faster)), by.get((scene, against))
                if a is None or b is None:
                    cells.append("")
                    continue
                ratio = a["cells_per_s"] / b["cells_per_s"]
                ratios.append(ratio)
                cells.append(f"{ratio:.2f}x")
            lines.append(f"| {what}: `{faster}` / `{against}` | " + " | ".join(cells) + " |")
        if ratios:
            above = sum(r > 1 for r in ratios)
            summary.append(
                f"- {what}: faster in {above} of {len(ratios)} pairs and scenes, {min(ratios):.2f}x to {max(ratios):.2f}x"
            )
    lines += ["", "In this run:", ""] + summary
    for scene, target in TARGETS.items():
        row = by.get((scene, DEFAULT))
        if row is not None:
            met = row["ratio_to_numpy"] >= target
            lines.append(
                f"- target, {scene}, default options at least {target:g}x numpy: "
                f"{row['ratio_to_numpy']:.3f}x, {'met' if met else '**missed**'}"
            )
    verdicts = [r for r in rows if r["variant"] != REFERENCE]
    differing = [r for r in verdicts if r["bits"] != "match"]
    lines.append(
        f"- bits: {len(verdicts) - len(differing)} of {len(verdicts)} timed configurations gave the reference's bits in every round"
        + ("" if not differing else "; **differ**: " + ", ".join(f"{r['scene']} {r['variant']}" for r in differing))
    )
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ command line
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gl_variants.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds, the best kept (default 3)")
    parser.add_argument("--quick", action="store_true", help="small scenes, one round (a smoke test)")
    add_output_arguments(parser, "gl_variants.json")
    return parser


def run(args: argparse.Namespace) -> int:
    parser = _parser()
    if args.from_json:
        return from_json(parser, args, PROGRAM, render)
    words = measurement_words(parser, args)
    check_doc(args)  # a clear error before any timing
    from flowlight.backends.gl import create_context

    scenes, repeats = (QUICK_SCENES, 1) if args.quick else (SCENES, args.repeats)
    machine = machine_state()
    machine["load_average_at_start"] = machine.pop("load_average")
    ctx = create_context()
    renderer = ctx.info["GL_RENDERER"]
    try:
        results, skipped = measure(scenes, repeats, ctx)
    finally:
        ctx.release()
    machine["load_average_at_end"] = machine_state()["load_average"]
    document = dict(
        command=full_command(PROGRAM, words, args.json, args.doc),
        date_utc=time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        renderer=renderer,
        machine=machine,
        repeats=repeats,
        scenes={label: dict(shape=list(shape), kernel=kernel, iterations=n) for label, (shape, kernel, n) in scenes.items()},
        results=results,
        skipped=skipped,
    )
    text = render(document)
    print(text, end="")
    publish(args, document, PROGRAM, words, text)
    differing = [r for r in results if r["bits"].startswith("differs")]
    if differing:
        print(f"{len(differing)} timed configurations did not give the reference's bits", file=sys.stderr)
        return 1
    return 0


main = script_main(run, _parser, "gl_variants.py")


if __name__ == "__main__":
    raise SystemExit(main())
