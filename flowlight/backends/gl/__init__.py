"""The GL backend: fragment-shader ping-pong on moderngl, 3D on the sliced 2D atlas,
headless through EGL (Mesa's llvmpipe stands in for a GPU).

May import: :mod:`flowlight.model`, :mod:`flowlight.backends` (base, registry),
:mod:`flowlight.resources`.
"""

from flowlight.backends.gl.backend import GLBackend, GLOptions, Layout, PingPong, create_context

__all__ = ["GLBackend", "GLOptions", "Layout", "PingPong", "create_context"]
