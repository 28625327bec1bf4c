"""How flowlight's objects show themselves in a notebook: IPython's rich display protocol
once, for :class:`~flowlight.model.scene.Scene`, :class:`~flowlight.solve.Simulation`
and :class:`~flowlight.model.volume.LightVolume`.

An object that mixes in :class:`ShowsItself` gives two things: ``summary()``, one line
that names what matters (its grid, and for a simulation the model, the engine and the
iterations), and ``picture()``, a :class:`Picture` of it (a light field or a volume with
its walls), made only when a notebook asks. From them the mixin makes the text form
(``__repr__``, ``_repr_pretty_``), the PNG (``_repr_png_``) and an HTML figure with the
PNG inside and the summary as its caption (``_repr_html_``); ``_repr_mimebundle_`` makes
all three from one drawing.

This layer cannot draw: the tone map, the colour bar and the PNG are
:mod:`flowlight.io`'s, a layer above. The drawer is handed down instead
(:func:`register_drawer`, which ``flowlight/__init__.py`` calls with
:func:`flowlight.io.notebook.draw_picture`); with none registered an object shows as its
summary alone.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from typing import Callable

import numpy as np

from flowlight.model.errors import FlowlightError

PNG, HTML, TEXT = "image/png", "text/html", "text/plain"


@dataclass(frozen=True, eq=False)
class Picture:
    """What to draw: ``values`` (grid + (C,), HDR, tone-mapped by the drawer; a 3D grid
    as the atlas), the ``transmittance`` (grid) and ``emission`` (grid + (C,)) that draw
    the walls (None: none), and the ``title`` above it."""

    values: np.ndarray
    transmittance: np.ndarray | None
    emission: np.ndarray | None
    title: str


Drawer = Callable[[Picture], bytes]
"""A picture to the bytes of a PNG."""

_drawers: list[Drawer] = []


def register_drawer(drawer: Drawer | None) -> None:
    """Make ``drawer`` the one that draws every object's picture (None: none, the
    summary alone)."""
    _drawers[:] = [] if drawer is None else [drawer]


def drawer() -> Drawer | None:
    """The registered drawer, or None."""
    return _drawers[0] if _drawers else None


def grid_text(shape) -> str:
    """``"2D, 128x64 cells (x by y)"``: the dimension and the grid, x first, as the
    pictures' titles give it."""
    axes = " by ".join("xyz"[: len(shape)])
    return f"{len(shape)}D, {'x'.join(str(n) for n in tuple(shape)[::-1])} cells ({axes})"


def count_text(count: int, noun: str) -> str:
    """``"1 channel"``, ``"3 channels"``."""
    return f"{count} {noun}{'' if count == 1 else 's'}"


def rule_text(config) -> str:
    """``"kernel 4, boundary dark, float32"``: a simulation's config (the flow's or the
    lpv's) in a few words."""
    boundary = config.boundary if isinstance(config.boundary, str) else "sky " + ", ".join(f"{v:g}" for v in config.boundary)
    return f"kernel {config.kernel}, boundary {boundary}, {config.precision}"


def figure_html(summary: str, png: bytes | None, reason: str = "") -> str:
    """An HTML figure: the PNG inline (a data URL), the summary as its caption; without
    a PNG, the summary and ``reason``."""
    caption = f"<figcaption><code>{html.escape(summary)}</code></figcaption>"
    if png is None:
        said = f" ({html.escape(reason)})" if reason else ""
        return f'<figure style="margin: 0">{caption}<p>no picture{said}</p></figure>'
    data = base64.b64encode(png).decode("ascii")
    image = f'<img src="data:image/png;base64,{data}" alt="{html.escape(summary)}"/>'
    return f'<figure style="margin: 0">{image}{caption}</figure>'


class ShowsItself:
    """The rich display protocol from ``summary()`` and ``picture()`` (see the module)."""

    def summary(self) -> str:
        """One line that names what matters (each class that mixes this in says what)."""
        raise NotImplementedError

    def picture(self) -> Picture:
        """What to draw; a FlowlightError where there is nothing to draw (its reason shown)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, printer, cycle: bool) -> None:
        printer.text(self.summary())

    def _drawn(self) -> tuple[bytes | None, str]:
        """(the PNG, or None and why not): drawn now, by the registered drawer."""
        draw = drawer()
        if draw is None:
            return None, "no drawer registered"
        try:
            picture = self.picture()
        except FlowlightError as exc:  # the light overflowed: the summary still shows
            return None, str(exc)
        return draw(picture), ""

    def _repr_png_(self) -> bytes | None:
        return self._drawn()[0]

    def _repr_html_(self) -> str:
        return figure_html(self.summary(), *self._drawn())

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        """The text, the PNG and the HTML figure, drawn once (what IPython asks for)."""
        wanted = {m for m in (TEXT, PNG, HTML) if (not include or m in include) and not (exclude and m in exclude)}
        summary = self.summary()
        bundle = {TEXT: summary}
        if wanted & {PNG, HTML}:
            png, reason = self._drawn()
            if png is not None:
                bundle[PNG] = png
            bundle[HTML] = figure_html(summary, png, reason)
        return {m: v for m, v in bundle.items() if m in wanted}
