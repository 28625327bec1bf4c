"""What the paint demo's window says about itself: its fields of the ``--report`` lines
(canvas rectangles, the panel's fit, the frame's parts) and of the ``--state`` file
written every frame, which the tests wait on instead of guessing delays.
"""

from __future__ import annotations


class WindowReports:
    """A mixin of :class:`~flowlight.apps.paint.window.PaintWindow`: its own fields of the
    report and the state file (:class:`flowlight.apps.window.DemoWindow` writes them);
    it reads the window's attributes and writes nothing."""

    def report_fields(self) -> dict:
        """The paint demo's fields of a ``--report`` line (besides the frame rate by
        the demo's own frame timer, the screenshots and the status line: the base's):
        the canvas rectangles in window pixels (x, y from the top left, width,
        height), the message shown, the autosave restored at the start (None when
        none was) and the one this window writes (``autosave``). Also: the window's size, the free area the canvases share
        (``free``: the window less the panel and the shortcut strip), the panel's fit
        (``panel``: its content height against its window height, imgui's scroll
        range, the open sections, whether it is open, its rectangle ``rect`` and each control's,
        ``widgets``: ``[name, x, y, width, height]``), the status line's strip and its text's
        rectangles (``status_line``: ``rect``, ``text``; empty with no status), the font's pixel size (the
        frame's parts, ``parts_ms``, are the base's: this window marks ``iterations``
        and ``display``, the canvases; the rest are the window's own, imgui and the swap), how the light reached the
        screen (``display``: ``backend`` when every frame was drawn from the GL
        backend's textures) and how often the light was read back (``reads``: the
        backend's ``read_light`` and ``read_previous`` calls over the run); the tone
        curve and the exposure shown (``tone``, ``exposure``: stops); the model computed
        and the mean of the light last read (``model``, ``light_mean``); the engine the
        light runs on and why (``engine``: :meth:`~flowlight.apps.paint.engines.EngineChoice.record`,
        with ``--backend auto``'s trial times in ``ms``)."""
        session = self.session
        return {
            "cells": list(session.painting.shape) if session else [],
            "iterations": session.sim.iterations if session and session.sim is not None else 0,
            "canvas": [list(r) for r in self.canvas_rects],
            "message": session.message if session else "",
            "restored": str(session.restored_from) if session and session.restored_from else None,
            "autosave": str(session.autosaves.path) if session and session.autosaves.path else None,
            "window": list(self.screen_size()) if self.ctx is not None else [],
            "free": list(self.free_rect),
            "panel": dict(self.panel_fit),
            "status_line": dict(self.status_fit),
            "font_px": self.font_px,
            "engine": session.engine.record() if session and session.engine is not None else None,
            "display": "backend" if self.frame and self.direct_frames >= self.frame else ("readback" if not self.direct_frames else "mixed"),
            "direct_frames": self.direct_frames,
            "reads": dict(session.reads) if session else {},
            "tone": session.settings.tone if session else None,
            "model": session.sim.model if session and session.sim is not None else None,
            "light_mean": session.light_mean() if session else None,
            "exposure": session.exposure() if session else None,
        }

    def state_fields(self) -> dict:
        """The paint demo's fields of the ``--state`` file (besides the frame counter,
        the keys and full screen: the base's): the pointer as this frame saw it
        (window pixels from the top left) and whether the left button was down;
        whether a stroke is open; the undo and redo depths; the painting's checksum
        (:meth:`Painting.checksum`); whether Ctrl is held; the canvas rectangles; the
        window's size; the autosave restored at the start, if any; the model and the
        engine the light runs on (``backend``)."""
        painting = self.session.painting
        if self._checksum[0] != painting.version:
            self._checksum = (painting.version, painting.checksum())
        x, y, down = self.pointer
        return {
            "pointer": [x, y],
            "button": down,
            "stroke_open": painting.stroke_open,
            "undo": painting.undo_depth,
            "redo": painting.redo_depth,
            "checksum": self._checksum[1],
            "ctrl": self.ctrl_down,
            "canvas": [list(r) for r in self.canvas_rects],
            "window": list(self.window_size),
            "restored": str(self.session.restored_from) if self.session.restored_from else None,
            "model": self.session.sim.model if self.session.sim is not None else self.session.settings.model,
            "backend": self.session.backend,
        }
