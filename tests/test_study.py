"""The study's code paths, on tiny grids (flowlight study --quick)."""

from __future__ import annotations

import json

from flowlight.cli import main


def test_quick_study_writes_the_report_and_its_figures(tmp_path, capsys):
    assert main(["study", "--quick", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "study.md").read_text()
    for heading in ("## Iterations", "## Kernels", "## Fall-off", "## The centre weight", "## Resolution",
                    "## Precision", "## Backends", "## Representation", "## Faster convergence", "## Time against error"):
        assert heading in text
    for chart in ("convergence.png", "falloff.png", "pareto.png"):
        assert (tmp_path / "study" / chart).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    figures = json.loads((tmp_path / "study" / "results.json").read_text())
    assert figures["precision"]["float16"]["stopped_by"] == "stalled"
    assert figures["precision"]["float32"]["stopped_by"] == "tolerance"
    assert figures["precision"]["float16"]["error"] > figures["precision"]["float32"]["error"]
    assert figures["kernels"]["gap-k4"]["behind"] == 0.0 < figures["kernels"]["gap-k8"]["behind"]
    assert {row["backend"] for row in figures["methods"].values()} >= {"numpy"}
    for row in figures["methods"].values():
        assert row["multigrid_error"] <= 1e-3 and row["plain_error"] <= 1e-3
    assert -1.2 < figures["falloff"]["2d-physical"]["power"] < -0.9
    bleeding = figures["bleeding"]["red_over_green"]
    assert min(bleeding.values()) > 1.0  # red in front of the red wall, in the flow and in physical light
    assert figures["bleeding"]["total_l2"] < 1.0
    sw = figures["self_weight"]
    assert abs(sw["0.0"]["smallest"] + sw["0.0"]["largest"]) < 1e-6  # bipartite: symmetric spectrum
    assert sw["0.5"]["smallest"] > sw["0.0"]["smallest"]
