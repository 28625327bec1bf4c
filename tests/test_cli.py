"""The flowlight command as a user meets it: results bit for bit, and one clean line
with exit status 2 for every kind of bad input."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import naive
from conftest import assert_same_light
from helpers import flowlight
from flowlight.io.images import write_image
from flowlight.model.config import KERNELS


@pytest.fixture(scope="module")
def painting(tmp_path_factory):
    """A small painting: walls, a half-open cell, a red and a blue light."""
    px = np.full((6, 7, 3), 255, np.uint8)
    px[0, :] = 0
    px[2, 1:5] = 0
    px[3, 3] = 128
    px[4, 1] = (255, 0, 0)
    px[1, 5] = (0, 0, 255)
    path = tmp_path_factory.mktemp("paint") / "room.png"
    write_image(path, px)
    return path


CASES = [(k, b) for k in KERNELS[2] for b in ("dark", "clamp", "sky:0.25,0.5,1")]


@pytest.mark.parametrize("kernel,boundary", CASES, ids=[f"k{k}-{b.split(':')[0]}" for k, b in CASES])
def test_run_painting_matches_the_contract_bit_for_bit(painting, tmp_path, kernel, boundary):
    from flowlight import load_scene

    out = tmp_path / "light.npy"
    done = flowlight("run", painting, "--kernel", kernel, "--boundary", boundary, "--iterations", 23, "--intensity", 5, "--out", out)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # no progress bar when stderr is not a terminal
    assert done.stdout.startswith("room: 23 iterations, residual ")
    scene = load_scene(painting, intensity=5)
    sky = boundary if not boundary.startswith("sky") else tuple(float(v) for v in boundary[4:].split(","))
    expected = naive.run(scene.transmittance, scene.dense_emission(), 23, kernel, sky)
    assert_same_light(np.load(out), expected)


def test_scenes_lists_the_builtins():
    done = flowlight("scenes")
    assert done.returncode == 0
    assert [line.split()[0] for line in done.stdout.splitlines()] == [
        "builtin:room", "builtin:maze", "builtin:cornell", "builtin:corridor", "builtin:cornell-bounce", "builtin:rooms-3d",
    ]


def test_run_writes_exr_and_png(tmp_path):
    done = flowlight("run", "builtin:corridor", "--tolerance", "1e-2", "--out", tmp_path / "c.exr", "--png", tmp_path / "c.png")
    assert done.returncode == 0, done.stderr
    assert "stopped by tolerance" in done.stdout
    from flowlight import load_light
    from flowlight.io.images import read_image

    assert load_light(tmp_path / "c.exr").shape == (12, 10, 64, 1)
    assert read_image(tmp_path / "c.png").shape[2] == 3


def corrupt_file(tmp_path):
    path = tmp_path / "corrupt.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)
    return path


def nan_scene_file(tmp_path):
    t = np.ones((4, 4), np.float32)
    t[1, 3] = np.nan
    path = tmp_path / "nan.npz"
    np.savez(path, format=np.array("flowlight-scene"), version=np.array(1), transmittance=t, emission=np.zeros((4, 4, 1), np.float32))
    return path


BAD = {
    "missing-file": (lambda p: ["run", p / "nothere.png"], "nothere.png: no such file"),
    "corrupt-file": (lambda p: ["run", corrupt_file(p)], "corrupt.png: cannot read as an image"),
    "nan-in-scene-file": (lambda p: ["run", nan_scene_file(p)], r"transmittance: NaN at cell (y=1, x=3)"),
    "unknown-scene": (lambda p: ["run", "builtin:nope"], "no built-in scene 'nope'"),
    "unknown-kernel": (lambda p: ["run", "builtin:room", "--kernel", "5"], "argument --kernel: invalid choice"),
    "wrong-dims-kernel": (lambda p: ["run", "builtin:room", "--kernel", "26"], "kernel: 26 is not a 2D kernel"),
    "unknown-precision": (lambda p: ["run", "builtin:room", "--precision", "float8"], "argument --precision: invalid choice"),
    "unknown-boundary": (lambda p: ["run", "builtin:room", "--boundary", "wrap"], "boundary: 'wrap' is not one of"),
    "bad-sky": (lambda p: ["run", "builtin:room", "--boundary", "sky:1,2"], "the sky has 2 values, the scene has 3 channels"),
    "unknown-backend": (lambda p: ["run", "builtin:room", "--backend", "cuda"], "argument --backend: invalid choice"),
    "bad-self-weight": (lambda p: ["run", "builtin:room", "--self-weight", "1.5"], "self_weight: 1.5 is outside"),
    "bad-iterations": (lambda p: ["run", "builtin:room", "--iterations", "ten"], "'ten' is not a whole number"),
    "both-stops": (lambda p: ["run", "builtin:room", "--iterations", "3", "--tolerance", "1e-3"], "not allowed with argument"),
    "bad-out-suffix": (lambda p: ["run", "builtin:room", "--out", p / "light.txt"], "expected a file ending in .exr or .npy"),
    "missing-out-folder": (lambda p: ["run", "builtin:room", "--out", p / "no" / "light.npy"], "does not exist"),
    "too-large": (lambda p: ["run", "builtin:cornell", "--out", p / "light.npy"], "more than the 0.0 GiB of memory available"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_gets_one_line_and_status_2(tmp_path, name):
    make_args, message = BAD[name]
    env = {"FLOWLIGHT_MEMORY_LIMIT": "1M"} if name == "too-large" else None
    done = flowlight(*make_args(tmp_path), env=env)
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("flowlight") and "error: " in lines[0]
    assert message in lines[0]
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "light.npy").exists() and not (tmp_path / "light.txt").exists()


def test_a_lossless_painting_is_refused(tmp_path):
    write_image(tmp_path / "open.png", np.full((5, 5, 3), 255, np.uint8))
    done = flowlight("run", tmp_path / "open.png", "--boundary", "clamp", "--out", tmp_path / "light.npy")
    assert done.returncode == 2
    assert "region of 25 open cell(s) (y 0..4, x 0..4) loses no light" in done.stderr
    assert not (tmp_path / "light.npy").exists()


def test_progress_bar_on_a_terminal_only():
    import fcntl
    import pty
    import select
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "flowlight", "run", "builtin:maze", "--iterations", "30000"], stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    seen = b""
    while proc.poll() is None or select.select([master], [], [], 0.1)[0]:
        if select.select([master], [], [], 0.2)[0]:
            try:
                seen += os.read(master, 65536)
            except OSError:
                break
    stdout = proc.stdout.read().decode()
    proc.wait(timeout=60)
    os.close(master)
    assert proc.returncode == 0
    assert b"maze:" in seen and b"/30000" in seen  # the bar, on the terminal
    assert stdout.startswith("maze: 30000 iterations")  # the summary, on stdout


@pytest.mark.parametrize("backend", ["opencl", "gl"])
@pytest.mark.parametrize("scene", ["builtin:room", "builtin:cornell"], ids=["2d", "3d"])
def test_run_gives_the_same_array_on_every_backend(tmp_path, backend, scene):
    arrays = {}
    for name in ("numpy", backend):
        out = tmp_path / f"{name}.npy"
        done = flowlight("run", scene, "--backend", name, "--iterations", 60, "--boundary", "clamp", "--self-weight", "0.2", "--out", out)
        assert done.returncode == 0, done.stderr
        arrays[name] = np.load(out)
    assert_same_light(arrays[backend], arrays["numpy"])


@pytest.mark.parametrize("model", ["flow", "lpv"])
def test_run_names_its_model_in_the_summary_line_and_the_png_title(model, tmp_path, monkeypatch, capsys):
    """``run --model lpv`` says lpv (and the flow says flow): in its one summary line
    and in its PNG's title (the title handed to the annotation, recorded on the way)."""
    from flowlight import cli
    from flowlight.io import annotate

    titles = []
    real = annotate.annotate
    monkeypatch.setattr(annotate, "annotate", lambda picture, title, *a, **k: titles.append(title) or real(picture, title, *a, **k))
    png = tmp_path / "room.png"
    assert cli.main(["run", "builtin:room", "--model", model, "--iterations", "3", "--png", str(png)]) in (0, None)
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith("room: 3 iterations, residual ") and line.endswith(f", model {model}"), line
    assert titles == [f"room ({model} model): light, 96x48 cells"] and png.is_file()
