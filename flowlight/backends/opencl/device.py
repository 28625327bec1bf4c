"""Which OpenCL device the OpenCL backend runs on: discovery (every platform's
devices), selection (:func:`select_device`: an explicit text, else the environment
variable ``FLOWLIGHT_OPENCL_DEVICE``, else the first PoCL CPU device) and the check
that a device can run a precision (:func:`check_precision`).
"""

from __future__ import annotations

import os
from typing import Any

from flowlight.model.errors import BackendUnavailableError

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
