"""The one registry of engines, keyed by model and engine: ``(model, name)`` -> class.

``get_backend(name, model="flow")`` returns the class registered for a model (the flow,
or light propagation volumes, ``"lpv"``) and engine name; the modules of the optional
engines (``opencl``, ``gl``) are imported only when asked for, so that a machine without
them can still use the numpy reference. :func:`available` lists the pairs that import
here. The models themselves, each one object with its checks, engines, state and steady
state, are :mod:`flowlight.backends.models`'s.

May import: :mod:`flowlight.model`, :mod:`flowlight.resources`. The engines live here:
``base`` (the interface every backend implements), ``reference`` (numpy, the oracle),
``opencl/`` and ``gl/``, and the lpv model's in ``lpv/``.
"""

from __future__ import annotations

import importlib

from flowlight.model.errors import BackendUnavailableError, FlowlightError
from flowlight.backends.base import Backend

# (model, name) -> module that defines and registers it
_MODULES = {
    ("flow", "numpy"): "flowlight.backends.reference",
    ("flow", "opencl"): "flowlight.backends.opencl",
    ("flow", "gl"): "flowlight.backends.gl",
    ("lpv", "numpy"): "flowlight.backends.lpv.reference",
    ("lpv", "opencl"): "flowlight.backends.lpv.opencl",
    ("lpv", "gl"): "flowlight.backends.lpv.gl",
}
_REGISTRY: dict[tuple[str, str], type[Backend]] = {}


def register(cls: type[Backend]) -> type[Backend]:
    """Class decorator: make ``cls`` the engine ``cls.name`` of the model ``cls.model``."""
    _REGISTRY[(cls.model, cls.name)] = cls
    return cls


def backend_names(model: str = "flow") -> list[str]:
    """Every engine name flowlight knows for ``model``, available here or not."""
    return [name for m, name in _MODULES if m == model]


def get_backend(name: str, model: str = "flow") -> type[Backend]:
    """The class registered as engine ``name`` of ``model``, importing its module when
    asked for the first time. An unknown name is a :class:`FlowlightError`; a known one
    whose Python package is missing here a :class:`BackendUnavailableError` (a subclass),
    so that callers can skip it."""
    key = (model, name)
    if key not in _MODULES:
        raise FlowlightError(f"backend: {name!r} is not one of {', '.join(backend_names(model))}")
    if key not in _REGISTRY:
        try:
            importlib.import_module(_MODULES[key])
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("flowlight"):
                what = f"has no {model} solver" if model != "flow" else "is not built"
                raise FlowlightError(f"backend: {name!r} {what} yet in this version of flowlight") from None
            raise BackendUnavailableError(f"backend: {name!r} needs the Python package {exc.name!r}, which is not installed") from None
    return _REGISTRY[key]


def available(model: str | None = None) -> list[tuple[str, str]]:
    """The ``(model, engine)`` pairs whose Python packages import here (of ``model``
    only, when given); a pair that imports may still find no device when it runs."""
    out = []
    for m, name in _MODULES:
        if model is None or m == model:
            try:
                get_backend(name, m)
            except BackendUnavailableError:
                continue
            out.append((m, name))
    return out


__all__ = ["Backend", "register", "get_backend", "backend_names", "available"]
