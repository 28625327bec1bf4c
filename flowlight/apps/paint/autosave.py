"""The paint demo's autosave: where it lives, and which window writes it.

This module owns :func:`state_dir` and :func:`autosave_path` (the one autosave a state
folder) and :class:`Autosave`: a session's claim on it. A session claims the autosave
with a lock on the state folder (``flock``, held while the session lives and released by
the kernel when its process ends, however it ends: no stale lock survives a crash).
A second window on the same folder cannot claim it: it autosaves to a file of its own
beside it (``autosave-TIME-TOKEN.png``) and says so, so that neither window's painting
overwrites the other's (before, the last window to write won and the other's work was
gone without a word).
"""

from __future__ import annotations

import fcntl
import os
import secrets
import time
import weakref
from pathlib import Path

STATE_ENV = "FLOWLIGHT_STATE_DIR"


def state_dir() -> Path:
    """Where the autosave lives: ``$FLOWLIGHT_STATE_DIR``, else
    ``$XDG_STATE_HOME/flowlight``, else ``~/.local/state/flowlight``."""
    if os.environ.get(STATE_ENV):
        return Path(os.environ[STATE_ENV])
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "flowlight"


def autosave_path() -> Path:
    """The autosaved painting (a painted PNG by the legend), which a start restores."""
    return state_dir() / "autosave.png"


class Autosave:
    """A session's autosave: :attr:`path`, once :meth:`claim` has chosen it."""

    def __init__(self):
        self.path: Path | None = None
        self._lock = None  # closes the state folder's locked descriptor: at release, or when collected

    def claim(self) -> str:
        """Choose where this session autosaves, once: :func:`autosave_path` where its
        lock is free (then held until :meth:`release`), else a file of this window's
        own beside it. Returns the note that says so in the second case, else "".
        Never raises: where the folder cannot be made or opened, the autosave is
        written (and fails, and says why) at :func:`autosave_path`."""
        if self.path is not None:
            return ""
        main = autosave_path()
        self.path = main
        try:
            main.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(main.parent, os.O_RDONLY | os.O_DIRECTORY)
        except OSError:
            return ""
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # held: another window autosaves there
            os.close(fd)
            self.path = main.with_name(f"autosave-{time.strftime('%Y%m%d-%H%M%S')}-{secrets.token_hex(3)}.png")
            return (f"the autosave {main} is in use by another paint window; this window autosaves to {self.path} "
                    f"instead (open it again with: flowlight paint {self.path})")
        self._lock = weakref.finalize(self, os.close, fd)  # closing the descriptor releases its flock
        return ""

    @property
    def held(self) -> bool:
        """This session holds the lock on :func:`autosave_path`."""
        return self._lock is not None and self._lock.alive

    def release(self) -> None:
        """Give the lock back (another window may then claim the autosave); also done
        when the claim is collected, and by the kernel when the process ends."""
        if self._lock is not None:
            self._lock()
            self._lock = None


__all__ = ["STATE_ENV", "Autosave", "autosave_path", "state_dir"]
