"""``flowlight study``: the measured trade between speed and accuracy.

One command sweeps the knobs (iterations, kernel, centre weight, resolution,
precision, backend, representation, method) on this machine, in one run, and writes a
Markdown report with tables and charts (Vega-Altair rendered to PNG by vl-convert,
Pillow-free) plus the raw figures as JSON. ``--quick`` runs the same code paths on
tiny grids (the tests use it). Errors are :mod:`flowlight.study.measures`'s; "exact" is
:func:`flowlight.steady_state`, "physical" is :func:`flowlight.light.physical.fluence`.

This module measures nothing itself: it runs each section's measurement (one module per
section), saves the figures as ``study/results.json``, and writes the charts and
``study.md`` from those figures alone, so :func:`rebuild_report` (``flowlight study
--rebuild``) can write them again from a saved ``results.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from flowlight.io.files import atomic_path
from flowlight.io.jsonfile import read_json
from flowlight.model.errors import FlowlightError
from flowlight.study.backends import markdown_backends, measure_backends
from flowlight.study.bleeding import markdown_bleeding, measure_bleeding
from flowlight.study.cascades import markdown_cascades, measure_cascades
from flowlight.study.falloff import chart_falloff, markdown_falloff, measure_falloff
from flowlight.study.iterations import chart_convergence, markdown_iterations, measure_iterations
from flowlight.study.kernels import markdown_kernels, measure_kernels
from flowlight.study.lpv_geometry import markdown_lpv_geometry, measure_section as measure_lpv_geometry
from flowlight.study.lpv_cost import chart_lpv_cost, markdown_lpv_cost, measure_lpv_cost
from flowlight.study.lpv_models import markdown_lpv_models, measure_lpv_models
from flowlight.study.methods import markdown_methods, measure_methods
from flowlight.study.motion_report import chart_motion, markdown_motion
from flowlight.study.motion_sweep import measure_motion
from flowlight.study.pareto import chart_pareto, markdown_pareto, measure_pareto
from flowlight.study.precision import markdown_precision, measure_precision
from flowlight.study.reference import markdown_reference, measure_reference
from flowlight.study.representation import markdown_representation, measure_representation
from flowlight.study.resolution import markdown_resolution, measure_resolution
from flowlight.study.scenes import FULL, QUICK, Profile
from flowlight.study.self_weight import markdown_self_weight, measure_self_weight
from flowlight.version import __version__

# The report's sections in order: key in results.json -> the function that writes its Markdown
MARKDOWN = {
    "iterations": markdown_iterations,
    "kernels": markdown_kernels,
    "falloff": markdown_falloff,
    "self_weight": markdown_self_weight,
    "resolution": markdown_resolution,
    "precision": markdown_precision,
    "backends": markdown_backends,
    "representation": markdown_representation,
    "methods": markdown_methods,
    "pareto": markdown_pareto,
    "bleeding": markdown_bleeding,
    "physical_reference": markdown_reference,
    "lpv_models": markdown_lpv_models,
    "lpv_cost": markdown_lpv_cost,
    "lpv_geometry": markdown_lpv_geometry,
    "motion": markdown_motion,
    "cascades": markdown_cascades,
}
# key in results.json -> the function that draws its chart into study/
CHARTS = {"iterations": chart_convergence, "falloff": chart_falloff, "pareto": chart_pareto, "lpv_cost": chart_lpv_cost, "motion": chart_motion}
# what results.json's meta records of the run, for the report's first paragraph
META_KEYS = ("quick", "seconds", "version", "out", "python", "machine", "cpu_cores", "profile")


def _steps(profile: Profile, report: dict, log) -> list:
    """(name, key in results.json, measure) of every section, in the report's order; a
    section that builds on another's figures reads them from ``report``."""
    return [
        ("iterations", "iterations", lambda: measure_iterations(profile)),
        ("kernels", "kernels", lambda: measure_kernels(profile)),
        ("fall-off", "falloff", lambda: measure_falloff(profile)),
        ("self weight", "self_weight", lambda: measure_self_weight(profile)),
        ("resolution", "resolution", lambda: measure_resolution(profile, report["iterations"])),
        ("precision", "precision", lambda: measure_precision(profile, log=log)),
        ("backends", "backends", lambda: measure_backends(profile, log=log)),
        ("representation", "representation", lambda: measure_representation(profile)),
        ("methods", "methods", lambda: measure_methods(profile, report["backends"])),
        ("pareto", "pareto", lambda: measure_pareto(profile)),
        ("colour bleeding", "bleeding", lambda: measure_bleeding(profile)),
        ("physical reference", "physical_reference", lambda: measure_reference(profile)),
        ("two models: where the light goes", "lpv_models", lambda: measure_lpv_models(profile)),
        ("two models: what the direction costs", "lpv_cost", lambda: measure_lpv_cost(profile, log=log)),
        ("the lpv's occlusion", "lpv_geometry", lambda: measure_lpv_geometry(profile)),
        ("light in motion", "motion", lambda: measure_motion(profile)),
        ("cascades", "cascades", lambda: measure_cascades(profile)),
    ]


