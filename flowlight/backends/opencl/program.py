"""The one OpenCL build path: ``kernels/<name>`` (``flow.cl``, ``frame.cl``,
``frame_half.cl``, the lpv's ``lpv.cl``) specialised with ``#define``s, each
``#include "FILE"`` of another file of ``kernels/`` expanded in place (the shared
padded index, ``kernels/padded.h``, whose ``HALO`` the caller defines: the config's
``halo``), every part marked with ``#line`` so that compiler errors point into the
real file; built once per context and specialisation for the life of the process, by
any thread.
"""

from __future__ import annotations

import re
import threading
from typing import Any

from flowlight import resources
from flowlight.model.errors import BackendUnavailableError

try:
    import pyopencl as cl
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None

_INCLUDE = re.compile(r'\s*#include\s+"([^"/]+)"\s*$')
_PROGRAMS: dict[tuple, Any] = {}
_PROGRAMS_LOCK = threading.Lock()


def _expanded(name: str) -> list[str]:
    """``kernels/<name>``'s lines, each ``#include "FILE"`` replaced by that file's
    (once each, not nested), with ``#line`` markers back into ``name``."""
    out = [f'#line 1 "{name}"']
    for number, line in enumerate(resources.source("kernels", name).splitlines(), 1):
        match = _INCLUDE.match(line)
        if match:
            out += [f'#line 1 "{match.group(1)}"', resources.source("kernels", match.group(1)).rstrip("\n"),
                    f'#line {number + 1} "{name}"']
        else:
            out.append(line)
    return out


def program_source(defines: dict[str, object], name: str = "flow.cl") -> str:
    """The text compiled for ``kernels/<name>``: the ``#define``s, then the file with
    its includes expanded (:func:`_expanded`)."""
    prelude = resources.specialised_source("kernels", name, defines).split(f'#line 1 "{name}"')[0]
    return prelude + "\n".join(_expanded(name)) + "\n"


def build_program(context, defines: dict[str, object], name: str = "flow.cl"):
    """``kernels/<name>`` specialised by ``defines`` (:func:`program_source`),
    compiled once per context and specialisation for the life of the process; a
    failed build is a :class:`BackendUnavailableError` naming the file and defines."""
    key = (context.int_ptr, name, tuple(sorted(defines.items())))
    with _PROGRAMS_LOCK:
        program = _PROGRAMS.get(key)
        if program is None:
            try:
                program = cl.Program(context, program_source(defines, name)).build(options=["-cl-std=CL1.2"])
            except cl.RuntimeError as exc:
                raise BackendUnavailableError(f"opencl: {name} failed to build for {defines}: {exc}") from None
            _PROGRAMS[key] = program
    return program
