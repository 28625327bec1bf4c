"""Run in a child process by test_fuzz.py: hostile JSON inputs through every reader of
them: the view's and the paint demo's scripts (``load_script``), a saved view state
(``saved.restore_saved``) and a benchmark's ``--from-json``. Each must give its value,
or one line: a FlowlightError (for the view state, the one-line note that it was
ignored, with the session unchanged); never another exception, a numpy warning (they
are errors here) or a hang. A crash fails the parent with the last case named.

``python fuzz_inputs_child.py N``: N examples for each of the four surfaces."""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import HypothesisWarning
from hypothesis import strategies as st

from flowlight import FlowlightError, Scene
from flowlight.apps import bench, benchdoc
from flowlight.apps.paint import load_script as paint_script
from flowlight.apps.paint.script import FIELDS as PAINT_FIELDS
from flowlight.apps.paint.script import CONTROLS_SCHEMA, PaintScriptPlayer
from flowlight.apps.paint.model import starting_painting
from flowlight.apps.paint.session import PaintSession
from flowlight.apps.view import ViewSession, saved
from flowlight.apps.view import objects as view_objects
from flowlight.apps.view import load_script as view_script
from flowlight.apps.view.script import FIELDS as VIEW_FIELDS
from flowlight.apps.view.script import SETTABLE, ViewScriptPlayer

work = Path(tempfile.mkdtemp(prefix="flowlight-fuzz-inputs-"))
os.environ["FLOWLIGHT_STATE_DIR"] = str(work)  # the paint demo's autosave and the view's states: here, never the user's
os.chdir(work)  # a script's save and screenshot: here
warnings.simplefilter("error", RuntimeWarning)  # a numpy warning on the way (overflow, invalid value) is a failure
warnings.filterwarnings("ignore", category=HypothesisWarning)  # its own note on a large example's repr
examples = int(sys.argv[1]) if len(sys.argv) > 1 else 10
BENCH = (Path(__file__).resolve().parents[1] / "benchmarks" / "results.json").read_bytes()

HOSTILE_NUMBERS = st.sampled_from([0, -1, 1, 2, 0.5, 1e12, -1e12, 1e39, 1e300, -1e300, 1e308, 2**63, 10**400, 255, 512, 513, 7, 8])
SCALARS = st.one_of(st.none(), st.booleans(), HOSTILE_NUMBERS, st.integers(), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=8), st.sampled_from(["", "room", "wall", "f12", "esc", "0,12,30", "nan,1,1", "x.png"]))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
                      max_leaves=12)


def text_of(value) -> str:
    """JSON as Python writes it: NaN and Infinity included, as a careless tool would."""
    return json.dumps(value, allow_nan=True)


def mutated(data: bytes, draw) -> bytes:
    """``data`` with a few bytes changed, cut short, or deep brackets put in."""
    buf = bytearray(data)
    kind = draw(st.sampled_from(["flip", "truncate", "deep", "nan"]))
    if kind == "flip":
        for _ in range(draw(st.integers(1, 8))):
            buf[draw(st.integers(0, len(buf) - 1))] = draw(st.sampled_from(b'[]{}",:0123456789.e-aN\\ '))
    elif kind == "truncate":
        buf = buf[: draw(st.integers(0, len(buf)))]
    elif kind == "deep":
        at, depth = draw(st.integers(0, len(buf))), draw(st.sampled_from([40, 1000, 100_000]))
        buf[at:at] = b"[" * depth + b"]" * depth
    else:
        text = buf.decode("utf-8", "replace").replace("1", "NaN", 1).replace("2", "1e400", 1)
        buf = bytearray(text.encode())
    return bytes(buf)


def one_line(exc: Exception) -> None:
    assert isinstance(exc, FlowlightError), f"{type(exc).__name__}: {exc}"
    message = str(exc)
    assert message and "\n" not in message, message


def case(name: str, payload: bytes) -> Path:
    path = work / f"{name}.json"
    path.write_bytes(payload)
    print(f"{name} {payload[:200]!r}", flush=True)
    return path


@st.composite
def scripts(draw, fields, controls):
    """A script of a few actions, each with fields of the window (a ``set`` of its
    controls) and hostile values; or a good script's bytes mutated."""
    actions = []
    for _ in range(draw(st.integers(0, 3))):
        action = {}
        for name in draw(st.lists(st.sampled_from(sorted(fields)), min_size=1, max_size=3, unique=True)):
            if name == "set":
                action[name] = draw(st.dictionaries(st.sampled_from(sorted(controls)), VALUES, max_size=3))
            elif name in ("stroke", "drag") and draw(st.booleans()):
                action[name] = draw(st.lists(st.lists(HOSTILE_NUMBERS | st.floats(allow_nan=True), min_size=1, max_size=3), max_size=3))
            else:
                action[name] = draw(VALUES)
        actions.append(action)
    payload = text_of(actions).encode()
    return mutated(payload, draw) if draw(st.integers(0, 3)) == 0 else payload


class Window:
    """What a script player asks of a window, without one: nothing drawn, nothing written."""

    def request_screenshot(self, path):
        pass

    def finish(self):
        pass

    def toggle_fullscreen(self):
        pass

    def click(self, xy):
        pass

    def write_probe(self, path):
        pass

    def cell_at(self, mx, my):
        return (mx / 8.0, my / 8.0) if 0 <= mx <= 800 and 0 <= my <= 600 else None


