"""The installed wheel works outside the checkout, with its kernels and shaders inside;
the environment is Pillow-free."""

from __future__ import annotations

import importlib.metadata
import os
import re
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np

import flowlight
from flowlight import resources

ROOT = Path(__file__).resolve().parents[1]


def test_sources_load_through_importlib_resources():
    for folder in ("kernels", "shaders"):
        on_disk = sorted(p.name for p in (ROOT / folder).iterdir() if p.is_file())
        assert resources.listing(folder) == on_disk
        for name in on_disk:
            assert resources.source(folder, name) == (ROOT / folder / name).read_text()


def test_specialised_source_puts_defines_then_a_line_marker():
    text = resources.specialised_source("kernels", resources.listing("kernels")[0], {"KERNEL": 8, "HAS_AXIS": True})
    head = text.splitlines()[:3]
    assert head[0] == "#define KERNEL 8" and head[1] == "#define HAS_AXIS" and head[2].startswith("#line 1 ")


def test_wheel_installs_and_runs_outside_the_checkout(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", dist, ROOT],
        check=True, cwd=tmp_path,
    )
    (wheel,) = dist.glob("flowlight-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for folder in ("kernels", "shaders"):
        for path in (ROOT / folder).iterdir():
            assert f"flowlight/{folder}/{path.name}" in names
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", venv], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], check=True, capture_output=True, text=True).stdout.strip())
    # The dependencies come from this environment (no network in tests), flowlight from the wheel.
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", "--no-index", wheel],
        check=True, cwd=tmp_path,
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    where = subprocess.run(
        [python, "-c", "import flowlight, flowlight.resources as r; print(flowlight.__file__); print(len(r.listing('kernels')), len(r.listing('shaders')))"],
        check=True, capture_output=True, text=True, cwd=work, env=env,
    ).stdout.split()
    assert where[0].startswith(str(venv)), where
    assert int(where[1]) >= 1 and int(where[2]) >= 1
    done = subprocess.run(
        [venv / "bin" / "flowlight", "run", "builtin:room", "--iterations", "40", "--out", "room.npy"],
        capture_output=True, text=True, cwd=work, env=env,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("room: 40 iterations")
    assert np.load(work / "room.npy").shape == (48, 96, 3)


def test_environment_is_pillow_free():
    installed = {d.metadata["Name"].lower() for d in importlib.metadata.distributions()}
    assert not installed & {"pillow", "pil", "imageio", "imageio-ffmpeg"}, installed & {"pillow", "imageio"}
    names = {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in importlib.metadata.requires("flowlight") or []}
    assert "openimageio" in names  # every extra included: nothing asks for Pillow or imageio
    assert not names & {"pillow", "pil", "imageio"}


def test_version_matches_metadata():
    assert importlib.metadata.version("flowlight") == flowlight.__version__
