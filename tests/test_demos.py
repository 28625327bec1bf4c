"""The scripted demos run and check what they claim."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_scratchpad_trail(tmp_path):
    out = tmp_path / "trail.gif"
    done = subprocess.run([sys.executable, str(ROOT / "demos" / "scratchpad_trail.py"), "--out", str(out), "--frames", "30"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    from flowlight.io.images import image_spec

    width, height, channels, frames, _ = image_spec(out)
    assert frames == 30 and channels in (3, 4) and width == 96 * 4  # GIFs read back as RGBA
    assert out.with_suffix(".png").exists()


def test_moving_light(tmp_path):
    """A light and a sphere through the Cornell box on the fastest backend, short and
    small: the GIF has the drawn frames, the frame rate is printed, the claims hold."""
    out = tmp_path / "moving.gif"
    done = subprocess.run([sys.executable, str(ROOT / "demos" / "moving_light.py"), "--out", str(out),
                           "--frames", "6", "--size", "16", "--every", "2"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "frames/s" in done.stdout and "all claims hold" in done.stdout
    from flowlight.io.images import image_spec

    width, height, channels, frames, _ = image_spec(out)
    # frames 0, 2, 4 and the last; each the 256x256 slice with its title and colour bar around it
    assert frames == 4 and channels in (3, 4) and width >= 256 and height > 256
