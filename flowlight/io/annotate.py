"""Pictures that explain themselves: a title above the picture, a colour bar below it
with the exposure and the units, a legend of what the flat colours mean, and on a 3D
atlas the z index of every tile. Text is drawn by OpenImageIO
(``ImageBufAlgo.render_text``, FreeType) in the Droid Sans font that OpenImageIO ships.

The picture itself is copied onto the canvas unchanged, at :func:`picture_box`, so its
pixels stay addressable: :func:`flowlight.io.images.write_image` stores the box as the
PNG attribute ``flowlight:picture`` and :func:`flowlight.io.images.read_picture` reads
the picture back out of an annotated file. Only the PNGs people look at are annotated;
EXR and ``.npy`` outputs hold the data alone.

The colour bar shows the tone curve the picture was drawn with (:mod:`flowlight.io.tone`)
from L = 0 to where it reaches white (L = 4 / 2^exposure), its ticks in the scene's
units where the curve puts them (:func:`bar_ticks`): under the linear curve the bar is
linear in L with round ticks; under the log curve it is linear in the display value
(each stop 1/16 of the bar) with a tick at every power of ten.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flowlight.io.tone import LOG_STOPS, WHITE, check_tone, describe, log_light_at, tone_map as _tone_map

FONT = "DroidSans"
BOLD_FONT = "DroidSans-Bold"
TITLE_SIZE = 16
LABEL_SIZE = 12
MIN_WIDTH = 360
"""A narrower picture is centred on a canvas this wide, so the bar and its text fit."""
TITLE_HEIGHT = 26
BAR_HEIGHT = 12
PAD = 8
BACKGROUND = np.array([0.07, 0.07, 0.08], np.float32)
TEXT_COLOUR = (0.92, 0.92, 0.92)
EMPTY_COLOURS = (np.array([0.07, 0.07, 0.08], np.float32), np.array([0.30, 0.30, 0.30], np.float32))
"""The hatch of an atlas tile past the last slice (dark and grey diagonal stripes), unlike
any wall colour."""
LIGHT_UNITS = "light L in the scene's emission units"
PICTURE_ATTRIBUTE = "flowlight:picture"
"""The PNG attribute that holds the picture's box on the canvas: ``"x y width height"``."""


@dataclass(frozen=True)
class Tiles:
    """Where an atlas's tiles lie in a picture: ``columns`` across, each
    ``width`` x ``height`` pixels, the first ``count`` of them slices z = 0, 1, ..."""

    columns: int
    width: int
    height: int
    count: int


def _oiio():
    import OpenImageIO as oiio

    return oiio


def text_width(text: str, size: int = LABEL_SIZE, font: str = FONT) -> int:
    """The width in pixels of ``text`` set in ``font`` at ``size`` pixels."""
    roi = _oiio().ImageBufAlgo.text_size(text, size, font)
    return max(0, roi.xend - roi.xbegin) if roi.defined else len(text) * size // 2


def _fit(text: str, width: int, size: int, font: str) -> tuple[str, int]:
    """``text`` at the largest size down to 10 pixels that fits ``width``, cut short
    (ending in "...") where even that does not fit."""
    while size > 10 and text_width(text, size, font) > width:
        size -= 1
    while len(text) > 4 and text_width(text, size, font) > width:
        text = text[:-4].rstrip() + "..."
    return text, size


def _draw_text(buf, x: int, y: int, text: str, size: int = LABEL_SIZE, font: str = FONT, align: str = "left", shadow: int = 0) -> None:
    oiio = _oiio()
    if not oiio.ImageBufAlgo.render_text(buf, int(x), int(y), text, int(size), font, TEXT_COLOUR, align, "baseline", shadow):
        from flowlight.model.errors import FlowlightError

        raise FlowlightError(f"annotate: OpenImageIO cannot draw text ({oiio.geterror() or 'no font'})")


def nice_ticks(top: float, most: int = 5) -> list[float]:
    """Round values (1, 2 or 5 times a power of ten) from 0 to at most ``top``."""
    if not (top > 0 and math.isfinite(top)):
        return [0.0]
    raw = top / most
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    return [i * step for i in range(int(top / step + 1e-9) + 1)]


