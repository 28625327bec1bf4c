"""The paint demo's window: imgui-bundle controls and moderngl drawing on the window's
own GL context, mouse and keyboard; a :class:`~flowlight.apps.window.DemoWindow`, which
owns the frame timer, the keys (:data:`~flowlight.apps.paint.session.SHORTCUTS`), Esc,
F11, F12, the shortcut strip, screenshots, the report and the state file.

This module owns :class:`PaintWindow`: the layout (the controls an overlay in folding
sections, folded to its title bar at the top left until Tab opens it over the canvas;
the status line in a strip right of it; the grid scaled to fill the window below them
with square cells, the shortcut strip under it, text scaled with the window:
:mod:`flowlight.apps.paint.layout`), drawing the
painting and its light (``shaders/paint/``: from a light texture the window uploads, or,
when the GL backend runs on the window's own context, straight from the backend's light
textures with nothing read back; each cell's colour once, then the canvas's pixels
from it), turning the mouse and keys into the session's strokes
and shortcuts; its own fields of the ``--report`` lines and the ``--state`` file are
:mod:`flowlight.apps.paint.reporting`. Everything it does to the painting goes
through :class:`~flowlight.apps.paint.session.PaintSession`.
"""

from __future__ import annotations

import sys

import numpy as np

from flowlight.apps.marked import MarkedControls
from flowlight.apps.paint.engines import drawn_from_textures
from flowlight.apps.paint.layout import SECTIONS, canvas_layout, text_scale
from flowlight.apps.paint.model import STARTERS
from flowlight.apps.paint.reporting import WindowReports
from flowlight.apps.paint.script import PaintScriptPlayer
from flowlight.apps.paint.session import BOUNDARIES, KERNEL_CHOICES, PAINT_MODELS, SHORTCUTS, TOOLS, PaintSession, autosave_path
from flowlight.apps.window import DemoWindow
from flowlight.io.images import WALL_COLOUR
from flowlight.io.tone import TONE_CODES

VERTEX, CELLS, BACKEND_CELLS, CANVAS = "paint/display.vert", "paint/cells.frag", "paint/cells_backend.frag", "paint/canvas.frag"
"""The display programs: each cell's colour (once per cell) from the light in a texture the
window uploads, or from the GL backend's own textures; then the canvas, each pixel its
cell's colour with the grid lines (the picture ``paint/display.frag`` draws in one pass,
pixel for pixel, with the tone curve per pixel)."""


