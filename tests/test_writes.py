"""Nothing lost (issue 14, items 1, 2, 6 and 7): on a full disk, a read-only folder, an
interrupt or a second output that fails, every old file stays as it was, no temporary
file is left, and the message names the user's file and tells the truth.

The full and read-only file systems are real (tests/smallfs.py), made by each test."""

from __future__ import annotations

import os
import signal
import textwrap
from pathlib import Path

import numpy as np
import pytest

from flowlight import FlowlightError, Scene, save_light, save_scene
from flowlight.io.images import read_image, write_image
from helpers import flowlight, python_script
from smallfs import SmallFS

HERE = Path(__file__).parent


def one_error_line(done, *expected):
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flowlight: error: "), done.stderr
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def small_fs(tmp_path):
    fs = SmallFS(tmp_path / "fs", 2 * 2**20)
    yield fs
    fs.close()


def noise(h=300, w=300, c=3, dtype=np.uint8):
    rng = np.random.default_rng(h * w + c)
    if dtype == np.uint8:
        return rng.integers(0, 256, (h, w, c), dtype=np.uint8)
    return rng.random((h, w, c), dtype=np.float32).astype(dtype)


OLD = b"old contents, a good file"

# every writer, with something too large for the space left
WRITERS = {
    "png": lambda p: write_image(p, noise()),
    "exr": lambda p: write_image(p, noise(dtype=np.float32)),
    "exr-half": lambda p: write_image(p, noise(dtype=np.float16)),
    "tif": lambda p: write_image(p, noise()),
    "gif": lambda p: write_image(p, noise()),
    "npy": lambda p: save_light(p, noise(dtype=np.float32)),
    "light-exr": lambda p: save_light(p, noise(60, 80, 8, np.float32).transpose(2, 0, 1)[..., None]),
    "npz": lambda p: save_scene(p, Scene(transmittance=noise(300, 300, 1, np.float32)[..., 0], emission=noise(300, 300, 3, np.float32))),
}
SUFFIX = {"exr-half": ".exr", "light-exr": ".exr"}


@pytest.mark.parametrize("leave", [0, 3 * 4096], ids=["no-space", "some-space"])
@pytest.mark.parametrize("kind", list(WRITERS))
def test_a_full_disk_keeps_the_old_file(small_fs, kind, leave):
    target = small_fs.root / f"old{SUFFIX.get(kind, '.' + kind)}"
    target.write_bytes(OLD)
    small_fs.fill(leave)
    with small_fs.limited(), pytest.raises(FlowlightError) as info:
        WRITERS[kind](target)
    message = str(info.value)
    assert message.startswith(f"{target}: ") and "\n" not in message, message
    assert "/." not in message  # names the user's file, never the hidden temporary
    assert target.read_bytes() == OLD
    assert small_fs.names() == [target.name]  # no temporary left


@pytest.mark.parametrize("kind", list(WRITERS))
def test_a_read_only_folder_keeps_the_old_file(small_fs, kind):
    target = small_fs.root / f"old{SUFFIX.get(kind, '.' + kind)}"
    target.write_bytes(OLD)
    small_fs.read_only()
    with pytest.raises(FlowlightError) as info:
        WRITERS[kind](target)
    assert str(info.value).startswith(f"{target}: ") and "/." not in str(info.value), info.value
    assert target.read_bytes() == OLD
    assert small_fs.names() == [target.name]


@pytest.mark.parametrize("option,name", [("--png", "old.png"), ("--out", "old.exr"), ("--out", "old.npy")])
def test_run_on_a_full_disk_fails_and_keeps_the_old_file(small_fs, option, name):
    target = small_fs.root / name
    target.write_bytes(OLD)
    small_fs.fill(0)
    done = flowlight("run", "builtin:corridor", "--iterations", 3, option, target, preexec=small_fs.preexec)
    line = one_error_line(done, str(target))
    assert "/." not in line and ": : " not in line
    assert target.read_bytes() == OLD
    assert small_fs.names() == [name]


@pytest.mark.parametrize("name", ["render.png", "render.exr"])
def test_render_on_a_full_disk_fails_and_keeps_the_old_file(small_fs, name):
    target = small_fs.root / name
    target.write_bytes(OLD)
    small_fs.fill(0)
    done = flowlight("render", "builtin:cornell", "--iterations", 5, "--size", "48x48", "--out", target, preexec=small_fs.preexec)
    line = one_error_line(done, str(target))
    assert "/." not in line
    assert target.read_bytes() == OLD
    assert small_fs.names() == [name]


def test_run_into_a_read_only_folder_names_the_users_file(small_fs):
    target = small_fs.root / "light.npy"
    small_fs.read_only()
    done = flowlight("run", "builtin:room", "--iterations", 2, "--out", target)
    line = one_error_line(done, f"{target}: ")
    assert "/." not in line
    assert not target.exists()


def test_when_the_second_output_fails_the_first_is_not_replaced(tmp_path, small_fs):
    out = tmp_path / "light.npy"
    out.write_bytes(OLD)
    png = small_fs.root / "preview.png"
    small_fs.read_only()
    done = flowlight("run", "builtin:room", "--iterations", 2, "--out", out, "--png", png)
    one_error_line(done, str(png))
    assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fs", "light.npy"]


