"""Where a window's controls lie: imgui with every control it draws recorded with its
rectangle, and every window it begins with its own, so that a window's report says
where each part of its layout went (the tests check each control lies inside its panel,
no two overlap and no panel scrolls: issue 25, "Windows that fit"); and what imgui drew
in a frame (:func:`drawn_ui`, the report's ``imgui``).

May import nothing of flowlight's; imgui-bundle's module is handed in.
"""

from __future__ import annotations

from typing import Callable

MARKED = frozenset("text text_colored text_wrapped plot_lines collapsing_header radio_button slider_float slider_int "
                   "color_edit3 button small_button checkbox input_text selectable begin_combo image dummy".split())
"""The imgui calls that draw a control (the item whose rectangle imgui keeps last)."""


def window_rect(imgui) -> list[float]:
    """The current imgui window's rectangle (x, y, width, height), window pixels from the top left."""
    pos, size = imgui.get_window_pos(), imgui.get_window_size()
    return [float(pos.x), float(pos.y), float(size.x), float(size.y)]


class MarkedControls:
    """imgui, with each control it draws (:data:`MARKED`) recorded with its rectangle
    (label included) as ``[name, x, y, width, height]`` (window pixels, top left
    origin) in ``widgets``. Given ``windows`` (a dict), each window begun and ended
    through it is recorded there too, by its name (its ``###`` id where it has one,
    else its title less any ``##`` id):
    ``rect`` (its rectangle), ``scroll_max_y`` (how far it scrolls: 0 when its content
    fits), ``content_height`` (its content's bottom plus the padding, window pixels)
    and ``widgets`` (the controls drawn in it). What an open combo box lists is not
    recorded, nor the box while it is open (its popup lies over the panels then).
    Everything else is imgui's own."""

    def __init__(self, imgui, widgets: list | None = None, windows: dict | None = None):
        self._imgui = imgui
        self._widgets = [] if widgets is None else widgets
        self._windows = windows
        self._open: list[tuple[str, list]] = []  # the windows begun and not ended: (name, their controls)
        self._popups = 0  # combo boxes open: what they list is not recorded

    def __getattr__(self, name):
        attr = getattr(self._imgui, name)
        if name in MARKED:
            return self._marked(name, attr)
        if self._windows is not None and name in ("begin", "end"):
            return self._begin(attr) if name == "begin" else self._end(attr)
        if name == "end_combo":
            self._popups -= 1
        return attr

    def _marked(self, name: str, attr) -> Callable:
        def marked(*args, **kwargs):
            result = attr(*args, **kwargs)
            if self._popups:
                return result
            if name == "begin_combo" and result:  # open: imgui's last item is its popup's now
                self._popups += 1
                return result
            lo, hi = self._imgui.get_item_rect_min(), self._imgui.get_item_rect_max()
            label = str(args[1] if name == "text_colored" else args[0]) if args and name not in ("image", "dummy") else name
            (self._open[-1][1] if self._open else self._widgets).append(
                [label, float(lo.x), float(lo.y), float(hi.x - lo.x), float(hi.y - lo.y)])
            return result

        return marked

    def _begin(self, attr) -> Callable:
        def begin(name, *args, **kwargs):
            result = attr(name, *args, **kwargs)
            name = str(name)
            self._open.append((name.split("###")[1] if "###" in name else name.split("##")[0], []))
            return result

        return begin

    def _end(self, attr) -> Callable:
        def end():
            imgui = self._imgui
            name, widgets = self._open.pop()
            style = imgui.get_style()
            self._windows[name] = {
                "rect": window_rect(imgui),
                "scroll_max_y": float(imgui.get_scroll_max_y()),
                "content_height": float(imgui.get_cursor_pos_y() - style.item_spacing.y + style.window_padding.y),
                "widgets": widgets,
            }
            return attr()

        return end


def drawn_ui(imgui) -> dict:
    """What imgui drew this frame (its draw data, after its render): draw lists, draw
    commands (a draw call each, on imgui's OpenGL renderer), vertices and indices, and
    its font texture's size in pixels."""
    data = imgui.get_draw_data()
    lists = [data.cmd_lists[i] for i in range(data.cmd_lists_count)]
    texture = imgui.get_io().fonts.tex_data
    return {"draw_lists": len(lists), "commands": sum(dl.cmd_buffer.size() for dl in lists), "vertices": int(data.total_vtx_count),
            "indices": int(data.total_idx_count), "font_texture": [int(texture.width), int(texture.height)]}


__all__ = ["MARKED", "MarkedControls", "drawn_ui", "window_rect"]
