"""The backend registry: one name, one class.

``get_backend(name)`` returns the class registered under a name; the modules of the
optional engines (``opencl``, ``gl``) are imported only when asked for, so that a
machine without them can still use the numpy reference.

May import: :mod:`flowlight.model`, :mod:`flowlight.resources`. The engines live here:
``base`` (the interface every backend implements), ``reference`` (numpy, the oracle),
``opencl/`` and ``gl/``.
"""

from __future__ import annotations

import importlib

from flowlight.model.errors import BackendUnavailableError, FlowlightError
from flowlight.backends.base import Backend

# name -> module that defines and registers it
_MODULES = {
    "numpy": "flowlight.backends.reference",
    "opencl": "flowlight.backends.opencl",
    "gl": "flowlight.backends.gl",
}
_REGISTRY: dict[str, type[Backend]] = {}


def register(cls: type[Backend]) -> type[Backend]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def backend_names() -> list[str]:
    """Every backend name flowlight knows, available here or not."""
    return list(_MODULES)


def lookup(name: str, modules: dict[str, str], registry: dict, model: str = "") -> type:
    """The class registered as ``name`` in ``registry``, importing its module from
    ``modules`` when asked for the first time; the one lookup of the flow's registry and
    the lpv model's. An unknown name is a :class:`FlowlightError`; a known one whose
    Python package is missing here a :class:`BackendUnavailableError` (a subclass), so
    that callers can skip it."""
    if name not in modules:
        raise FlowlightError(f"backend: {name!r} is not one of {', '.join(modules)}")
    if name not in registry:
        try:
            importlib.import_module(modules[name])
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("flowlight"):
                what = f"has no {model} solver" if model else "is not built"
                raise FlowlightError(f"backend: {name!r} {what} yet in this version of flowlight") from None
            raise BackendUnavailableError(f"backend: {name!r} needs the Python package {exc.name!r}, which is not installed") from None
    return registry[name]


def get_backend(name: str) -> type[Backend]:
    """The backend class called ``name`` (:func:`lookup`'s errors)."""
    return lookup(name, _MODULES, _REGISTRY)


__all__ = ["Backend", "register", "get_backend", "backend_names"]
