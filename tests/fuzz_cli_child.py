"""Run in a child process by test_fuzz.py (with a memory cap): hostile PNG, EXR, TIFF and
scene files (truncated, lying headers, odd channel counts, NaN and Inf, huge declared
sizes) through the command line, ``flowlight run FILE --out OLD``. Each must end with
exit 0, or exit 2 and one line ``flowlight: error: ...`` with OLD unchanged; never a
traceback (an exception out of cli.main), a hang (an alarm per case), or a temporary
file left behind. Prints the case before it runs, so a crash names it."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flowlight import Scene, cli, save_scene
from flowlight.io.images import write_image

work = Path(tempfile.mkdtemp(prefix="flowlight-fuzz-cli-"))
examples = int(sys.argv[1]) if len(sys.argv) > 1 else 120
OLD = b"a pre-existing output file"
CASE_SECONDS = 30


def seeds() -> dict[str, bytes]:
    out = {}
    px = np.full((12, 10, 4), 255, np.uint8)
    px[3, :] = (0, 0, 0, 255)
    px[6, 4] = (255, 80, 0, 255)
    px[8, 8] = (128, 128, 128, 0)
    for name, pixels in {
        "rgba.png": px,
        "grey.png": px[..., :1],
        "ga.png": px[..., :2],
        "rgb.tif": px[..., :3],
        "five.tif": np.concatenate([px, px[..., :1]], axis=-1),
        "float.exr": px.astype(np.float32) / 255,
        "two.exr": px[..., :2].astype(np.float32) / 255,
        "half.exr": (px[..., :3].astype(np.float32) / 255).astype(np.float16),
    }.items():
        path = work / f"seed-{name}"
        write_image(path, pixels)
        out[name] = path.read_bytes()
    hdr = px[..., :3].astype(np.float32) / 255
    hdr[2, 2] = (np.nan, 1, 1)
    hdr[4, 4] = (np.inf, 0, 0)
    write_image(work / "seed-nan.exr", hdr)
    out["nan.exr"] = (work / "seed-nan.exr").read_bytes()
    t = np.ones((5, 6), np.float32)
    t[2, 2] = 0.0
    e = np.zeros((5, 6, 3), np.float32)
    e[1, 1] = 4.0
    save_scene(work / "seed.npz", Scene(transmittance=t, emission=e))
    out["scene.npz"] = (work / "seed.npz").read_bytes()
    np.savez(work / "seed-plain.npz", format=np.array("flowlight-scene"), version=np.array(1), transmittance=t, emission=e)
    out["plain.npz"] = (work / "seed-plain.npz").read_bytes()  # stored, not deflated: headers in the clear
    return out


SEEDS = seeds()

mutation = st.one_of(
    st.tuples(st.just("flip"), st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=16)),
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
    st.tuples(st.just("insert"), st.tuples(st.integers(0, 10**6), st.binary(min_size=1, max_size=64))),
    st.tuples(st.just("header"), st.tuples(st.integers(8, 40), st.binary(min_size=4, max_size=8))),
    st.tuples(st.just("huge"), st.tuples(st.integers(0, 400), st.sampled_from([2**31 - 1, 2**32 - 1, 100_000, 65_535, 2**24]))),
    st.tuples(st.just("none"), st.just(0)),
)


def mutate(data: bytes, how) -> bytes:
    kind, arg = how
    buf = bytearray(data)
    if kind == "flip":
        for pos, value in arg:
            buf[pos % len(buf)] = value
    elif kind == "truncate":
        buf = buf[: int(len(buf) * arg)]
    elif kind == "insert":
        pos, blob = arg
        buf[pos % len(buf) : pos % len(buf)] = blob
    elif kind == "header":  # overwrite header bytes, where sizes and counts live
        pos, blob = arg
        buf[pos : pos + len(blob)] = blob
    elif kind == "huge":  # a lying size or count, big- or little-endian as the format has it
        pos, value = arg
        pos %= max(1, len(buf) - 4)
        buf[pos : pos + 4] = struct.pack(">I" if pos % 2 else "<I", value)
    return bytes(buf)


def alarm(_signum, _frame):
    raise TimeoutError(f"a case ran past {CASE_SECONDS} s (a hang)")


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(name=st.sampled_from(sorted(SEEDS)), how=mutation)
def fuzz(name, how):
    case = work / "case"
    case.mkdir(exist_ok=True)
    path = case / f"in.{name.rsplit('.', 1)[1]}"
    path.write_bytes(mutate(SEEDS[name], how))
    out = case / "old.npy"
    out.write_bytes(OLD)
    print(f"{name} {how!r}"[:300], flush=True)
    err = io.StringIO()
    signal.alarm(CASE_SECONDS)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(["run", str(path), "--iterations", "2", "--out", str(out), "--max-iterations", "50"])
    finally:
        signal.alarm(0)
    text = err.getvalue()
    left = sorted(p.name for p in case.iterdir() if p.name.startswith("."))
    assert not left, f"temporary files left: {left}"
    if code == 0:
        assert np.load(out).ndim in (3, 4)
        return
    lines = text.strip().splitlines()
    assert code == 2, (code, text)
    assert len(lines) == 1 and lines[0].startswith("flowlight: error: "), text
    assert out.read_bytes() == OLD, "a failed run changed the old output"


if __name__ == "__main__":
    signal.signal(signal.SIGALRM, alarm)
    fuzz()
    print("fuzz: done", flush=True)
