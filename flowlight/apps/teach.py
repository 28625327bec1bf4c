"""Small helpers the lessons use: figures that show inline in a notebook and are also
written to files in plain ``python lessons/NN_....py`` runs.

- ``QUICK`` is true when ``FLOWLIGHT_LESSON_QUICK=1``: the lessons shrink their grids (CI).
- :func:`show` writes a light field or an 8-bit image as PNG (OpenImageIO) and shows it;
- :func:`panels` writes titled small multiples of 8-bit images (Vega-Altair) and shows them;
- :func:`animate` writes an animated GIF (OpenImageIO) of light spreading and shows it;
- :func:`chart` renders a Vega-Altair chart to PNG (vl-convert) and shows it;
- :func:`slider` is a live ipywidgets slider in a notebook that someone is using, and
  its precomputed frames (an animated GIF) everywhere else: in the executed HTML copy
  (the lesson runner sets ``FLOWLIGHT_LESSON_STATIC=1``: nobody can move a slider
  there) and in a plain script.

Each returns None, so a cell that ends with one shows the figure, not a file name.
Figures go to ``FLOWLIGHT_LESSON_OUT`` (default ``out/lessons``).
"""

from __future__ import annotations

import base64
import html
import inspect
import os
from pathlib import Path

import numpy as np

from flowlight.io.annotate import annotate, picture_box
from flowlight.io.images import picture_attributes, preview_picture, write_image
from flowlight.io.notebook import png_bytes
from flowlight.io.tone import DEFAULT_TONE

QUICK = os.environ.get("FLOWLIGHT_LESSON_QUICK") == "1"
CHART_SCALE = 1.5  # output pixels per chart pixel (vl-convert)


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


def live() -> bool:
    """True in a notebook that a person runs (a slider there can move)."""
    return in_notebook() and os.environ.get("FLOWLIGHT_LESSON_STATIC") != "1"


def _announce(kind: str, path: Path, extra: str = "") -> None:
    """Plain scripts say where each figure went; a notebook shows the figure instead."""
    if not in_notebook():
        print(f"[{kind}] {path}{extra}")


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


def _rgb8(image) -> np.ndarray:
    pixels = np.ascontiguousarray(image)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 3:
        raise ValueError(f"expected an 8-bit RGB image (h, w, 3) uint8, got {pixels.dtype} {pixels.shape}")
    return pixels


def show(name: str, image, transmittance=None, emission=None, exposure="auto", scale=None, tone: str = DEFAULT_TONE) -> None:
    """Show a light field (grid + (C,), HDR, tone-mapped by the curve ``tone``, the log
    one by default (:mod:`flowlight.io.tone`), with walls drawn) or an 8-bit
    RGB image, and write it to ``<out>/<name>.png``, titled from ``name``
    (:func:`figure_title`); a light field gets its colour bar and, in 3D, its tiles' z
    indices (:func:`flowlight.io.images.preview`)."""
    pixels = np.asarray(image)
    if pixels.dtype != np.uint8:
        pixels, attributes = preview_picture(pixels, transmittance, emission, exposure=exposure, scale=scale, title=figure_title(name), tone=tone)
    else:
        rgb = pixels if pixels.ndim == 3 else pixels[..., None].repeat(3, axis=-1)
        attributes = picture_attributes(picture_box(rgb.shape[1], rgb.shape[0]))
        pixels = annotate(rgb, figure_title(name))
    path = out_dir() / f"{name}.png"
    write_image(path, pixels, attributes=attributes)  # flowlight:picture: read_picture crops it back
    _display_file(path)
    _announce("figure", path)


def animate(name: str, frames, fps: int = 10, caption: str | None = None) -> None:
    """Write 8-bit RGB frames (h, w, 3) as an animated GIF and show it (as an HTML
    ``<img>``: the HTML export renders no image/gif output)."""
    import OpenImageIO as oiio

    frames = [_rgb8(f) for f in frames]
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
    if in_notebook():
        from IPython.display import display

        data = base64.b64encode(path.read_bytes()).decode("ascii")
        text = caption or f"{name}: {len(frames)} frames"
        figure = f'<figure style="margin: 0"><img src="data:image/gif;base64,{data}" alt="{html.escape(text)}"/>'
        if caption:
            figure += f"<figcaption>{html.escape(caption)}</figcaption>"
        display({"text/html": figure + "</figure>", "text/plain": f"[animation] {text}"}, raw=True)
    _announce("animation", path, f" ({len(frames)} frames)" + (f": {caption}" if caption else ""))


