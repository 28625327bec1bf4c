"""The LPV model's backends (DESIGN.md, "Light propagation volumes"): one name, one class,
beside the flow's registry and with the same names (``numpy``, ``opencl``, ``gl``).

``get_lpv_backend(name)`` imports an engine only when asked for. Each class implements
:class:`flowlight.backends.lpv.base.LpvBackend`, the flow's interface plus the coefficients.

May import: :mod:`flowlight.model`, :mod:`flowlight.resources` and the flow's backends
(their base interface and device helpers), as :mod:`flowlight.backends` does.
"""

from __future__ import annotations

from flowlight.backends import lookup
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
    return lookup(name, _MODULES, _REGISTRY, model="lpv")


__all__ = ["LpvBackend", "register_lpv", "get_lpv_backend", "lpv_backend_names"]
