"""The scripted demos run and check what they claim (each as ``python demos/NAME.py``,
forked from the session's fork server: tests/helpers.py's ``python_script``)."""

from __future__ import annotations

from pathlib import Path

from helpers import python_script

ROOT = Path(__file__).resolve().parents[1]


def test_scratchpad_trail(tmp_path):
    out = tmp_path / "trail.gif"
    done = python_script(ROOT / "demos" / "scratchpad_trail.py", "--out", out, "--frames", "30")
    assert done.returncode == 0, done.stderr
    from flowlight.io.images import image_spec

    width, height, channels, frames, _ = image_spec(out)
    assert frames == 30 and channels in (3, 4) and width == 96 * 4  # GIFs read back as RGBA
    assert out.with_suffix(".png").exists()


def test_moving_light(tmp_path):
    """A light and a sphere through the Cornell box on the fastest backend, short and
    small: the GIF has the drawn frames, the frame rate is printed, the claims hold."""
    out = tmp_path / "moving.gif"
    done = python_script(ROOT / "demos" / "moving_light.py", "--out", out, "--frames", "6", "--size", "16", "--every", "2")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "frames/s" in done.stdout and "all claims hold" in done.stdout
    from flowlight.io.images import image_spec

    width, height, channels, frames, _ = image_spec(out)
    # frames 0, 2, 4 and the last; each the 256x256 slice with its title and colour bar around it
    assert frames == 4 and channels in (3, 4) and width >= 256 and height > 256
