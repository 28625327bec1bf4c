"""The promises on flowlight's JSON inputs and the values in them (issue 26, items 3, 4,
5, 10, 12 and 15; docs/reliability.md, "The inputs"): one bounded reader for every JSON
input, the saved view state's bounds, one schema for every script value, the lpv sky
named, and an up-front budget warning that sees ordinary slow runs.

In-process where it can be: the reader, the schemas and the warning are called
directly; two runs of the command line hold the exit-2 one-liner."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from flowlight import FlowlightError, Scene, Simulation
from flowlight.apps import bench, benchdoc
from flowlight.apps.paint import load_script as paint_script
from flowlight.apps.view import ViewSession, saved
from flowlight.apps.view import load_script as view_script
from flowlight.io import jsonfile
from flowlight.io.builtins import builtin_scene
from flowlight.model.config import FlowConfig
from flowlight.model.lpv import LpvConfig
from flowlight.model.steady import flow_matrix
from flowlight.solve.convergence import budget_warning, contraction_bound
from flowlight.study import report
from helpers import flowlight

DEADLINE = 20  # seconds: an input that blocks or reads without bound is far past it


@contextmanager
def deadline(seconds: int = DEADLINE):
    """Fail, rather than hang, where a read blocks (a FIFO waited on)."""

    def expired(signum, frame):
        raise AssertionError(f"still reading after {seconds} s: the read blocked")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def one_line(exc, path) -> str:
    message = str(exc)
    assert "\n" not in message and str(path) in message, message
    return message


# ------------------------------------------------------------------ hostile files
def hostile(tmp_path: Path, kind: str) -> tuple[Path, str]:
    """A hostile JSON input of ``kind`` and what its refusal must say."""
    path = tmp_path / f"{kind}.json"
    if kind == "fifo":
        os.mkfifo(path)
        return path, "not a regular file (a FIFO)"
    if kind == "device":
        return Path("/dev/zero"), "not a regular file (a device)"
    if kind == "folder":
        path.mkdir()
        return path, "not a regular file (a folder)"
    if kind == "endless":  # 64 GiB that reads as zeros: only limit + 1 bytes may be read
        with open(path, "wb") as f:
            f.truncate(64 * 2**30)
        return path, "larger than "
    if kind == "deep":
        path.write_text("[" * 200_000 + "]" * 200_000)
        return path, "nested 200000 deep, deeper than the 32 levels"
    if kind == "deep-object":
        path.write_text('{"a": ' * 5000 + "1" + "}" * 5000)
        return path, "nested 5000 deep"
    if kind == "huge-integer":  # past float64: math.isfinite and float() raise OverflowError on it
        path.write_text('{"light": [0, 0, 1' + "0" * 400 + "]}")
        return path, "an integer of 401 digits"
    raise AssertionError(kind)


KINDS = ["fifo", "device", "folder", "endless", "deep", "deep-object", "huge-integer"]


@pytest.mark.parametrize("kind", KINDS)
def test_the_one_reader_refuses_without_blocking_or_reading_all(tmp_path, kind):
    path, why = hostile(tmp_path, kind)
    with deadline(), pytest.raises(jsonfile.JsonFileError) as caught:
        jsonfile.read_json(path)
    assert why in one_line(caught.value, path)


def test_brackets_in_strings_do_not_count_and_escapes_are_followed():
    assert jsonfile.nesting_depth(b'["[[[[", "\\\\", ["]]\\"[[["]]') == 2
    assert jsonfile.nesting_depth(b'{"a": [1, {"b": []}]}') == 4
    assert jsonfile.nesting_depth(b"3") == 0


def test_an_out_of_memory_in_a_json_names_the_file_not_the_grid(tmp_path, monkeypatch):
    path = tmp_path / "script.json"
    path.write_text("[]")

    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(jsonfile.json, "loads", no_memory)
    with pytest.raises(FlowlightError) as caught:
        view_script(path)
    message = one_line(caught.value, path)
    assert "out of memory reading this JSON" in message and "grid" not in message


@pytest.mark.parametrize("kind", ["fifo", "deep", "endless"])
def test_every_json_input_goes_through_the_one_reader(tmp_path, kind):
    """A view and a paint script, a benchmark's --from-json and the study's
    results.json: one line naming the file."""
    path, why = hostile(tmp_path, kind)
    study = tmp_path / "out" / "study"
    study.mkdir(parents=True)
    os.rename(path, study / "results.json")
    results = study / "results.json"
    path, _ = hostile(tmp_path, kind)
    parser = bench._parser()
    loads = {
        "view script": lambda: view_script(path),
        "paint script": lambda: paint_script(path),
        "--from-json": lambda: benchdoc.from_json(parser, parser.parse_args(["--from-json", str(path)]), "bench", bench.render),
        "results.json": lambda: report.rebuild_report(tmp_path / "out"),
    }
    for what, load in loads.items():
        with deadline(), pytest.raises(FlowlightError) as caught:
            load()
        assert why in one_line(caught.value, results if what == "results.json" else path), what


def test_a_benchmark_json_of_another_shape_is_one_line(tmp_path):
    parser = bench._parser()
    for text in ('[1, 2]', '{"machine": 3}', '{"command": "x"}', "NaN"):
        path = tmp_path / "odd.json"
        path.write_text(text)
        with pytest.raises(FlowlightError) as caught:
            benchdoc.from_json(parser, parser.parse_args(["--from-json", str(path)]), "bench", bench.render)
        one_line(caught.value, path)


# ------------------------------------------------------------------ the saved view state
@pytest.fixture(scope="module")
def session():
    s = ViewSession(builtin_scene("cornell-bounce"), "numpy")
    yield s
    s.release()


def test_a_hostile_saved_state_is_one_line_and_never_fatal(tmp_path, session):
    before = saved.view_state(session)
    for kind in KINDS:
        path, why = hostile(tmp_path, kind)
        with deadline():
            note = saved.restore_saved(session, path)
        assert note.startswith(f"view state {path} ignored: ") and why in note and "\n" not in note, (kind, note)
        assert saved.view_state(session) == before, kind


HUGE = {
    "a sphere of radius 1e300": lambda s: dict(s, objects=[dict(s["objects"][0], radius=1e300)]),
    "a box of +-1e300": lambda s: dict(s, objects=[{"kind": "box", "low": [-1e300] * 3, "high": [1e300] * 3, "opacity": 1.0}]),
    "an object far outside": lambda s: dict(s, objects=[dict(s["objects"][0], centre=[1e300, 5.0, 5.0])]),
    "the light far outside": lambda s: dict(s, light=[5.0, -1e300, 5.0]),
    "a camera 1e300 away": lambda s: dict(s, camera=dict(s["camera"], distance=1e300)),
    "a camera target far away": lambda s: dict(s, camera=dict(s["camera"], target=[1e300, 0.0, 0.0])),
    "a yaw of 1e300": lambda s: dict(s, camera=dict(s["camera"], yaw=1e300)),
    "a camera target of 10**400": lambda s: dict(s, camera=dict(s["camera"], target=[0, 0, 10**400])),
}


@pytest.mark.parametrize("case", sorted(HUGE))
def test_a_saved_state_with_huge_values_is_refused_by_its_checks(tmp_path, session, case):
    """Item 4: refused in one line and ignored, never an OverflowError, never restored
    with warnings (and so never saved again)."""
    path = tmp_path / "state.json"
    saved.save(session, path)
    before = saved.view_state(session)
    path.write_text(json.dumps(HUGE[case](json.loads(path.read_text()))))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        note = saved.restore_saved(session, path)
    assert note.startswith(f"view state {path} ignored: ") and "\n" not in note, note
    assert saved.view_state(session) == before


def test_a_state_the_view_saved_still_restores(tmp_path, session):
    path = tmp_path / "state.json"
    session.orbit_camera(yaw=170.0, pitch=80.0, zoom=100.0, pan=(3.0, -2.0, 1.0))
    saved.save(session, path)
    assert saved.restore_saved(session, path).startswith("view state restored from")


# ------------------------------------------------------------------ one schema for scripts
PAINT_REFUSED = {  # item 10: each refused in one line before a window opens
    '{"stroke": [[1, 2]], "occlusion": 5}': "occlusion 5 is not a number in [0, 1]",
    '{"set": {"iterations_per_frame": 1e12}}': "iterations_per_frame 1000000000000.0 is not a whole number in [1, 512]",
    '{"stroke": [[NaN, 2]]}': "stroke [[NaN, 2]] is not [[x, y], ...]",
    '{"stroke": [["a", 2]]}': 'stroke [["a", 2]] is not [[x, y], ...]',
    '{"wait": "ten"}': 'wait "ten" is not a whole number of frames',
    '{"set": {"intensity": 1e39}}': "intensity: 1e+39 is beyond float32's range",
    '{"set": {"intensity": NaN}}': "intensity: nan is not a finite number >= 0",
    '{"set": {"intensity": "5"}}': 'intensity "5" is not a number',
    '{"wait": 1000000000}': "wait 1000000000 is not a whole number of frames in [0, 1,000,000]",
    '{"set": {"kernel": 6}}': "kernel 6 is not one of 4, 8",
    '{"set": {"tool": "brush"}}': 'tool "brush" is not one of "wall", "eraser", "light"',
    '{"colour": [2, 0, 0]}': "colour [2, 0, 0] is not [r, g, b] (numbers) within [0, 1]",
    '{"size": 1e300}': "size 1e+300 is not a number in [0.5, 32]",
    '{"drag": [[1e308, 0]]}': "drag [[1e+308, 0]] is not [[x, y], ...] window pixels",
    '{"save": 3}': "save 3 is not a file name",
    '{"set": {"self_weight": 1}}': "self_weight 1 is not a number in [0, 1)",
    '{"set": {"brushes": 1}}': "no control called 'brushes'",
}
VIEW_REFUSED = {
    '{"wait": 1000000000}': "wait 1000000000 is not a whole number of frames in [0, 1,000,000]",
    '{"click": [1e308, -1e308]}': "click [1e+308, -1e+308] is not [x, y] (numbers) within [-1e+06, 1e+06]",
    '{"light": [1e300, 1, 2]}': "light [1e+300, 1, 2] is not [x, y, z] (numbers)",
    '{"select": 99}': "select 99 is not an object's index",
    '{"screenshot": ""}': 'screenshot "" is not a file name',
}


@pytest.mark.parametrize("window,action", [("paint", a) for a in PAINT_REFUSED] + [("view", a) for a in VIEW_REFUSED])
def test_every_script_value_is_checked_by_the_schema(tmp_path, window, action):
    path = tmp_path / "script.json"
    path.write_text(f'[{{"wait": 1}}, {action}]')
    load, why = (paint_script, PAINT_REFUSED[action]) if window == "paint" else (view_script, VIEW_REFUSED[action])
    with pytest.raises(FlowlightError) as caught:
        load(path)
    message = one_line(caught.value, path)
    assert f"action 1: {why}" in message, message


def test_a_good_paint_script_passes_the_schema(tmp_path):
    path = tmp_path / "script.json"
    script = [{"set": {"iterations_per_frame": 128, "intensity": 37.5, "exposure": -1.0, "auto_exposure": False, "boundary": "sky"}},
              {"stroke": [[48, -2], [48, 66]], "tool": "wall", "size": 1.5, "occlusion": 0.6},
              {"stroke": [[20, 30]], "tool": "light", "size": 1, "colour": [1.0, 0.8, 0.4]}, {"key": "c"}, {"wait": 100000},
              {"drag": [[3.5, 4]]}, {"save": "a.png"}, {"load": "room"}, {"quit": True}]
    path.write_text(json.dumps(script))
    assert paint_script(path) == script


def command(*args) -> subprocess.CompletedProcess:
    """``flowlight ARGS`` with no display (DISPLAY and WAYLAND_DISPLAY unset)."""
    return flowlight(*args, env={"DISPLAY": None, "WAYLAND_DISPLAY": None}, timeout=DEADLINE * 3)


def test_a_bad_script_value_is_one_line_and_status_2_before_any_window(tmp_path):
    path = tmp_path / "script.json"
    path.write_text('[{"stroke": [[1, 2]], "occlusion": 5}]')
    done = command("paint", "--script", path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"flowlight: error: {path}: action 0: occlusion 5 is not a number in [0, 1]"]


def test_a_fifo_as_a_script_is_one_line_and_status_2(tmp_path):
    path, why = hostile(tmp_path, "fifo")
    done = command("view", "--script", path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"flowlight: error: {path}: {why}"]


# ------------------------------------------------------------------ the lpv sky
def test_an_lpv_sky_past_its_range_is_named_without_a_numpy_warning():
    """Item 12: a sky of 3e38 (K0 * sky overflows float32) is refused by name; an
    overflow under a sky says to lower the sky too."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FlowlightError, match=r"boundary: sky 3e\+38 is beyond what the lpv model holds in float32.*lower the sky"):
            LpvConfig(2, 3, boundary=(3e38, 3e38, 3e38))
        assert LpvConfig(2, 3, boundary=(3e38,) * 3, precision="float64").sky == (3e38,) * 3
        scene = Scene(transmittance=np.ones((8, 8), np.float32), emission=np.full((8, 8, 1), 1e38, np.float32))
        with Simulation(scene, boundary="sky:3e38") as sim, pytest.raises(FlowlightError, match="lower the emission or the sky"):
            sim.run(4)


