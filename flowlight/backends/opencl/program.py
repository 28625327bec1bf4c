"""The OpenCL backend's programs: ``kernels/flow.cl`` (and ``kernels/frame.cl``) specialised with ``#define``s
(through :func:`flowlight.resources.specialised_source`, which adds the ``#line``
marker), built once per context and specialisation for the life of the process, by
any thread.
"""

from __future__ import annotations

import threading
from typing import Any

from flowlight import resources
from flowlight.model.errors import BackendUnavailableError

try:
    import pyopencl as cl
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None

_PROGRAMS: dict[tuple, Any] = {}
_PROGRAMS_LOCK = threading.Lock()


def build_program(context, defines: dict[str, object], name: str = "flow.cl"):
    """``kernels/<name>`` (the flow, or ``frame.cl``, the resident frame) specialised
    by ``defines``, compiled once per context and specialisation for the life of the
    process."""
    key = (context.int_ptr, name, tuple(sorted(defines.items())))
    with _PROGRAMS_LOCK:
        program = _PROGRAMS.get(key)
        if program is None:
            text = resources.specialised_source("kernels", name, defines)
            try:
                program = cl.Program(context, text).build(options=["-cl-std=CL1.2"])
            except cl.RuntimeError as exc:
                raise BackendUnavailableError(f"opencl: {name} failed to build for {defines}: {exc}") from None
            _PROGRAMS[key] = program
    return program
