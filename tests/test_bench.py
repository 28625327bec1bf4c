"""The benchmark harness runs (``--quick``, a narrow selection), writes its table, says
what it skipped and why, and renders into a doc's section; gl_variants checks the bits
of every configuration it times. Nothing here asserts a speed."""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from flowlight import backends
from flowlight.apps import bench, benchdoc
from flowlight.io import markdown
from flowlight.model.errors import BackendUnavailableError, FlowlightError

ROOT = Path(__file__).resolve().parents[1]


def parse(*argv):
    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    return parser.parse_args(list(argv))


def test_quick_run_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    args = parse("--quick", "--kernels", "4,6", "--channels", "1", "--backends", "numpy,opencl", "--json", str(out))
    assert bench.run(args) == 0
    document = json.loads(out.read_text())
    results = document["results"]
    cases = {(r["backend"], r["size"], r["kernel"], r["storage"]) for r in results}
    assert cases == {
        (b, s, k, p)
        for b in ("numpy", "opencl")
        for s, k in (("2d-32", 4), ("3d-12", 6))
        for p in ("float32", "float16")
    }
    for r in results:
        assert r["seconds_per_iteration"] > 0 and r["cells_per_second"] > 0
        assert r["percent_of_floor"] == pytest.approx(100 * r["floor_seconds_per_iteration"] / r["seconds_per_iteration"])
        if r["backend"] == "opencl":
            assert r["speedup_over_numpy"] > 0 and "opencl" in r["device"]
    assert document["machine"]["floor_bandwidth_bytes_per_second"] > 0
    printed = capsys.readouterr().out
    assert "Gcells/s" in printed and "% floor" in printed


def test_bytes_per_iteration_counts_what_must_move():
    scene = bench.bench_scene((8, 8), channels=3)
    config = bench.FlowConfig(dims=2, channels=3, precision="float16")
    # read and write 3 half planes, read float32 transmittance; sparse lamps move nothing
    assert bench.bytes_per_iteration(scene, config) == 64 * (2 * 3 * 2 + 4)


@pytest.mark.parametrize("text", ["2d", "4d-12", "2d-x", "3d-2"])
def test_bad_size_is_a_clear_error(text):
    with pytest.raises(FlowlightError, match="sizes"):
        bench.parse_size(text)


def test_unknown_backend_is_a_clear_error():
    with pytest.raises(FlowlightError, match="backend"):
        bench.run(parse("--quick", "--backends", "cuda"))


# ------------------------------------------------------------------ skipped, and said so
def _no_device(self, scene, config, options=None):
    """The OpenCL backend's constructor where no device can run it."""
    raise BackendUnavailableError("opencl: no OpenCL device found (monkeypatched)")


ONE_CASE = ("--quick", "--sizes", "2d-32", "--kernels", "4", "--channels", "1", "--storage", "float32")


