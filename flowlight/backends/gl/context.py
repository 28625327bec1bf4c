"""The GL context side of the GL backend: what it needs of a context, and what it keeps
per context.

- :func:`create_context`, the one place flowlight makes a headless (EGL) context;
- :func:`glsl_prelude`, the ``#version`` line the flow shaders are built with;
- :func:`program`, flowlight's one cache of compiled GL programs (the flow's, the
  renderer's and the view's, the paint demo's), per context and keyed on all that changes
  the program: the stages, ``#version``, the ``#define``s and the transform feedback
  varyings (a test session builds hundreds of backends on one context from a few dozen
  distinct specialisations); :func:`release` releases a context with its programs;
- :func:`null_framebuffer`, framebuffer 0 of a context, which a backend leaves bound.

This module imports moderngl; where it is missing, importing it raises the
``ModuleNotFoundError`` that the registry turns into a :class:`FlowlightError`.
"""

from __future__ import annotations

import weakref

from flowlight import resources
from flowlight.model.errors import BackendUnavailableError

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None

REQUIRED_GL = 400  # `precise` needs GLSL 4.00
IMAGE_LOAD_GL = 430  # imageLoad with layout(binding = ...) under #version 430


def glsl_prelude(version_code: int) -> str:
    """The ``#version`` line for a context: 4.30 where it has it, else 4.00 (the
    shaders need only 4.00 unless they read with imageLoad, which needs 4.20)."""
    return "#version 430" if version_code >= IMAGE_LOAD_GL else "#version 400"


def create_context(require: int = REQUIRED_GL):
    """A headless EGL context with GL >= ``require`` (400: 4.0), or
    :class:`BackendUnavailableError`. The one place flowlight makes a headless context."""
    try:
        return moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as exc:  # glcontext raises plain Exceptions with the EGL reason
        raise BackendUnavailableError(
            f"gl: cannot create a headless EGL context with OpenGL >= {require // 100}.{require % 100 // 10} "
            f"({' '.join(str(exc).split())}); install Mesa's EGL and llvmpipe, or pass a context in"
        ) from None


# context -> {(#version line, vertex, fragment, defines, varyings): program}: flowlight's one
# GL program cache (the GL backends, the renderer, the view, the paint demo). Every part of
# the key changes the compiled program; a program built under another prelude is another
# program. A plain dict, not a weak one: each program holds its context, so a weak key
# would never go; a released context's entry is dropped on the next call instead (its
# programs went with it).
_PROGRAMS: dict = {}


def program(ctx, vertex: str, fragment: str | None, defines: dict | None = None, *, varyings=(), version: str | None = None):
    """The program of the ``shaders/`` stages ``vertex`` and ``fragment`` (None: the
    vertex stage alone, for transform feedback of ``varyings``) for ``defines``, built
    once per context with ``version`` (default :func:`glsl_prelude`'s for ``ctx``).
    Shared by everything that draws on ``ctx``: never release it; it goes with its
    context (:func:`release`)."""
    version = version or glsl_prelude(ctx.version_code)
    defines = defines or {}
    key = (version, vertex, fragment, tuple(defines.items()), tuple(varyings))
    for gone in [c for c in _PROGRAMS if released(c)]:
        del _PROGRAMS[gone]
    cache = _PROGRAMS.setdefault(ctx, {})
    if key not in cache:
        cache[key] = resources.glsl_program(ctx, vertex, fragment, version=version, defines=defines, varyings=varyings)
    return cache[key]


def cached_programs(ctx) -> int:
    """How many programs :func:`program` holds for ``ctx``."""
    return len(_PROGRAMS.get(ctx, {}))


def released(obj) -> bool:
    """Whether a moderngl object (a context, a framebuffer) has been released."""
    return isinstance(obj.mglo, moderngl.InvalidObject)


def release(ctx) -> None:
    """Release ``ctx`` (for whoever made it) and forget its cached programs, which the
    GL releases with their context."""
    _PROGRAMS.pop(ctx, None)
    ctx.release()


_NULL_FRAMEBUFFERS: "weakref.WeakKeyDictionary[moderngl.Context, object]" = weakref.WeakKeyDictionary()


def null_framebuffer(ctx):
    """Framebuffer 0 of ``ctx`` (the window's, or none on a headless context)."""
    if ctx not in _NULL_FRAMEBUFFERS:
        _NULL_FRAMEBUFFERS[ctx] = ctx.detect_framebuffer(0)
    return _NULL_FRAMEBUFFERS[ctx]
