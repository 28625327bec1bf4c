"""The OpenCL backend: ``kernels/flow.cl`` through PyOpenCL, on PoCL or any OpenCL device.

It runs on any OpenCL device; CI and this project's tests use PoCL's CPU device
(``pip install pocl-binary-distribution``). In float32 it matches the numpy reference
bit for bit (the kernel keeps the contract's order of operations, with
``FP_CONTRACT OFF``); float16 storage rounds with ``vstore_half_rte`` like the
reference's round to nearest even; float64 runs where the device has ``cl_khr_fp64``.

Device selection: :class:`OpenCLOptions` ``device``, else the environment variable
``FLOWLIGHT_OPENCL_DEVICE`` (syntax in :func:`select_device`), else the first PoCL CPU
device found.

Modules: ``device`` (discovery, :func:`select_device`, :data:`DEVICE_ENV`,
:func:`check_precision`, and the set-up every OpenCL backend calls, ``open_device`` and
``work_group``), ``program`` (:func:`build_program`, the one build path: ``flow.cl``,
``frame.cl``, the lpv's ``lpv.cl``, each after the shared ``padded.h``, built once per
context and specialisation), ``backend``
(:class:`OpenCLBackend` and :class:`OpenCLOptions`: upload, step, read back, release).

May import: :mod:`flowlight.model`, :mod:`flowlight.backends` (base, registry),
:mod:`flowlight.resources`.
"""

from flowlight.backends.opencl.backend import OpenCLBackend, OpenCLOptions
from flowlight.backends.opencl.device import DEVICE_ENV, check_precision, select_device
from flowlight.backends.opencl.program import build_program

__all__ = ["DEVICE_ENV", "OpenCLBackend", "OpenCLOptions", "build_program", "check_precision", "select_device"]
