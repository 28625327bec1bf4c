"""The 3D view's window: imgui-bundle controls and the scene drawn with moderngl on the
window's own GL context, mouse and keyboard.

This module owns :class:`ViewWindow`: the layout (controls on the left, the 3D view on
the rest, the shortcut strip under it), stepping the light and drawing it each frame
(:class:`~flowlight.apps.view.draw.SceneDrawer`), turning the mouse and keys into the
session's moves and shortcuts, screenshots, and what the window reports about itself
(``--report`` lines and the ``--state`` file), full screen (F11), and the view state
saved on quit (:mod:`flowlight.apps.view.saved`). Everything it does to the scene goes
through :class:`~flowlight.apps.view.session.ViewSession`.
"""

from __future__ import annotations

import collections
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from flowlight.apps.scripts import write_state
from flowlight.apps.view import objects as view_objects
from flowlight.apps.view import saved
from flowlight.apps.view.draw import ResidentDisplay, SceneDrawer
from flowlight.apps.view.overlays import Overlays, drawn_object_colours, host_volume, project
from flowlight.apps.view.script import ViewScriptPlayer, load_script
from flowlight.apps.view.session import LIMITS, MODES, SHORTCUTS, ViewSession
from flowlight.backends import get_backend
from flowlight.io.files import atomic_path
from flowlight.io.images import write_image
from flowlight.model.config import KERNELS
from flowlight.model.errors import FlowlightError
from flowlight.render.surfaces import OBJECT_ALBEDO

ORBIT_DEGREES_PER_PIXEL = 0.3
ZOOM_PER_NOTCH = 0.9
CLICK_PIXELS = 4.0
"""A press and release of the left button closer than this is a click (it selects the
object under the pointer), not an orbit."""


def _gl_backend_available() -> bool:
    try:
        get_backend("gl")
        return True
    except FlowlightError:
        return False


