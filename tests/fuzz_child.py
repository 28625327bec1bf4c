"""Run in a child process by test_fuzz.py: hypothesis mutates valid scene and image
files and every load must give a Scene or a FlowlightError, nothing else. A crash of
this process (a segfault in a C library) fails the parent test with the last file named."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from flowlight import FlowlightError, Scene, load_scene, save_scene
from flowlight.io.images import write_image

work = Path(tempfile.mkdtemp(prefix="flowlight-fuzz-"))
examples = int(sys.argv[1]) if len(sys.argv) > 1 else 200


def seeds() -> dict[str, bytes]:
    px = np.full((12, 10, 4), 255, np.uint8)
    px[3, :] = (0, 0, 0, 255)
    px[6, 4] = (255, 80, 0, 255)
    px[8, 8] = (128, 128, 128, 0)
    out = {}
    for ext in ("png", "tif", "exr", "bmp", "tga"):
        path = work / f"seed.{ext}"
        write_image(path, px if ext != "exr" else px.astype(np.float32) / 255)
        out[ext] = path.read_bytes()
    t = np.ones((5, 6), np.float32)
    t[2, 2] = 0.0
    e = np.zeros((5, 6, 3), np.float32)
    e[1, 1] = 4.0
    save_scene(work / "seed.npz", Scene(transmittance=t, emission=e))
    out["npz"] = (work / "seed.npz").read_bytes()
    return out


SEEDS = seeds()

mutation = st.one_of(
    st.tuples(st.just("flip"), st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=16)),
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
    st.tuples(st.just("insert"), st.tuples(st.integers(0, 10**6), st.binary(min_size=1, max_size=64))),
    st.tuples(st.just("header"), st.tuples(st.integers(8, 40), st.binary(min_size=4, max_size=8))),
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
    else:  # overwrite header bytes, where sizes and counts live
        pos, blob = arg
        buf[pos : pos + len(blob)] = blob
    return bytes(buf)


@settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(ext=st.sampled_from(sorted(SEEDS)), how=mutation)
def fuzz(ext, how):
    path = work / f"case.{ext}"
    path.write_bytes(mutate(SEEDS[ext], how))
    print(f"{ext} {how!r}"[:300], flush=True)
    try:
        scene = load_scene(path)
    except FlowlightError as exc:
        message = str(exc)
        assert message and "\n" not in message, message
        return
    assert isinstance(scene, Scene)


if __name__ == "__main__":
    fuzz()
    print("fuzz: done", flush=True)
