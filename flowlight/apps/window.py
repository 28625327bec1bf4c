"""The demo window base: what the paint demo's window and the 3D view's share, so that
each says only what is its own (moderngl-window's ``WindowConfig``, STYLE.md).

:class:`DemoWindow` owns the window's life on hello_imgui's runner
(:func:`flowlight.apps.desktop.run_window` calls its ``post_init``, ``background``,
``gui``, ``before_swap`` and ``before_exit``): the backend choice on the window's own GL
context, the frame timer, the script player, the keyboard from the window's one
shortcut table (:mod:`flowlight.apps.shortcuts`) with Esc, F11 and F12, full screen, the
shortcut strip, screenshots, the ``--report`` lines, the ``--state`` file and the end of
a frame. A subclass says what it draws and what it reports through the hooks below.

May import: :mod:`flowlight.model`, :mod:`flowlight.io`, :mod:`flowlight.backends`;
moderngl and imgui-bundle when a window opens.
"""

from __future__ import annotations

import collections
import json
import sys
import time
from pathlib import Path

import numpy as np

from flowlight.apps.marked import MarkedControls, drawn_ui
from flowlight.apps.pacing import FrameParts
from flowlight.apps.scripts import write_state
from flowlight.apps.shortcuts import Shortcut, key_bindings, resolve
from flowlight.backends import get_backend
from flowlight.io.images import write_image
from flowlight.model.errors import FlowlightError

KEY_COLOUR = (1.0, 0.85, 0.4, 1.0)
"""The keys' colour in the shortcut strip."""
BACKGROUND = (0.08, 0.08, 0.1)
"""The window's colour behind the picture and the controls."""
MAX_COLUMNS = 6
"""The most column pairs the shortcut strip is laid out in."""


def gl_backend_available() -> bool:
    """The GL backend is built here (moderngl imports)."""
    try:
        get_backend("gl")
        return True
    except FlowlightError:
        return False


def window_backend(choice: str, ctx, **gl_options):
    """The backend a window computes on, and its options: ``auto`` is ``gl`` on the
    window's own context ``ctx`` where the GL backend is built, else ``numpy``."""
    backend = ("gl" if gl_backend_available() else "numpy") if choice == "auto" else choice
    if backend != "gl":
        return backend, None
    from flowlight.backends.gl import GLOptions

    return backend, GLOptions(context=ctx, **gl_options)


def model_options(model: str, backend: str, options):
    """A window's backend ``options`` (:func:`window_backend`'s: the GL backend's
    context and layout) for ``model``'s engine: the lpv's GL engine takes the context
    alone (``GLLpvOptions``); None stays None."""
    from flowlight.backends.models import get_model

    engine = get_model(model).engine(backend)
    if options is None or isinstance(options, engine.options_type or object):
        return options
    from flowlight.backends.lpv.gl import GLLpvOptions

    if engine.options_type is GLLpvOptions:
        return GLLpvOptions(context=getattr(options, "context", None))
    raise FlowlightError(f"options: the {model} {backend} backend takes {engine.options_type.__name__}, not {type(options).__name__}")


HELP_KEY = Shortcut("F1", "all shortcuts / fold them", ("f1",))
"""Every window's key for its shortcut strip: folded (the default: one line, a reminder
that F1 shows the rest) or all of it."""
REMINDER = ("f1", "esc", "space", "f12", "f11")
"""The rows a folded strip shows first (by a name of theirs), then the others in order,
as many as fit on its one line."""


