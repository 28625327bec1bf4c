"""Writing files so that nothing is lost: a file is either the old one or the whole,
verified new one, and the outputs of one command are replaced all together or not at all.

- :func:`atomic_path` yields a hidden temporary path beside the target; the writer
  writes it and checks what it wrote; then the temporary is flushed to the disk
  (``fsync``) and renamed over the target. On any error, an interrupt or a termination
  signal, the temporary is removed and the target is left as it was.
- :func:`all_or_nothing` groups several writes: each is written and verified to its
  temporary, and only when all succeeded are they renamed, one after another, with
  interrupts held back until the last rename is made. Should a rename fail, the targets
  already replaced are put back from hard links made just before.
- :func:`written_files` lists the files replaced so far, for a message that tells the
  truth after an interrupt.

Errors are :class:`FlowlightError` naming the user's path, never the temporary.
Temporary names fit the folder's name limit, so any name the file system takes works.
A SIGKILL or a power cut can still leave a hidden ``.NAME.XXXXXXXX.SUFFIX`` file behind
(never a damaged target); nothing in Python sees those.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import secrets
import signal
import stat
import threading
from pathlib import Path

from flowlight.model.errors import FlowlightError

_HELD_SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)
_TERMINATING = tuple(s for s in _HELD_SIGNALS if s != signal.SIGINT)
_batch: contextvars.ContextVar["_Batch | None"] = contextvars.ContextVar("flowlight_batch", default=None)
_written: list[Path] = []


class Terminated(BaseException):
    """SIGTERM or SIGHUP, raised as an exception so that ``finally`` blocks run and
    temporary files are removed (like KeyboardInterrupt for SIGINT)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def raise_terminated(signum, _frame):
    """A signal handler that turns SIGTERM or SIGHUP into :class:`Terminated`."""
    raise Terminated(signum)


def written_files() -> list[Path]:
    """The files replaced (committed) in this process since :func:`forget_written`."""
    return list(_written)


def forget_written() -> None:
    _written.clear()


def one_line(text: str) -> str:
    """Text as one line: runs of white space and control characters become one space."""
    return " ".join(str(text).replace("\0", " ").split())


def failure(path, exc, tmp=None) -> FlowlightError:
    """A :class:`FlowlightError` for ``exc`` that names ``path`` (never ``tmp``)."""
    if isinstance(exc, OSError):
        reason = exc.strerror or str(exc)
        if exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
            reason += " (the file system is full; the old file, if any, is kept)"
    else:
        reason = str(exc) or type(exc).__name__
    if tmp is not None:
        reason = reason.replace(str(tmp), str(path))
    prefix = f"{path}: "
    reason = reason[len(prefix):] if reason.startswith(prefix) else reason
    return FlowlightError(f"{path}: {one_line(reason)[:300]}")


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def _hidden_name(folder: Path, name: str, suffix: str, tag: str = "") -> str:
    """``.NAME.XXXXXXXX[TAG]SUFFIX``, NAME shortened to fit the folder's limit; the
    suffix is kept so that writers that pick the format by extension still do."""
    token = secrets.token_hex(4)
    room = _name_max(folder) - len(suffix) - len(token) - len(tag) - 2
    return f".{name[:max(0, room)]}.{token}{tag}{suffix}"


def _create_temporary(folder: Path, name: str, suffix: str) -> Path:
    for _ in range(100):
        tmp = folder / _hidden_name(folder, name, suffix)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(errno.EEXIST, "cannot make a temporary file name")


