"""Where the paint demo's parts go in its window, and how large its text is: pure
arithmetic on window pixels, no imgui or GL (so it is tested without a window).
"""

from __future__ import annotations


REFERENCE_SIZE = (1280, 800)
"""The window size at which ``--font-scale`` is the text scale (1.6: readable from the
back of a classroom); text grows and shrinks with the window from there."""
GAP = 12.0
"""Pixels between and around the canvases."""
SECTIONS = (("paint", True), ("light flow", True), ("scenes and files", False))
"""The control panel's folding sections and whether each starts open: the open ones fit
a 1280 x 800 window at the default font scale without scrolling."""


def text_scale(width: float, height: float, font_scale: float) -> float:
    """imgui's main font scale for a window of ``width`` x ``height`` pixels:
    ``font_scale`` at :data:`REFERENCE_SIZE`, in proportion to the window's smaller
    ratio to it (so a 1920 x 1080 projector gets 1.35 times the text of 1280 x 800),
    within 0.6 and 3 times."""
    factor = min(width / REFERENCE_SIZE[0], height / REFERENCE_SIZE[1])
    return font_scale * min(3.0, max(0.6, factor))


def canvas_layout(free, shape, views: int, gap: float = GAP) -> list[tuple[int, int, int, int]]:
    """The canvas rectangles ``(x, y, width, height)`` in whole window pixels (top-left
    origin) of ``views`` views of a grid of ``shape = (ny, nx)`` cells in the free area
    ``free = (x, y, width, height)``: square cells as large as fit, the views side by
    side or stacked, whichever gives larger cells, the block centred."""
    x0, y0, fw, fh = free
    ny, nx = shape
    best = None
    for columns in range(1, views + 1):
        rows = -(-views // columns)
        scale = min((fw - gap * (columns + 1)) / columns / nx, (fh - gap * (rows + 1)) / rows / ny)
        if best is None or scale > best[0]:
            best = (max(scale, 0.1), columns, rows)
    scale, columns, rows = best
    cw, ch = int(nx * scale), int(ny * scale)
    left = x0 + (fw - (columns * cw + (columns - 1) * gap)) / 2
    top = y0 + (fh - (rows * ch + (rows - 1) * gap)) / 2
    return [(int(round(left + (i % columns) * (cw + gap))), int(round(top + (i // columns) * (ch + gap))), cw, ch)
            for i in range(views)]