class ViewWindow:
    """The imgui-bundle window: controls on the left, the 3D view on the rest."""

    def __init__(self, session_factory, args):
        self.session_factory = session_factory
        self.args = args
        self.session: ViewSession | None = None
        self.drawer: SceneDrawer | None = None
        self.resident: ResidentDisplay | None = None  # the light drawn from the backend's textures
        self.ctx = None
        self.script = ViewScriptPlayer(load_script(args.script) if args.script else [])
        self.frame = 0
        self.frame_times: collections.deque = collections.deque(maxlen=60)
        self.all_frame_times: list[float] = []
        self.draw_seconds = 0.0
        self.all_draw_times: list[float] = []  # each frame's read-out and draw, for --report's mean
        self._last = None
        self._drawn_volume = None
        self.view_rect = (0.0, 0.0, 1.0, 1.0)  # window pixels, top-left origin
        self.keys_height = 0.0
        self.pending_screenshot: Path | None = None
        self.screenshots: dict[str, dict] = {}
        self.quit = False
        self.pointer = (0.0, 0.0)
        self.dragging = None  # "orbit", "pan", "light", "object" while a button is held in the view
        self.pressed_at = None  # where the left button went down, for telling a click from a drag
        self.fullscreen = bool(getattr(args, "fullscreen", False))
        self.keys_pressed = 0
        self.last_key = ""
        self.drawn_lights = None  # (index, object, light set) the selected object was last drawn with, fixed-function

    # ------------------------------------------------------------------ GL
    def post_init(self) -> None:
        import moderngl

        self.ctx = moderngl.create_context()
        backend, options = self.args.backend, None
        if backend == "auto":
            backend = "gl" if _gl_backend_available() else "numpy"
        if backend == "gl":
            from flowlight.backends.gl import GLOptions

            options = GLOptions(context=self.ctx, pack="off")  # unpacked: the layout with a resident frame
        self.backend_label = backend
        self.session = self.session_factory(backend, options)
        self.drawer = SceneDrawer(self.ctx, self.session.walls)
        self.overlays = Overlays(self.ctx)
        if self.args.display == "auto" and backend == "gl" and self.session.dyn.path == "device":
            self.resident = ResidentDisplay(self.drawer, self.session.dyn)

    def background(self) -> None:
        """Step the light and draw the scene (behind the imgui controls)."""
        session = self.session
        now = time.perf_counter()
        if self._last is not None:
            self.frame_times.append(now - self._last)
            self.all_frame_times.append(now - self._last)
        self._last = now
        if self.resident is not None and self.resident.dyn is not session.dyn:  # a new kernel rebuilt the simulation (K)
            self.resident.release()
            self.resident = ResidentDisplay(self.drawer, session.dyn) if session.dyn.path == "device" else None
        session.advance()
        start = time.perf_counter()
        volume = session.volume(self.resident)
        if volume is not self._drawn_volume:
            self.drawer.set_volume(volume)
            self._drawn_volume = volume
        self.drawer.set_objects(session.objects, OBJECT_ALBEDO)
        ctx = self.ctx
        ctx.screen.use()  # a GL backend may have left its own framebuffer bound
        w, h = ctx.screen.size
        ctx.viewport = (0, 0, w, h)
        ctx.clear(0.08, 0.08, 0.1)
        x, y, rw, rh = self.view_rect
        s = session.settings
        shown = self.overlays.measure(session, volume, self.drawer)
        self.drawer.draw((x, h - y - rh, rw, rh), session.camera, s.mode, s.fudge, s.exposure, volume, walls=s.walls, **shown)
        chosen = session.selected
        if s.mode == "fixed-function" and chosen is not None and chosen not in (shown["object_colours"] or {}):
            # what the selected object's program was given (probe)
            self.drawn_lights = (chosen, session.objects[chosen], shown["light_sets"][chosen])
        ctx.viewport = (0, 0, w, h)
        self.draw_seconds = time.perf_counter() - start
        self.all_draw_times.append(self.draw_seconds)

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
            self.screenshots[str(path)] = {"view": list(self.view_rect), **self.session.state(), **self.overlays.state(self.session)}
            self.session.status = f"screenshot {path}"
        except (OSError, FlowlightError) as exc:
            self.session.status = f"screenshot failed: {exc}"

    # ------------------------------------------------------------------ gui
    def gui(self) -> None:
        from imgui_bundle import imgui

        session = self.session
        s = session.settings
        io = imgui.get_io()
        width, height = io.display_size.x, io.display_size.y
        panel = min(max(width * 0.3, 340.0), width * 0.6)
        self.view_rect = (panel, 0.0, max(1.0, width - panel), max(1.0, height - self.keys_height))
        self.script.step(session, self)
        self.keyboard(imgui, io)
        self.mouse(imgui, io)

        imgui.set_next_window_pos((0, 0))
        imgui.set_next_window_size((panel, height))
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
        imgui.begin("flowlight view", None, flags)
        imgui.push_item_width(panel * 0.45)
        fps, ms = self._rate()
        nz, ny, nx = session.scene.shape
        imgui.text(f"{session.scene.name or 'scene'}: {nx}x{ny}x{nz} cells")
        imgui.text(f"backend {self.backend_label} ({session.dyn.path} frame, {self.display_label} display)")
        imgui.text(f"frame {ms:.1f} ms ({fps:.0f} fps)")
        imgui.text(f"light {session.sim_seconds * 1e3:.1f} ms, draw {self.draw_seconds * 1e3:.1f} ms")
        imgui.text(f"iteration {session.sim.iterations}" + ("   PAUSED" if s.paused else ""))
        imgui.separator()
        for mode in MODES:
            if imgui.radio_button(mode, s.mode == mode):
                s.mode = mode
            imgui.same_line()
        imgui.new_line()
        changed, fudge = imgui.slider_float("fudge", s.fudge, *LIMITS["fudge"], "%.2f")
        if changed:
            s.fudge = fudge
            session.refresh()
        _, s.iterations_per_frame = imgui.slider_int("iterations/frame", s.iterations_per_frame, *LIMITS["iterations_per_frame"])
        imgui.text("kernel (K)")
        for kernel in KERNELS[3]:
            imgui.same_line()
            if imgui.radio_button(str(kernel), s.kernel == kernel) and kernel != s.kernel:
                try:
                    session.set_kernel(kernel)
                except FlowlightError as exc:
                    session.status = f"kernel not changed: {exc}"
        if imgui.button("run" if s.paused else "pause"):
            session.press("space")
        for label, key in (("step", "n"), ("reset", "r")):
            imgui.same_line()
            if imgui.button(label):
                session.press(key)
        changed, s.auto_exposure = imgui.checkbox("auto exposure", s.auto_exposure)
        if changed:
            session.refresh()
        changed, exposure = imgui.slider_float("exposure", s.exposure, -16.0, 8.0, "%.1f stops")
        if changed:
            s.exposure, s.auto_exposure = exposure, False
        _, s.orbit = imgui.checkbox("light orbits", s.orbit)
        imgui.separator()
        imgui.text("light  ({:.1f}, {:.1f}, {:.1f})".format(*session.light.position))
        for i, obj in enumerate(session.objects):
            label = "{} {} ({:.1f}, {:.1f}, {:.1f})".format(i + 1, type(obj).__name__.lower(), *view_objects.centre(obj))
            if imgui.selectable(label, i == session.selected)[0]:
                session.select(i)
        for label, key in (("+ sphere", "s"), ("+ box", "b"), ("remove", "delete"), ("next", "tab")):
            if imgui.button(label):
                session.press(key)
            imgui.same_line()
        imgui.new_line()
        c = session.camera
        imgui.text(f"camera yaw {c.yaw:.0f} pitch {c.pitch:.0f}")
        imgui.separator()
        self.overlays.panel(imgui, session)
        if session.status:
            imgui.text_wrapped(session.status)
        imgui.pop_item_width()
        imgui.end()
        if s.slices and self._drawn_volume is not None:
            self.overlays.slice_window(imgui, session, self._drawn_volume, self.view_rect, flags)

        # every shortcut, always on screen, in a strip under the view
        imgui.set_next_window_pos((panel, height - self.keys_height))
        imgui.set_next_window_size((width - panel, self.keys_height))
        imgui.begin("shortcuts", None, flags | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_scrollbar)
        # as many columns as fit the strip; where not even two fit (a narrow window at a
        # large font), the shortcuts flow as lines of "key action" pairs instead
        style = imgui.get_style()
        avail = width - panel - 2 * style.window_padding.x
        pair = (max(imgui.calc_text_size(k).x for k, _ in SHORTCUTS) + max(imgui.calc_text_size(d).x for _, d in SHORTCUTS)
                + 4 * style.cell_padding.x + style.item_spacing.x)
        columns = min(4, int(avail // pair))
        if columns >= 2 and imgui.begin_table("keys", 2 * columns, imgui.TableFlags_.sizing_fixed_fit):
            rows = -(-len(SHORTCUTS) // columns)
            for r in range(rows):
                imgui.table_next_row()
                for col in range(columns):
                    i = col * rows + r
                    imgui.table_next_column()
                    if i < len(SHORTCUTS):
                        imgui.text_colored((1.0, 0.85, 0.4, 1.0), SHORTCUTS[i][0])
                    imgui.table_next_column()
                    if i < len(SHORTCUTS):
                        imgui.text(SHORTCUTS[i][1])
            imgui.end_table()
        elif columns < 2:
            gap = imgui.calc_text_size("   ").x
            used = 0.0
            for key, action in SHORTCUTS:
                size = imgui.calc_text_size(f"{key} {action}").x + gap
                if used and used + size <= avail:
                    imgui.same_line(0.0, gap)
                else:
                    used = 0.0
                imgui.text_colored((1.0, 0.85, 0.4, 1.0), key)
                imgui.same_line()
                imgui.text(action)
                used += size
        self.keys_height = imgui.get_cursor_pos_y() + imgui.get_style().window_padding.y
        imgui.end()

        # the mode, large, over the view: what a class must see when it toggles
        draw = imgui.get_foreground_draw_list()
        draw.add_text((self.view_rect[0] + 10, self.view_rect[1] + 8), 0xFFFFFFFF,
                      f"{s.mode}   kernel {s.kernel}   fudge {s.fudge:.2f}   {s.iterations_per_frame} it/frame   {fps:.0f} fps")
        self.overlays.foreground(imgui, session, self.view_rect)
        marker = self.on_screen(session.light.position)
        if marker is not None:  # where the point light is: it has no mesh of its own
            draw.add_circle_filled(marker, 7.0, 0xFF40D8FF)
            draw.add_circle(marker, 9.0, 0xFF000000, 0, 2.0)
        chosen = session.selected_object
        marker = None if chosen is None else self.on_screen(view_objects.centre(chosen))
        if marker is not None:  # the selected object: what Shift + drag and Shift + keys move
            draw.add_circle(marker, 6.0, 0xFFFFC040, 0, 2.0)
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

    @property
    def display_label(self) -> str:
        """``resident`` (drawn from the backend's textures) or ``readback``."""
        return "readback" if self.resident is None else self.resident.name

    def _rate(self) -> tuple[float, float]:
        total = sum(self.frame_times)
        fps = len(self.frame_times) / total if total > 0 else 0.0
        return fps, (1e3 / fps if fps else 0.0)

    # ------------------------------------------------------------------ input
    def keyboard(self, imgui, io) -> None:
        if io.want_text_input:
            return
        K = imgui.Key
        if imgui.is_key_pressed(K.escape, False):
            self.finish()
        if imgui.is_key_pressed(K.f12, False):
            self.request_screenshot(Path(f"view-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png"))
        if imgui.is_key_pressed(K.f11, False):
            self.toggle_fullscreen()
        names = {K.left_arrow: "left", K.right_arrow: "right", K.up_arrow: "up", K.down_arrow: "down",
                 K.page_up: "pageup", K.page_down: "pagedown", K.m: "m", K.left_bracket: "[", K.right_bracket: "]",
                 K.comma: ",", K.period: ".", K.space: "space", K.n: "n", K.r: "r", K.o: "o", K.c: "c",
                 K.equal: "=", K.minus: "-", K.keypad_add: "+", K.keypad_subtract: "-", K.a: "a",
                 K.s: "s", K.b: "b", K.delete: "delete", K.tab: "tab",
                 K.v: "v", K.l: "l", K.semicolon: ";", K.apostrophe: "'", K._8: "8", K.e: "e", K.k: "k"}  # v to e: the overlays
        repeat = {"left", "right", "up", "down", "pageup", "pagedown", "[", "]", "n"}
        for key, name in names.items():
            if imgui.is_key_pressed(key, name in repeat):
                if io.key_ctrl:
                    continue
                if io.key_shift and name in ("left", "right", "up", "down", "pageup", "pagedown"):
                    name = "shift+" + name
                if self.session.press(name):
                    self.keys_pressed += 1
                    self.last_key = name

    def toggle_fullscreen(self) -> None:
        """Full screen (the monitor's work area, hello_imgui's) or back to the window's
        starting size."""
        from imgui_bundle import hello_imgui

        self.fullscreen = not self.fullscreen
        if self.fullscreen:
            hello_imgui.use_window_full_monitor_work_area()
        else:
            hello_imgui.change_window_size(tuple(int(v) for v in self.args.size))

    def on_screen(self, point):
        """``point`` (x, y, z cells) in window pixels (top-left origin), or None when
        it is behind the camera or outside the view."""
        x, y, w, h = self.view_rect
        px, py = project(self.session.camera, self.session.scene.shape, self.view_rect, [point])[0]
        return (float(px), float(py)) if x <= px < x + w and y <= py < y + h else None  # NaN (behind) compares false

    def mouse(self, imgui, io) -> None:
        mx, my = float(io.mouse_pos.x), float(io.mouse_pos.y)
        self.pointer = (mx, my)
        x, y, w, h = self.view_rect
        inside = x <= mx < x + w and y <= my < y + h and not io.want_capture_mouse
        left, right = imgui.MouseButton_.left, imgui.MouseButton_.right
        if self.dragging is None and inside:
            if imgui.is_mouse_clicked(left):
                self.pressed_at = (mx, my)
                if io.key_shift:  # grab the object under the pointer, else the selected one
                    self.click((mx, my))
                self.dragging = "light" if io.key_ctrl else "object" if io.key_shift else "orbit"
            elif imgui.is_mouse_clicked(right):
                self.dragging = "pan"
            if io.mouse_wheel:
                self.session.orbit_camera(zoom=ZOOM_PER_NOTCH ** io.mouse_wheel)
        if self.dragging is not None:
            held = imgui.is_mouse_down(right if self.dragging == "pan" else left)
            dx, dy = float(io.mouse_delta.x), float(io.mouse_delta.y)
            if not held:
                start, self.pressed_at = self.pressed_at, None
                if self.dragging == "orbit" and start is not None and math.dist(start, (mx, my)) < CLICK_PIXELS:
                    self.click((mx, my))
                self.dragging = None
            elif dx or dy:
                if self.dragging == "orbit":
                    self.session.orbit_camera(yaw=-dx * ORBIT_DEGREES_PER_PIXEL, pitch=dy * ORBIT_DEGREES_PER_PIXEL)
                else:
                    side, up, per_pixel = self.session.camera.screen_axes(self.session.scene.shape, self.view_rect[3])
                    delta = (side * dx - up * dy) * per_pixel
                    if self.dragging == "pan":
                        self.session.orbit_camera(pan=-delta)
                    elif self.dragging == "object":
                        self.session.move_object(delta)
                    else:
                        self.session.move_light(delta)

    def click(self, pointer) -> int | None:
        """Select the object under ``pointer`` (window pixels, top-left origin): the
        index picked, or None where no object is under it (the selection kept)."""
        x, y, w, h = self.view_rect
        ndc = (2 * (pointer[0] - x) / w - 1, 1 - 2 * (pointer[1] - y) / h)
        return self.session.pick(ndc, w / h)

    # ------------------------------------------------------------------ ending
    def request_screenshot(self, path: Path) -> None:
        """Write the window to ``path`` (PNG) once this frame is drawn."""
        self.pending_screenshot = Path(path)

    def finish(self) -> None:
        if self.args.screenshot:
            self.request_screenshot(Path(self.args.screenshot))
        self.quit = True

    def before_exit(self) -> None:
        if self.args.report:
            print(json.dumps(self.report("exit")), flush=True)
        path = getattr(self.args, "view_state", None)
        if path and self.session is not None:
            try:
                saved.save(self.session, path)
            except FlowlightError as exc:
                print(f"flowlight: warning: the view state was not saved: {' '.join(str(exc).split())}", file=sys.stderr)
        if self.resident is not None:
            self.resident.release()
        if self.drawer is not None:
            self.overlays.release()
            self.drawer.release()
        if self.session is not None:
            self.session.release()

    def report(self, event: str) -> dict:
        """What ``--report`` prints: the frame rate by this window's own frame timer
        (the first five frames, which compile shaders, left out), the last frame's light
        and draw times, the mean draw time (read-out included; the first five left out), the view rectangle in window pixels (x, y from the top left,
        width, height), the screenshots written (each with the state it showed), and
        the session's state."""
        times = np.array(self.all_frame_times[min(5, max(0, len(self.all_frame_times) - 1)):])
        return {
            "event": event,
            "frames": self.frame,
            "fps": float(len(times) / times.sum()) if times.size and times.sum() > 0 else 0.0,
            "ms_per_frame": float(times.mean() * 1e3) if times.size else 0.0,
            "light_ms": self.session.sim_seconds * 1e3,
            "draw_ms": self.draw_seconds * 1e3,
            "draw_ms_mean": float(np.mean(self.all_draw_times[5:]) * 1e3) if len(self.all_draw_times) > 5 else 0.0,
            "backend": self.backend_label,
            "display": self.display_label,
            "cells": list(self.session.scene.shape),
            "view": list(self.view_rect),
            "screenshots": self.screenshots,
            "status": self.session.status,
            "fullscreen": self.fullscreen,
            **self.session.state(),
            **self.overlays.state(self.session),
        }

    def state(self) -> dict:
        """What ``--state`` writes at the end of every frame, after this frame's input
        has been handled: the frame counter, the pointer (window pixels from the top
        left) and the drag under way, how many shortcuts the keyboard gave and the
        last one, the view rectangle, whether F11 asked for full screen, and the session's state (mode, light, objects,
        camera, settings)."""
        return {
            "frame": self.frame,
            "pointer": list(self.pointer),
            "dragging": self.dragging,
            "keys_pressed": self.keys_pressed,
            "last_key": self.last_key,
            "view": list(self.view_rect),
            "fullscreen": self.fullscreen,
            **self.session.state(),
            **self.overlays.state(self.session),
        }

    def write_probe(self, path: Path) -> None:
        """Write what the window drew the selected object with, fixed-function (a
        script's ``probe``): the colours at its vertices read back from the drawing
        program, the light set in that program, its vertices, the object (``kind``,
        ``centre``, ``half_size``) and the volume (read back where it is resident), as
        ``.npz``."""
        if self.drawn_lights is None:
            self.session.status = "probe: no object has been drawn fixed-function yet"
            return
        index, obj, lights = self.drawn_lights
        mesh = self.drawer.object_mesh(index)
        if mesh is None or index >= len(self.session.objects) or self.session.objects[index] is not obj:
            self.session.status = "probe: the object drawn fixed-function has changed since"
            return
        surf = mesh.surfaces
        try:
            with atomic_path(path) as tmp, open(tmp, "wb") as f:
                np.savez(f, colours=drawn_object_colours(self.drawer, index, lights), positions=surf.positions, normals=surf.normals,
                         albedo=surf.albedo, directions=lights.directions, light_colours=lights.colours, ambient=lights.ambient,
                         volume=host_volume(self.session, self._drawn_volume), fudge=self.session.settings.fudge,
                         kind=type(obj).__name__.lower(), centre=view_objects.centre(obj), half_size=view_objects.half_size(obj),
                         display=self.display_label)
            self.session.status = f"probe {path}"
        except FlowlightError as exc:
            self.session.status = f"probe failed: {exc}"

    def write_state(self, path: Path) -> None:
        """Replace ``path`` by :meth:`state` as JSON, atomically (:func:`flowlight.apps.scripts.write_state`)."""
        failed = write_state(path, self.state())
        if failed:
            self.session.status = f"state file failed: {failed}"
