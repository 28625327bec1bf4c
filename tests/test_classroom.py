"""What a teacher and a newcomer meet in the first hour (issue 15): a lossy painting is
refused with the reason, the progress of a run to a tolerance tells the truth, one
default intensity for paintings and a word where an option does nothing, and
``flowlight demo`` (``make run``) runs every built-in into a page a browser shows."""

from __future__ import annotations

import os
import re
import select
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flowlight.io.builtins import BUILTINS
from flowlight.io.images import read_image, write_image
from flowlight.model.errors import FlowlightError
from helpers import flowlight

ROOT = Path(__file__).resolve().parent.parent


def one_line(done) -> str:
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    return lines[0]


def painted_room() -> np.ndarray:
    """Two rooms, a door, a warm and a cool lamp: 2 emitters, 142 wall cells."""
    px = np.full((24, 40, 3), 255, np.uint8)
    px[0] = px[-1] = 0
    px[:, 0] = px[:, -1] = 0
    px[:, 20] = 0
    px[10:14, 20] = 255
    px[5, 5] = (255, 200, 120)
    px[18, 30] = (120, 160, 255)
    return px


# --------------------------------------------------------------------------- 1. lossy input
@pytest.fixture
def jpeg_painting(tmp_path):
    path = tmp_path / "room.jpg"
    write_image(path, painted_room())  # a real JPEG, through OpenImageIO
    assert not np.array_equal(np.round(read_image(path) * 255).astype(np.uint8), painted_room())  # it is lossy
    return path


def test_a_jpeg_painting_is_refused_with_the_reason_and_the_way_out(jpeg_painting, tmp_path):
    done = flowlight("run", jpeg_painting, "--iterations", 5, "--out", tmp_path / "light.npy")
    assert done.returncode == 2, done.stdout
    line = one_line(done)
    assert line.startswith(f"flowlight: error: {jpeg_painting}: ")
    assert "JPEG" in line and "lossy" in line  # what it is
    assert "exact colours" in line  # why: the legend
    assert "PNG" in line  # what to do
    assert not (tmp_path / "light.npy").exists()
    from flowlight import load_scene

    with pytest.raises(FlowlightError, match="lossy"):
        load_scene(jpeg_painting)


def test_a_jpeg_refused_whatever_its_name_and_as_a_slice(jpeg_painting, tmp_path):
    from flowlight import load_scene

    disguised = tmp_path / "disguised.png"
    shutil.copy(jpeg_painting, disguised)
    with pytest.raises(FlowlightError, match="lossy"):
        load_scene(disguised)
    slices = tmp_path / "slices"
    slices.mkdir()
    write_image(slices / "0.png", painted_room())
    shutil.copy(jpeg_painting, slices / "1.jpg")
    done = flowlight("run", slices, "--iterations", 5)
    assert done.returncode == 2
    assert "1.jpg" in one_line(done) and "lossy" in done.stderr


def test_lossless_paintings_still_load(tmp_path):
    from flowlight import load_scene

    for name in ("room.png", "room.tif"):
        write_image(tmp_path / name, painted_room())
        assert load_scene(tmp_path / name).emitter_count == 2


def test_the_scenes_page_does_not_offer_jpeg_as_a_painting():
    paragraphs = (ROOT / "docs" / "scenes.md").read_text().split("\n\n")
    inputs = [p for p in paragraphs if "is a 2D scene" in p]
    assert inputs and not any("JPEG" in p for p in inputs), inputs
    assert any("JPEG" in p and "refused" in p for p in paragraphs)


@pytest.mark.parametrize("kind", ["webp", "exr-dwaa"])
def test_other_lossy_files_are_named(tmp_path, kind):
    import OpenImageIO as oiio

    from flowlight.io.scenefiles import lossy_format

    pixels = painted_room().astype(np.float32) / 255
    buf = oiio.ImageBuf(pixels)
    path = tmp_path / ("room.webp" if kind == "webp" else "room.exr")
    if kind == "exr-dwaa":
        buf.specmod().attribute("compression", "dwaa")
    assert buf.write(str(path))
    assert lossy_format(path) == ("a lossy WebP" if kind == "webp" else "an OpenEXR file with DWAA compression")
    lossless = tmp_path / "lossless.exr"
    assert oiio.ImageBuf(pixels).write(str(lossless))
    assert lossy_format(lossless) == ""


