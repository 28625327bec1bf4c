"""The LPV model's engines (DESIGN.md, "Light propagation volumes"), registered in the one
registry (:mod:`flowlight.backends`) under the model ``"lpv"`` with the flow's engine
names (``numpy``, ``opencl``, ``gl``): ``get_backend(name, model="lpv")``.

Each class implements :class:`flowlight.backends.lpv.base.LpvBackend`, the flow's
interface plus the coefficients.

May import: :mod:`flowlight.model`, :mod:`flowlight.resources` and the flow's backends
(their base interface and device helpers), as :mod:`flowlight.backends` does.
"""

from __future__ import annotations

from flowlight.backends import get_backend, register
from flowlight.backends.lpv.base import LpvBackend

register_lpv = register
"""The one registry's decorator (an ``LpvBackend`` registers under ``model = "lpv"``)."""


def get_lpv_backend(name: str) -> type[LpvBackend]:
    """``get_backend(name, model="lpv")``."""
    return get_backend(name, model="lpv")


__all__ = ["LpvBackend", "register_lpv", "get_lpv_backend"]
