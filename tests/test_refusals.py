"""Every failure named, before anything is spent (issue 14, items 3, 4, 5, 6 and 8):
grids too large are refused from the headers with little memory used, nothing hangs,
and every bad value is one line naming the option, checked before any output."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from flowlight import FlowlightError, Scene, Simulation
from flowlight.io.images import write_image
from helpers import flowlight as run_flowlight

MAX_PAGES = 4096  # the documented limit (flowlight.io.images.MAX_PAGES, docs/scenes.md)
PEAK_BOUND = 400 * 2**20  # bytes of resident memory: the interpreter, numpy, OpenImageIO and a small margin


def run_child(args, env=None, timeout=60, cwd=None):
    """flowlight in a child process: (exit status, stdout, stderr); a hang fails the test."""
    done = run_flowlight(*args, env=env, timeout=timeout, cwd=cwd)
    return done.returncode, done.stdout, done.stderr


def peak_of(args, env=None, timeout=120):
    """Run flowlight in a child and return (status, stderr, its peak resident bytes).

    The peak is the child's own high-water mark since its exec (tests/peak_child.py
    reads VmHWM), not the rusage of the fork, which would count this test process's
    memory too."""
    import tempfile

    full_env = dict(os.environ, **(env or {}))
    with tempfile.TemporaryDirectory() as folder:
        peak_file = Path(folder) / "peak"
        done = subprocess.run([sys.executable, str(Path(__file__).with_name("peak_child.py")), str(peak_file), *map(str, args)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=full_env, timeout=timeout)
        return done.returncode, done.stderr.decode(), int(peak_file.read_text())


def one_line_error(code, stderr, *expected):
    assert code == 2, (code, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flowlight: error: "), stderr
    assert "Traceback" not in stderr and "Warning" not in stderr
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


def flowlight(*args, **kw):
    code, _, stderr = run_child(args, **kw)
    return code, stderr


# --------------------------------------------------------------------------- item 3
def grey_png(path: Path, width: int, height: int) -> Path:
    """A white grey PNG written row by row: a few dozen KB that decode to width x height."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    packer = zlib.compressobj(9)
    row = b"\0" + b"\xff" * width
    data = b"".join(packer.compress(row) for _ in range(height)) + packer.flush()
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b""))
    return path


@pytest.fixture(scope="module")
def huge_png(tmp_path_factory):
    return grey_png(tmp_path_factory.mktemp("huge") / "huge.png", 8000, 8000)


def test_a_huge_painting_is_refused_from_its_header(huge_png, tmp_path):
    assert huge_png.stat().st_size < 200_000
    code, stderr, peak = peak_of(["run", huge_png, "--out", tmp_path / "l.npy"], env={"FLOWLIGHT_MEMORY_LIMIT": "1G"})
    one_line_error(code, stderr, "8000x8000", "GiB")
    assert peak < PEAK_BOUND, f"peaked at {peak / 2**20:.0f} MiB before refusing"


def test_a_folder_of_slices_is_refused_as_a_total(tmp_path):
    folder = tmp_path / "slices"
    folder.mkdir()
    for z in range(48):
        grey_png(folder / f"{z:02d}.png", 1024, 1024)
    code, stderr, peak = peak_of(["run", folder], env={"FLOWLIGHT_MEMORY_LIMIT": "1G"})
    one_line_error(code, stderr, "48x1024x1024", "GiB")
    assert peak < PEAK_BOUND, f"peaked at {peak / 2**20:.0f} MiB before refusing"


def test_a_huge_scene_file_is_refused_from_its_headers(tmp_path):
    path = tmp_path / "big.npz"
    t = np.ones((6000, 6000), np.float32)
    np.savez_compressed(path, format=np.array("flowlight-scene"), version=np.array(1), transmittance=t, emitter_cells=np.zeros((1, 2), np.int64), emitter_colours=np.ones((1, 1), np.float32))
    del t
    code, stderr, peak = peak_of(["run", path], env={"FLOWLIGHT_MEMORY_LIMIT": "1G"})
    one_line_error(code, stderr, "6000x6000", "GiB")
    assert peak < PEAK_BOUND, f"peaked at {peak / 2**20:.0f} MiB before refusing"