def _fsync_path(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _unlink_quietly(path: Path | None) -> None:
    if path is not None:
        with contextlib.suppress(OSError):
            os.unlink(path)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT, SIGTERM and SIGHUP back while the renames are made (so a set of
    outputs is replaced whole); deliver them, to their own handlers, afterwards."""
    if not _in_main_thread():
        yield
        return
    pending: list[int] = []
    saved = {}
    for s in _HELD_SIGNALS:
        saved[s] = signal.signal(s, lambda signum, _frame: pending.append(signum))
    try:
        yield
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(pending):
            signal.raise_signal(s)


@contextlib.contextmanager
def _terminations_unwind():
    """Where SIGTERM or SIGHUP would kill the process outright (their default), raise
    :class:`Terminated` instead while files are being written, so the temporaries are
    removed; then the signal is delivered again with its default action."""
    if not _in_main_thread():
        yield
        return
    installed = [s for s in _TERMINATING if signal.getsignal(s) == signal.SIG_DFL]
    for s in installed:
        signal.signal(s, raise_terminated)
    try:
        yield
    except Terminated as exc:
        if exc.signum in installed:
            for s in installed:
                signal.signal(s, signal.SIG_DFL)
            installed = []
            signal.raise_signal(exc.signum)
        raise
    finally:
        for s in installed:
            signal.signal(s, signal.SIG_DFL)


class _Batch:
    """The temporaries of one set of outputs, renamed together by :meth:`commit`."""

    def __init__(self):
        self.staged: list[tuple[Path, Path]] = []  # (temporary, target)

    def stage(self, path: Path, suffix: str) -> Path:
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise FlowlightError(f"{path}: folder {folder} does not exist")
        if path.is_dir():
            raise FlowlightError(f"{path}: is a folder, not a file")
        if any(target == path for _, target in self.staged):
            raise FlowlightError(f"{path}: written twice by one command")
        try:
            tmp = _create_temporary(folder, path.name, suffix)
        except OSError as exc:
            raise failure(path, exc) from None
        self.staged.append((tmp, path))
        return tmp

    def discard(self) -> None:
        for tmp, _ in self.staged:
            _unlink_quietly(tmp)
        self.staged.clear()

    def commit(self) -> None:
        """Rename every temporary over its target. With more than one, each old target
        is first hard-linked aside so that a failed rename can put back those made."""
        backups: dict[Path, Path | None] = {}
        done: list[Path] = []
        with _signals_held():
            try:
                for tmp, target in self.staged:
                    if len(self.staged) > 1:
                        backups[target] = self._backup(target)
                    try:
                        os.replace(tmp, target)
                    except OSError as exc:
                        raise failure(target, exc, tmp) from None
                    done.append(target)
            except BaseException:
                for target in reversed(done):
                    backup = backups.get(target)
                    with contextlib.suppress(OSError):
                        if backup is not None:
                            os.replace(backup, target)
                            backups[target] = None
                        else:
                            os.unlink(target)
                raise
            finally:
                for backup in backups.values():
                    _unlink_quietly(backup)
                self.discard()
            _written.extend(done)
            for folder in dict.fromkeys(t.parent if str(t.parent) else Path(".") for t in done):
                with contextlib.suppress(OSError):
                    _fsync_path(folder, directory=True)  # make the renames durable

    @staticmethod
    def _backup(target: Path) -> Path | None:
        try:
            if not stat.S_ISREG(os.lstat(target).st_mode):
                return None
        except OSError:
            return None
        folder = target.parent if str(target.parent) else Path(".")
        backup = folder / _hidden_name(folder, target.name, target.suffix, "~old")
        try:
            os.link(target, backup)
        except OSError:
            return None  # no hard links here: this target cannot be put back
        return backup


@contextlib.contextmanager
def all_or_nothing():
    """Group the writes inside into one set: none of their targets is replaced until
    all are written and verified, and then all are. Nested groups join the outer one."""
    if _batch.get() is not None:
        yield
        return
    batch = _Batch()
    token = _batch.set(batch)
    try:
        with _terminations_unwind():
            try:
                yield
            except BaseException:
                batch.discard()
                raise
            batch.commit()
    finally:
        _batch.reset(token)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path beside ``path`` (same folder, same suffix, so that format
    detection by extension works). The caller writes it, and should check what it
    wrote; then it is flushed to the disk and replaces ``path`` (at once, or with the
    rest of its :func:`all_or_nothing` set). On any error it is removed and ``path`` is
    left as it was; an OSError becomes a :class:`FlowlightError` naming ``path``."""
    path = Path(path)
    if not path.name:
        raise FlowlightError(f"{str(path)!r}: not a file name")
    with all_or_nothing():
        batch = _batch.get()
        tmp = batch.stage(path, suffix if suffix is not None else path.suffix)
        try:
            yield tmp
            _fsync_path(tmp)
        except FlowlightError as exc:
            raise failure(path, exc, tmp) from None
        except OSError as exc:
            raise failure(path, exc, tmp) from None
