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
import pytest

import flowlight
from flowlight import resources

ROOT = Path(__file__).resolve().parents[1]


def test_sources_load_through_importlib_resources():
    for folder in ("kernels", "shaders"):
        on_disk = sorted(str(p.relative_to(ROOT / folder)) for p in (ROOT / folder).rglob("*") if p.is_file())
        assert resources.listing(folder) == on_disk and on_disk
        for name in on_disk:
            assert resources.source(folder, name) == (ROOT / folder / name).read_text()


def test_shaders_are_in_folders_per_user_and_named_by_stage():
    names = resources.listing("shaders")
    assert {name.split("/")[0] for name in names} == {"flow", "lpv", "render", "paint", "view"}  # by user: the two models, the renderer, the two windows
    for name in names:
        assert name.count("/") == 1 and name.rsplit(".", 1)[1] in ("vert", "frag", "glsl"), name
        included = any(name in resources.glsl_strings(other)[1:] for other in names if not other.endswith(".glsl"))
        # an include file is included by a stage; a stage is never included
        assert included == name.endswith(".glsl"), name


def test_glsl_puts_version_defines_includes_and_line_markers():
    text = resources.glsl("render/pixel.frag", version="#version 430", defines={"DIMS": 3, "FLAG": True})
    lines = text.splitlines()
    assert lines[:4] == ["#version 430", "#define DIMS 3", "#define FLAG", "#line 1 0"]
    strings = resources.glsl_strings("render/pixel.frag")
    assert strings == ["render/pixel.frag", "render/sample_volume.glsl", "render/tonemap.glsl", "render/tone_curve.glsl", "render/outputs.glsl"]
    assert not any('#include' in line for line in lines)
    # each included file starts at line 1 of its own string, and the file that included it
    # (the shader, string 0, or an include file: tonemap.glsl includes tone_curve.glsl)
    # resumes at the line after the #include, in its own string
    for number, name in enumerate(strings[1:], start=1):
        at = lines.index(f"#line 1 {number}")
        assert lines[at + 1] == resources.source("shaders", name).splitlines()[0]
        includer, include = next((k, i) for k, other in enumerate(strings[:number])
                                 for i, line in enumerate(resources.source("shaders", other).splitlines(), start=1)
                                 if f'"{name}"' in line)
        assert f"#line {include + 1} {includer}" in lines


def test_glsl_refuses_a_cycle_and_a_missing_file(monkeypatch):
    files = {"a.frag": '#include "b.glsl"\n', "b.glsl": '#include "a.frag"\n'}
    real = resources.source
    monkeypatch.setattr(resources, "source", lambda folder, name: files[name] if name in files else real(folder, name))
    with pytest.raises(flowlight.FlowlightError, match="includes itself"):
        resources.glsl("a.frag", version="#version 430")
    monkeypatch.undo()
    with pytest.raises(flowlight.FlowlightError, match="missing"):
        resources.glsl("render/none.frag", version="#version 430")
    with pytest.raises(flowlight.FlowlightError, match="for kernels"):
        resources.specialised_source("shaders", "render/pixel.frag", {})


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
        for path in (ROOT / folder).rglob("*"):
            if path.is_file():
                assert f"flowlight/{folder}/{path.relative_to(ROOT / folder)}" in names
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


HARD = ("pyopencl", "moderngl", "OpenImageIO", "numpy")
"""Hard dependencies (pyproject.toml's ``dependencies``): a broken install of one must
fail the tests that need it, never skip them."""
SKIP_ON_IMPORT = re.compile(r"""importorskip\(\s*(?:modname\s*=\s*)?["'](\w+)""")


def test_no_test_skips_on_a_hard_dependency():
    found = [
        f"{path.relative_to(ROOT)}:{number}: importorskip({match.group(1)!r})"
        for path in sorted((ROOT / "tests").rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        for match in SKIP_ON_IMPORT.finditer(line)
        if match.group(1) in HARD
    ]
    assert not found, "a hard dependency is imported, not skipped on:\n" + "\n".join(found)
