"""Small helpers the lessons use: figures that show inline in a notebook and are also
written to files in plain ``python lessons/NN_....py`` runs.

- ``QUICK`` is true when ``FLOWLIGHT_LESSON_QUICK=1``: the lessons shrink their grids (CI).
- :func:`show` writes a light field or an 8-bit image as PNG (OpenImageIO) and shows it;
- :func:`animate` writes an animated GIF (OpenImageIO) of light spreading;
- :func:`chart` renders a Vega-Altair chart to PNG (vl-convert) and shows it;
- :func:`slider` gives an ipywidgets slider in a notebook, and does nothing elsewhere.

Figures go to ``FLOWLIGHT_LESSON_OUT`` (default ``out/lessons``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flowlight.io.annotate import annotate
from flowlight.io.images import preview, write_image

QUICK = os.environ.get("FLOWLIGHT_LESSON_QUICK") == "1"


def out_dir() -> Path:
    path = Path(os.environ.get("FLOWLIGHT_LESSON_OUT", "out/lessons"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def in_notebook() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def _display_file(path: Path) -> None:
    if in_notebook():
        from IPython.display import Image, display

        display(Image(data=path.read_bytes(), format=path.suffix.lstrip(".")))


def figure_title(name: str) -> str:
    """A figure's title from its file name: ``"02_room_after_2000"`` is
    ``"lesson 02: room after 2000"``."""
    number, _, rest = name.partition("_")
    if number.isdigit() and rest:
        return f"lesson {number}: {rest.replace('_', ' ')}"
    return name.replace("_", " ")


def show(name: str, image, transmittance=None, emission=None, exposure="auto", scale=None) -> Path:
    """Show a light field (grid + (C,), HDR, tone-mapped with walls drawn) or an 8-bit
    RGB image, and write it to ``<out>/<name>.png``, titled from ``name``
    (:func:`figure_title`); a light field gets its colour bar and, in 3D, its tiles' z
    indices (:func:`flowlight.io.images.preview`)."""
    pixels = np.asarray(image)
    if pixels.dtype != np.uint8:
        pixels = preview(pixels, transmittance, emission, exposure=exposure, scale=scale, title=figure_title(name))
    else:
        pixels = annotate(pixels if pixels.ndim == 3 else pixels[..., None].repeat(3, axis=-1), figure_title(name))
    path = out_dir() / f"{name}.png"
    write_image(path, pixels)
    _display_file(path)
    print(f"[figure] {path}")
    return path


def animate(name: str, frames, fps: int = 10) -> Path:
    """Write 8-bit RGB frames (h, w, 3) as an animated GIF and show it."""
    import OpenImageIO as oiio

    frames = [np.ascontiguousarray(f, np.uint8) for f in frames]
    path = out_dir() / f"{name}.gif"
    out = oiio.ImageOutput.create(str(path))
    specs = []
    for f in frames:
        spec = oiio.ImageSpec(f.shape[1], f.shape[0], f.shape[2], "uint8")
        spec.attribute("FramesPerSecond", oiio.TypeRational, (fps, 1))
        spec.attribute("oiio:LoopCount", 0)
        specs.append(spec)
    if not out.open(str(path), specs):
        raise RuntimeError(out.geterror())
    for i, f in enumerate(frames):
        if i and not out.open(str(path), specs[i], "AppendSubimage"):
            raise RuntimeError(out.geterror())
        out.write_image(f)
    out.close()
    _display_file(path)
    print(f"[animation] {path} ({len(frames)} frames)")
    return path


def chart(name: str, chart_object) -> Path:
    """Render a Vega-Altair chart to PNG, write and show it."""
    import vl_convert as vlc

    path = out_dir() / f"{name}.png"
    path.write_bytes(vlc.vegalite_to_png(chart_object.to_json(), scale=1.5))
    _display_file(path)
    print(f"[chart] {path}")
    return path


def slider(function, **ranges):
    """In a notebook, ``ipywidgets.interact(function, **ranges)``; elsewhere nothing."""
    if not in_notebook():
        return None
    import ipywidgets

    return ipywidgets.interact(function, **ranges)