def strip_columns(pairs, avail: float, pad: float) -> int:
    """How many column pairs a strip of ``pairs`` ((key width, text width) each) fits
    in ``avail`` pixels, each pair as wide as its own widest key and text plus four
    cell paddings ``pad``: 2 to :data:`MAX_COLUMNS`, or 0 where not even two fit."""
    columns = 0
    for c in range(2, MAX_COLUMNS + 1):
        rows = -(-len(pairs) // c)
        groups = [pairs[i:i + rows] for i in range(0, len(pairs), rows)]
        if sum(max(k for k, _ in g) + max(t for _, t in g) + 4 * pad for g in groups) <= avail:
            columns = c
    return columns


class DemoWindow:
    """A demo's imgui-bundle window: controls on the left, the picture on the rest, the
    shortcut strip under it. A subclass sets :attr:`name`, :attr:`shortcuts` and
    :attr:`player`, and overrides the hooks: :meth:`start`, :meth:`draw`,
    :meth:`layout`, :meth:`controls`, :meth:`overlay`, :meth:`mouse`,
    :meth:`screenshot_record`, :meth:`report_fields`, :meth:`state_fields`,
    :meth:`session_failures`, :meth:`save_on_exit` and :meth:`release`."""

    name = "demo"
    """The demo's name: the window's title is ``flowlight NAME``; F12 writes ``NAME-screenshot-TIME.png``."""
    shortcuts: tuple = ()
    """The window's shortcut table (:class:`flowlight.apps.shortcuts.Shortcut` rows)."""
    player = None
    """The script player class (a :class:`flowlight.apps.scripts.ScriptPlayer`)."""
    gl_options: dict = {}
    """The GL backend's options besides the window's context."""
    rate_frames = 60
    """Frames the on-screen frame rate is measured over."""
    display_keys: tuple = ()
    """The window's own keys that only change what is shown: they keep the status line."""
    marks_panels = False
    """Every window and control it draws recorded with its rectangle (:class:`MarkedControls`):
    the report's ``panels``."""
    screen_depth = True
    """The window draws into the screen against its depth buffer (the view's 3D picture at
    render scale 1): :meth:`begin_screen` clears the depth too. A window that never depth
    tests there clears the colour alone (llvmpipe: a depth clear of a 1280 x 800 window,
    its stencil kept, is a pass over every pixel)."""

    def __init__(self, session_factory, args, script=()):
        self.session_factory = session_factory
        self.args = args
        self.session = None
        self.ctx = None
        self.backend_label = ""
        self.script = self.player(list(script))
        self.frame = 0
        self.frame_times: collections.deque = collections.deque(maxlen=self.rate_frames)
        self.all_frame_times: list[float] = []
        self._last = None
        self.keys_height = 0.0  # the shortcut strip's height, measured as it is drawn
        self.panels: dict = {}  # with marks_panels: each window drawn this frame, its rectangle and its controls'
        self.drawn_panels: dict = {}  # the last frame's panels (a layout may give way to what was drawn then)
        self.strip_rows: list[str] = []  # the keys the folded strip showed, as drawn
        self.pending_screenshot: Path | None = None
        self.screenshots: dict[str, object] = {}  # path -> what it shows (screenshot_record)
        self.quit = False
        self.fullscreen = bool(args.fullscreen)
        self.keys_pressed = 0
        self.last_key = ""
        self.failed_writes: list[str] = []  # what failed to be written, each message once
        self.keys = (HELP_KEY,) + tuple(self.shortcuts)
        """Every row of the shortcut strip: F1's, then the window's."""
        self.keys_folded = True  # the strip as one line (F1 shows all of it)
        self._names = {name for row in self.keys for name in row.names}
        self._bindings = None
        self.parts = FrameParts()  # where the frame goes (``--report``'s parts_ms); its context once the window opens
        self.ui_drawn: dict = {}  # with --report: what imgui drew in the last frame (drawn_ui)

    # ------------------------------------------------------------------ the runner's callbacks
    def post_init(self) -> None:
        """The window's GL context, the backend on it, the session, then :meth:`start`."""
        import moderngl

        self.ctx = moderngl.create_context()
        self.parts = FrameParts(self.ctx, sync=bool(getattr(self.args, "timing", False)))
        self.backend_label, options = window_backend(self.args.backend, self.ctx, **self.gl_options)
        self.session = self.session_factory(self.backend_label, options)
        self.start()

    def background(self) -> None:
        """The frame timer, then :meth:`draw` (behind the imgui controls)."""
        now = time.perf_counter()
        if self._last is not None:
            self.frame_times.append(now - self._last)
            self.all_frame_times.append(now - self._last)
        self._last = now
        self.draw(now)

    def gui(self) -> None:
        """The controls, the keys and the mouse, the shortcut strip, then the end of the frame."""
        from imgui_bundle import imgui

        self.parts.mark("events")  # since the swap: the window's events, imgui's new frame
        io = imgui.get_io()
        width, height = io.display_size.x, io.display_size.y
        panel = self.layout(imgui, width, height)
        self.script.step(self.session, self)
        self.keyboard(imgui, io)
        self.mouse(imgui, io)
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
        self.drawn_panels, self.panels = self.panels, {}  # the last frame's, this frame's
        ui = MarkedControls(imgui, windows=self.panels) if self.marks_panels else imgui  # where each control went (the report's panels)
        self.controls(ui, panel, height, flags)
        self.shortcut_strip(ui, panel, width, height, flags)
        self.overlay(ui)
        self.end_frame()
        self.parts.mark("controls")

    def before_imgui_render(self) -> None:
        self.parts.mark("imgui wait")

    def before_swap(self) -> None:
        self.parts.mark("imgui draw")
        if self.args.report:
            from imgui_bundle import imgui

            self.ui_drawn = drawn_ui(imgui)
        if self.pending_screenshot is not None:
            path, self.pending_screenshot = self.pending_screenshot, None
            self.write_screenshot(path)
            self.parts.mark("screenshot")

    def after_swap(self) -> None:
        """The swap's end: the next frame's parts begin."""
        self.parts.mark("swap")
        self.parts.start()

    def before_exit(self) -> None:
        """:meth:`save_on_exit`, the exit report, then :meth:`release`."""
        if self.session is not None:
            self.save_on_exit()
        if self.args.report:
            print(json.dumps(self.report("exit")), flush=True)
        self.release()

    # ------------------------------------------------------------------ hooks
    def start(self) -> None:
        """After the session is made: the window's own programs and drawers."""

    def draw(self, now: float) -> None:
        """Step the light and draw the picture; ``now`` (``perf_counter``) began the frame."""
        raise NotImplementedError

    def layout(self, imgui, width: float, height: float) -> float:
        """Lay the window out for this frame (``height`` less :attr:`keys_height` is
        above the strip); the control panel's width."""
        raise NotImplementedError

    def controls(self, imgui, panel: float, height: float, flags) -> None:
        """The control panel, ``panel`` pixels wide, and any window of the demo's own."""
        raise NotImplementedError

    def overlay(self, imgui) -> None:
        """What is drawn over the picture, after the strip."""

    def mouse(self, imgui, io) -> None:
        """This frame's mouse."""

    def screenshot_record(self):
        """What :attr:`screenshots` keeps of a screenshot written now."""
        return None

    def report_fields(self) -> dict:
        """The demo's own fields of a ``--report`` line."""
        return {}

    def state_fields(self) -> dict:
        """The demo's own fields of the ``--state`` file."""
        return {}

    def session_failures(self) -> list[str]:
        """The session's writes that failed since the last frame (each a message), taken."""
        return []

    def save_on_exit(self) -> None:
        """What the demo keeps when it quits (before the exit report)."""

    def release(self) -> None:
        """Release the session and the GL objects (after the exit report)."""

    def window_key(self, name: str) -> bool:
        """Do the window's own shortcut ``name`` (a row of :attr:`shortcuts` without a
        session method, besides Esc, F11 and F12); False where it is none."""
        return False

    # ------------------------------------------------------------------ keys
    def keyboard(self, imgui, io) -> None:
        """Every key of :attr:`shortcuts` pressed this frame, with its modifiers."""
        if io.want_text_input:
            return
        if self._bindings is None:
            self._bindings = key_bindings(imgui.Key, self.keys)
        for key, base, repeat in self._bindings:
            if imgui.is_key_pressed(key, repeat):
                name = resolve(self._names, base, bool(io.key_ctrl), bool(io.key_shift))
                if name:
                    self.press(name)

    def press(self, name: str) -> bool:
        """The keyboard's shortcut ``name``: :meth:`act`, counted for ``--state`` (but
        Esc, F11 and F12). False where ``name`` is no shortcut."""
        if not self.act(name):
            return False
        if name not in ("esc", "f11", "f12"):
            self.keys_pressed += 1
            self.last_key = name
        return True

    def act(self, name: str) -> bool:
        """Do what the shortcut ``name`` does, from the keyboard or a script: Esc, F1,
        F11 and F12 here, the window's own keys (:meth:`window_key`), the rest the
        session's. False where ``name`` is no shortcut. The status line clears as the
        next action comes (the action may write a new one); keys that only change what
        is shown (F1, F11, :attr:`display_keys`) keep it."""
        kept = self.session.status if self.session is not None else ""
        if self.session is not None and name not in ("esc", "f1", "f11", *self.display_keys):
            self.session.status = ""
        if name == "esc":
            self.finish()
        elif name == "f11":
            self.toggle_fullscreen()
        elif name == "f12":
            self.request_screenshot(Path(f"{self.name}-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png"))
        elif name == "f1":
            self.keys_folded = not self.keys_folded
        elif not (self.window_key(name) or self.session.press(name)):
            if self.session is not None:
                self.session.status = kept  # no shortcut: nothing came
            return False
        return True

    def toggle_fullscreen(self) -> None:
        """Full screen (the monitor's work area, hello_imgui's: as ``--fullscreen``
        starts) or back to the window's ``--size``."""
        from imgui_bundle import hello_imgui

        self.fullscreen = not self.fullscreen
        if self.fullscreen:
            hello_imgui.use_window_full_monitor_work_area()
        else:
            hello_imgui.change_window_size(tuple(int(v) for v in self.args.size))

    # ------------------------------------------------------------------ drawing
    def screen_size(self) -> tuple[int, int]:
        """The window's framebuffer now, pixels (imgui's: moderngl's ``ctx.screen``
        keeps the size the window opened with, also after full screen)."""
        from imgui_bundle import imgui

        io = imgui.get_io()
        return (max(1, int(io.display_size.x * io.display_framebuffer_scale.x)),
                max(1, int(io.display_size.y * io.display_framebuffer_scale.y)))

    def begin_screen(self) -> tuple[int, int]:
        """Draw into the window (a GL backend may have left its own framebuffer bound),
        all of it, cleared to the background (and its depth, with :attr:`screen_depth`); its size."""
        w, h = self.screen_size()
        screen = self.ctx.screen
        screen.use()
        self.ctx.viewport = (0, 0, w, h)
        self.ctx.scissor = None
        screen.depth_mask = self.screen_depth  # moderngl clears the depth where the mask lets it write
        self.ctx.clear(*BACKGROUND, viewport=(0, 0, w, h))
        screen.depth_mask = True
        return w, h

    def rate(self) -> tuple[float, float]:
        """The frame rate over the last :attr:`rate_frames` frames, and its ms a frame."""
        total = sum(self.frame_times)
        fps = len(self.frame_times) / total if total > 0 else 0.0
        return fps, (1e3 / fps if fps else 0.0)

    def shortcut_strip(self, imgui, panel: float, width: float, height: float, flags) -> None:
        """Every shortcut, always on screen, in a strip under the picture: as many
        column pairs as fit its width at this font (:func:`strip_columns`), so it stays
        few rows high; where not even two fit, the shortcuts flow as lines of "key
        action" pairs. Measures :attr:`keys_height` for the next frame's layout."""
        imgui.set_next_window_pos((panel, height - self.keys_height))
        imgui.set_next_window_size((width - panel, self.keys_height))
        imgui.begin("shortcuts", None, flags | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_scrollbar)
        style = imgui.get_style()
        rows_shown = self.keys
        avail = width - panel - 2 * style.window_padding.x
        if self.keys_folded:
            self._folded_strip(imgui, avail)
            self.keys_height = imgui.get_cursor_pos_y() + style.window_padding.y
            imgui.end()
            return
        pairs = [(imgui.calc_text_size(row.keys).x, imgui.calc_text_size(row.action).x) for row in rows_shown]
        columns = strip_columns(pairs, avail, style.cell_padding.x)
        if columns and imgui.begin_table("keys", 2 * columns, imgui.TableFlags_.sizing_fixed_fit):
            rows = -(-len(rows_shown) // columns)
            for r in range(rows):
                imgui.table_next_row()
                for c in range(columns):
                    i = c * rows + r
                    imgui.table_next_column()
                    if i < len(rows_shown):
                        imgui.text_colored(KEY_COLOUR, rows_shown[i].keys)
                    imgui.table_next_column()
                    if i < len(rows_shown):
                        imgui.text(rows_shown[i].action)
            imgui.end_table()
        elif not columns:
            gap = imgui.calc_text_size("   ").x
            used = 0.0
            for row in rows_shown:
                size = imgui.calc_text_size(f"{row.keys} {row.action}").x + gap
                if used and used + size <= avail:
                    imgui.same_line(0.0, gap)
                else:
                    used = 0.0
                imgui.text_colored(KEY_COLOUR, row.keys)
                imgui.same_line()
                imgui.text(row.action)
                used += size
        self.keys_height = imgui.get_cursor_pos_y() + style.window_padding.y
        imgui.end()

    def _folded_strip(self, imgui, avail: float) -> None:
        """The folded strip: one line of "key action" pairs, :data:`REMINDER`'s rows
        first, as many as fit ``avail`` pixels."""
        first = [row for name in REMINDER for row in self.keys if name in row.names]
        rows = first + [row for row in self.keys if all(row is not f for f in first)]
        gap = imgui.calc_text_size("   ").x
        used = 0.0
        self.strip_rows = []
        for row in rows:
            size = (imgui.calc_text_size(row.keys).x + imgui.get_style().item_spacing.x + imgui.calc_text_size(row.action).x
                    + (gap if used else 0.0))
            if used + size > avail:
                continue
            if used:
                imgui.same_line(0.0, gap)
            imgui.text_colored(KEY_COLOUR, row.keys)
            imgui.same_line()
            imgui.text(row.action)
            used += size
            self.strip_rows.append(row.keys)
        if not self.strip_rows:
            imgui.new_line()

    def end_frame(self) -> None:
        """The frame's end: the ready report at the third frame (the layout has
        settled: the strip is measured), the ``--state`` file, quitting where
        ``--frames`` or the script's end says so, or where asked."""
        for message in self.session_failures():
            self.write_failed(message)
        self.frame += 1
        if self.frame == 3 and self.args.report:
            print(json.dumps(self.report("ready")), flush=True)
        if self.args.state:
            self.write_state(Path(self.args.state))
        if not self.script.busy():
            if (self.args.frames and self.frame >= self.args.frames) or (self.args.script and not self.args.stay and not self.args.frames):
                self.finish()
        if self.quit:
            from imgui_bundle import hello_imgui

            hello_imgui.get_runner_params().app_shall_exit = True

    # ------------------------------------------------------------------ writes and reports
    def request_screenshot(self, path: Path) -> None:
        """Write the window to ``path`` (PNG) once this frame is drawn."""
        self.pending_screenshot = Path(path)

    def write_screenshot(self, path) -> None:
        """The window as drawn, to ``path``; the status line says how it went."""
        w, h = self.screen_size()
        self.ctx.screen.use()
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        pixels = np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]
        try:
            write_image(Path(path), pixels)
            self.screenshots[str(path)] = self.screenshot_record()
            self.session.status = f"screenshot {path}"
        except (OSError, FlowlightError) as exc:
            self.write_failed(f"screenshot failed: {exc}")

    def write_failed(self, message: str) -> None:
        """A write the window was asked for failed (a screenshot, the state file, a
        script's save or probe): the status line says ``message``, and so does one line
        on stderr (once for each message: a state file that fails every frame says so
        once); the window then ends with exit status 2 (:func:`flowlight.apps.desktop.run_window`)."""
        message = " ".join(str(message).split())
        if self.session is not None:
            self.session.status = message
        if message not in self.failed_writes:
            self.failed_writes.append(message)
            print(f"flowlight: warning: {message}", file=sys.stderr, flush=True)

    def finish(self) -> None:
        """Quit at this frame's end (the ``--screenshot`` written first)."""
        if self.args.screenshot:
            self.request_screenshot(Path(self.args.screenshot))
        self.quit = True

    def report(self, event: str) -> dict:
        """What ``--report`` prints: the event (``ready`` or ``exit``), the frames, the
        frame rate by this window's own frame timer (the first five frames, which
        compile shaders, left out), the rate on screen (``fps_shown``: over the last
        :attr:`rate_frames`), the frame's parts (``parts_ms``, :class:`FrameParts`),
        the backend, the screenshots written (each with
        :meth:`screenshot_record`), the status line, whether it is full screen, the
        strip's fold, what imgui drew in the last frame (``imgui``: :func:`~flowlight.apps.marked.drawn_ui`), with :attr:`marks_panels` every window drawn in the last frame
        (``panels``: name -> its rectangle, scroll, content height and controls, as
        :class:`MarkedControls` records them), and the demo's own fields
        (:meth:`report_fields`)."""
        times = np.array(self.all_frame_times[self.settled_frames():])
        session = self.session
        return {
            "event": event,
            "frames": self.frame,
            "fps": float(len(times) / times.sum()) if times.size and times.sum() > 0 else 0.0,
            "ms_per_frame": float(times.mean() * 1e3) if times.size else 0.0,
            "fps_shown": self.rate()[0],
            "backend": self.backend_label,
            "screenshots": self.screenshots,
            "status": session.status if session is not None else "",
            "fullscreen": self.fullscreen,
            "keys_folded": self.keys_folded,
            "keys_height": self.keys_height,
            "strip_rows": list(self.strip_rows) if self.keys_folded else [row.keys for row in self.keys],
            "parts_ms": self.parts.means(self.settled_frames()),
            "timing": self.parts.sync,
            "imgui": self.ui_drawn,
            **({"panels": self.panels} if self.marks_panels else {}),
            **self.report_fields(),
        }

    def settled_frames(self) -> int:
        """How many first frames a report's means leave out (five, fewer in a short run)."""
        return min(5, max(0, len(self.all_frame_times) - 1))

    def state(self) -> dict:
        """What ``--state`` writes at the end of every frame, after this frame's input
        has been handled: the frame counter, how many shortcuts the keyboard gave and
        the last one, whether it is full screen, and the demo's own fields
        (:meth:`state_fields`)."""
        return {
            "frame": self.frame,
            "keys_pressed": self.keys_pressed,
            "last_key": self.last_key,
            "fullscreen": self.fullscreen,
            **self.state_fields(),
        }

    def write_state(self, path: Path) -> None:
        """Replace ``path`` by :meth:`state` as JSON, atomically (:func:`flowlight.apps.scripts.write_state`)."""
        failed = write_state(path, self.state())
        if failed:
            self.write_failed(f"state file failed: {failed}")
