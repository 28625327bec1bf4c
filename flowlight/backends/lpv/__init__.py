"""The LPV model's backends (DESIGN.md, "Light propagation volumes"): one name, one class,
beside the flow's registry and with the same names (``numpy``, ``opencl``, ``gl``).

``get_lpv_backend(name)`` imports an engine only when asked for. Each class implements
:class:`flowlight.backends.lpv.base.LpvBackend`, the flow's interface plus the coefficients.

May import: :mod:`flowlight.model`, :mod:`flowlight.resources` and the flow's backends
(their base interface and device helpers), as :mod:`flowlight.backends` does.
"""

from __future__ import annotations

import importlib

from flowlight.model.errors import BackendUnavailableError, FlowlightError
from flowlight.backends.lpv.base import LpvBackend

_MODULES = {
    "numpy": "flowlight.backends.lpv.reference",
    "opencl": "flowlight.backends.lpv.opencl",
    "gl": "flowlight.backends.lpv.gl",
}
_REGISTRY: dict[str, type[LpvBackend]] = {}


def register_lpv(cls: type[LpvBackend]) -> type[LpvBackend]:
    """Class decorator: make ``cls`` the LPV backend called ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def lpv_backend_names() -> list[str]:
    return list(_MODULES)


def get_lpv_backend(name: str) -> type[LpvBackend]:
    """The LPV backend class called ``name`` (errors as :func:`flowlight.backends.get_backend`)."""
    if name not in _MODULES:
        raise FlowlightError(f"backend: {name!r} is not one of {', '.join(_MODULES)}")
    if name not in _REGISTRY:
        try:
            importlib.import_module(_MODULES[name])
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("flowlight"):
                raise FlowlightError(f"backend: {name!r} has no lpv solver yet in this version of flowlight") from None
            raise BackendUnavailableError(f"backend: {name!r} needs the Python package {exc.name!r}, which is not installed") from None
    return _REGISTRY[name]


__all__ = ["LpvBackend", "register_lpv", "get_lpv_backend", "lpv_backend_names"]