def panels(name: str, images: dict, columns: int | None = None, width: int = 220, title: str | None = None) -> None:
    """Titled small multiples: ``images`` maps each panel's title to an 8-bit RGB image
    (all the same size; see :func:`flowlight.io.images.preview` for light fields),
    shown ``width`` pixels wide, cells kept sharp; written to ``<out>/<name>.png``."""
    import altair as alt

    pictures = [(str(t), _rgb8(image)) for t, image in images.items()]
    h, w = pictures[0][1].shape[:2]
    if any(p.shape[:2] != (h, w) for _, p in pictures):
        raise ValueError(f"panels: every image must be {w}x{h} like the first")
    # enlarge by whole pixels to exactly the size the chart draws at: one image pixel per
    # output pixel, so nothing is resampled (sharp cells, flat areas that compress well)
    zoom = max(1, round(width * CHART_SCALE / w))
    width, height = zoom * w / CHART_SCALE, zoom * h / CHART_SCALE
    values = [
        {"panel": t, "order": i, "url": "data:image/png;base64," + base64.b64encode(png_bytes(np.repeat(np.repeat(p, zoom, 0), zoom, 1))).decode("ascii")}
        for i, (t, p) in enumerate(pictures)
    ]
    picture = (
        alt.Chart(alt.Data(values=values))
        .mark_image(width=width, height=height, align="left", baseline="top")
        .encode(x=alt.value(0), y=alt.value(0), url="url:N")
        .properties(width=width, height=height)
    )
    grid = picture.facet(facet=alt.Facet("panel:N", title=None, sort=alt.SortField("order"), header=alt.Header(labelFontSize=13)), columns=columns or len(values))
    if title:
        grid = grid.properties(title=title)
    chart(name, grid.configure_view(strokeWidth=0))


def chart(name: str, chart_object) -> None:
    """Render a Vega-Altair chart to PNG, write and show it."""
    import vl_convert as vlc

    path = out_dir() / f"{name}.png"
    path.write_bytes(vlc.vegalite_to_png(chart_object.to_json(), scale=CHART_SCALE))
    _display_file(path)
    _announce("chart", path)


def _values(spec, frames: int) -> list:
    """``frames`` values spread over a slider's range ``(low, high[, step])``, on its steps."""
    low, high = spec[0], spec[1]
    step = spec[2] if len(spec) > 2 else (1 if all(isinstance(v, int) for v in spec[:2]) else (high - low) / 100)
    values = []
    for v in np.linspace(low, high, frames):
        v = low + round((v - low) / step) * step
        v = int(v) if isinstance(step, int) and isinstance(low, int) else float(v)
        if v not in values:
            values.append(v)
    return values


def slider(name: str, frame, frames: int = 8, fps: int = 2, **ranges) -> None:
    """One slider over one argument of ``frame`` (a function returning an 8-bit RGB
    image): ``slider("02_slider", picture, iterations=(1, 2000, 10))``.

    Where a person runs the notebook: an ipywidgets slider, the picture redrawn when it
    is let go. Elsewhere (the executed HTML copy, a plain script): ``frames`` values
    spread over the range, drawn once each into ``<out>/<name>.gif``, shown as an
    animation whose caption lists the values."""
    if len(ranges) != 1:
        raise TypeError(f"slider: one range (name=(low, high[, step])), got {sorted(ranges) or 'none'}")
    (argument, spec), = ranges.items()
    if live():
        import ipywidgets
        from IPython.display import Image, display

        low, high = spec[0], spec[1]
        default = inspect.signature(frame).parameters.get(argument)
        start = default.default if default is not None and default.default is not inspect.Parameter.empty else low
        start = min(max(start, low), high)
        options = dict(min=low, max=high, value=start, description=argument, continuous_update=False)
        if len(spec) > 2:
            options["step"] = spec[2]
        integer = all(isinstance(v, int) for v in spec)
        widget = (ipywidgets.IntSlider if integer else ipywidgets.FloatSlider)(**options)

        def draw(**values):
            display(Image(data=png_bytes(_rgb8(frame(**values))), format="png"))

        display(ipywidgets.interactive(draw, **{argument: widget}))
        return
    values = _values(spec, frames)
    animate(name, [frame(**{argument: v}) for v in values], fps=fps,
            caption=f"{argument} = " + ", ".join(f"{v:g}" for v in values) + " (one frame each; in JupyterLab, a slider)")