# --------------------------------------------------------------------------- 4. progress
def _on_a_terminal(args, width: int | None, env=None, timeout=120) -> tuple[str, str, int]:
    """Run flowlight with stderr on a pseudo-terminal (``width`` columns, or no size set)."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    if width is not None:
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, width, 0, 0))
    full_env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    full_env.update(env or {})
    proc = subprocess.Popen([sys.executable, "-m", "flowlight", *map(str, args)], stdout=subprocess.PIPE, stderr=slave, env=full_env)
    os.close(slave)
    seen = b""
    while True:
        ready = select.select([master], [], [], 0.2)[0]
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
        elif proc.poll() is not None:
            break
    stdout = proc.stdout.read().decode()
    proc.wait(timeout=timeout)
    os.close(master)
    return seen.decode(errors="replace"), stdout, proc.returncode


def test_a_run_to_a_tolerance_shows_the_error_falling_towards_it():
    seen, stdout, rc = _on_a_terminal(["run", "builtin:room", "--tolerance", "1e-5"], width=100)
    assert rc == 0
    assert "stopped by tolerance" in stdout
    assert "/200000" not in seen  # not a count towards --max-iterations
    frames = [f for f in re.split(r"[\r\n]", seen) if "est. error" in f]
    assert frames, seen
    assert all("-> 1e-05" in f for f in frames), frames
    assert any(re.search(r"\d+%\|.*\|.*\d+(\.\d+)? ?s left", f) for f in frames), frames
    assert all(len(f.rstrip()) <= 100 for f in frames)


def test_a_terminal_with_no_width_gets_plain_lines():
    seen, stdout, rc = _on_a_terminal(["run", "builtin:maze", "--iterations", "20000"], width=None)
    assert rc == 0 and stdout.startswith("maze: 20000 iterations")
    lines = [line for line in seen.splitlines() if line.strip()]
    assert lines and all(line.startswith("maze: ") and "\r" not in line for line in lines), seen
    assert any(re.search(r"maze: \d+ of 20000 iterations", line) for line in lines), seen


def test_the_bar_text_from_a_fake_terminal(monkeypatch):
    import io

    from flowlight.apps.progress import ToleranceProgress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setenv("COLUMNS", "72")
    now = [0.0]
    stream = Terminal()
    bar = ToleranceProgress("room", 1e-3, stream=stream, clock=lambda: now[0])
    now[0] = 1.0
    bar.progress(100, float("inf"), float("nan"))  # no estimate yet
    assert stream.getvalue().split("\r")[-1].startswith("room: 100 iterations, estimating the error (tolerance 1e-03)")
    now[0] = 2.0
    bar.progress(200, 1e-1, 0.99)  # the first estimate: 0% of the way in log scale
    assert "  0%|" in stream.getvalue().split("\r")[-1]
    now[0] = 3.0
    bar.progress(300, 1e-2, 0.99)  # half way from 1e-1 to 1e-3 on a log scale
    frame = stream.getvalue().split("\r")[-1]
    assert frame.startswith("room: est. error 1.0e-02 -> 1e-03") and " 50%|" in frame, frame
    # left: log(1e-3 / 1e-2) / log(0.99) = 229 iterations at (3 s / 300 iterations) = 2.3 s
    assert "2.3 s left" in frame, frame
    assert len(frame) <= 71  # the last column is left free: it would wrap on some terminals
    now[0] = 3.05
    bar.progress(310, 5e-3, 0.99)  # within tqdm's interval of the last frame: not drawn
    assert stream.getvalue().split("\r")[-1] == frame
    bar.close()
    assert stream.getvalue().endswith("\r" + " " * 71 + "\r")  # the bar leaves no trace



def test_plain_lines_from_a_fake_terminal_of_unknown_width(monkeypatch):
    import io

    from flowlight.apps.progress import LINE_INTERVAL, IterationProgress

    class Terminal(io.StringIO):  # no fileno: its size is unknown
        def isatty(self):
            return True

    monkeypatch.delenv("COLUMNS", raising=False)
    now = [0.0]
    stream = Terminal()
    shown = IterationProgress("maze", 1000, stream=stream, clock=lambda: now[0])
    for done in (100, 200, 300):
        now[0] += LINE_INTERVAL / 2  # every other call is due
        shown.progress(done, 1000)
    shown.close()
    assert "\r" not in stream.getvalue()
    lines = stream.getvalue().splitlines()
    # the first line as tqdm starts, then one an interval; closing adds nothing
    assert lines == ["maze: 0 of 1000 iterations (0%), ? left", "maze: 200 of 1000 iterations (20%), 8.0 s left"], lines

# --------------------------------------------------------------------------- 5. defaults and warnings
@pytest.fixture
def png_painting(tmp_path):
    path = tmp_path / "room.png"
    write_image(path, painted_room())
    return path


def test_run_and_paint_share_one_default_intensity(png_painting, tmp_path):
    from flowlight import load_scene
    from flowlight.apps.paint.model import DEFAULT_INTENSITY as PAINT_DEFAULT
    from flowlight.io.scenefiles import DEFAULT_INTENSITY

    assert DEFAULT_INTENSITY == PAINT_DEFAULT == 100.0
    done = flowlight("run", png_painting, "--iterations", 1, "--out", tmp_path / "light.npy")
    assert done.returncode == 0 and done.stderr == "", done.stderr
    light = np.load(tmp_path / "light.npy")  # one iteration from dark: the emission itself
    assert np.array_equal(light, load_scene(png_painting, intensity=100).dense_emission())
    assert np.array_equal(light, load_scene(png_painting).dense_emission())  # the API's default too
    helped = flowlight("run", "--help").stdout
    assert "default 100" in " ".join(helped.split())


@pytest.mark.parametrize("kind", ["builtin", "scene-file"])
def test_intensity_where_it_does_nothing_is_warned(tmp_path, kind):
    import flowlight as fl

    source = "builtin:maze"
    if kind == "scene-file":
        source = tmp_path / "maze.npz"
        fl.save_scene(source, fl.builtin_scene("maze"))
    done = flowlight("run", source, "--iterations", 3, "--intensity", 5)
    assert done.returncode == 0
    line = one_line(done)
    assert line.startswith("flowlight: warning: --intensity has no effect on ")
    assert "painted" in line
    quiet = flowlight("run", source, "--iterations", 3)
    assert quiet.stderr == ""


@pytest.mark.parametrize("how", ["intensity-0", "no-lamps"])
def test_a_scene_with_no_light_says_so(tmp_path, png_painting, how):
    source, extra = png_painting, ["--intensity", 0]
    if how == "no-lamps":
        px = painted_room()
        px[5, 5] = px[18, 30] = 255
        source, extra = tmp_path / "dark.png", []
        write_image(source, px)
    done = flowlight("run", source, "--tolerance", "1e-3", *extra)
    assert done.returncode == 0, done.stderr
    assert "this scene has no light" in done.stdout
    assert "fixed point" not in done.stdout


# --------------------------------------------------------------------------- 6. make run
@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    done = flowlight("demo", "--out", out, "--tolerance", "1e-2")
    assert done.returncode == 0, done.stderr
    return out, done


def test_demo_runs_every_builtin_into_an_index_page(demo):
    out, done = demo
    lines = done.stdout.splitlines()
    assert [line.split(":")[0] for line in lines if ": " in line and "->" in line] == list(BUILTINS)
    page = (out / "index.html").read_text()
    for name in BUILTINS:
        assert (out / f"{name}.png").is_file() and (out / f"{name}.exr").is_file()
        assert f'src="{name}.png"' in page  # relative, so the folder can move
        summary = next(line for line in lines if line.startswith(f"{name}: "))
        assert summary.split(" -> ")[0].replace("&", "&amp;") in page
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left
    assert "index.html" in lines[-1]


def test_cornell_bounce_is_lit_by_its_point_light(demo):
    from flowlight import load_light

    light = load_light(demo[0] / "cornell-bounce.exr")
    assert light.shape == (24, 24, 24, 3)
    assert light.max() > 1.0
    red_wall_side, green_wall_side = light[12, 12, 2], light[12, 12, 21]
    assert red_wall_side[0] > red_wall_side[1] and green_wall_side[1] > green_wall_side[0]  # the bounce's colour


def test_the_scenes_page_lists_every_builtin():
    text = (ROOT / "docs" / "scenes.md").read_text()
    for name in BUILTINS:
        assert f"| `builtin:{name}` |" in text, name


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Chromium is not installed (scripts/system-deps.sh installs it)")
def test_the_index_page_shows_every_image_in_a_real_browser(demo):
    out, _ = demo
    probe = out / "probe.html"
    script = (
        "<script>window.addEventListener('load', () => { const p = document.createElement('pre'); p.id = 'widths';"
        " p.textContent = [...document.images].map(i => i.getAttribute('src') + '=' + i.naturalWidth + 'x' + i.naturalHeight).join(' ');"
        " document.body.appendChild(p); });</script>"
    )
    probe.write_text((out / "index.html").read_text().replace("</body>", script + "</body>"))
    done = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
         "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
        capture_output=True, text=True, timeout=120,
    )
    probe.unlink()
    found = re.search(r'<pre id="widths">(.*?)</pre>', done.stdout, re.S)
    assert found, (done.stdout[-2000:], done.stderr[-2000:])
    sizes = dict(item.split("=") for item in found.group(1).split())
    assert sorted(sizes) == sorted(f"{name}.png" for name in BUILTINS)
    for src, size in sizes.items():
        h, w, _ = read_image(out / src).shape
        assert size == f"{w}x{h}", (src, size)


def test_run_takes_the_intensity_a_painting_keeps(tmp_path):
    # the paint demo saves its intensity in the PNG; run uses it unless --intensity is given
    from flowlight.apps.paint.model import Painting
    from flowlight.cli import main

    painting = Painting.blank((12, 16), intensity=7.0)
    painting.paint_segment((4, 6), (4, 6), 0.5, (255, 200, 120))
    painting.end_stroke()
    painting.save(tmp_path / "kept.png")
    for extra, scale in (([], 7.0), (["--intensity", "2"], 2.0)):
        assert main(["run", str(tmp_path / "kept.png"), "--iterations", "1", "--out", str(tmp_path / "l.npy"), *extra]) == 0
        assert np.load(tmp_path / "l.npy").max() == pytest.approx(scale * float(np.max(painting.scene().dense_emission() / painting.intensity)), rel=1e-6)
