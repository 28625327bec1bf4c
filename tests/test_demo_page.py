"""``flowlight demo`` (``make run``) runs every built-in into a page a browser shows."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from flowlight.io.builtins import BUILTINS
from flowlight.io.images import read_image
from helpers import flowlight

ROOT = Path(__file__).resolve().parent.parent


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


def test_the_index_page_shows_every_image_in_a_real_browser(demo):
    # a hard dependency of the suite: a missing Chromium fails, never skips
    assert shutil.which("chromium"), "Chromium is not installed: scripts/system-deps.sh (make test, as root) installs it"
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