def bar_ticks(exposure: float, tone: str, width: int, stops: float = LOG_STOPS) -> list[tuple[float, int]]:
    """(light L, pixel offset along a bar ``width`` pixels wide) of each tick of the
    colour bar of ``tone`` at ``exposure`` (the log curve over ``stops``): the display
    value the curve gives L is the offset's fraction of the bar (linear: L itself is,
    the bar being linear in L)."""
    top = WHITE / 2.0**exposure
    if check_tone(tone) == "linear":
        return [(value, round(value / top * (width - 1))) for value in nice_ticks(top)]
    ticks = [(0.0, 0)]
    floor = log_light_at(max(1.0 / stops, 0.06), exposure, stops)  # labels nearer black would crowd "0"
    first, last = math.ceil(math.log10(floor)), math.floor(math.log10(top * (1 + 1e-9)))
    steps = (1, 2, 5) if last - first < 2 else (1,)  # a short range: 1, 2 and 5 times each power of ten
    for decade in range(first - 1, last + 1):
        for step in steps:
            value = step * 10.0**decade
            if floor <= value <= top * (1 + 1e-9):
                fraction = math.log2(1.0 + value * 2.0**exposure * 2.0**stops / WHITE) / stops
                ticks.append((value, round(min(1.0, fraction) * (width - 1))))
    return ticks


def _tick_label(value: float) -> str:
    return f"{value:.3g}" if value == 0 or 1e-3 <= abs(value) < 1e4 else f"{value:.0e}"