def test_all_or_nothing_rolls_back_the_renames_already_made(tmp_path):
    """The second rename fails (its target has become a folder): the first target is put
    back as it was."""
    from flowlight.io.files import all_or_nothing

    first = tmp_path / "a.npy"
    first.write_bytes(OLD)
    second = tmp_path / "b.png"
    with pytest.raises(FlowlightError, match="b.png"):
        with all_or_nothing():
            save_light(first, np.ones((2, 2, 1), np.float32))
            write_image(second, np.zeros((2, 2, 3), np.uint8))
            second.mkdir()  # now the rename onto it cannot succeed
    assert first.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npy", "b.png"]


# --------------------------------------------------------------------------- signals
CHILD = textwrap.dedent(
    """
    import os, signal, sys
    # Python's own SIGINT handler, as an interactive shell gives it: a shell without job
    # control starts a background job with SIGINT ignored, and Python keeps that
    signal.signal(signal.SIGINT, signal.default_int_handler)
    real_fsync = os.fsync
    calls = [0]
    def interrupted_fsync(fd):
        calls[0] += 1
        real_fsync(fd)
        if calls[0] == int(sys.argv[1]):
            print("fsync", flush=True)
            os.kill(os.getpid(), int(sys.argv[2]))  # the signal arrives now, right after this fsync
    os.fsync = interrupted_fsync
    from flowlight import cli
    sys.exit(cli.main(sys.argv[3:]))
    """
)


def interrupted_run(tmp_path, fsync_call, signum):
    """``flowlight run`` with the signal ``signum`` sent to it right after its
    ``fsync_call``-th fsync (by itself, so that it lands exactly there); the script is
    forked from the session's fork server, as a command is."""
    out, png = tmp_path / "light.npy", tmp_path / "light.png"
    out.write_bytes(OLD)
    png.write_bytes(OLD)
    args = ["run", "builtin:room", "--iterations", "2", "--out", str(out), "--png", str(png)]
    script = tmp_path.parent / f"{tmp_path.name}-interrupted.py"  # outside the folder the test lists
    script.write_text(CHILD)
    done = python_script(script, fsync_call, int(signum), *args, timeout=60)
    return done.returncode, done.stdout, done.stderr, out, png


FSYNC_CALLS = 3
"""The fsync calls of ``flowlight run --out light.npy --png light.png``: each file's
temporary before its rename, then the folder after both renames."""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("fsync_call", range(1, FSYNC_CALLS + 1))
def test_an_interrupt_tells_the_truth_and_leaves_no_temporary(tmp_path, signum, fsync_call):
    code, stdout, stderr, out, png = interrupted_run(tmp_path, fsync_call, signum)
    assert stdout.startswith("fsync"), f"the run made fewer than {fsync_call} fsync calls: nothing was interrupted (exit {code})"
    assert code == 128 + signum, (code, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["light.npy", "light.png"]  # no temporary left
    replaced = [p for p in (out, png) if p.read_bytes() != OLD]
    assert replaced in ([], [out, png])  # all or nothing
    if replaced:
        assert np.load(out).shape == (48, 96, 3) and read_image(png).shape[2] == 3
        assert f"{out}" in lines[0] and f"{png}" in lines[0] and "no output file" not in lines[0], lines[0]
    else:
        assert "no output file was written" in lines[0], lines[0]


# --------------------------------------------------------------------------- long names
@pytest.mark.parametrize("length", [246, 255])
def test_the_longest_names_the_file_system_allows_are_written(tmp_path, length):
    target = tmp_path / ("x" * (length - 4) + ".npy")
    done = flowlight("run", "builtin:room", "--iterations", 1, "--out", target)
    assert done.returncode == 0, done.stderr
    assert np.load(target).shape == (48, 96, 3)
    png = tmp_path / ("y" * (length - 4) + ".png")
    write_image(png, np.zeros((2, 2, 3), np.uint8))
    assert read_image(png).shape == (2, 2, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, png.name])


def test_a_write_is_verified_before_it_replaces(tmp_path, monkeypatch):
    """A writer that reports success but leaves a short file (as OpenImageIO's GIF
    writer does on a full disk) is caught by reading the file back."""
    import flowlight.io.images as images

    target = tmp_path / "a.png"
    target.write_bytes(OLD)
    real = images._write_pixels

    def short_write(tmp, *args, **kwargs):
        real(tmp, *args, **kwargs)
        os.truncate(tmp, os.path.getsize(tmp) // 2)

    monkeypatch.setattr(images, "_write_pixels", short_write)
    with pytest.raises(FlowlightError, match=r"a\.png: .*verif"):
        write_image(target, noise(40, 40))
    assert target.read_bytes() == OLD
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]


def test_floats_into_an_8_bit_file_verify_as_what_the_file_holds(tmp_path):
    # the verification compares with the levels the file can hold, not the floats given
    from flowlight.io.images import read_image, write_image

    pixels = np.random.default_rng(5).random((9, 11, 3)).astype(np.float32) * 1.2 - 0.1  # some out of [0, 1]
    write_image(tmp_path / "x.png", pixels)
    assert np.abs(read_image(tmp_path / "x.png") - np.clip(pixels, 0, 1)).max() <= 0.5 / 255 + 1e-6
    write_image(tmp_path / "x.tif", pixels)  # a float TIFF holds them as they are
    assert np.array_equal(read_image(tmp_path / "x.tif"), pixels)