def run_study(out: Path, quick: bool = False, log=print) -> dict:
    """Run every section and write ``out/study.md``, ``out/study/*.png`` and
    ``out/study/results.json``. Returns the figures. ``log`` gets one line per section,
    and one per backend that could not be timed, with the reason."""
    profile = QUICK if quick else FULL
    out = Path(out)
    charts = out / "study"
    charts.mkdir(parents=True, exist_ok=True)
    report: dict = {}
    started = time.perf_counter()
    for name, key, measure in _steps(profile, report, log):
        t0 = time.perf_counter()
        report[key] = measure()
        log(f"study: {name} ({time.perf_counter() - t0:.1f} s)")
    report["meta"] = dict(
        quick=quick,
        seconds=time.perf_counter() - started,
        version=__version__,
        out=str(out),
        python=platform.python_version(),
        machine=platform.machine(),
        cpu_cores=_cpu_count(),
        profile=asdict(profile),
    )
    figures = _to_json(report)
    with atomic_path(charts / "results.json") as tmp:
        tmp.write_text(figures)
    results = json.loads(figures)  # the report is written from what results.json holds, and only that
    t0 = time.perf_counter()
    write_report(results, out)
    log(f"study: charts and study.md ({time.perf_counter() - t0:.1f} s)")
    return report


def remeasure_sections(out: Path, sections, log=print) -> dict:
    """Measure only ``sections`` (keys of :data:`MARKDOWN`) again, with the profile of
    the run saved in ``out/study/results.json``, and write their figures into it (the
    other sections' figures stay as they were); then write ``study.md`` and the charts.
    ``meta.remeasured`` records each section's seconds, the load average and the time,
    and the report's first paragraph says so. Returns the figures."""
    unknown = [key for key in sections if key not in MARKDOWN]
    if unknown:
        raise FlowlightError(f"section: {', '.join(unknown)} is not one of {', '.join(MARKDOWN)}")
    results = _load_results(Path(out))
    profile = _profile_of(results, measuring=sections)  # a section new to results.json is measured here
    remeasured = results["meta"].setdefault("remeasured", {})
    for name, key, measure in _steps(profile, results, log):
        if key not in sections:
            continue
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        t0 = time.perf_counter()
        results[key] = measure()
        seconds = time.perf_counter() - t0
        remeasured[key] = dict(seconds=seconds, load=load, when=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))
        log(f"study: {name} ({seconds:.1f} s)")
    figures = _to_json(results)
    with atomic_path(Path(out) / "study" / "results.json") as tmp:
        tmp.write_text(figures)
    results = json.loads(figures)
    write_report(results, Path(out))
    return results


def _profile_of(results: dict, measuring=()) -> Profile:
    """The run's profile, once ``results`` is seen to hold every section and meta field
    the report is written from, but those ``measuring`` is about to measure (a
    FlowlightError naming those it lacks otherwise)."""
    meta = results.get("meta", {})
    missing = [key for key in MARKDOWN if key not in results and key not in measuring] + [f"meta.{key}" for key in META_KEYS if key not in meta]
    if missing:
        raise FlowlightError(f"results.json: no {', '.join(missing)} (written by an older flowlight study?); run flowlight study again")
    return Profile.from_json(meta["profile"])