def picture_box(width: int, height: int) -> tuple[int, int, int, int]:
    """(x, y, width, height) of a ``width`` x ``height`` picture on its annotated canvas."""
    return max(0, (MIN_WIDTH - width) // 2), TITLE_HEIGHT, width, height


def _legend_width(legend) -> int:
    return sum(14 + 4 + text_width(label) + 12 for label, _ in legend)


def annotate(picture: np.ndarray, title: str, exposure: float | None = None, *, tone_map=None, tone: str = "linear", stops: float = LOG_STOPS, units: str = LIGHT_UNITS, legend=(), tiles: Tiles | None = None) -> np.ndarray:
    """``picture`` (h, w, 3) uint8 on a canvas with ``title`` above it and, below it, the
    colour bar of ``exposure`` (stops; None: no bar, for a picture that is not tone-mapped
    light) under the curve ``tone`` (:mod:`flowlight.io.tone`; the log curve over
    ``stops``; ``tone_map``, where given,
    a ``tone_map(light, exposure)`` of the linear curve, is kept for older callers) with
    its ticks (:func:`bar_ticks`) labelled with ``units``, and a ``legend`` of (label, colour) pairs (colour an
    RGB triple in display space, or ``"hatch"`` for the empty-tile hatch). With ``tiles``
    each slice's tile is labelled with its z index. Returns the canvas, uint8 RGB; the
    picture is at :func:`picture_box`, unchanged except for the tile labels."""
    oiio = _oiio()
    picture = np.ascontiguousarray(picture, np.uint8)
    h, w = picture.shape[:2]
    x0, y0, _, _ = picture_box(w, h)
    width = max(w, MIN_WIDTH)
    lines = 2 if exposure is not None else 0
    bottom = PAD
    if exposure is not None:
        bottom += BAR_HEIGHT + 4 + LABEL_SIZE + 4
    bottom += lines * (LABEL_SIZE + 6)
    legend_rows = 0
    if legend:
        legend_rows = 1 if _legend_width(legend) <= width - 2 * PAD else len(legend)
        bottom += legend_rows * (LABEL_SIZE + 6)
    bottom += PAD
    height = y0 + h + bottom
    canvas = np.empty((height, width, 3), np.float32)
    canvas[:] = BACKGROUND
    canvas[y0 : y0 + h, x0 : x0 + w] = picture / 255.0
    buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, "float"))
    buf.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, 3), canvas)

    text, size = _fit(title, width - 2 * PAD, TITLE_SIZE, BOLD_FONT)
    _draw_text(buf, PAD, TITLE_HEIGHT - 8, text, size, BOLD_FONT)
    if tiles is not None:
        _label_tiles(buf, x0, y0, tiles)
    y = y0 + h + PAD
    if exposure is not None:
        check_tone(tone)
        left, right = PAD, width - PAD
        if tone == "linear":
            values = np.linspace(0.0, WHITE / 2.0**exposure, right - left)
        else:
            values = log_light_at(np.linspace(0.0, 1.0, right - left), exposure, stops)
        grey = np.repeat(values[:, None], 3, axis=1)
        ramp = tone_map(grey, exposure) if tone_map is not None and tone == "linear" else _tone_map(grey, exposure, tone, stops)
        canvas = np.asarray(buf.get_pixels(oiio.FLOAT)).reshape(height, width, 3)
        canvas[y : y + BAR_HEIGHT, left:right] = ramp[None]
        ticks = bar_ticks(exposure, tone, right - left, stops)
        for _, offset in ticks:
            canvas[y + BAR_HEIGHT : y + BAR_HEIGHT + 3, left + offset] = TEXT_COLOUR
        buf.set_pixels(oiio.ROI(0, width, 0, height, 0, 1, 0, 3), canvas)
        for value, offset in ticks:
            x = left + offset
            label = _tick_label(value)
            align = "left" if x - left < 12 else "right" if right - x < 12 else "center"
            _draw_text(buf, x, y + BAR_HEIGHT + 4 + LABEL_SIZE, label, align=align)
        y += BAR_HEIGHT + 4 + LABEL_SIZE + 4
        for line in (f"{units}; exposure {exposure:+.2f} stops, {tone} tone curve", describe(tone, stops)):
            text, size = _fit(line, width - 2 * PAD, LABEL_SIZE, FONT)
            _draw_text(buf, PAD, y + LABEL_SIZE, text, size)
            y += LABEL_SIZE + 6
    if legend:
        _draw_legend(buf, legend, y, width, legend_rows)
    out = np.asarray(buf.get_pixels(oiio.FLOAT)).reshape(height, width, 3)
    return np.round(np.clip(out, 0.0, 1.0) * 255.0).astype(np.uint8)  # k / 255 rounds back to k: the picture is unchanged


def _label_tiles(buf, x0: int, y0: int, tiles: Tiles) -> None:
    size = int(min(LABEL_SIZE, max(8, tiles.height // 4)))
    for z in range(tiles.count):
        row, column = divmod(z, tiles.columns)
        x = x0 + column * tiles.width + 3
        y = y0 + row * tiles.height + size + 1
        _draw_text(buf, x, y, f"z={z}", size, BOLD_FONT, shadow=1)


def _draw_legend(buf, legend, y: int, width: int, rows: int) -> None:
    oiio = _oiio()
    x = PAD
    for label, colour in legend:
        swatch = np.empty((LABEL_SIZE, 14, 3), np.float32)
        if isinstance(colour, str):  # the hatch
            swatch[:] = hatch(LABEL_SIZE, 14)
        else:
            swatch[:] = np.asarray(colour, np.float32)
        buf.set_pixels(oiio.ROI(x, x + 14, y + 2, y + 2 + LABEL_SIZE, 0, 1, 0, 3), swatch)
        _draw_text(buf, x + 18, y + LABEL_SIZE, label)
        if rows == 1:
            x += 14 + 4 + text_width(label) + 12
        else:
            y += LABEL_SIZE + 6


def hatch(height: int, width: int, period: int = 6) -> np.ndarray:
    """(height, width, 3) float32 diagonal stripes in :data:`EMPTY_COLOURS`."""
    rows, columns = np.indices((height, width))
    stripe = ((rows + columns) % period) < period // 2
    return np.where(stripe[..., None], EMPTY_COLOURS[1], EMPTY_COLOURS[0]).astype(np.float32)
