"""Kernel and shader sources: package data, loaded in one place.

The sources live once, in the top-level ``kernels/`` and ``shaders/`` folders of the
project; ``flowlight/kernels`` and ``flowlight/shaders`` link to them, and the wheel
carries them inside the package. Everything that needs a source calls
:func:`source` (or :func:`specialised_source`), from a checkout and from an installed
wheel alike.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

from flowlight.model.errors import FlowlightError

_FOLDERS = ("kernels", "shaders")


@lru_cache(maxsize=None)
def source(folder: str, name: str) -> str:
    """The text of ``folder/name`` (folder is ``kernels`` or ``shaders``)."""
    if folder not in _FOLDERS:
        raise FlowlightError(f"resources: {folder!r} is not one of {', '.join(_FOLDERS)}")
    path = resources.files("flowlight").joinpath(folder, name)
    if not path.is_file():
        raise FlowlightError(f"resources: {folder}/{name} is missing from the flowlight package")
    return path.read_text(encoding="utf-8")


def listing(folder: str) -> list[str]:
    """The file names in ``folder``, sorted."""
    if folder not in _FOLDERS:
        raise FlowlightError(f"resources: {folder!r} is not one of {', '.join(_FOLDERS)}")
    return sorted(p.name for p in resources.files("flowlight").joinpath(folder).iterdir() if p.is_file())


def specialised_source(folder: str, name: str, defines: dict[str, object], prelude: str = "") -> str:
    """``#define``s (and an optional prelude such as a ``#version`` line) put before the
    file's text, then a ``#line`` marker so that compiler errors point into the real
    file at the right line.

    In GLSL a ``#version`` line must come first: pass it as ``prelude``.
    """
    lines = [prelude] if prelude else []
    for key, value in defines.items():
        lines.append(f"#define {key}" if value is None or value is True else f"#define {key} {value}")
    # GLSL's #line takes a source-string number, not a file name; OpenCL C takes a name.
    marker = f'#line 1 "{name}"' if folder == "kernels" else "#line 1"
    lines.append(marker)
    return "\n".join(lines) + "\n" + source(folder, name)
