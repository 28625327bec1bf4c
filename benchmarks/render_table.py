"""Render a results JSON of ``run_bench.py`` as the Markdown tables of docs/benchmarks.md.

    python benchmarks/render_table.py benchmarks/results.json
"""

import json
import sys


def render(document: dict) -> str:
    machine = document["machine"]
    bw = machine["copy_bandwidth_bytes_per_second"]
    lines = [
        f"Run {document['date_utc']} UTC on {machine['platform']}, {machine['cpu_count']} CPUs.",
        "Copy bandwidth measured in the run: " + ", ".join(f"{k} {v / 1e9:.1f} GB/s" for k, v in bw.items())
        + f"; the floor uses the fastest, {machine['floor_bandwidth_bytes_per_second'] / 1e9:.1f} GB/s.",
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
    lines += ["", "| target | case | value | met |", "|---|---|---|---|"]
    for t in document["targets"]:
        lines.append(f"| {t['target']} | {t['case']} | {t['value']:.2f} | {'yes' if t['met'] else '**no**'} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    with open(sys.argv[1], encoding="utf-8") as f:
        print(render(json.load(f)), end="")
