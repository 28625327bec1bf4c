"""The paint demo's window: imgui-bundle controls and moderngl drawing on the window's
own GL context, mouse and keyboard.

This module owns :class:`PaintWindow`: the layout (controls on the left in folding
sections, the grid scaled to fill the rest with square cells, the shortcut strip under
it, text scaled with the window: :mod:`flowlight.apps.paint.layout`), drawing the
painting and its light (``shaders/paint/``: from a light texture the window uploads, or,
when the GL backend runs on the window's own context, straight from the backend's light
textures with nothing read back), turning the mouse and keys into the session's strokes
and shortcuts, screenshots, full screen; what the window reports about itself
(``--report`` lines and the ``--state`` file) is :mod:`flowlight.apps.paint.reporting`. Everything it does to the painting goes
through :class:`~flowlight.apps.paint.session.PaintSession`.
"""

from __future__ import annotations

import collections
import json
import sys
import time
from pathlib import Path

import numpy as np

from flowlight import resources
from flowlight.apps.paint.script import PaintScriptPlayer, load_script
from flowlight.apps.paint.layout import SECTIONS, canvas_layout, text_scale
from flowlight.apps.paint.model import STARTERS
from flowlight.apps.paint.reporting import WindowReports
from flowlight.apps.paint.session import BOUNDARIES, SHORTCUTS, TOOLS, PaintSession, autosave_path
from flowlight.backends import get_backend
from flowlight.io.images import WALL_COLOUR, write_image
from flowlight.model.errors import FlowlightError


def _gl_backend_available() -> bool:
    try:
        get_backend("gl")
        return True
    except FlowlightError:
        return False


