"""The study's code paths, on tiny grids (flowlight study --quick)."""

from __future__ import annotations

import json
import shutil
from contextlib import contextmanager

import pytest

from flowlight import backends
from flowlight.backends.base import Backend
from flowlight.cli import main
from flowlight.io.builtins import room
from flowlight.model.errors import BackendUnavailableError, FlowlightError
from flowlight.study.report import remeasure_sections


@pytest.fixture(scope="module")
def quick_study(quick_study_run):
    """``flowlight study --quick``'s report folder (the session's one run, conftest.py)."""
    folder, done = quick_study_run
    assert done.returncode == 0, done.stderr[-3000:]
    return folder / "report"


@contextmanager
def engine(cls):
    """``cls`` registered as its model's engine ``cls.name`` (``get_backend`` finds it),
    the engine it replaced registered again afterwards."""
    replaced = backends.get_backend(cls.name, cls.model)
    backends.register(cls)
    try:
        yield
    finally:
        backends.register(replaced)


def test_quick_study_writes_the_report_and_its_figures(quick_study):
    tmp_path = quick_study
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
    # spreading, kernel 4 reaches the diagonals late (a diamond), kernel 8 early (a square)
    k4, k8 = (figures["kernels"][f"ring-2d-k{k}"]["spreading"][-1]["diagonal_over_axis"] for k in (4, 8))
    assert k4 < 1 < k8, (k4, k8)
    assert {row["backend"] for row in figures["methods"].values()} >= {"numpy"}
    for row in figures["methods"].values():
        assert row["multigrid_error"] <= 1e-3 and row["plain_error"] <= 1e-3
    assert -1.2 < figures["falloff"]["2d-physical"]["power"] < -0.9
    bleeding = figures["bleeding"]["red_over_green"]
    assert min(bleeding.values()) > 1.0  # red in front of the red wall, in the flow and in physical light
    assert figures["bleeding"]["total_l2"] < 1.0
    lpv = figures["lpv_models"]
    for dims in (2, 3):
        for model in ("flow", "lpv"):
            assert 0 < lpv[f"shadow-{dims}d-{model}"]["l2"] < 1
    assert lpv["leak-thin-wall-lpv"]["behind"] == 0.0 == lpv["leak-diagonal-gap-lpv"]["behind"]  # face neighbours only
    assert lpv["leak-diagonal-gap-flow k8"]["behind"] > 0
    assert lpv["bounce"]["lpv"]["red_over_green"] > 1.0
    for dims in (2, 3):
        aniso = lpv[f"aniso-{dims}d"]
        for model in ("flow", "lpv"):
            steady, spreading = aniso[model], aniso[f"{model} after N"]
            assert [ring["radius"] for ring in steady] == aniso["radii"]
            # a light still spreading is less round than its steady state, at every radius
            assert all(late["cv"] > settled["cv"] > 0 for late, settled in zip(spreading, steady)), (dims, model)
    cost = figures["lpv_cost"]
    assert {"flow", "lpv"} <= {p["method"].split()[0] for p in cost["pareto"]["points"]}
    for per_model in cost["seconds"].values():
        assert "seconds" in per_model["lpv"]["numpy"] and "seconds" in per_model["flow"]["numpy"]
    for v in cost["bytes_per_cell"].values():
        assert v["lpv"] > v["flow"]  # d + 1 coefficients a channel against one value
    for heading in ("## Two models: the flow and light propagation volumes", "## Two models: what the direction costs"):
        assert heading in text
    assert "**Where each model wins**" in text
    assert (tmp_path / "study" / "lpv-pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    sw = figures["self_weight"]
    assert abs(sw["0.0"]["smallest"] + sw["0.0"]["largest"]) < 1e-6  # bipartite: symmetric spectrum
    assert sw["0.5"]["smallest"] > sw["0.0"]["smallest"]


def test_the_motion_section_from_the_quick_study(quick_study):
    """The motion section's figures: on every engine that runs here, more iterations a
    frame lag less and warm lags less than dark, the engines agree on the flow's lag, both
    models run at both starts (the lpv per frame: the paper's operating point), the
    rooms' model error in motion is above its model error at rest, and the section has
    its tables, its front in motion, its 60 fps answer and its charts."""
    from flowlight.study.motion_report import engine_spread

    figures = json.loads((quick_study / "study" / "results.json").read_text())["motion"]
    cornell = {(r["engine"], r["model"], r["start"], r["iterations"]): r for r in figures["runs"] if r["motion"] == "cornell"}
    engines = {key[0] for key in cornell}
    assert engines >= {"numpy"} and engines | set(figures["not_run"]) == {"numpy", "opencl", "gl"}
    for engine in engines:
        assert cornell[engine, "flow", "warm", 32]["max"] < cornell[engine, "flow", "warm", 1]["max"]
        assert cornell[engine, "lpv", "warm", 4]["max"] < cornell[engine, "lpv", "accumulate", 4]["max"]
        assert cornell[engine, "flow", "warm", 1]["ms"] > 0
    assert cornell["numpy", "flow", "warm", 32]["l2"] < cornell["numpy", "flow", "dark", 32]["l2"]  # dark: numpy only
    # the flow's iterations are bit for bit given the emission; the device's direct light within 1e-4 (tests/test_frame.py)
    assert engine_spread([r for r in figures["runs"] if r["model"] == "flow"]) < 1e-4
    assert {r["motion"] for r in figures["runs"]} == {"cornell", "rooms", "sphere", "switch"}
    rooms = [r for r in figures["runs"] if r["motion"] == "rooms"]
    assert {r["model"] for r in rooms} == {"flow", "lpv"}
    for r in rooms:
        assert 0 < r["model_rest_l2"] < r["model_motion_l2"] < 1, r  # the lag adds to the model's own error
    assert figures["large"]["rows"] and all(r["ms"] > 0 for r in figures["large"]["rows"])
    text = _section((quick_study / "study.md").read_text(), "Light in motion")
    for part in ("**The moving light through the Cornell box**", "**The Pareto front in motion**", "At 60 fps (16.7 ms a frame)", "**Reading**"):
        assert part in text, part
    for chart in ("motion-lag.png", "motion-frames.png", "motion-pareto-rooms.png"):
        assert (quick_study / "study" / chart).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ring_anisotropy_is_zero_for_round_light_and_exact_for_a_diamond():
    """A field that depends on the distance alone is round (CV and the ratio at the
    sampling's precision); exp(-(|dx| + |dy|) / s), the flow's diamond in a transient,
    gives diagonal / axis = exp(-(sqrt 2 - 1) r / s) and a spread of 1 - that ratio."""
    import math

    import numpy as np

    from flowlight.study.measures import ring_anisotropy

    n, s, r = 161, 20.0, 24.0
    y, x = np.indices((n, n)) + 0.5
    c = n / 2
    dist = np.hypot(x - c, y - c)
    round_light = np.exp(-((dist / s) ** 2))[..., None]
    ring = ring_anisotropy(round_light, (c, c), r)
    assert ring["cv"] < 1e-3 and abs(ring["diagonal_over_axis"] - 1) < 1e-3, ring
    diamond = np.exp(-(np.abs(x - c) + np.abs(y - c)) / s)[..., None]
    ring = ring_anisotropy(diamond, (c, c), r)
    expected = math.exp(-(math.sqrt(2) - 1) * r / s)
    assert abs(ring["diagonal_over_axis"] - expected) < 1e-3 * expected, (ring, expected)
    angle = 2 * np.pi * np.arange(256) / 256
    exact = np.exp(-r * (np.abs(np.cos(angle)) + np.abs(np.sin(angle))) / s)
    assert abs(ring["spread"] / ((exact.max() - exact.min()) / exact.mean()) - 1) < 1e-2, ring
    shell = ring_anisotropy(np.exp(-((np.linalg.norm(np.indices((41, 41, 41)) + 0.5 - 20.5, axis=0) / 16.0) ** 2))[..., None], (20.5,) * 3, 6.0)
    assert shell["cv"] < 5e-3 and abs(shell["diagonal_over_axis"] - 1) < 5e-3, shell


def test_a_section_is_measured_again_alone(quick_study, tmp_path):
    """flowlight study --section KEY: that section's figures are measured again with the
    saved profile, the others kept, and the report says which and when; a section that
    results.json does not hold yet (one added since) is measured into it, while a
    results.json that lacks a section not asked for is refused in one line."""
    out = quick_study
    before = json.loads((out / "study" / "results.json").read_text())
    (tmp_path / "study").mkdir()
    older = {k: v for k, v in before.items() if k != "physical_reference"}  # written before the section existed
    (tmp_path / "study" / "results.json").write_text(json.dumps(older))
    assert main(["study", "--out", str(tmp_path), "--section", "precision"]) == 2  # physical_reference still missing
    assert main(["study", "--out", str(tmp_path), "--section", "physical_reference"]) == 0
    after = json.loads((tmp_path / "study" / "results.json").read_text())
    assert set(after["meta"]["remeasured"]) == {"physical_reference"}
    assert {k: v for k, v in after.items() if k not in ("meta", "physical_reference")} == {k: v for k, v in before.items() if k not in ("meta", "physical_reference")}
    assert "Measured again later, alone" in (tmp_path / "study.md").read_text()
    assert main(["study", "--out", str(tmp_path / "none"), "--section", "physical_reference"]) == 2


class _Unavailable(Backend):
    """A backend that cannot run here, as opencl is on a machine without a device."""

    name = "opencl"

    def __init__(self, scene, config, options=None):
        raise BackendUnavailableError("opencl: no OpenCL device found (simulated by the test)")


@pytest.fixture(scope="module")
def study_without_opencl(quick_study, tmp_path_factory):
    """The quick study with its sections that time opencl (precision, backends) measured
    again, once, on a machine where opencl cannot run: (folder, log lines)."""
    out = tmp_path_factory.mktemp("study")
    (out / "study").mkdir()
    shutil.copy(quick_study / "study" / "results.json", out / "study" / "results.json")
    log = []
    with engine(_Unavailable):
        remeasure_sections(out, ["precision", "backends"], log=log.append)
    return out, log


def _section(text: str, heading: str) -> str:
    """The Markdown of the section whose heading starts with ``heading``."""
    (section,) = [part for part in text.split("\n## ") if part.startswith(heading)]
    return section


def test_the_report_names_a_backend_it_could_not_time_and_why(study_without_opencl):
    out, log = study_without_opencl
    text = (out / "study.md").read_text()
    why = "opencl: no OpenCL device found (simulated by the test)"
    # the precision table shows "-" for opencl: the text under it must say why
    precision = _section(text, "Precision")
    assert f"opencl at float64, float32, float16 ({why})" in precision, precision
    assert why in _section(text, "Backends")
    assert any("opencl" in line and why in line for line in log), log
    figures = json.loads((out / "study" / "results.json").read_text())
    assert figures["precision"]["float32"]["seconds"]["opencl"] is None
    assert figures["precision"]["float32"]["not_timed"]["opencl"] == why
    assert figures["backends"]["opencl"] == {"error": why}


def test_the_report_is_written_from_results_json_alone(quick_study, tmp_path):
    from flowlight.study import markdown_report, rebuild_report

    out = quick_study
    results = json.loads((out / "study" / "results.json").read_text())
    assert markdown_report(results) == (out / "study.md").read_text()
    # a copy of results.json alone, elsewhere, rebuilds the same report and charts
    (tmp_path / "study").mkdir()
    shutil.copy(out / "study" / "results.json", tmp_path / "study" / "results.json")
    assert main(["study", "--rebuild", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "study.md").read_text() == (out / "study.md").read_text()
    for chart in ("convergence.png", "falloff.png", "pareto.png", "motion-pareto-rooms.png"):
        assert (tmp_path / "study" / chart).read_bytes() == (out / "study" / chart).read_bytes(), chart
    with pytest.raises(FlowlightError, match="meta.profile"):
        markdown_report({**results, "meta": {k: v for k, v in results["meta"].items() if k != "profile"}})
    with pytest.raises(FlowlightError, match="no results"):
        rebuild_report(tmp_path / "elsewhere")


class _Faulty(Backend):
    """A backend that fails for a reason other than not being available here."""

    name = "opencl"

    def __init__(self, scene, config, options=None):
        raise FlowlightError("light: values must be finite and >= 0")


def _missing_package(name):
    # what the registry raises when a backend's package is missing (see test_registry_...)
    raise BackendUnavailableError(f"backend: {name!r} needs the Python package 'pyopencl', which is not installed")


def test_only_a_backend_that_cannot_run_here_is_skipped(monkeypatch):
    from flowlight.study import timing

    scene = room(8, 8, channels=1)
    with engine(_Unavailable):
        assert timing.time_where_available(scene, "opencl") == (None, "opencl: no OpenCL device found (simulated by the test)")
    with engine(_Faulty), pytest.raises(FlowlightError, match="finite"):  # a fault is not a skip: it propagates
        timing.time_where_available(scene, "opencl")
    monkeypatch.setattr(timing, "get_backend", _missing_package)
    seconds, why = timing.time_where_available(scene, "opencl")
    assert seconds is None and "pyopencl" in why
