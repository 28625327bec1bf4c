"""The 3D view's window: imgui-bundle controls and the scene drawn with moderngl on the
window's own GL context, mouse and keyboard; a :class:`~flowlight.apps.window.DemoWindow`,
which owns the frame timer, the keys (:data:`~flowlight.apps.view.session.SHORTCUTS`),
Esc, F11, F12, the shortcut strip, screenshots, the report and the state file.

This module owns :class:`ViewWindow`: the layout (controls on the left, the 3D view on
the rest), stepping the light and drawing it each frame
(:class:`~flowlight.apps.view.draw.SceneDrawer`), turning the mouse into the session's
moves, its own fields of the ``--report`` lines and the ``--state`` file, a script's
probe, and the view state saved on quit (:mod:`flowlight.apps.view.saved`). Everything it does to the scene goes
through :class:`~flowlight.apps.view.session.ViewSession`.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from flowlight.apps import explain
from flowlight.apps.view import objects as view_objects
from flowlight.apps.view import saved
from flowlight.apps.pacing import RenderScale
from flowlight.apps.shortcuts import Shortcut
from flowlight.apps.view.cascades import Extents
from flowlight.apps.view.draw import ResidentDisplay, ScaledView, SceneDrawer, drawn_on_device
from flowlight.apps.view.models import VIEW_MODELS, next_model
from flowlight.apps.view.outline import Outline
from flowlight.apps.view.overlays import Overlays, drawn_object_colours, host_volume, project
from flowlight.apps.view.script import ViewScriptPlayer
from flowlight.apps.view.session import LIMITS, MODES, SHORTCUTS, ViewSession
from flowlight.apps.window import DemoWindow
from flowlight.io.files import atomic_path
from flowlight.model.config import KERNELS
from flowlight.model.errors import FlowlightError
from flowlight.render.surfaces import OBJECT_ALBEDO

ORBIT_DEGREES_PER_PIXEL = 0.3
ZOOM_PER_NOTCH = 0.9
SCALE_KEY = Shortcut("F9", "render scale: auto / 1 / 0.75 / 0.5 / 0.35", ("f9",))
"""The window's own key for the render scale (:meth:`ViewWindow.window_key`), shown
before F11 in the strip."""
OUTLINE_KEY = Shortcut("W", "wall outlines on / off", ("w",))
"""The window's own key for the wall outlines (:mod:`flowlight.apps.view.outline`)."""
OWN_PANELS = ("flowlight view", "shortcuts", "view", "slices (L)")
"""The report's panels the view lays out itself (the rest lie over the view's top left)."""
PACKED = 0.5
"""The panel's rows packed closer than imgui's default: its item spacing and the
frames' padding, up and down, scaled by this."""
CLICK_PIXELS = 4.0
"""A press and release of the left button closer than this is a click (it selects the
object under the pointer), not an orbit."""