def play(player, session) -> None:
    """Every action of ``player`` through ``session``, the waits skipped: what a
    script that loaded does in its window."""
    window = Window()
    while player.actions:
        try:
            player.step(session, window)
        except Exception as exc:  # noqa: BLE001 - a checked script may still name a missing object or key
            one_line(exc)
        player.wait = 0


def check_script(load, name: str, payload: bytes, playing) -> None:
    try:
        actions = load(case(name, payload))
    except Exception as exc:  # noqa: BLE001 - what else it may raise is the finding
        one_line(exc)
        return
    assert isinstance(actions, list)
    playing(actions)


def play_view(actions) -> None:
    try:
        play(ViewScriptPlayer(actions), SESSION)
    finally:
        saved.restore(SESSION, GOOD_STATE)


def play_paint(actions) -> None:
    session = PaintSession(starting_painting("empty"))
    try:
        play(PaintScriptPlayer(actions), session)
        assert np.isfinite(session.painting.intensity) and session.painting.intensity <= np.finfo(np.float32).max
    finally:
        session.release() if hasattr(session, "release") else None


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(payload=scripts(VIEW_FIELDS, SETTABLE))
def fuzz_view_scripts(payload):
    check_script(view_script, "view-script", payload, play_view)


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(payload=scripts(PAINT_FIELDS, set(CONTROLS_SCHEMA)))
def fuzz_paint_scripts(payload):
    check_script(paint_script, "paint-script", payload, play_paint)


def small_session() -> ViewSession:
    t = np.ones((8, 8, 8), np.float32)
    t[0], t[-1], t[:, 0], t[:, -1], t[:, :, 0], t[:, :, -1] = 0, 0, 0, 0, 0, 0  # a closed box
    e = np.zeros((8, 8, 8, 3), np.float32)
    e[4, 2, 4] = 1.0
    return ViewSession(Scene(transmittance=t, emission=e), "numpy")


SESSION = small_session()
GOOD_STATE = saved.view_state(SESSION)
STATE_PATHS = [("camera", "yaw"), ("camera", "pitch"), ("camera", "distance"), ("camera", "target"), ("camera", "fov"),
               ("light",), ("objects",), ("objects", 0, "radius"), ("objects", 0, "centre"), ("objects", 0, "opacity"),
               ("objects", 0, "kind"), ("selected",), ("cells",), ("version",), ("settings", "fudge"), ("settings", "kernel"),
               ("settings", "exposure"), ("settings", "iterations_per_frame"), ("settings", "mode")]


@st.composite
def states(draw):
    """A saved state with one field made hostile, or its bytes mutated."""
    state = json.loads(json.dumps(GOOD_STATE))
    where = draw(st.sampled_from(STATE_PATHS))
    holder = state
    for key in where[:-1]:
        holder = holder[key]
    holder[where[-1]] = draw(VALUES | st.lists(HOSTILE_NUMBERS, min_size=3, max_size=3))
    payload = text_of(state).encode()
    return mutated(payload, draw) if draw(st.integers(0, 3)) == 0 else payload


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(payload=states())
def fuzz_saved_states(payload):
    path = case("state", payload)
    before = saved.view_state(SESSION)
    note = saved.restore_saved(SESSION, path)  # never raises: a bad state is one line, ignored
    assert note and "\n" not in note, note
    if " ignored: " in note:
        assert saved.view_state(SESSION) == before, note
    else:  # restored: what the view could have made (inside the grid, a camera it can draw with), saved again
        grid = np.array(SESSION.scene.shape[::-1], np.float64)
        assert all(0 <= v <= n for v, n in zip(SESSION.light.position, grid)), SESSION.light
        for obj in SESSION.objects:
            centre, half = view_objects.centre(obj), view_objects.half_size(obj)
            assert np.all((0 <= centre) & (centre <= grid)) and np.all(half <= grid.max()), obj
        assert np.isfinite(SESSION.camera.view_projection(SESSION.scene.shape, 1.5)).all(), SESSION.camera
        saved.save(SESSION, work / "again.json")
    saved.restore(SESSION, GOOD_STATE)


@st.composite
def bench_documents(draw):
    """benchmarks/results.json with a field made hostile, or its bytes mutated."""
    document = json.loads(BENCH)
    key = draw(st.sampled_from(sorted(document)))
    if isinstance(document[key], list) and document[key] and draw(st.booleans()):
        row = document[key][0]
        if isinstance(row, dict) and row:
            row[draw(st.sampled_from(sorted(row)))] = draw(VALUES)
    elif isinstance(document[key], dict) and document[key] and draw(st.booleans()):
        document[key][draw(st.sampled_from(sorted(document[key])))] = draw(VALUES)
    else:
        document[key] = draw(VALUES)
    payload = text_of(document).encode()
    return mutated(payload, draw) if draw(st.integers(0, 2)) == 0 else payload


PARSER = bench._parser()


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(payload=bench_documents())
def fuzz_benchmark_json(payload):
    path = case("bench", payload)
    args = PARSER.parse_args(["--from-json", str(path)])
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            assert benchdoc.from_json(PARSER, args, "flowlight bench", bench.render) == 0
    except Exception as exc:  # noqa: BLE001
        one_line(exc)


if __name__ == "__main__":
    for fuzz in (fuzz_view_scripts, fuzz_paint_scripts, fuzz_saved_states, fuzz_benchmark_json):
        fuzz()
    SESSION.release()
    print("fuzz: done", flush=True)
