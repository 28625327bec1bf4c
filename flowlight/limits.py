"""Memory estimates, made before allocating, so that a grid too big is refused cleanly."""

from __future__ import annotations

import os

from .errors import ResourceLimitError


def available_memory() -> int:
    """Bytes of memory available to this process now (MemAvailable, else physical)."""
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
    reference's two padded light buffers and two scratch planes, and the readback."""
    cells = 1
    padded = 1
    for n in shape:
        cells *= n
        padded *= n + 2
    scene = cells * 4 * (1 + channels + (len(shape) if axis else 0))
    light = channels * (2 * padded + 2 * cells) * itemsize + cells * channels * 8
    axis_products = cells * itemsize * (2 ** len(shape) - 1) if axis else 0
    return scene + light + axis_products


def check_fits(needed: int, what: str) -> None:
    """Refuse, before allocating, what would not fit in this machine's memory."""
    free = available_memory()
    if needed > free:
        raise ResourceLimitError(
            f"{what} needs about {needed / 2**30:.1f} GiB, more than the {free / 2**30:.1f} GiB of memory available"
        )