class PaintWindow(WindowReports, DemoWindow):
    """The imgui-bundle window: the grid across the window, the controls an overlay (Tab)."""

    name = "paint"
    shortcuts = SHORTCUTS
    player = PaintScriptPlayer
    rate_frames = 120
    display_keys = ("tab",)  # the controls opened or folded: the status line stays
    screen_depth = False  # the canvases are flat: nothing depth tested on the screen

    def __init__(self, session_factory, args, script=()):
        super().__init__(session_factory, args, script)
        self.session: PaintSession | None = None
        self.canvas_rects: list[tuple[float, float, float, float]] = []
        self.path_text = ""
        self.painting_mouse = False
        # what the --state file reports of the input this window has seen
        self.pointer = (0.0, 0.0, False)  # window pixels, and the left button
        self.ctrl_down = False
        self._checksum = (-1, "")
        self.window_size = (0.0, 0.0)
        self.free_rect = (0.0, 0.0, 0.0, 0.0)  # the window less the panel and the shortcut strip
        self.panel_fit: dict = {}  # the control panel's content height against its window's, as drawn
        self.panel_open = False  # the controls: an overlay over the canvas, folded to its title bar (Tab)
        self.panel_width = 0.0
        self.title_height = 0.0  # the folded panel's title bar: the canvases begin below it
        self.status_height = 0.0  # the status line's strip right of it, measured as drawn (0: no status)
        self.status_fit: dict = {}  # the status strip's rectangle and its text's, as drawn (the report's)
        self.widgets: list = []  # [name, x, y, w, h] of each control drawn this frame (the report's panel)
        self.font_px = 0.0
        self.open_sections: list[str] = []
        self.textures: dict = {}  # name -> the texture on the window's context
        self._uploaded: dict[str, object] = {}  # texture name -> what it holds (skip same uploads)
        self._arrays: dict = {}  # program -> its vertex array
        self._cell_targets: dict = {}  # canvas -> the framebuffer of its cell colours
        self.direct_frames = 0  # frames drawn straight from the backend's light textures

    # ------------------------------------------------------------------ the start
    def start(self) -> None:
        """The engine the session's light runs on named (``--backend auto`` chose it:
        :mod:`flowlight.apps.paint.engines`); the autosave claimed as the window opens:
        where another window holds it, this one says so (stderr and the status line)
        and autosaves to a file of its own."""
        self.backend_label = self.session.backend
        note = self.session.claim_autosave()
        if note:
            print(f"flowlight: warning: {note}", file=sys.stderr, flush=True)

    # ------------------------------------------------------------------ GL
    def _program(self, fragment: str, defines: dict):
        """A display program and its vertex array, from the one GL program cache
        (:func:`flowlight.backends.gl.context.program`: built once per context and
        defines; the backend's light textures need one per layout of them)."""
        from flowlight.backends.gl.context import program

        shader = program(self.ctx, VERTEX, fragment, defines)
        vao = self._arrays.get(shader)
        if vao is None:
            vao = self._arrays[shader] = self.ctx.vertex_array(shader, [])
        return shader, vao

    def _texture(self, name, data: np.ndarray, dtype: str, holds=None):
        """Texture ``name`` with ``data`` on it; written only when ``holds`` (what the
        data is, e.g. a painting version) differs from the last write, or is None."""
        h, w, c = data.shape
        tex = self.textures.get(name)
        if tex is None or tex.size != (w, h) or tex.dtype != dtype or tex.components != c:
            if tex is not None:
                tex.release()
            tex = self.ctx.texture((w, h), c, dtype=dtype)
            tex.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
            self.textures[name] = tex
            self._uploaded.pop(name, None)
        if holds is None or self._uploaded.get(name) != holds:
            tex.write(np.ascontiguousarray(data).tobytes())
            self._uploaded[name] = holds
        return tex

    def _light_view(self):
        """The GL backend's light as it is now (``GLBackend.light_view``), when this window
        draws it straight from the backend's textures; else None (the light is read back)."""
        sim = self.session.sim
        if self.args.display == "readback" or sim is None or not drawn_from_textures(sim, self.ctx):
            return None
        return sim.backend.light_view()

    def draw(self, now: float) -> None:
        """Step the light and draw the grid, each a part of the frame
        (:class:`~flowlight.apps.pacing.FrameParts`: ``iterations``, ``display``; with
        ``--timing`` each waits for the GPU)."""
        self.session.advance()
        self.parts.mark("iterations")
        self.draw_canvases()
        self.parts.mark("display")

    def draw_canvases(self) -> None:
        """Draw the live light (and the steady state beside it) into the canvas
        rectangles: each cell's colour once (:meth:`_cell_colours`: straight from the GL
        backend's textures when it shares this context, nothing read back; else from a
        texture of the light read back this frame), then each pixel of the canvas its
        cell's colour with the grid lines."""
        session = self.session
        ctx = self.ctx
        live = self._light_view()
        if live is not None:
            self.direct_frames += 1
            light = None
            exposure = session.exposure()  # from the light sampled with the residual
        else:
            light = session.light()
            exposure = session.exposure(light)
        views = [live if live is not None else light]
        if session.settings.compare:
            steady = session.steady_light()
            views.append(steady if steady is not None else np.zeros(session.painting.shape + (3,), np.float32))
        colours = [self._cell_colours(i, view, exposure) for i, view in enumerate(views[:len(self.canvas_rects)])]
        w, h = self.begin_screen()
        program, vao = self._program(CANVAS, {})
        for (x, y, rw, rh), cells in zip(self.canvas_rects, colours):
            cells.use(0)
            program["cells"] = 0
            program["grid_lines"] = bool(rw / session.painting.shape[1] >= 8)
            ctx.viewport = (int(x), int(h - y - rh), int(rw), int(rh))
            vao.render(mode=ctx.TRIANGLE_STRIP, vertices=4)
        ctx.viewport = (0, 0, w, h)

    def _cell_colours(self, i: int, view, exposure: float):
        """Canvas ``i``'s cell colours (``paint/cells*.frag``: a texel a cell, RGBA32F)
        from ``view``, the light read back (an array) or the GL backend's light view,
        drawn into a framebuffer of the canvas's own; its texture."""
        session, ctx = self.session, self.ctx
        painting = session.painting
        ny, nx = painting.shape
        fbo = self._cell_targets.get(i)
        if fbo is None or fbo.size != (nx, ny):
            if fbo is not None:
                fbo.color_attachments[0].release()
                fbo.release()
            fbo = self._cell_targets[i] = ctx.framebuffer([ctx.texture((nx, ny), 4, dtype="f4")])
        paint_tex = self._texture("painting", painting.pixels, "f1", holds=(painting.version, painting.shape))
        if isinstance(view, np.ndarray):
            program, vao = self._program(CELLS, {})
            holds = None if i == 0 else (session.steady_version, id(view))  # the steady state: once per solve
            self._texture(f"light{i}", view.astype(np.float32, copy=False), "f4", holds=holds).use(0)
            program["light"] = 0
            unit = 1
        else:
            program, vao = self._program(BACKEND_CELLS, view.defines)
            for k, texture in enumerate(view.textures):
                texture.use(location=k)
                program[f"light_{k}"] = k
            unit = len(view.textures)
        paint_tex.use(unit)
        program["painting"] = unit
        program["exposure_scale"] = float(2.0 ** exposure)
        program["tone"] = TONE_CODES[session.settings.tone]
        program["tone_stops"] = float(session.tone_stops)
        program["wall_colour"] = tuple(float(v) for v in WALL_COLOUR)
        fbo.use()
        ctx.viewport = (0, 0, nx, ny)
        vao.render(mode=ctx.TRIANGLE_STRIP, vertices=4)
        return fbo.color_attachments[0]

    def screenshot_record(self):
        """The canvas rectangles a screenshot shows."""
        return [list(r) for r in self.canvas_rects]

    # ------------------------------------------------------------------ layout
    def layout(self, imgui, width: float, height: float) -> float:
        """The text in proportion to the window (set before any window begins: it
        applies to all), the panel as wide as its widest row (a slider and its label),
        an overlay over the canvas folded to its title bar (Tab opens it); the canvases
        in the window less that title bar and the shortcut strip (:meth:`place_canvases`).
        The strip spans the window (the panel's width returned is 0)."""
        style = imgui.get_style()
        self.window_size = (float(width), float(height))
        style.font_scale_main = text_scale(width, height, self.args.font_scale)
        em = style.font_size_base * style.font_scale_main * style.font_scale_dpi
        self.panel_width = float(int(min(max(17.5 * em, 300.0), width * 0.5)))
        self.title_height = float(int(em + 2.0 * style.frame_padding.y + 1.0))
        self.place_canvases(width, height - self.keys_height, max(self.title_height, self.status_height))
        return 0.0

    def place_canvases(self, width: float, height: float, top: float) -> None:
        """The canvas rectangles (window pixels, top-left origin) filling the free area
        below ``top`` and above ``height``, cell aspect kept (:func:`canvas_layout`)."""
        self.free_rect = (0.0, float(top), float(width), float(max(height - top, 1.0)))
        views = 2 if self.session.settings.compare else 1
        self.canvas_rects = canvas_layout(self.free_rect, self.session.painting.shape, views)

    def cell_at(self, mx: float, my: float):
        """Cell position (x, y) under window pixel (mx, my) on the live canvas, or None."""
        if not self.canvas_rects:
            return None
        x, y, w, h = self.canvas_rects[0]
        ny, nx = self.session.painting.shape
        cx, cy = (mx - x) / w * nx, (my - y) / h * ny
        return (cx, cy) if (-2 <= cx <= nx + 2 and -2 <= cy <= ny + 2) else None

    # ------------------------------------------------------------------ gui
    def controls(self, imgui, panel: float, height: float, flags) -> None:
        """The control panel, in folding sections (:data:`SECTIONS`)."""
        session = self.session
        s = session.settings
        style = imgui.get_style()
        imgui.set_next_window_pos((0, 0))
        need = self.panel_fit.get("content_height", 0.0) if self.panel_fit.get("open") else 0.0
        # open, as tall as its content (to the window's foot, over the strip's start, where it needs that)
        imgui.set_next_window_size((self.panel_width, min(need, height) if need else height - self.keys_height))
        imgui.set_next_window_collapsed(not self.panel_open, imgui.Cond_.always)
        # an overlay over the canvas, folded to its title bar (its arrow, a double click or Tab opens it)
        expanded, _ = imgui.begin("controls (Tab)###controls", None, flags & ~int(imgui.WindowFlags_.no_collapse))
        self.panel_open = not imgui.is_window_collapsed()
        self.font_px = float(imgui.get_font_size())
        self.widgets = []
        ui = MarkedControls(imgui, self.widgets)
        if not expanded:
            self.panel_fit = {"open": False, "rect": self._window_rect(imgui), "widgets": [], "width": self.panel_width,
                              "content_height": 0.0, "window_height": float(imgui.get_window_height()),
                              "scroll_max_y": float(imgui.get_scroll_max_y()), "open_sections": []}
            imgui.end()
            self.status_line(imgui, flags)
            return
        imgui.push_item_width(self.panel_width * 0.5)  # room for the labels at a large font
        fps, ms = self.rate()
        iters = session.sim.iterations if session.sim is not None else 0
        engine = session.engine
        auto = engine is not None and engine.asked == "auto"
        ui.text_wrapped(f"{session.painting.shape[1]}x{session.painting.shape[0]} cells, model {s.model} (P), "
                        f"{session.backend}{' (auto)' if auto else ''}")
        if engine is not None and imgui.is_item_hovered():
            imgui.set_tooltip(engine.line)  # the trial's times (the status line at the start says them too)
        ui.text(f"iteration {iters}   {ms:.0f} ms ({fps:.0f} fps)")
        if imgui.is_item_hovered():
            imgui.set_tooltip("the iterations of the simulation now running: K, B, P and R start the count again")
        if session.message:
            ui.text_colored((1.0, 0.45, 0.35, 1.0), session.message)
        if session.residuals:
            values = np.array(session.residuals, np.float32)
            ui.plot_lines("##residual", values, overlay_text=f"log10 residual {values[-1]:.2f}",
                             scale_min=-8.0, scale_max=0.0, graph_size=(-1.0, 2.0 * self.font_px))
        self.open_sections = []

        def section(index: int) -> bool:
            name, default_open = SECTIONS[index]
            shown = ui.collapsing_header(name, imgui.TreeNodeFlags_.default_open if default_open else 0)
            if shown:
                self.open_sections.append(name)
            return shown

        if section(0):
            for tool in TOOLS:
                if ui.radio_button(tool, s.tool == tool):
                    s.tool = tool
                imgui.same_line()
            imgui.new_line()
            _, s.brush = ui.slider_float("brush", s.brush, 0.5, 32.0, "%.1f cells")
            _, s.occlusion = ui.slider_float("occlusion", s.occlusion, 0.0, 1.0, "%.2f")
            changed, colour = ui.color_edit3("light colour", list(s.light_colour))
            if changed:
                s.light_colour = tuple(colour)
            changed, intensity = ui.slider_float("intensity", session.painting.intensity, 0.1, 10000.0, "%.1f",
                                                    imgui.SliderFlags_.logarithmic)
            if changed:
                session.painting.intensity = intensity
                session.painting.version += 1
            if ui.button("undo"):
                session.press("ctrl+z")
            imgui.same_line()
            if ui.button("redo"):
                session.press("ctrl+y")
        if section(1):
            _, s.iterations_per_frame = ui.slider_int("iterations/frame", s.iterations_per_frame, 1, 512)
            ui.text("kernel")
            for k in KERNEL_CHOICES:
                imgui.same_line()
                if ui.radio_button(f"{k}##kernel", s.kernel == k) and s.kernel != k:
                    s.kernel = k
                    session.changed("kernel")
            for i, m in enumerate(PAINT_MODELS):  # the model beside the kernels (P)
                imgui.same_line(0.0, 2.0 * self.font_px if i == 0 else -1.0)
                if ui.radio_button(f"{m}##model", s.model == m) and s.model != m:
                    session.press("p")
            changed, sw = ui.slider_float("self_weight", s.self_weight, 0.0, 0.95, "%.2f")
            if imgui.is_item_deactivated_after_edit() or (changed and not imgui.is_item_active()):
                s.self_weight = sw
                session.rebuild()
            elif changed:
                s.self_weight = sw
            for b in BOUNDARIES:
                if ui.radio_button(b, s.boundary == b) and s.boundary != b:
                    s.boundary = b
                    session.changed("boundary")
                imgui.same_line()
            imgui.new_line()
            _, s.auto_exposure = ui.checkbox("auto exposure", s.auto_exposure)
            imgui.same_line()
            imgui.set_next_item_width(-1.0)  # the rest of the line, not past the panel's edge
            _, s.exposure = ui.slider_float("##exposure", s.exposure, -12.0, 8.0, f"exposure %.1f, {s.tone} (T)")
            if ui.button("run" if s.paused else "pause"):
                session.press("space")
            for label, key in (("step", "n"), ("reset", "r"), ("steady" if not s.compare else "hide steady", "c")):
                imgui.same_line()
                if ui.button(label):
                    session.press(key)
        if section(2):
            for i, name in enumerate(STARTERS):
                if ui.button(name):
                    session.press(str(i + 1))
                imgui.same_line()
            imgui.new_line()
            _, self.path_text = ui.input_text("image", self.path_text)
            if ui.button("load image") and self.path_text:
                session.load(self.path_text)
            imgui.same_line()
            if ui.button("save"):
                session.save(self.path_text or None)
            imgui.same_line()
            if ui.button("screenshot"):
                self.press("f12")
            ui.text_wrapped(f"autosave: {session.autosaves.path or autosave_path()}")
        imgui.pop_item_width()
        # what the panel needs against what it has (the report's "panel"): the content's
        # bottom (the cursor sits one item spacing below the last item) plus the padding
        self.panel_fit = {
            "content_height": float(imgui.get_cursor_pos_y() - style.item_spacing.y + style.window_padding.y),
            "window_height": float(imgui.get_window_height()),
            "scroll_max_y": float(imgui.get_scroll_max_y()),
            "width": self.panel_width,
            "open_sections": list(self.open_sections),
            "open": True,
            "rect": self._window_rect(imgui),
            "widgets": list(self.widgets),
        }
        imgui.end()
        self.status_line(imgui, flags)

    def status_line(self, imgui, flags) -> None:
        """The status line, wrapped, in a strip along the window's top right of the
        panel's title bar, always shown (the panel folded or open); the canvases begin
        under it (:attr:`status_height`, measured for the next frame's layout)."""
        status = self.session.status
        if not status:
            self.status_height, self.status_fit = 0.0, {}
            return
        width = self.window_size[0]
        style = imgui.get_style()
        imgui.set_next_window_pos((self.panel_width, 0))
        imgui.set_next_window_size((max(width - self.panel_width, 1.0), max(self.status_height, self.title_height)))
        imgui.begin("status", None, flags | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_scrollbar)
        imgui.text_wrapped(status)
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.status_height = float(max(imgui.get_cursor_pos_y() - style.item_spacing.y + style.window_padding.y,
                                       style.window_min_size.y))  # imgui keeps a window at least that tall
        self.status_fit = {"rect": self._window_rect(imgui), "text": [float(lo.x), float(lo.y), float(hi.x - lo.x), float(hi.y - lo.y)]}
        imgui.end()

    @staticmethod
    def _window_rect(imgui) -> list[float]:
        """The current imgui window's rectangle (x, y, width, height), window pixels."""
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        return [float(pos.x), float(pos.y), float(size.x), float(size.y)]

    def window_key(self, name: str) -> bool:
        """Tab: the control panel opened over the canvas, or folded to its title bar."""
        if name != "tab":
            return False
        self.panel_open = not self.panel_open
        return True

    def overlay(self, imgui) -> None:
        """The canvases' names, when the steady state is shown beside the live light."""
        if self.session.settings.compare and len(self.canvas_rects) > 1:
            draw = imgui.get_foreground_draw_list()
            for rect, label in zip(self.canvas_rects, ("live", "steady state")):
                draw.add_text((rect[0] + 6, rect[1] + 4), 0xFFFFFFFF, label)

    # ------------------------------------------------------------------ input
    def keyboard(self, imgui, io) -> None:
        """The shortcuts (the base's), Ctrl's state kept for ``--state``."""
        self.ctrl_down = bool(io.key_ctrl)
        super().keyboard(imgui, io)

    def mouse(self, imgui, io) -> None:
        down = imgui.is_mouse_down(imgui.MouseButton_.left)
        self.pointer = (float(io.mouse_pos.x), float(io.mouse_pos.y), bool(down))
        if down and (self.painting_mouse or not io.want_capture_mouse):
            cell = self.cell_at(io.mouse_pos.x, io.mouse_pos.y)
            if cell is not None:
                if not self.painting_mouse:  # a stroke begins: the status line of what came before clears
                    self.session.status = ""
                self.painting_mouse = True
                self.session.stroke_to(*cell)
        elif self.painting_mouse:
            self.painting_mouse = False
            self.session.end_stroke()

    # ------------------------------------------------------------------ ending
    def session_failures(self) -> list[str]:
        """The saves and autosaves that failed (a script's, Ctrl+S, the button, a stroke's)."""
        failed, self.session.failed_writes = self.session.failed_writes, []
        return failed

    def save_on_exit(self) -> None:
        """The open stroke closed and the painting autosaved; a failure said as every
        failed write is (:meth:`~flowlight.apps.window.DemoWindow.write_failed`)."""
        self.session.end_stroke()
        self.session.autosave()
        for message in self.session_failures():
            self.write_failed(message)

    def release(self) -> None:
        if self.session is not None:
            self.session.release()
