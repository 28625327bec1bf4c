"""The set-up script waits for apt's lock instead of giving up (a shared machine's
unattended upgrade), and says so; it gives up, saying why, after its limit."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _fake_apt(tmp_path: Path, locked_calls: int, wait_limit: int) -> dict:
    """A PATH where dpkg-query reports every package missing and apt-get fails with
    apt's lock message for its first ``locked_calls`` calls, then succeeds."""
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    (bin_ / "dpkg-query").write_text("#!/bin/sh\necho 'deinstall ok config-files'\n")
    count = tmp_path / "calls"
    count.write_text("0")
    (bin_ / "apt-get").write_text(
        "#!/bin/sh\n"
        f'n=$(cat {count}); n=$((n + 1)); echo $n > {count}; echo "apt-get $*" >> {tmp_path / "log"}\n'
        f'if [ $n -le {locked_calls} ]; then echo "E: Could not get lock /var/lib/dpkg/lock-frontend. It is held by process 4242 (apt-get)" >&2; exit 100; fi\n'
        "exit 0\n"
    )
    for tool in bin_.iterdir():
        tool.chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_}:{os.environ['PATH']}", FLOWLIGHT_APT_POLL="0.2", FLOWLIGHT_APT_WAIT=str(wait_limit))
    return env


def _run(env) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", ROOT / "scripts" / "system-deps.sh"], env=env, capture_output=True, text=True, timeout=60)


def test_waits_for_the_apt_lock_and_says_so(tmp_path):
    # a limit far above the two short polls: bash's $SECONDS counts whole seconds, so
    # on a loaded machine a 1 s limit can be reached after two 0.2 s polls
    done = _run(_fake_apt(tmp_path, locked_calls=2, wait_limit=50))
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("another apt process holds the lock; waiting") == 2
    calls = (tmp_path / "log").read_text().splitlines()
    assert calls[0].startswith("apt-get update") and calls[-1].startswith("apt-get install") and len(calls) == 4


def test_gives_up_after_the_limit_and_names_the_lock(tmp_path):
    done = _run(_fake_apt(tmp_path, locked_calls=1000, wait_limit=1))
    assert done.returncode != 0
    assert "gave up" in done.stderr and "lock" in done.stderr and "apt-get" in done.stderr