def test_the_simulation_checks_the_size_before_any_grid_sized_work(monkeypatch):
    import tracemalloc

    scene = Scene.empty((3000, 3000))
    monkeypatch.setenv("FLOWLIGHT_MEMORY_LIMIT", "64M")
    tracemalloc.start()
    try:
        with pytest.raises(FlowlightError, match="GiB"):
            Simulation(scene, boundary="clamp")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 4 * 2**20, f"allocated {peak / 2**20:.0f} MiB before refusing"


# --------------------------------------------------------------------------- item 4
def multipage_tiff(path: Path, pages: int) -> Path:
    """A baseline TIFF of ``pages`` 1x1 white grey pages, written directly (linear time)."""
    entries = lambda strip: [(256, 3, 1, 1), (257, 3, 1, 1), (258, 3, 1, 8), (259, 3, 1, 1), (262, 3, 1, 1), (273, 4, 1, strip), (277, 3, 1, 1), (278, 3, 1, 1), (279, 4, 1, 1)]
    ifd_size = 2 + 12 * 9 + 4
    out = bytearray(b"II*\0" + struct.pack("<I", 8))
    for page in range(pages):
        start = len(out)
        strip = start + ifd_size
        nxt = 0 if page == pages - 1 else strip + 2  # the pixel byte, padded to an even offset
        out += struct.pack("<H", 9)
        for tag, kind, count, value in entries(strip):
            out += struct.pack("<HHII", tag, kind, count, value) if kind == 4 else struct.pack("<HHIHH", tag, kind, count, value, 0)
        out += struct.pack("<I", nxt) + b"\xff\0"
    path.write_bytes(bytes(out))
    return path


def test_a_multipage_tiff_at_the_page_limit_loads_in_linear_time(tmp_path):
    path = multipage_tiff(tmp_path / "pages.tif", MAX_PAGES)
    out = tmp_path / "light.npy"
    code, _, stderr = run_child(["run", path, "--iterations", 1, "--out", out], timeout=120)
    assert code == 0, stderr
    assert np.load(out).shape == (MAX_PAGES, 1, 1, 1)


def test_a_multipage_tiff_past_the_limit_is_refused(tmp_path):
    path = multipage_tiff(tmp_path / "pages.tif", 5000)
    code, _, stderr = run_child(["run", path], timeout=60)
    one_line_error(code, stderr, f"more than {MAX_PAGES} pages")


@pytest.mark.parametrize("name", ["scene", "scene.png", "scene.npz"])
def test_a_fifo_as_the_scene_is_refused_not_waited_on(tmp_path, name):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    code, _, stderr = run_child(["run", fifo], timeout=30)
    one_line_error(code, stderr, str(fifo), "not a regular file")


# --------------------------------------------------------------------------- item 5
def scene_file(path: Path, version) -> Path:
    np.savez(path, format=np.array("flowlight-scene"), version=np.array(version), transmittance=np.full((3, 3), 0.5, np.float32), emission=np.ones((3, 3, 1), np.float32))
    return path


@pytest.mark.parametrize("version", ["1", float("nan"), 1 + 2j, 1.5, [1, 1], True], ids=["string", "nan", "complex", "fraction", "list", "bool"])
def test_a_scene_file_with_a_strange_version_is_one_line(tmp_path, version):
    code, stderr = flowlight("run", scene_file(tmp_path / "v.npz", version))
    one_line_error(code, stderr, "v.npz", "version")


@pytest.mark.parametrize("exposure", ["2000", "-2000", "nan", "inf", "-inf"])
def test_a_bad_exposure_is_refused_before_any_output(tmp_path, exposure):
    out, png = tmp_path / "light.npy", tmp_path / "light.png"
    code, stderr = flowlight("run", "builtin:room", "--iterations", 2, "--out", out, "--png", png, f"--exposure={exposure}")
    one_line_error(code, stderr, "exposure")
    assert not out.exists() and not png.exists()


# --------------------------------------------------------------------------- item 6
@pytest.fixture(scope="module")
def painting(tmp_path_factory):
    px = np.full((6, 7, 3), 255, np.uint8)
    px[0, :] = 0
    px[3, 3] = (255, 0, 0)
    path = tmp_path_factory.mktemp("paint") / "room.png"
    write_image(path, px)
    return path