# ------------------------------------------------------------------ the budget warning
def true_rho(scene, config) -> float:
    import scipy.sparse.linalg as sla

    m, _ = flow_matrix(scene, config)
    return float(abs(sla.eigs(m, k=1, which="LM", return_eigenvectors=False)[0]))


@pytest.mark.parametrize("name", ["room", "cornell-bounce"])
def test_the_contraction_bound_is_a_close_lower_bound(name):
    scene = builtin_scene(name)
    config = FlowConfig(scene.dims, scene.channels)
    bound, rho = contraction_bound(scene, config), true_rho(scene, config)
    assert 0.99 * rho < bound <= rho, (bound, rho)


def test_an_ordinary_slow_run_is_warned_and_a_run_that_fits_is_not():
    """Item 15: ``run builtin:room --tolerance 1e-12 --max-iterations 500`` warned
    nothing; a run that reaches its tolerance within its budget is still not warned."""
    scene = builtin_scene("room")
    config = FlowConfig(scene.dims, scene.channels)
    warning = budget_warning(scene, config, 1e-12, 500)
    assert "within 500 iterations" in warning and "\n" not in warning
    assert budget_warning(scene, config, 1e-3, 2700) == ""
    with Simulation(scene) as sim:
        assert sim.run_to(1e-3, max_iterations=2700).stopped_by == "tolerance"
    # the lpv's iteration is not the flow's: the flow's sharp bound would warn it falsely
    with Simulation(scene, model="lpv") as sim:
        assert sim.budget_warning(1e-3, 1500) == ""
        assert sim.run_to(1e-3, max_iterations=1500).stopped_by == "tolerance"
