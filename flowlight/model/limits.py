"""Memory estimates, made before allocating, so that a grid too big is refused cleanly."""

from __future__ import annotations

import os

from flowlight.model.config import KERNEL_SHAPES, padded_shape
from flowlight.model.errors import ResourceLimitError


def _memory_limit() -> int | None:
    """FLOWLIGHT_MEMORY_LIMIT: a cap on what flowlight plans to use, in bytes, or with
    a K, M or G suffix (binary units). Handy on shared machines, and for tests."""
    text = os.environ.get("FLOWLIGHT_MEMORY_LIMIT", "").strip()
    if not text:
        return None
    scale = {"K": 2**10, "M": 2**20, "G": 2**30}.get(text[-1].upper(), 1)
    number = text[:-1] if scale != 1 else text
    try:
        return int(float(number) * scale)
    except ValueError:
        raise ResourceLimitError(f"FLOWLIGHT_MEMORY_LIMIT: {text!r} is not a size such as 512M or 4G") from None


def available_memory() -> int:
    """Bytes of memory available to this process now (MemAvailable, else physical),
    capped by FLOWLIGHT_MEMORY_LIMIT where that is set."""
    limit = _memory_limit()
    free = _system_available()
    return free if limit is None else min(free, limit)


def _system_available() -> int:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 2**40


def simulation_bytes(shape, channels: int, kernel: int, itemsize: int, axis: bool) -> int:
    """What a simulation of this size holds on the host: the scene (T, E, A), the
    reference's two padded light buffers and two scratch planes, the readback, and the
    convergence checks made before the first step."""
    cells = 1
    padded = 1
    halo = KERNEL_SHAPES[len(shape)][kernel][0] if kernel in KERNEL_SHAPES.get(len(shape), {}) else 1
    for n, p in zip(shape, padded_shape(tuple(shape), halo)):
        cells *= n
        padded *= p
    scene = cells * 4 * (1 + channels + (len(shape) if axis else 0))
    light = channels * (2 * padded + 2 * cells) * itemsize + cells * channels * 8
    axis_products = cells * itemsize * (2 ** len(shape) - 1) if axis else 0
    checks = cells * 16  # the convergence checks before it runs: masks, int32 labels, a float64 row sum
    return scene + light + axis_products + checks


def check_fits(needed: int, what: str) -> None:
    """Refuse, before allocating, what would not fit in this machine's memory."""
    free = available_memory()
    if needed > free:
        raise ResourceLimitError(
            f"{what} needs about {needed / 2**30:.1f} GiB, more than the {free / 2**30:.1f} GiB of memory available"
        )
