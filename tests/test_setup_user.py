"""The set-up as a normal user (a student's own account): with every Debian package
installed it says apt is not needed and goes on; with some missing and no password-less
sudo it stops, naming them and what to run as root. The set-up script is run with a PATH
whose ``id`` says uid 1000 and whose ``dpkg-query`` answers for the packages, so nothing
is installed and the test needs no second account."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _as_a_student(tmp_path: Path, installed: bool) -> subprocess.CompletedProcess:
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    status = "install ok installed" if installed else "deinstall ok config-files"
    tools = {
        "id": "#!/bin/sh\necho 1000\n",
        "dpkg-query": f"#!/bin/sh\necho '{status}'\n",
        "apt-get": f"#!/bin/sh\necho \"apt-get $*\" >> {tmp_path / 'apt-calls'}\nexit 100\n",
        "sudo": "#!/bin/sh\necho 'sudo: a password is required' >&2\nexit 1\n",
    }
    for name, text in tools.items():
        (bin_ / name).write_text(text)
        (bin_ / name).chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_}:{os.environ['PATH']}")
    return subprocess.run(["bash", ROOT / "scripts" / "system-deps.sh"], env=env, capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("installed", [True, False], ids=["installed", "missing"])
def test_a_normal_user_is_told_what_apt_needs(tmp_path, installed):
    done = _as_a_student(tmp_path, installed)
    assert not (tmp_path / "apt-calls").exists(), "apt-get ran for a normal user without sudo"
    if installed:
        assert done.returncode == 0 and done.stdout.strip() == "system-deps: the Debian packages are all installed; apt is not needed (nor root)", done
    else:
        said = done.stderr.strip()
        assert done.returncode == 1 and said.count("\n") == 0, done
        assert "missing Debian packages: libegl1 " in said and "chromium-driver;" in said, said
        assert "run `bash scripts/system-deps.sh` as root" in said and "then make again" in said, said
