"""The OpenCL backend: ``kernels/flow.cl`` through PyOpenCL, on PoCL or any OpenCL device.

May import: :mod:`flowlight.model`, :mod:`flowlight.backends` (base, registry),
:mod:`flowlight.resources`.
"""

from flowlight.backends.opencl.backend import DEVICE_ENV, OpenCLBackend, OpenCLOptions, build_program, check_precision, select_device

__all__ = ["DEVICE_ENV", "OpenCLBackend", "OpenCLOptions", "build_program", "check_precision", "select_device"]
