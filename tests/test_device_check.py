"""scripts/device-check.sh (docs/device.md): its options, the runs it plans on this
machine's devices (``--dry-run``: nothing is run), and, with FLOWLIGHT_SLOW=1, its
reduced mode (``--quick``) run for real."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "device-check.sh"
CROSS_BACKEND = ("tests/test_conformance.py", "tests/test_lpv_reference.py", "tests/test_opencl.py",
                 "tests/test_lpv_opencl.py", "tests/test_gl.py", "tests/test_lpv_gl.py", "tests/test_frame.py",
                 "tests/test_lpv_device_frame.py")


def check(*args, tmp_path, env=None):
    env = dict(os.environ, PY=sys.executable, **(env or {}))
    env.pop("FLOWLIGHT_DEVICE_CHECK_QUICK", None)
    return subprocess.run(["bash", str(SCRIPT), "--out", str(tmp_path), *args], capture_output=True, text=True,
                          env=env, timeout=120)


def test_help_and_unknown_options(tmp_path):
    done = check("--help", tmp_path=tmp_path)
    assert done.returncode == 0 and "--quick" in done.stdout and "FLOWLIGHT_OPENCL_DEVICE" in done.stdout
    done = check("--bogus", tmp_path=tmp_path)
    assert done.returncode == 2 and "unknown option --bogus" in done.stderr
    done = subprocess.run(["bash", str(SCRIPT), "--out"], capture_output=True, text=True)
    assert done.returncode == 2 and "--out needs a folder" in done.stderr


def _planned(stdout: str) -> dict[str, str]:
    """name -> command line of each run a --dry-run lists."""
    lines = [line for line in stdout.splitlines() if not line.startswith(("device-check:", "  "))]
    return dict(line.split(": ", 1) for line in lines)


@pytest.fixture(scope="module")
def dry_run(tmp_path_factory):
    """``--dry-run`` once for the module (each run probes the devices in a fresh
    interpreter): (its folder, the completed process)."""
    folder = tmp_path_factory.mktemp("dry-run")
    return folder, check("--dry-run", tmp_path=folder)


def test_dry_run_plans_every_device_and_the_issues_sizes(dry_run):
    tmp_path, done = dry_run
    assert done.returncode == 0, done.stderr
    listed = [line for line in done.stdout.splitlines() if line.startswith("  ")]
    opencl = [line for line in listed if line.startswith("  OpenCL ")]
    egl = [line for line in listed if line.startswith("  EGL ")]
    runs = _planned(done.stdout)
    # one test run per device listed, each naming its device, and the two benchmarks (the frame, the view's: tests/test_view_headless.py)
    assert len(runs) == 1 + len(opencl) + len(egl) + 2, runs
    for line in opencl:
        spec = line.split()[1].rstrip(":")
        assert any(f"FLOWLIGHT_OPENCL_DEVICE={spec} " in cmd and "tests/test_opencl.py" in cmd for cmd in runs.values())
    for line in egl:
        index = line.split()[1].rstrip(":")
        assert any(f"GLCONTEXT_DEVICE_INDEX={index} " in cmd and "tests/test_gl.py" in cmd for cmd in runs.values())
    every = " ".join(runs.values())
    for name in CROSS_BACKEND:
        assert name in every or not (opencl or egl), f"{name} is not run"
    bench = runs["frame benchmark"]
    assert "benchmarks/frame.py --sizes 2d-256,2d-1024,3d-32,3d-64,3d-128" in bench
    assert not list(tmp_path.glob("run-*.log")), "a dry run ran something"


def test_motion_plans_the_study_section_over_the_committed_figures(tmp_path, dry_run):
    done = check("--dry-run", "--no-bench", "--motion", tmp_path=tmp_path)
    assert done.returncode == 0, done.stderr
    assert f"-m flowlight study --out {tmp_path}/study --section motion" in _planned(done.stdout)["motion study"]
    assert "motion study" not in _planned(dry_run[1].stdout)  # only with --motion


def test_quick_dry_run_is_the_reduced_mode(tmp_path):
    done = check("--quick", "--dry-run", "--no-bench", tmp_path=tmp_path)
    assert done.returncode == 0, done.stderr
    runs = _planned(done.stdout)
    assert "frame benchmark" not in runs
    assert all("tests/test_opencl.py" not in cmd and "tests/test_gl.py" not in cmd for cmd in runs.values())


def test_list_prints_the_devices_only(tmp_path):
    done = check("--list", tmp_path=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "OpenCL" in done.stdout or "no opencl device" in done.stdout
    assert not _planned(done.stdout)


SELECTION = "2d_k4_dark or release_gives"
"""A test or two of each file the quick mode runs (tests/test_conformance.py,
tests/test_frame.py), which the default suite runs whole anyway."""


@pytest.mark.slow
@pytest.mark.parametrize("selection", [pytest.param(SELECTION, id="a-selection"), pytest.param("", id="whole")])
def test_quick_mode_runs_and_summarises(tmp_path, selection):
    # the whole check in its reduced form, on this machine's CPU devices (about 25 s
    # whole; 30 CPU-s even narrowed to a selection: three pytest runs and the frame
    # benchmark), under FLOWLIGHT_SLOW=1; the default suite holds its plans (the dry runs
    # above) and runs every file it runs
    done = check("--quick", tmp_path=tmp_path, env={"PYTEST_ADDOPTS": f"-k '{selection}'"} if selection else None)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr
    summary = (tmp_path / "summary.md").read_text()
    assert "frame benchmark: pass" in summary and "32^3 frame" in summary
    runs = [line for line in summary.splitlines() if ": pass" in line and "benchmark" not in line]
    assert len(runs) >= 2 and all("passed" in line for line in runs), summary
