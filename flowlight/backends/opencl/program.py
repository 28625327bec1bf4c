"""The one OpenCL build path: ``kernels/<name>`` (``flow.cl``, ``frame.cl``,
``frame_half.cl``, the lpv's ``lpv.cl``) after the shared include ``kernels/padded.h``
(the padded index), specialised with ``#define``s (the halo width
:data:`flowlight.model.config.HALO` always among them), each part marked with
``#line`` so that compiler errors point into the real file, built once per context and
specialisation for the life of the process, by any thread.
"""

from __future__ import annotations

import threading
from typing import Any

from flowlight import resources
from flowlight.model import config
from flowlight.model.errors import BackendUnavailableError

try:
    import pyopencl as cl
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None

PRELUDE = "padded.h"
_PROGRAMS: dict[tuple, Any] = {}
_PROGRAMS_LOCK = threading.Lock()


def program_source(defines: dict[str, object], name: str = "flow.cl") -> str:
    """The text compiled for ``kernels/<name>``: the ``#define``s (``HALO`` first),
    the shared include, then the file."""
    prelude = resources.specialised_source("kernels", PRELUDE, {"HALO": config.HALO, **defines})
    return f'{prelude}\n#line 1 "{name}"\n{resources.source("kernels", name)}'


def build_program(context, defines: dict[str, object], name: str = "flow.cl"):
    """``kernels/<name>`` specialised by ``defines`` (:func:`program_source`),
    compiled once per context and specialisation for the life of the process; a
    failed build is a :class:`BackendUnavailableError` naming the file and defines."""
    key = (context.int_ptr, name, config.HALO, tuple(sorted(defines.items())))
    with _PROGRAMS_LOCK:
        program = _PROGRAMS.get(key)
        if program is None:
            try:
                program = cl.Program(context, program_source(defines, name)).build(options=["-cl-std=CL1.2"])
            except cl.RuntimeError as exc:
                raise BackendUnavailableError(f"opencl: {name} failed to build for {defines}: {exc}") from None
            _PROGRAMS[key] = program
    return program
