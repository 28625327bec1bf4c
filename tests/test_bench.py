"""The benchmark harness runs (``--quick``, a narrow selection) and writes its table."""

from __future__ import annotations

import argparse
import json

import pytest

from flowlight.apps import bench
from flowlight.model.errors import FlowlightError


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
