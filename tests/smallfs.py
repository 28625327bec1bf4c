"""Small file systems that a test makes for itself: one that fills up, one that is
read-only. Both are real: a tmpfs mounted in the test's own folder (flowlight's tests
run as root in CI; ``make test`` on a laptop too, under sudo, or falls back below).

Where mounting is refused (not root), the same failures are injected at the OS level
instead, never skipped: a full disk is ``RLIMIT_FSIZE`` in the child process that
writes (the kernel then fails every write past the limit with EFBIG, as a full disk
fails it with ENOSPC), and a read-only folder is one without write permission (EACCES).
``mode`` says which one a test got.
"""

from __future__ import annotations

import contextlib
import errno
import os
import resource
import subprocess
from pathlib import Path

PAGE = 4096


def _mount(folder: Path, size: int) -> bool:
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0777", "tmpfs", str(folder)], capture_output=True)
    return done.returncode == 0


def _umount(folder: Path) -> None:
    subprocess.run(["umount", "-l", str(folder)], capture_output=True)


class SmallFS:
    """A folder on a file system of its own. ``fill(leave)`` uses up all but ``leave``
    bytes; ``read_only()`` freezes it. Run writers in a child with ``preexec_fn=fs.preexec``
    (None on a real tmpfs; the injected limit otherwise)."""

    def __init__(self, root: Path, size: int):
        self.root = root
        root.mkdir(parents=True, exist_ok=True)
        self.mounted = _mount(root, size)
        self.mode = "tmpfs" if self.mounted else "rlimit"
        self._limit: int | None = None

    def fill(self, leave: int = 0) -> None:
        """Leave ``leave`` bytes free (whole pages on tmpfs)."""
        if not self.mounted:
            self._limit = leave
            return
        filler = self.root / "filler"
        chunk = b"\0" * PAGE
        fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        try:
            while True:
                os.write(fd, chunk)
        except OSError as exc:
            assert exc.errno == errno.ENOSPC, exc
        finally:
            os.close(fd)
        if leave:
            size = filler.stat().st_size
            os.truncate(filler, max(0, size - -(-leave // PAGE) * PAGE))

    def read_only(self) -> None:
        if self.mounted:
            subprocess.run(["mount", "-o", "remount,ro", str(self.root)], check=True, capture_output=True)
        else:
            self.root.chmod(0o555)

    @property
    def preexec(self):
        """What a child that writes here runs before its exec (``preexec_fn``, or
        tests/helpers.py's ``flowlight(preexec=...)``): the injected limit, or None on a
        real tmpfs, where there is nothing to inject (so that such a command is forked
        from the fork server like any other, not a fresh interpreter)."""
        return None if self._limit is None else self._inject

    def _inject(self) -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (self._limit, self._limit))

    @contextlib.contextmanager
    def limited(self):
        """The injected limit in this process, for in-process API calls."""
        if self._limit is None:
            yield
            return
        old = resource.getrlimit(resource.RLIMIT_FSIZE)
        resource.setrlimit(resource.RLIMIT_FSIZE, (self._limit, old[1]))
        try:
            yield
        finally:
            resource.setrlimit(resource.RLIMIT_FSIZE, old)

    def names(self) -> list[str]:
        return sorted(p.name for p in self.root.iterdir() if p.name != "filler")

    def close(self) -> None:
        if self.mounted:
            _umount(self.root)
        else:
            self.root.chmod(0o755)