class PaintWindow(WindowReports):
    """The imgui-bundle window: controls on the left, the grid scaled to the rest."""

    def __init__(self, session_factory, args):
        self.session_factory = session_factory
        self.args = args
        self.session: PaintSession | None = None
        self.ctx = None
        self.script = PaintScriptPlayer(load_script(args.script) if args.script else [])
        self.frame = 0
        self.frame_times: collections.deque = collections.deque(maxlen=120)
        self.all_frame_times: list[float] = []
        self._last = None
        self.canvas_rects: list[tuple[float, float, float, float]] = []
        self.pending_screenshot: Path | None = None
        self.quit = False
        self.fullscreen = False
        self._saved_geometry = None
        self.path_text = ""
        self.painting_mouse = False
        self.keys_height = 0.0  # the shortcut strip's height, measured as it is drawn
        self.screenshots: dict[str, list] = {}  # path -> the canvas rectangles it shows
        # what the --state file reports of the input this window has seen
        self.pointer = (0.0, 0.0, False)  # window pixels, and the left button
        self.ctrl_down = False
        self.keys_pressed = 0
        self.last_key = ""
        self._checksum = (-1, "")
        self.free_rect = (0.0, 0.0, 0.0, 0.0)  # the window less the panel and the shortcut strip
        self.panel_fit: dict = {}  # the control panel's content height against its window's, as drawn
        self.font_px = 0.0
        self.open_sections: list[str] = []
        # the demo's own timer, per part of a frame (ms): the iterations (advance), the
        # canvases (display), the frame; with --timing each part waits for the GPU
        self.part_times: dict[str, list] = {"iterations": [], "display": []}
        self._uploaded: dict[str, object] = {}  # texture name -> what it holds (skip same uploads)
        self._backend_programs: dict = {}  # display programs by the backend's light defines
        self.direct_frames = 0  # frames drawn straight from the backend's light textures

    # ------------------------------------------------------------------ GL
    def post_init(self) -> None:
        import moderngl

        from flowlight.backends.gl.context import glsl_prelude

        self.ctx = moderngl.create_context()
        self.glsl_version = glsl_prelude(self.ctx.version_code)
        self.program = resources.glsl_program(self.ctx, "paint/display.vert", "paint/display.frag", version=self.glsl_version)
        self.vao = self.ctx.vertex_array(self.program, [])
        self.textures = {}
        backend, options = self.args.backend, None
        if backend == "auto":
            backend = "gl" if _gl_backend_available() else "numpy"
        if backend == "gl":
            from flowlight.backends.gl import GLOptions

            def options():
                return GLOptions(context=self.ctx)

        self.backend_label = backend
        self.session = self.session_factory(backend, options)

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
        if self.args.display == "readback" or sim is None or not hasattr(sim.backend, "light_view"):
            return None
        if getattr(sim.backend, "ctx", None) is not self.ctx:
            return None
        return sim.backend.light_view()

    def _backend_program(self, view):
        """The display program that reads the backend's light textures (built once per
        layout of them: a new kernel or grid size may need another)."""
        key = tuple(sorted(view.defines.items()))
        program = self._backend_programs.get(key)
        if program is None:
            program = resources.glsl_program(self.ctx, "paint/display.vert", "paint/display_backend.frag",
                                             version=self.glsl_version, defines=view.defines)
            self._backend_programs[key] = (program, self.ctx.vertex_array(program, []))
        return self._backend_programs[key]

    def _sync(self) -> None:
        """With ``--timing``: wait until the GPU has done what was asked so far, so that
        the part just timed holds its GPU work (the frame is a little slower so)."""
        if self.args.timing:
            self.ctx.finish()

    def background(self) -> None:
        """Step the light and draw the grid (behind the imgui controls)."""
        session = self.session
        now = time.perf_counter()
        if self._last is not None:
            dt = now - self._last
            self.frame_times.append(dt)
            self.all_frame_times.append(dt)
        self._last = now
        session.advance()
        self._sync()
        start = time.perf_counter()
        self.part_times["iterations"].append(start - now)
        self.draw_canvases()
        self._sync()
        self.part_times["display"].append(time.perf_counter() - start)

    def draw_canvases(self) -> None:
        """Draw the live light (and the steady state beside it) into the canvas
        rectangles: straight from the GL backend's textures when it shares this context
        (nothing read back), else from a texture of the light read back this frame."""
        session = self.session
        ctx = self.ctx
        ctx.screen.use()  # a GL backend may have left its own framebuffer bound
        w, h = ctx.screen.size
        ctx.viewport = (0, 0, w, h)
        ctx.clear(0.08, 0.08, 0.1)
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
        painting = session.painting
        paint_tex = self._texture("painting", painting.pixels, "f1", holds=(painting.version, painting.shape))
        for i, (rect, view) in enumerate(zip(self.canvas_rects, views)):
            x, y, rw, rh = rect
            if isinstance(view, np.ndarray):
                program, vao = self.program, self.vao
                holds = None if i == 0 else (session.steady_version, id(view))  # the steady state: once per solve
                self._texture(f"light{i}", view.astype(np.float32, copy=False), "f4", holds=holds).use(0)
                program["light"] = 0
                unit = 1
            else:
                program, vao = self._backend_program(view)
                for k, texture in enumerate(view.textures):
                    texture.use(location=k)
                    program[f"light_{k}"] = k
                unit = len(view.textures)
            paint_tex.use(unit)
            program["painting"] = unit
            program["exposure_scale"] = float(2.0 ** exposure)
            program["wall_colour"] = tuple(float(v) for v in WALL_COLOUR)
            program["grid_lines"] = bool(rw / painting.shape[1] >= 8)
            ctx.viewport = (int(x), int(h - y - rh), int(rw), int(rh))
            vao.render(mode=ctx.TRIANGLE_STRIP, vertices=4)
        ctx.viewport = (0, 0, w, h)

    def before_swap(self) -> None:
        if self.pending_screenshot is not None:
            path, self.pending_screenshot = self.pending_screenshot, None
            self.write_screenshot(path)

    def write_screenshot(self, path) -> None:
        w, h = self.ctx.screen.size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        pixels = np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]
        try:
            write_image(Path(path), pixels)
            self.screenshots[str(path)] = [list(r) for r in self.canvas_rects]
            self.session.status = f"screenshot {path}"
        except (OSError, FlowlightError) as exc:
            self.session.status = f"screenshot failed: {exc}"

    # ------------------------------------------------------------------ layout
    def layout(self, width: float, height: float, panel: float) -> None:
        """The canvas rectangles (window pixels, top-left origin) filling the free area
        right of the panel and above ``height``, cell aspect kept (:func:`canvas_layout`)."""
        self.free_rect = (float(panel), 0.0, float(width - panel), float(max(height, 1.0)))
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
    def gui(self) -> None:
        from imgui_bundle import imgui

        session = self.session
        s = session.settings
        io = imgui.get_io()
        style = imgui.get_style()
        width, height = io.display_size.x, io.display_size.y
        # text in proportion to the window (set before any window begins: it applies to all)
        style.font_scale_main = text_scale(width, height, self.args.font_scale)
        em = style.font_size_base * style.font_scale_main * style.font_scale_dpi
        panel = float(int(min(max(17.5 * em, 300.0), width * 0.5)))  # the widest row: a slider and its label
        self.layout(width, height - self.keys_height, panel)
        self.script.step(session, self)
        self.keyboard(imgui, io)
        self.mouse(imgui, io)

        imgui.set_next_window_pos((0, 0))
        imgui.set_next_window_size((panel, height))
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
        # no title bar: the window's own title says "flowlight paint", and the line is worth more to the controls
        imgui.begin("flowlight paint", None, flags | imgui.WindowFlags_.no_title_bar)
        self.font_px = float(imgui.get_font_size())
        imgui.push_item_width(panel * 0.5)  # room for the labels at a large font
        fps = len(self.frame_times) / sum(self.frame_times) if self.frame_times and sum(self.frame_times) > 0 else 0.0
        ms = 1e3 / fps if fps else 0.0
        iters = session.sim.iterations if session.sim is not None else 0
        imgui.text(f"{session.painting.shape[1]}x{session.painting.shape[0]} cells, backend {self.backend_label}")
        imgui.text(f"iteration {iters}   {ms:.0f} ms ({fps:.0f} fps)")
        if session.message:
            imgui.text_colored((1.0, 0.45, 0.35, 1.0), session.message)
        if session.residuals:
            values = np.array(session.residuals, np.float32)
            imgui.plot_lines("##residual", values, overlay_text=f"log10 residual {values[-1]:.2f}",
                             scale_min=-8.0, scale_max=0.0, graph_size=(-1.0, 2.5 * self.font_px))
        self.open_sections = []

        def section(index: int) -> bool:
            name, default_open = SECTIONS[index]
            shown = imgui.collapsing_header(name, imgui.TreeNodeFlags_.default_open if default_open else 0)
            if shown:
                self.open_sections.append(name)
            return shown

        if section(0):
            for tool in TOOLS:
                if imgui.radio_button(tool, s.tool == tool):
                    s.tool = tool
                imgui.same_line()
            imgui.new_line()
            _, s.brush = imgui.slider_float("brush", s.brush, 0.5, 32.0, "%.1f cells")
            _, s.occlusion = imgui.slider_float("occlusion", s.occlusion, 0.0, 1.0, "%.2f")
            changed, colour = imgui.color_edit3("light colour", list(s.light_colour))
            if changed:
                s.light_colour = tuple(colour)
            changed, intensity = imgui.slider_float("intensity", session.painting.intensity, 0.1, 10000.0, "%.1f",
                                                    imgui.SliderFlags_.logarithmic)
            if changed:
                session.painting.intensity = intensity
                session.painting.version += 1
            if imgui.button("undo"):
                session.press("ctrl+z")
            imgui.same_line()
            if imgui.button("redo"):
                session.press("ctrl+y")
        if section(1):
            _, s.iterations_per_frame = imgui.slider_int("iterations/frame", s.iterations_per_frame, 1, 512)
            for k in (4, 8):
                if imgui.radio_button(f"kernel {k}", s.kernel == k) and s.kernel != k:
                    s.kernel = k
                    session.rebuild()
                imgui.same_line()
            imgui.new_line()
            changed, sw = imgui.slider_float("self_weight", s.self_weight, 0.0, 0.95, "%.2f")
            if imgui.is_item_deactivated_after_edit() or (changed and not imgui.is_item_active()):
                s.self_weight = sw
                session.rebuild()
            elif changed:
                s.self_weight = sw
            for b in BOUNDARIES:
                if imgui.radio_button(b, s.boundary == b) and s.boundary != b:
                    s.boundary = b
                    session.rebuild()
                imgui.same_line()
            imgui.new_line()
            _, s.auto_exposure = imgui.checkbox("auto exposure", s.auto_exposure)
            imgui.same_line()
            imgui.set_next_item_width(-1.0)  # the rest of the line, not past the panel's edge
            _, s.exposure = imgui.slider_float("##exposure", s.exposure, -12.0, 8.0, "exposure %.1f")
            if imgui.button("run" if s.paused else "pause"):
                session.press("space")
            for label, key in (("step", "n"), ("reset", "r"), ("steady" if not s.compare else "hide steady", "c")):
                imgui.same_line()
                if imgui.button(label):
                    session.press(key)
        if section(2):
            for i, name in enumerate(STARTERS):
                if imgui.button(name):
                    session.press(str(i + 1))
                imgui.same_line()
            imgui.new_line()
            _, self.path_text = imgui.input_text("image", self.path_text)
            if imgui.button("load image") and self.path_text:
                session.load(self.path_text)
            imgui.same_line()
            if imgui.button("save"):
                session.save(self.path_text or None)
            imgui.same_line()
            if imgui.button("screenshot"):
                self.request_screenshot(Path(f"paint-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png"))
            imgui.text_wrapped(f"autosave: {autosave_path()}")
        if session.status:
            imgui.separator()
            imgui.text_wrapped(session.status)
        imgui.pop_item_width()
        # what the panel needs against what it has (the report's "panel"): the content's
        # bottom (the cursor sits one item spacing below the last item) plus the padding
        self.panel_fit = {
            "content_height": float(imgui.get_cursor_pos_y() - style.item_spacing.y + style.window_padding.y),
            "window_height": float(imgui.get_window_height()),
            "scroll_max_y": float(imgui.get_scroll_max_y()),
            "width": panel,
            "open_sections": list(self.open_sections),
        }
        imgui.end()

        # every shortcut, always on screen, in a strip under the grid
        imgui.set_next_window_pos((panel, height - self.keys_height))
        imgui.set_next_window_size((width - panel, self.keys_height))
        imgui.begin("shortcuts", None, flags | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_scrollbar)
        # as many columns as fit the strip's width at this font, so it stays few rows high
        # (each column pair as wide as its own widest key and text, as the table sizes it)
        keys = [(imgui.calc_text_size(k).x, imgui.calc_text_size(t).x) for k, t in SHORTCUTS]
        avail, pad = width - panel - 2 * style.window_padding.x, style.cell_padding.x
        columns = 1
        for c in range(2, 7):
            rows = -(-len(keys) // c)
            groups = [keys[i:i + rows] for i in range(0, len(keys), rows)]
            if sum(max(k for k, _ in g) + max(t for _, t in g) + 4 * pad for g in groups) <= avail:
                columns = c
        if imgui.begin_table("keys", 2 * columns, imgui.TableFlags_.sizing_fixed_fit):
            rows = -(-len(SHORTCUTS) // columns)
            for r in range(rows):
                imgui.table_next_row()
                for c in range(columns):
                    i = c * rows + r
                    imgui.table_next_column()
                    if i < len(SHORTCUTS):
                        imgui.text_colored((1.0, 0.85, 0.4, 1.0), SHORTCUTS[i][0])
                    imgui.table_next_column()
                    if i < len(SHORTCUTS):
                        imgui.text(SHORTCUTS[i][1])
            imgui.end_table()
        self.keys_height = imgui.get_cursor_pos_y() + imgui.get_style().window_padding.y
        imgui.end()

        if s.compare and len(self.canvas_rects) > 1:
            draw = imgui.get_foreground_draw_list()
            for rect, label in zip(self.canvas_rects, ("live", "steady state")):
                draw.add_text((rect[0] + 6, rect[1] + 4), 0xFFFFFFFF, label)
        self.frame += 1
        if self.frame == 3 and self.args.report:  # the layout has settled (the shortcut strip is measured)
            print(json.dumps(self.report("ready")), flush=True)
        if self.args.state:
            self.write_state(Path(self.args.state))
        if not self.script.busy():
            if (self.args.frames and self.frame >= self.args.frames) or (self.args.script and not self.args.stay and not self.args.frames):
                self.finish()
        if self.quit:
            from imgui_bundle import hello_imgui

            hello_imgui.get_runner_params().app_shall_exit = True

    # ------------------------------------------------------------------ input
    def keyboard(self, imgui, io) -> None:
        ctrl = self.ctrl_down = bool(io.key_ctrl)
        if io.want_text_input:
            return
        K = imgui.Key
        shift = io.key_shift
        if imgui.is_key_pressed(K.escape, False):
            self.finish()
        if imgui.is_key_pressed(K.f11, False):
            self.toggle_fullscreen()
        if imgui.is_key_pressed(K.f12, False):
            self.request_screenshot(Path(f"paint-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png"))
        names = {K.w: "w", K.e: "e", K.l: "l", K.u: "u", K.n: "n", K.r: "r", K.k: "k", K.b: "b", K.c: "c", K.a: "a",
                 K.left_bracket: "[", K.right_bracket: "]", K.space: "space", K.equal: "=", K.minus: "-",
                 K.keypad_add: "+", K.keypad_subtract: "-", K.up_arrow: "up", K.down_arrow: "down",
                 K._1: "1", K._2: "2", K._3: "3", K.z: "z", K.y: "y", K.s: "s"}
        for key, name in names.items():
            if imgui.is_key_pressed(key, name in ("[", "]", "n")):
                if ctrl:
                    name = {"z": "ctrl+shift+z" if shift else "ctrl+z", "y": "ctrl+y", "s": "ctrl+s"}.get(name, "")
                elif name in ("z", "y", "s"):
                    continue
                if name:
                    self.session.press(name)
                    self.keys_pressed += 1
                    self.last_key = name

    def mouse(self, imgui, io) -> None:
        down = imgui.is_mouse_down(imgui.MouseButton_.left)
        self.pointer = (float(io.mouse_pos.x), float(io.mouse_pos.y), bool(down))
        if down and (self.painting_mouse or not io.want_capture_mouse):
            cell = self.cell_at(io.mouse_pos.x, io.mouse_pos.y)
            if cell is not None:
                self.painting_mouse = True
                self.session.stroke_to(*cell)
        elif self.painting_mouse:
            self.painting_mouse = False
            self.session.end_stroke()

    def toggle_fullscreen(self) -> None:
        """Full screen through the GLFW library hello_imgui uses (its own copy)."""
        import ctypes

        from imgui_bundle import hello_imgui

        try:
            lib = ctypes.CDLL(str(Path(sys.modules["imgui_bundle"].__file__).parent / "libglfw.so.3"))
            window = ctypes.c_void_p(hello_imgui.get_glfw_window_address())
            lib.glfwGetPrimaryMonitor.restype = ctypes.c_void_p
            lib.glfwGetVideoMode.restype = ctypes.POINTER(ctypes.c_int * 6)
            lib.glfwGetVideoMode.argtypes = [ctypes.c_void_p]
            lib.glfwSetWindowMonitor.argtypes = [ctypes.c_void_p, ctypes.c_void_p] + [ctypes.c_int] * 5
            lib.glfwGetWindowPos.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]
            lib.glfwGetWindowSize.argtypes = lib.glfwGetWindowPos.argtypes
            if not self.fullscreen:
                x, y, w, h = (ctypes.c_int() for _ in range(4))
                lib.glfwGetWindowPos(window, ctypes.byref(x), ctypes.byref(y))
                lib.glfwGetWindowSize(window, ctypes.byref(w), ctypes.byref(h))
                self._saved_geometry = (x.value, y.value, w.value, h.value)
                monitor = lib.glfwGetPrimaryMonitor()
                mode = lib.glfwGetVideoMode(monitor).contents
                lib.glfwSetWindowMonitor(window, monitor, 0, 0, mode[0], mode[1], mode[5])
            else:
                x, y, w, h = self._saved_geometry or (0, 0, 1280, 800)
                lib.glfwSetWindowMonitor(window, None, x, y, w, h, 0)
            self.fullscreen = not self.fullscreen
        except (OSError, AttributeError, ValueError) as exc:
            self.session.status = f"full screen is not available here ({exc})"

    # ------------------------------------------------------------------ ending
    def request_screenshot(self, path: Path) -> None:
        """Write the window to ``path`` (PNG) once this frame is drawn."""
        self.pending_screenshot = Path(path)

    def finish(self) -> None:
        if self.args.screenshot:
            self.request_screenshot(Path(self.args.screenshot))
        self.quit = True

    def before_exit(self) -> None:
        if self.session is not None:
            self.session.end_stroke()
            self.session.autosave()
            if self.session.sim is not None:
                self.session.sim.release()
        if self.args.report:
            print(json.dumps(self.report("exit")), flush=True)