def markdown_report(results: dict) -> str:
    """``study.md``'s text from the figures of ``results.json`` alone."""
    profile = _profile_of(results)
    meta = results["meta"]
    head = [
        "# The measured trade: speed against accuracy",
        "",
        f"Made by `flowlight study{' --quick' if meta['quick'] else ''} --out {meta['out']}` "
        f"(flowlight {meta['version']}, Python {meta['python']}, {meta['machine']}, "
        f"{meta['cpu_cores']} CPU cores) in {meta['seconds']:.0f} s. Every time in this report was measured in that "
        "run, on that machine; rerun the command to get yours. Errors: relative max unless "
        "marked L2 (`flowlight.study.measures`).",
        "",
    ]
    again = meta.get("remeasured") or {}
    if again:
        parts = ", ".join(_remeasured(key, v) for key, v in again.items())
        head[-1:] = [f"Measured again later, alone, by `flowlight study --out {meta['out']} --section KEY`: {parts}.", ""]
    parts = [text for key, markdown in MARKDOWN.items() if (text := markdown(results[key], profile))]
    return "\n".join(head + parts) + "\n"


def _remeasured(key: str, record: dict) -> str:
    """One section measured again: its key, when, how long, and the load average then."""
    load = f", load {record['load']:.1f}" if record.get("load") is not None else ""
    return f"{key} ({record['when']}, {record['seconds']:.0f} s{load})"


def write_report(results: dict, out: Path) -> None:
    """Write ``out/study/*.png`` and ``out/study.md`` from the figures of ``results.json``."""
    out = Path(out)
    profile = _profile_of(results)
    text = markdown_report(results)
    for key, chart in CHARTS.items():
        chart(results[key], profile, out / "study")
    with atomic_path(out / "study.md") as tmp:
        tmp.write_text(text)


def rebuild_report(out: Path) -> None:
    """Write ``out/study.md`` and the charts again from ``out/study/results.json``,
    measuring nothing."""
    write_report(_load_results(Path(out)), out)


def _load_results(out: Path) -> dict:
    """``out/study/results.json``'s figures (a FlowlightError if it is missing or not JSON)."""
    path = out / "study" / "results.json"
    if not os.path.lexists(path):
        raise FlowlightError(f"{path}: no results to rebuild the report from; run flowlight study --out {out} first")
    results = read_json(path)  # bounded: a FIFO, a device, a huge or deep file is one line
    if not isinstance(results, dict):
        raise FlowlightError(f"{path}: not the figures of a study (a JSON object), but {type(results).__name__}")
    return results


def _cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(type(value))


def _to_json(report: dict) -> str:
    return json.dumps(report, indent=1, default=_json_default)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("study-report"), help="folder for study.md and study/ (default %(default)s)")
    parser.add_argument("--quick", action="store_true", help="tiny grids: the same code paths in seconds")
    parser.add_argument("--rebuild", action="store_true", help="measure nothing: write study.md and the charts again from OUT/study/results.json")
    parser.add_argument("--section", action="append", default=[], choices=list(MARKDOWN), metavar="KEY",
                        help=f"measure only this section again (repeatable; one of {', '.join(MARKDOWN)}) with the profile saved in OUT/study/results.json, keep the other sections' figures, and write the report")


def run(args) -> int:
    if args.section:
        if args.rebuild or args.quick:
            raise FlowlightError("section: measures with the profile saved in OUT/study/results.json; leave out --rebuild and --quick")
        remeasure_sections(args.out, args.section)
        print(f"study: measured {', '.join(args.section)} again; rewrote {args.out / 'study.md'} and the charts")
        return 0
    if args.rebuild:
        rebuild_report(args.out)
        print(f"study: rewrote {args.out / 'study.md'} and the charts from {args.out / 'study' / 'results.json'}")
        return 0
    if not args.out.parent.exists() and str(args.out.parent):
        raise FlowlightError(f"{args.out}: folder {args.out.parent} does not exist")
    run_study(args.out, quick=args.quick)
    print(f"study: wrote {args.out / 'study.md'} and {args.out / 'study'}/")
    return 0
