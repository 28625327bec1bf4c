"""The one reader of every JSON input: a view or paint script, a saved view state, a
benchmark's ``--from-json``, the study's ``results.json``.

:func:`read_json` never blocks and never reads without bound: a FIFO, a device, a
socket or a folder is refused before anything is read (the file is opened with
``O_NONBLOCK`` and checked with ``fstat``, so nothing waits on a writer); at most
``limit + 1`` bytes are read, so an endless or huge file is refused after ``limit``;
nesting deeper than ``depth`` is refused from the text before ``json.loads`` parses it
(counted without recursion), so no ``RecursionError`` can come. Every refusal is a
:class:`JsonFileError`, one line naming the file and the problem; its ``reason`` is the
problem alone, for a caller that names the file its own way.

May import: :mod:`flowlight.model` (its errors).
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np

from flowlight.model.errors import FlowlightError

MAX_BYTES = 16 * 2**20
"""The default size limit: 16 MiB, far above any script, state or results flowlight writes."""
MAX_DEPTH = 32
"""The default nesting limit (objects and lists within each other); flowlight's own files nest 6 deep at most."""

_KINDS = {stat.S_IFIFO: "a FIFO", stat.S_IFSOCK: "a socket", stat.S_IFCHR: "a device", stat.S_IFBLK: "a device",
          stat.S_IFDIR: "a folder"}


class JsonFileError(FlowlightError):
    """A JSON input refused: ``str()`` is ``PATH: REASON`` in one line."""

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path = path
        self.reason = reason


def _size_words(n: int) -> str:
    return f"{n // 2**20} MiB" if n >= 2**20 and n % 2**20 == 0 else f"{n:,} bytes"


def read_bytes(path, limit: int = MAX_BYTES) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit``; a
    :class:`JsonFileError` for anything that is not a regular file, is missing, cannot
    be read, or holds more than ``limit`` bytes."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        if os.path.islink(path):
            raise JsonFileError(path, f"a symbolic link to {os.readlink(path)}, which does not exist") from None
        raise JsonFileError(path, "no such file") from None
    except OSError as exc:
        raise JsonFileError(path, f"cannot read ({exc.strerror or exc})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise JsonFileError(path, f"not a regular file ({_KINDS.get(stat.S_IFMT(mode), 'not a file')})")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(2**20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as exc:
        raise JsonFileError(path, f"cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if total > limit:
        raise JsonFileError(path, f"larger than {_size_words(limit)}, the most this JSON may hold")
    return b"".join(chunks)


def nesting_depth(data: bytes) -> int:
    """How deep the lists and objects of the JSON text ``data`` nest (0 for a bare
    value), counted without recursion in time linear in its length: a bracket inside a
    string does not count (a quote is a string's end unless an odd run of backslashes
    comes before it)."""
    code = np.frombuffer(data, np.uint8)
    index = np.arange(code.size, dtype=np.int64)
    # the last byte at or before each position that is not a backslash (-1: none)
    last_other = np.maximum.accumulate(np.where(code == ord("\\"), -1, index))
    quotes = np.flatnonzero(code == ord('"'))
    before = quotes - 1
    backslashes = np.where(before >= 0, before - last_other[np.maximum(before, 0)], 0)
    ends = quotes[backslashes % 2 == 0]  # the quotes that open or close a string
    brackets = np.flatnonzero(np.isin(code, np.frombuffer(b"[]{}", np.uint8)))
    brackets = brackets[np.searchsorted(ends, brackets) % 2 == 0]  # outside every string
    step = np.where(np.isin(code[brackets], np.frombuffer(b"[{", np.uint8)), 1, -1)
    return int(np.cumsum(step).max(initial=0))


class _HugeInteger(ValueError):
    pass


def _integer(text: str) -> int:
    """A JSON integer, refused past float64's range: every number flowlight reads is
    one a float holds, and a check such as ``math.isfinite`` raises on a larger one."""
    value = int(text)
    try:
        float(value)
    except OverflowError:
        raise _HugeInteger(f"an integer of {len(text.lstrip('-'))} digits, beyond any number a flowlight JSON holds") from None
    return value


def read_json(path, *, limit: int = MAX_BYTES, depth: int = MAX_DEPTH):
    """The JSON value in the file ``path``: read through :func:`read_bytes` (a regular
    file of at most ``limit`` bytes), UTF-8, nested at most ``depth`` deep, and JSON
    whose integers a float holds (NaN and Infinity pass, as Python's ``json`` writes
    them: each schema checks its own numbers); anything else is a
    :class:`JsonFileError` in one line naming ``path``."""
    data = read_bytes(path, limit)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise JsonFileError(path, f"not UTF-8 text (byte {exc.start})") from None
    try:
        deepest = nesting_depth(data)
        if deepest > depth:
            raise JsonFileError(path, f"nested {deepest} deep, deeper than the {depth} levels a flowlight JSON may have")
        return json.loads(text, parse_int=_integer)
    except (ValueError, RecursionError) as exc:  # RecursionError: only where depth is set past the interpreter's limit
        if isinstance(exc, JsonFileError):
            raise
        if isinstance(exc, _HugeInteger):
            raise JsonFileError(path, str(exc)) from None
        raise JsonFileError(path, f"not JSON ({' '.join(str(exc).split())[:160]})") from None
    except MemoryError:
        raise JsonFileError(path, f"out of memory reading this JSON of {len(data):,} bytes") from None


__all__ = ["MAX_BYTES", "MAX_DEPTH", "JsonFileError", "nesting_depth", "read_bytes", "read_json"]
