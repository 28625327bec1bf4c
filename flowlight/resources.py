"""Kernel and shader sources: package data, loaded in one place.

The sources live once, in the top-level ``kernels/`` and ``shaders/`` folders of the
project; ``flowlight/kernels`` and ``flowlight/shaders`` link to them, and the wheel
carries them inside the package. Everything that needs a source comes here, from a
checkout and from an installed wheel alike:

- OpenCL C: :func:`specialised_source` (``#define``s, then ``#line 1 "name"``);
- GLSL: :func:`glsl` and :func:`glsl_program`, the one GLSL loader of the GL backend,
  the renderer and the paint demo. Shaders sit in ``shaders/`` by user (``flow/``,
  ``render/``, ``paint/``) and are named by stage: ``NAME.vert`` and ``NAME.frag``
  are stages, ``NAME.glsl`` is only ever included.

May import: :mod:`flowlight.model` (its errors). The GL context is passed in (moderngl is
imported only to name its error).
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources

from flowlight.model.errors import FlowlightError

_FOLDERS = ("kernels", "shaders")
STAGES = {".vert": "vertex", ".frag": "fragment"}
_INCLUDE = re.compile(r'\s*#include\s+"([^"]+)"\s*(//.*)?$')


def _root(folder: str):
    if folder not in _FOLDERS:
        raise FlowlightError(f"resources: {folder!r} is not one of {', '.join(_FOLDERS)}")
    return resources.files("flowlight").joinpath(folder)


@lru_cache(maxsize=None)
def source(folder: str, name: str) -> str:
    """The text of ``folder/name`` (folder is ``kernels`` or ``shaders``; name may hold
    a subfolder, ``render/pixel.frag``)."""
    path = _root(folder).joinpath(*name.split("/"))
    if not path.is_file():
        raise FlowlightError(f"resources: {folder}/{name} is missing from the flowlight package")
    return path.read_text(encoding="utf-8")


def listing(folder: str) -> list[str]:
    """Every file below ``folder``, as sorted paths relative to it (``flow/iterate.frag``)."""

    def walk(node, prefix):
        for child in node.iterdir():
            if child.is_dir():
                yield from walk(child, f"{prefix}{child.name}/")
            elif child.is_file():
                yield prefix + child.name

    return sorted(walk(_root(folder), ""))


def _define_lines(defines: dict[str, object]) -> list[str]:
    return [f"#define {key}" if value is None or value is True else f"#define {key} {value}" for key, value in defines.items()]


def specialised_source(folder: str, name: str, defines: dict[str, object]) -> str:
    """An OpenCL C source with ``#define``s put before the file's text, then a
    ``#line`` marker so that compiler errors point into the real file at the right line.
    GLSL goes through :func:`glsl`."""
    if folder != "kernels":
        raise FlowlightError(f"resources: specialised_source is for kernels; shaders go through glsl(), not {folder!r}")
    return "\n".join(_define_lines(defines) + [f'#line 1 "{name}"']) + "\n" + source(folder, name)


def glsl_strings(name: str) -> list[str]:
    """The files that make up shader ``name`` in GLSL source-string order: the shader
    itself (string 0), then each file it includes, directly or not, in the order they
    are first met (strings 1, 2, ...). Compiler messages say ``string:line``."""
    order: list[str] = []

    def visit(current: str, chain: tuple[str, ...]) -> None:
        if current in chain:
            raise FlowlightError(f"shaders: {current} includes itself (through {' -> '.join(chain)})")
        if current not in order:
            order.append(current)
        for line in source("shaders", current).split("\n"):
            match = _INCLUDE.match(line)
            if match:
                visit(match.group(1), chain + (current,))

    visit(name, ())
    return order


def glsl(name: str, *, version: str, defines: dict[str, object] | None = None) -> str:
    """Shader ``name`` (a path below ``shaders/``) ready to compile: ``version`` (the
    ``#version`` line, which GLSL wants first), the ``#define``s, then the file with
    every ``#include "path"`` expanded in place, once per file, each part marked with
    ``#line`` so that a compiler message's ``string:line`` points into the right file
    (string numbers as :func:`glsl_strings` lists them)."""
    if not version.startswith("#version "):
        raise FlowlightError(f"shaders: version {version!r} is not a #version line")
    numbers = {path: number for number, path in enumerate(glsl_strings(name))}
    done: set[str] = set()

    def expand(current: str) -> list[str]:
        done.add(current)
        out = [f"#line 1 {numbers[current]}"]
        for line_number, line in enumerate(source("shaders", current).split("\n"), start=1):
            match = _INCLUDE.match(line)
            if not match:
                out.append(line)
                continue
            included = match.group(1)
            if included not in done:
                out.extend(expand(included))
            out.append(f"#line {line_number + 1} {numbers[current]}")
        return out

    return "\n".join([version, *_define_lines(dict(defines or {})), *expand(name)]) + "\n"


def glsl_program(ctx, vertex: str, fragment: str | None = None, *, version: str, defines: dict[str, object] | None = None, varyings=()):
    """A moderngl program from shader files (``fragment`` None: a vertex stage alone,
    for transform feedback), built on ``ctx``. A shader that does not build is a
    :class:`FlowlightError` naming the files and their source-string numbers."""
    for name, suffix in ((vertex, ".vert"), (fragment, ".frag")):
        if name is not None and not name.endswith(suffix):
            raise FlowlightError(f"shaders: {name} is not a {STAGES[suffix]} stage (NAME{suffix})")
    import moderngl

    texts = {stage: glsl(name, version=version, defines=defines) for stage, name in (("vertex_shader", vertex), ("fragment_shader", fragment)) if name}
    try:
        return ctx.program(**texts, varyings=tuple(varyings))
    except moderngl.Error as exc:
        strings = "; ".join(f"{stage.split('_')[0]} strings: " + ", ".join(f"{n} {p}" for n, p in enumerate(glsl_strings(name))) for stage, name in (("vertex_shader", vertex), ("fragment_shader", fragment)) if name)
        raise FlowlightError(f"shaders: {vertex} + {fragment} do not build ({strings}): {' '.join(str(exc).split())[:400]}") from None
