"""The devices scripts/device-check.sh runs on: every OpenCL device and every EGL device
of this machine, one a line, tab-separated:

    opencl  P:D  <platform> / <device>  <type>
    egl     I    <GL_RENDERER>          <GL_VERSION>

``P:D`` is what ``FLOWLIGHT_OPENCL_DEVICE`` takes (flowlight/backends/opencl/device.py),
``I`` what ``GLCONTEXT_DEVICE_INDEX`` takes (glcontext's EGL device index, which
flowlight's ``create_context`` passes on). A kind with no device prints one line
``opencl none <why>`` or ``egl none <why>``. EGL devices are tried from index 0 until
one is refused (glcontext says how many there are).

    python scripts/device_probe.py [--max-egl 8]
"""

from __future__ import annotations

import argparse
import sys


def opencl_devices():
    """[(P:D, label, type)] or raises BackendUnavailableError."""
    import pyopencl as cl

    from flowlight.backends.opencl.device import _all_devices

    out = []
    for p, d, platform, device in _all_devices():
        kind = cl.device_type.to_string(device.type)
        out.append((f"{p}:{d}", f"{platform.name.strip()} / {device.name.strip()}", kind))
    return out


def egl_devices(limit: int = 8):
    """[(index, renderer, version)], index 0 up to the first that is refused."""
    import moderngl

    out = []
    for index in range(limit):
        try:
            ctx = moderngl.create_standalone_context(backend="egl", device_index=index, require=430)
        except Exception as exc:  # glcontext raises plain Exceptions
            if not out:
                raise RuntimeError(" ".join(str(exc).split())) from None
            break
        out.append((str(index), ctx.info["GL_RENDERER"], ctx.info["GL_VERSION"]))
        ctx.release()
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="device_probe.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--max-egl", type=int, default=8, help="EGL device indices to try (default 8)")
    args = parser.parse_args(argv)
    clean = lambda text: " ".join(str(text).split())  # noqa: E731 - one field, no tabs
    try:
        rows = opencl_devices()
    except Exception as exc:
        rows, why = [], clean(exc)
    else:
        why = "no OpenCL device found"
    for spec, label, kind in rows:
        print(f"opencl\t{spec}\t{clean(label)}\t{kind}")
    if not rows:
        print(f"opencl\tnone\t{why}")
    try:
        rows = egl_devices(args.max_egl)
    except Exception as exc:
        rows, why = [], clean(exc)
    for index, renderer, version in rows:
        print(f"egl\t{index}\t{clean(renderer)}\t{clean(version)}")
    if not rows:
        print(f"egl\tnone\t{why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