class ViewWindow(DemoWindow):
    """The imgui-bundle window: controls on the left, the 3D view on the rest."""

    name = "view"
    shortcuts = tuple(row for row in SHORTCUTS if row.keys != "F11") + (OUTLINE_KEY, SCALE_KEY) + tuple(row for row in SHORTCUTS if row.keys == "F11")
    player = ViewScriptPlayer
    gl_options = {"pack": "off"}  # unpacked: the layout with a resident frame
    marks_panels = True  # the report's panels: every window's rectangle and its controls'

    def __init__(self, session_factory, args, script=()):
        super().__init__(session_factory, args, script)
        self.session: ViewSession | None = None
        self.drawer: SceneDrawer | None = None
        self.resident: ResidentDisplay | None = None  # the light drawn from the backend's textures
        self.overlays: Overlays | None = None
        self.draw_seconds = 0.0
        self.all_draw_times: list[float] = []  # each frame's read-out and draw, for --report's mean
        self._drawn_volume = None
        self.view_rect = (0.0, 0.0, 1.0, 1.0)  # window pixels, top-left origin
        self.pointer = (0.0, 0.0)
        self.dragging = None  # "orbit", "pan", "light", "object" while a button is held in the view
        self.pressed_at = None  # where the left button went down, for telling a click from a drag
        self.drawn_lights = None  # (index, object, light set) the selected object was last drawn with, fixed-function
        self.scale = RenderScale(getattr(args, "render_scale", 1.0))  # the 3D view's fraction of the view's pixels
        self.scaled: ScaledView | None = None
        self.outline: Outline | None = None
        self.outlined = True  # the walls' crease edges drawn over the view (W)

    # ------------------------------------------------------------------ GL
    def start(self) -> None:
        self.backend_label = self.session.backend_name  # --backend auto's trial may have chosen another (apps.view.engines)
        self.drawer = SceneDrawer(self.ctx, self.session.walls, pixel_walls=self.session.pixel_walls)
        self.scaled = ScaledView(self.drawer)
        self.outline = Outline(self.drawer.renderer, self.session.walls)
        self.extents = Extents(self.drawer.renderer)  # the cascades' boxes (X)
        self.overlays = Overlays(self.ctx)
        self._resident_for = None
        self._follow_simulation()

    def _follow_simulation(self) -> None:
        """The resident display for the session's frame now (K and P make a new one):
        the flow's on the GL backend's device frame (``--display auto``); the lpv's
        coefficients are read back and drawn (``set_volume(coefficients=...)``)."""
        dyn = self.session.dyn
        if self._resident_for is dyn:
            return
        if self.resident is not None:
            self.resident.release()
            self.resident = None
        if self.args.display == "auto" and drawn_on_device(self.backend_label, self.session):
            self.resident = ResidentDisplay(self.drawer, dyn)
        self._resident_for = dyn

    def draw(self, now: float) -> None:
        """Step the light and draw the scene."""
        session = self.session
        self._follow_simulation()  # a new kernel or model rebuilt the simulation (K, P)
        if self.frame >= 5 and self.all_frame_times and not session.settings.paused:  # past the shaders compiling
            self.scale.frame(self.all_frame_times[-1] * 1e3)  # auto: held while paused, so a paused picture stays as it is
        session.advance()
        self.parts.mark("light")
        start = time.perf_counter()
        volume = session.volume(self.resident)
        if volume is not self._drawn_volume:
            self.drawer.show(session, volume)
            self._drawn_volume = volume
        self.drawer.set_objects(session.objects, OBJECT_ALBEDO)
        s = session.settings
        shown = self.overlays.measure(session, volume, self.drawer)
        self.parts.mark("read-out")
        ctx = self.ctx
        w, h = self.begin_screen()
        self.parts.mark("window clear")  # llvmpipe: the window's own framebuffer, all of it (no part of the light's)
        x, y, rw, rh = self.view_rect
        drawn = None if session.coefficients is not None else volume  # the lpv's: set above
        self.scaled.draw((x, h - y - rh, rw, rh), self.scale.value, session.camera, s.mode, s.fudge, s.exposure, drawn, walls=s.walls,
                         tone=session.tone, after=self._outline if self.outlined or s.extents else None, **shown)
        self.parts.mark("3D view")
        chosen = session.selected
        if s.mode == "fixed-function" and chosen is not None and chosen not in (shown["object_colours"] or {}):
            # what the selected object's program was given (probe)
            self.drawn_lights = (chosen, session.objects[chosen], shown["light_sets"][chosen])
        ctx.viewport = (0, 0, w, h)
        self.draw_seconds = time.perf_counter() - start
        self.all_draw_times.append(self.draw_seconds)

    def _outline(self, viewport) -> None:
        """The wall outlines over the 3D view just drawn (its depth), and the cascades'
        boxes where X shows them, in ``viewport``."""
        if self.outlined:
            self.outline.draw(viewport, self.session.camera, self.session.scene.shape)
        self.extents.draw(viewport, self.session)

    def screenshot_record(self):
        """The view rectangle and the state a screenshot shows, its status line included."""
        return {"view": list(self.view_rect), "render_scale": self.scale.value, "status": self.session.status, **self.session.state(),
                **self.overlays.state(self.session)}

    # ------------------------------------------------------------------ gui
    def layout(self, imgui, width: float, height: float) -> float:
        """The panel (24% of the width, within 300 pixels and 60%), the view on the
        rest above the strip: at 1280 x 800 and 1920 x 1080 the view takes over 70% of
        the window with the strip folded (F1)."""
        panel = min(max(width * 0.24, 300.0), width * 0.6)
        self.view_rect = (panel, 0.0, max(1.0, width - panel), max(1.0, height - self.keys_height))
        return panel

    def controls(self, imgui, panel: float, height: float, flags) -> None:
        """The control panel, and the slice view's window where it is on. Laid out to
        fit 1280 x 800 at the default font scale without scrolling (issue 25, item 5):
        its rows packed closer than imgui's default, the figures a class need not read
        (the frame's parts, the render scale, the camera, the backend's words) in
        tooltips, the objects in one list box line, the status line last, wrapped."""
        session = self.session
        s = session.settings
        imgui.set_next_window_pos((0, 0))
        imgui.set_next_window_size((panel, height))
        style = imgui.get_style()
        imgui.push_style_var(imgui.StyleVar_.item_spacing, (style.item_spacing.x, style.item_spacing.y * PACKED))
        imgui.push_style_var(imgui.StyleVar_.frame_padding, (style.frame_padding.x, style.frame_padding.y * PACKED))
        imgui.begin("flowlight view", None, flags | imgui.WindowFlags_.no_title_bar)
        imgui.push_item_width(panel * 0.38)  # room for the labels beside in a narrow panel
        self._readouts(imgui)
        imgui.separator()
        self._simulation_controls(imgui)
        imgui.separator()
        self._objects(imgui)
        imgui.separator()
        self.overlays.panel(imgui, session)
        if session.status:
            self._status_line(imgui, height)
        imgui.pop_item_width()
        imgui.end()
        imgui.pop_style_var(2)
        if s.slices and self._drawn_volume is not None:
            # right of the other windows over the view's top left (the lag overlay's) as last drawn
            x, y, w, h = self.view_rect
            left = max([x] + [r[0] + r[2] for name, p in self.drawn_panels.items() if name not in OWN_PANELS
                              for r in [p["rect"]] if r[0] < x + w / 2 and r[1] < y + h / 2])
            self.overlays.slice_window(imgui, session, self._drawn_volume, self.view_rect, flags, left=left + 8)

    def _status_line(self, imgui, height: float) -> None:
        """The status line, wrapped, in the room left at the panel's foot: a line too
        long for it is cut at a word, ending in "...", whole in its tooltip."""
        text = self.session.status
        width = imgui.get_content_region_avail().x
        room = height - imgui.get_cursor_pos_y() - imgui.get_style().window_padding.y
        shown = text
        words = text.split(" ")
        while len(words) > 1 and imgui.calc_text_size(shown, wrap_width=width).y > room:
            words.pop()
            shown = " ".join(words) + " ..."
        imgui.text_wrapped(shown)
        if shown != text and imgui.is_item_hovered():
            imgui.set_tooltip(text)

    def _readouts(self, imgui) -> None:
        """The scene, how the light is computed and shown, the iteration count; the
        times of a frame's parts and the render scale in the last one's tooltip."""
        session = self.session
        nz, ny, nx = session.scene.shape
        imgui.text_wrapped(f"{session.scene.name or 'scene'}: {nx}x{ny}x{nz}")
        auto = session.engine is not None and session.engine.asked == "auto"
        imgui.text(f"{self.backend_label}{' (auto)' if auto else ''}, {session.dyn.path} frame, {self.display_label}")
        if imgui.is_item_hovered():
            imgui.set_tooltip(f"{session.engine.line if session.engine else 'backend ' + self.backend_label}; the light's frame on the {'device' if session.dyn.path == 'device' else 'host'}; "
                              f"displayed {'from the backend textures (resident)' if self.resident is not None else 'from the light read back'}")
        imgui.text(f"iteration {session.sim.iterations}" + ("   PAUSED" if session.settings.paused else ""))
        if imgui.is_item_hovered():
            fps, ms = self.rate()
            imgui.set_tooltip(f"iterations of the simulation now running: K, P and R start it again ({explain.RESTARTS})\n"
                              f"frame {ms:.1f} ms ({fps:.0f} fps): light {session.sim_seconds * 1e3:.1f} ms, draw {self.draw_seconds * 1e3:.1f} ms\n"
                              f"render scale {self.scale.label} (F9)")

    def _simulation_controls(self, imgui) -> None:
        """The objects' mode, the model, the fudge, iterations per frame, the kernel,
        run, step and reset, the exposure, the light's orbit. A control with no status
        line of its own clears the one shown (the next action came)."""
        session = self.session
        s = session.settings
        for mode in MODES:
            if imgui.radio_button(mode, s.mode == mode) and s.mode != mode:
                s.mode = mode
                session.status = explain.mode_line(mode)
            imgui.same_line()
        imgui.new_line()
        imgui.text("model (P)")
        if imgui.is_item_hovered():
            imgui.set_tooltip(explain.model_line(session.sim.model, False, scheme=session.dyn.scheme))
        for model in VIEW_MODELS:
            imgui.same_line()
            if imgui.radio_button(model, s.model == model) and model != s.model:
                next_model(session)
        changed, fudge = imgui.slider_float("fudge", s.fudge, *LIMITS["fudge"], "%.2f")
        if changed:
            s.fudge = fudge
            session.status = explain.fudge_line(fudge, s.model)
            session.refresh()
        changed, s.iterations_per_frame = imgui.slider_int("iterations/frame", s.iterations_per_frame, *LIMITS["iterations_per_frame"])
        if changed:
            session.status = ""
        imgui.text("kernel")
        for kernel in KERNELS[3]:
            imgui.same_line()
            if imgui.radio_button(str(kernel), s.kernel == kernel) and kernel != s.kernel:
                try:
                    session.set_kernel(kernel)
                except FlowlightError as exc:
                    session.status = f"kernel not changed: {exc}"
        for i, (label, key) in enumerate((("run" if s.paused else "pause", "space"), ("step", "n"), ("reset", "r"))):
            if i:
                imgui.same_line()
            if imgui.button(label):
                self.act(key)
        changed, s.auto_exposure = imgui.checkbox("auto", s.auto_exposure)
        if changed:
            session.status = ""
            session.refresh()
        imgui.same_line()
        imgui.set_next_item_width(-1.0)  # the rest of the line
        changed, exposure = imgui.slider_float("##exposure", s.exposure, -16.0, 8.0, "exposure %.1f")
        if changed:
            s.exposure, s.auto_exposure, session.status = exposure, False, ""
        changed, s.orbit = imgui.checkbox("light orbits (O)", s.orbit)
        if changed:
            session.status = ""

    def _objects(self, imgui) -> None:
        """The light's position; the objects in one list box (the selected one shown,
        every one a line when it opens); add, remove; the camera in a tooltip."""
        session = self.session
        imgui.text("light ({:.1f}, {:.1f}, {:.1f})".format(*session.light.position))
        if imgui.is_item_hovered():
            c = session.camera
            imgui.set_tooltip(f"arrows, PgUp, PgDn and Ctrl + drag move the light, O orbits it\ncamera yaw {c.yaw:.0f} pitch {c.pitch:.0f} (C: home)")
        labels = ["{} {} ({:.1f}, {:.1f}, {:.1f})".format(i + 1, type(obj).__name__.lower(), *view_objects.centre(obj))
                  for i, obj in enumerate(session.objects)]
        chosen = session.selected
        shown = labels[chosen] if chosen is not None else f"{len(labels)} objects, none selected" if labels else "no objects (S, B)"
        imgui.set_next_item_width(-1.0)
        room = imgui.calc_item_width() - imgui.get_frame_height() - 2 * imgui.get_style().frame_padding.x
        if imgui.calc_text_size(shown).x > room:  # shortened to fit its box; all of it in the tooltip
            shown = shown.split(" (")[0]
        if imgui.begin_combo("##objects", shown):
            for i, label in enumerate(labels):
                if imgui.selectable(label, i == chosen)[0]:
                    session.select(i)
            imgui.end_combo()
        if imgui.is_item_hovered() and chosen is not None:
            imgui.set_tooltip(f"{labels[chosen]}: click or Tab selects, Shift + drag moves it")
        for i, (label, key) in enumerate((("+ sphere", "s"), ("+ box", "b"), ("remove", "delete"))):
            if i:
                imgui.same_line()
            if imgui.button(label):
                self.act(key)

    def overlay(self, imgui) -> None:
        """The mode, the light's marker and the selected object's, over the view."""
        session = self.session
        s = session.settings
        fps, _ = self.rate()
        # the mode, large, over the view: what a class must see when it toggles
        draw = imgui.get_foreground_draw_list()
        model = session.sim.model + (f" {session.dyn.scheme}" if len(session.sim.variant.frame_schemes) > 1 else "")  # the lpv's frames named
        kernel = "faces" if session.sim.variant.coefficients else s.kernel
        line = (f"{model}   {s.mode}   kernel {kernel}   fudge {s.fudge:.2f}   {s.iterations_per_frame} it/frame   {fps:.0f} fps   "
                f"scale {self.scale.label}")
        corner = (self.view_rect[0] + 10, self.view_rect[1] + 8)
        draw.add_text(corner, 0xFFFFFFFF, line)
        size = imgui.calc_text_size(line)
        self.panels["view"] = {"rect": list(self.view_rect), "scroll_max_y": 0.0, "content_height": 0.0,
                               "widgets": [["the mode line", *corner, float(size.x), float(size.y)]]}
        self.overlays.foreground(imgui, session, self.view_rect)
        marker = self.on_screen(session.light.position)
        if marker is not None:  # where the point light is: it has no mesh of its own
            draw.add_circle_filled(marker, 7.0, 0xFF40D8FF)
            draw.add_circle(marker, 9.0, 0xFF000000, 0, 2.0)
        chosen = session.selected_object
        marker = None if chosen is None else self.on_screen(view_objects.centre(chosen))
        if marker is not None:  # the selected object: what Shift + drag and Shift + keys move
            draw.add_circle(marker, 6.0, 0xFFFFC040, 0, 2.0)

    def window_key(self, name: str) -> bool:
        """F9: the next render scale (:meth:`~flowlight.apps.pacing.RenderScale.cycle`);
        W: the wall outlines on or off."""
        if name == "w":
            self.outlined = not self.outlined
            self.session.status = ("wall outlines: the walls' edges drawn, so an unlit room's shape shows" if self.outlined
                                   else "wall outlines off: only the light shows the walls")
            return True
        if name != "f9":
            return False
        self.scale.cycle()
        self.session.status = f"render scale {self.scale.label}"
        return True

    @property
    def display_label(self) -> str:
        """``resident`` (drawn from the backend's textures) or ``readback``."""
        return "readback" if self.resident is None else self.resident.name

    # ------------------------------------------------------------------ input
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
    def save_on_exit(self) -> None:
        """The view state saved (unless ``--fresh``); a failure is a warning."""
        path = getattr(self.args, "view_state", None)
        if path:
            try:
                saved.save(self.session, path)
            except FlowlightError as exc:
                print(f"flowlight: warning: the view state was not saved: {' '.join(str(exc).split())}", file=sys.stderr)

    def release(self) -> None:
        if self.resident is not None:
            self.resident.release()
        if self.scaled is not None:
            self.scaled.release()
        if self.outline is not None:
            self.outline.release()
            self.extents.release()
        if self.drawer is not None:
            self.overlays.release()
            self.drawer.release()
        if self.session is not None:
            self.session.release()

    def report_fields(self) -> dict:
        """The view's fields of a ``--report`` line (besides the frame rate by this
        window's own frame timer, the screenshots, each with the state it showed, the
        status line and full screen: the base's): the last frame's light and draw
        times, the mean draw time (read-out included; the first five left out), how the
        light reaches the screen, the engine the light runs on and why (``engine``:
        :meth:`~flowlight.apps.engines.EngineChoice.record`, ``--backend auto``'s trial
        times in ``ms``), the cells, the view rectangle in window pixels (x, y
        from the top left, width, height), the window's size and the share of it the
        3D view takes (``view_share``), and the session's state."""
        return {
            "light_ms": self.session.sim_seconds * 1e3,
            "draw_ms": self.draw_seconds * 1e3,
            "draw_ms_mean": float(np.mean(self.all_draw_times[5:]) * 1e3) if len(self.all_draw_times) > 5 else 0.0,
            "display": self.display_label,
            "engine": self.session.engine.record() if self.session.engine is not None else None,
            "render_scale": self.scale.value,
            "render_scale_auto": self.scale.auto,
            "view_pixels": list(ScaledView.scaled(self.view_rect, self.scale.value)),
            "cells": list(self.session.scene.shape),
            "view": list(self.view_rect),
            "window": list(self.screen_size()),
            "view_share": self.view_rect[2] * self.view_rect[3] / float(np.prod(self.screen_size())),
            "outline": self.outlined,
            "extents_drawn": self.extents.shown,  # the cascades' boxes outlined in the last frame (X)
            **self.session.state(),
            **self.overlays.state(self.session),
        }

    def state_fields(self) -> dict:
        """The view's fields of the ``--state`` file (besides the frame counter, the
        keys and full screen: the base's): the pointer (window pixels from the top
        left) and the drag under way, the view rectangle, and the session's state
        (mode, light, objects, camera, settings)."""
        return {
            "pointer": list(self.pointer),
            "dragging": self.dragging,
            "view": list(self.view_rect),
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
            self.write_failed(f"probe failed: {exc}")
