"""Which OpenCL device the OpenCL backends (the flow's and the lpv's) run on:
discovery (every platform's devices), selection (:func:`select_device`: an explicit
text, else the environment variable ``FLOWLIGHT_OPENCL_DEVICE``, else the first PoCL
CPU device), the check that a device can run a precision (:func:`check_precision`),
and the one set-up both backends call (:func:`open_device`: device, context, queue;
:func:`work_group`: the launch's local size).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from flowlight.model.errors import BackendUnavailableError, FlowlightError

try:
    import pyopencl as cl
except ImportError:  # pragma: no cover - the package depends on pyopencl
    cl = None

DEVICE_ENV = "FLOWLIGHT_OPENCL_DEVICE"
_HOW_TO_GET_ONE = "install an OpenCL driver, e.g. `pip install pocl-binary-distribution` for PoCL on the CPU"


def _all_devices() -> list[tuple[int, int, Any, Any]]:
    """(platform index, device index, platform, device) for every device found."""
    if cl is None:
        raise BackendUnavailableError(f"opencl: the Python package pyopencl is missing; {_HOW_TO_GET_ONE}")
    try:
        platforms = cl.get_platforms()
    except cl.Error:  # "platform not found": no ICD at all
        platforms = []
    out = []
    for p, platform in enumerate(platforms):
        try:
            devices = platform.get_devices()
        except cl.Error:
            devices = []
        out.extend((p, d, platform, device) for d, device in enumerate(devices))
    return out


def _platform_text(platform) -> str:
    """Name, vendor and version: PoCL calls itself "Portable Computing Language" by
    name and "The pocl project" by vendor."""
    return f"{platform.name} {platform.vendor} {platform.version}".lower()


def _label(p: int, d: int, platform, device) -> str:
    return f"{p}:{d} {platform.name.strip()} / {device.name.strip()}"


def select_device(spec: str | None = None):
    """The OpenCL device to use.

    ``spec`` (else ``FLOWLIGHT_OPENCL_DEVICE``) is either ``P:D`` (platform index P,
    device index D, as ``PYOPENCL_CTX`` writes them), ``P`` (that platform's first
    device), or a text matched case-insensitively against ``"<platform> / <device>"``
    and the device type (``cpu``, ``gpu``), the first match winning: ``pocl``,
    ``nvidia``, ``gpu``. Unset or empty: the first PoCL CPU device, else the first CPU
    device, else the first device. The platform text includes its vendor and version
    (PoCL: "Portable Computing Language", "The pocl project"). Raises
    :class:`BackendUnavailableError` when nothing matches or no device exists, with a
    one-line message saying what to do.
    """
    found = _all_devices()
    if not found:
        raise BackendUnavailableError(f"opencl: no OpenCL device found; {_HOW_TO_GET_ONE}")
    if spec is None:
        spec = os.environ.get(DEVICE_ENV, "")
    spec = spec.strip()
    choices = "; ".join(_label(*f) for f in found)
    if not spec:
        for wanted in (
            lambda pl, dv: "pocl" in _platform_text(pl) and dv.type & cl.device_type.CPU,
            lambda pl, dv: dv.type & cl.device_type.CPU,
            lambda pl, dv: True,
        ):
            for _, _, platform, device in found:
                if wanted(platform, device):
                    return device
    parts = spec.split(":")
    if all(part.strip().isdigit() for part in parts) and len(parts) in (1, 2):
        p = int(parts[0])
        d = int(parts[1]) if len(parts) == 2 else 0
        for fp, fd, _, device in found:
            if (fp, fd) == (p, d):
                return device
        raise BackendUnavailableError(f"opencl: {DEVICE_ENV}={spec!r} names no device (found: {choices})")
    text = spec.lower()
    for _, _, platform, device in found:
        kind = cl.device_type.to_string(device.type).lower()
        if text in f"{_platform_text(platform)} / {device.name.lower()}" or text in kind:
            return device
    raise BackendUnavailableError(
        f"opencl: {DEVICE_ENV}={spec!r} matches no device (use P:D or a name; found: {choices})"
    )


def check_precision(device, precision: str) -> None:
    """Raise :class:`BackendUnavailableError` where ``device`` cannot run ``precision``
    (float64 needs ``cl_khr_fp64``; float32 and float16 storage run everywhere)."""
    if precision == "float64" and not device.double_fp_config:
        raise BackendUnavailableError(
            f"opencl: {device.name.strip()} has no double precision (cl_khr_fp64); use float32 or another device"
        )


def open_device(options, precision: str):
    """(device, context, queue) for a backend's options (an
    :class:`~flowlight.backends.opencl.backend.OpenCLOptions`): the options' shared
    context and its first device, else a new context on the selected device; checked
    for ``precision`` (:func:`check_precision`)."""
    if options.context is not None:
        context = options.context
        device = context.devices[0]
    else:
        device = select_device(options.device)
        context = cl.Context([device])
    check_precision(device, precision)
    return device, context, cl.CommandQueue(context, device)


def _largest_divisor(n: int, limit: int) -> int:
    return max(d for d in range(1, max(1, min(n, limit)) + 1) if n % d == 0)


def default_local_size(grid_xyz: tuple[int, ...], items: int = 256, along_x: int = 128) -> tuple[int, ...]:
    """Up to ``along_x`` work-items along x, then along y up to ``items`` in all, each a
    divisor of the grid (OpenCL 1.2 needs the global size to be a multiple of the local
    size). On PoCL CPU, wide groups along x let the work-item loop vectorise over long
    rows: (128, 2, 1) measured best at 128^3, (64, 1, 1) about 10-30% slower,
    (16, 1, 1) 2x slower (benchmarks/local_size_sweep.py, docs/opencl.md)."""
    lx = _largest_divisor(grid_xyz[0], along_x)
    ly = _largest_divisor(grid_xyz[1], items // lx)
    return (lx, ly) + (1,) * (len(grid_xyz) - 2)


def work_group(local_size: tuple[int, ...] | None, grid_xyz: tuple[int, ...], device) -> tuple[int, ...]:
    """The local size of a launch over ``grid_xyz`` ((x, y[, z])): ``local_size``
    checked against the grid and the device, or None for :func:`default_local_size`."""
    if local_size is None:
        return default_local_size(grid_xyz)
    dims = len(grid_xyz)
    if len(local_size) != dims or any(n % l for n, l in zip(grid_xyz, local_size)):
        raise FlowlightError(f"local_size: {local_size} must have {dims} sizes dividing the grid {grid_xyz} (x, y[, z])")
    if int(np.prod(local_size)) > device.max_work_group_size:
        raise FlowlightError(
            f"local_size: {local_size} is {int(np.prod(local_size))} work-items, more than "
            f"{device.name.strip()} allows in a group ({device.max_work_group_size})"
        )
    return tuple(local_size)