@pytest.mark.parametrize("args,option", [
    (["--boundary", "sky:1e39"], "boundary"),
    (["--boundary", "sky:1,1e39,1"], "boundary"),
    (["--intensity", "1e39"], "intensity"),
    (["--intensity", "nan"], "intensity"),
    (["--intensity", "-1"], "intensity"),
])
def test_overflowing_options_are_named(painting, args, option):
    code, stderr = flowlight("run", painting, "--iterations", 2, *args)
    line = one_line_error(code, stderr, option)
    assert "emission" not in line


def test_an_empty_scene_path_is_named_as_such(tmp_path):
    (tmp_path / "api.py").write_text("x = 1\n")
    code, stderr = flowlight("run", "", cwd=tmp_path)
    line = one_line_error(code, stderr, "empty")
    assert "api.py" not in line


def test_a_file_name_with_a_newline_gives_one_line(tmp_path):
    path = tmp_path / "two\nlines.png"
    path.write_bytes(b"not an image")
    code, stderr = flowlight("run", path)
    one_line_error(code, stderr, "lines.png")


def test_an_edit_of_the_wrong_shape_names_the_field():
    t = np.ones((4, 5), np.float32)
    t[0] = 0
    sim = Simulation(Scene(transmittance=t, emission=np.ones((4, 5, 1), np.float32)))
    with pytest.raises(FlowlightError, match=r"^transmittance: shape \(3, 3\) does not match the grid \(4, 5\)"):
        sim.edit(transmittance=np.ones((3, 3), np.float32))
    with pytest.raises(FlowlightError, match=r"^emission: shape"):
        sim.edit(emission=np.ones((3, 3, 1), np.float32))
    with pytest.raises(FlowlightError, match=r"^axis_transmittance: shape"):
        sim.edit(axis_transmittance=np.ones((4, 5, 3), np.float32))


def test_boundary_none_is_named_plainly():
    scene = Scene.empty((4, 4))
    with pytest.raises(FlowlightError, match=r"boundary: None is not one of dark, clamp, sky"):
        Simulation(scene, boundary=None)


# --------------------------------------------------------------------------- item 8
@pytest.mark.parametrize("kind", ["dangling-symlink", "fifo", "folder"])
def test_a_strange_entry_in_a_folder_of_slices_is_refused_by_name(tmp_path, kind):
    folder = tmp_path / "slices"
    folder.mkdir()
    for z in range(3):
        write_image(folder / f"{z}.png", np.full((4, 4, 3), 255, np.uint8))
    odd = folder / "1b.png"
    if kind == "dangling-symlink":
        odd.symlink_to(tmp_path / "gone.png")
    elif kind == "fifo":
        os.mkfifo(odd)
    else:
        odd.mkdir()
    code, _, stderr = run_child(["run", folder, "--iterations", 1], timeout=30)
    one_line_error(code, stderr, "1b.png")


def test_exr_emitters_above_1_are_refused_with_a_reason(tmp_path):
    px = np.ones((5, 5, 3), np.float32)
    px[0] = 0
    px[2, 2] = (4.0, 2.0, 0.5)
    write_image(tmp_path / "hdr.exr", px)
    code, stderr = flowlight("run", tmp_path / "hdr.exr", "--iterations", 1)
    one_line_error(code, stderr, "hdr.exr", "(x=2, y=2)", "above 1", "--intensity")


def test_one_intensity_check_for_every_command():
    from flowlight.io.scenefiles import check_intensity

    assert check_intensity("2.5") == 2.5
    for bad in ("nan", float("inf"), -1, 1e39, "x", None):
        with pytest.raises(FlowlightError, match=r"^intensity: "):
            check_intensity(bad)


def test_a_run_that_cannot_converge_in_its_budget_is_warned_up_front():
    scene = Scene(transmittance=np.full((16, 16), np.float32(1 - 2**-20)), emission=np.ones((16, 16, 1), np.float32))
    code, stdout, stderr = run_child(["run", scene_path(scene), "--boundary", "clamp", "--tolerance", "1e-3", "--max-iterations", "300"])
    assert code == 0, stderr
    first = stderr.splitlines()[0]
    assert first.startswith("flowlight: warning: ") and "300" in first and "iterations" in first, stderr
    estimate = int(first.split("about ")[1].split()[0].replace(",", ""))
    assert estimate > 10**6


def scene_path(scene) -> Path:
    import tempfile

    from flowlight import save_scene

    path = Path(tempfile.mkdtemp(prefix="flowlight-test-")) / "slow.npz"
    save_scene(path, scene)
    return path