def test_a_backend_that_cannot_run_is_reported_not_dropped(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(backends.get_backend("opencl"), "__init__", _no_device)
    out = tmp_path / "bench.json"
    assert bench.run(parse(*ONE_CASE, "--backends", "numpy,opencl", "--json", str(out))) == 0
    printed = capsys.readouterr().out
    assert "skipped opencl, 2d-32 k4 C1 float32: opencl: no OpenCL device found (monkeypatched)" in printed
    document = json.loads(out.read_text())
    assert [r["backend"] for r in document["results"]] == ["numpy"]
    assert document["skipped"] == [
        dict(backend="opencl", case="2d-32 k4 C1 float32", reason="opencl: no OpenCL device found (monkeypatched)")
    ]
    assert "- opencl, 2d-32 k4 C1 float32: opencl: no OpenCL device found (monkeypatched)" in bench.render(document)


def test_a_backend_whose_package_is_missing_is_reported(tmp_path, capsys, monkeypatch):
    real = bench.get_backend

    def get_backend(name):
        if name == "gl":
            raise BackendUnavailableError("backend: 'gl' needs the Python package 'moderngl', which is not installed")
        return real(name)

    monkeypatch.setattr(bench, "get_backend", get_backend)
    out = tmp_path / "bench.json"
    assert bench.run(parse(*ONE_CASE, "--backends", "numpy,gl", "--json", str(out))) == 0
    assert "skipped gl, every case: backend: 'gl' needs the Python package 'moderngl'" in capsys.readouterr().out
    assert [s["backend"] for s in json.loads(out.read_text())["skipped"]] == ["gl"]


def test_a_copy_bandwidth_that_cannot_be_measured_is_reported(capsys, monkeypatch):
    def no_device(src, repeat):
        raise BackendUnavailableError("opencl: no OpenCL device found (monkeypatched)")

    monkeypatch.setattr(bench, "_opencl_copy_bandwidth", no_device)
    bandwidth, skipped = bench.copy_bandwidth(megabytes=1, repeat=1)
    assert list(bandwidth) == ["numpy"]
    assert skipped == {"opencl": "opencl: no OpenCL device found (monkeypatched)"}
    assert "copy bandwidth: opencl not measured: opencl: no OpenCL device found (monkeypatched)" in capsys.readouterr().out


def test_numpy_left_out_by_its_cell_limit_is_reported(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert bench.run(parse(*ONE_CASE, "--backends", "numpy", "--numpy-max-cells", "100", "--json", str(out))) == 0
    assert "skipped numpy, 2d-32 k4 C1 float32: 1024 cells, more than --numpy-max-cells 100" in capsys.readouterr().out


# ------------------------------------------------------------------ the doc section
def test_quick_run_renders_into_its_doc_section_and_again_from_json(tmp_path, capsys):
    doc, out = tmp_path / "doc.md", tmp_path / "quick.json"
    doc.write_text("# Bench\n\n<!-- begin: quick (generated by X from Y; do not edit) -->\n<!-- end: quick -->\n\nend\n")
    assert bench.run(parse(*ONE_CASE, "--backends", "numpy", "--json", str(out), "--doc", str(doc))) == 0
    [section] = markdown.sections(doc.read_text())
    # the options in the parser's order, however they were typed
    assert section.command == (
        f"{bench.PROGRAM} --quick --backends numpy --sizes 2d-32 --kernels 4 --channels 1 --storage float32 --json {out} --doc {doc}"
    )
    assert section.source == str(out) and "| 2d-32 | 4 | 1 | float32 | numpy |" in section.body
    assert "Load average (1, 5 and 15 minutes)" in section.body
    assert json.loads(out.read_text())["command"] == section.command
    written = doc.read_text()
    assert bench.run(parse("--from-json", str(out), "--doc", str(doc))) == 0
    assert doc.read_text() == written
    assert "unchanged:" in capsys.readouterr().out


def test_doc_without_its_section_is_refused_before_timing(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text("# Bench\n")
    with pytest.raises(FlowlightError, match="no section quick"):
        bench.run(parse(*ONE_CASE, "--json", str(tmp_path / "quick.json"), "--doc", str(doc)))
    assert not (tmp_path / "quick.json").exists()


def test_from_json_measures_nothing():
    with pytest.raises(FlowlightError, match="--from-json measures nothing: leave out --sizes 2d-32"):
        bench.run(parse("--from-json", "benchmarks/results.json", "--sizes", "2d-32"))


def test_an_old_command_line_reads_as_its_options():
    parser = bench._parser()
    args = benchdoc.recorded_args(parser, "benchmarks/run_bench.py --sizes 2d-1024,3d-128 --rounds 3 --json /tmp/t.json")
    assert benchdoc.measurement_words(parser, args) == ["--sizes", "2d-1024,3d-128", "--rounds", "3"]


# ------------------------------------------------------------------ gl_variants' bit check
def _gl_variants():
    spec = importlib.util.spec_from_file_location("benchmarks_gl_variants", ROOT / "benchmarks" / "gl_variants.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bits_verdict_says_where_and_how_much():
    gl_variants = _gl_variants()
    reference = np.zeros((4, 5, 1), np.float32)
    light = reference.copy()
    assert gl_variants.bits_verdict(light, reference) is None
    light[2, 3, 0] = 0.5
    assert gl_variants.bits_verdict(light, reference).startswith("1 of 20 values differ")


def test_gl_variants_checks_the_bits_of_every_timed_configuration(gl_context):
    gl_variants = _gl_variants()
    variants = [v for v in gl_variants.VARIANTS if v[0] in ("packed texture half imageLoad", "default (auto options)")]
    scenes = {"2d 24^2 k8": ((24, 24), 8, 3), "3d 8^3 k6 atlas": ((8, 8, 8), 6, 3)}
    rows, skipped = gl_variants.measure(scenes, 2, gl_context, variants=variants, log=lambda line: None)
    assert not skipped
    verdicts = {(r["scene"], r["variant"]): (r["bits"], r["rounds_checked"]) for r in rows}
    assert verdicts == {
        (scene, name): ("reference", 0) if name == gl_variants.REFERENCE else ("match", 2)
        for scene in scenes
        for name in (gl_variants.REFERENCE, *(v[0] for v in variants))
    }
