"""What the paint demo's window says about itself: the ``--report`` lines (frame rate,
canvas rectangles, the panel's fit, the frame's parts) and the ``--state`` file written
every frame, which the tests wait on instead of guessing delays.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flowlight.apps.scripts import write_state


class WindowReports:
    """A mixin of :class:`~flowlight.apps.paint.window.PaintWindow`: it reads the
    window's attributes and writes nothing but the report and the state file."""

    def report(self, event: str) -> dict:
        """What ``--report`` prints: the frame rate by this window's own frame timer
        (the first frames, which compile shaders, left out), the canvas rectangles in
        window pixels (x, y from the top left, width, height), the message and the
        status line shown, and the autosave restored at the start (None when none was).
        Also: the window's size, the free area the canvases share (``free``: the window
        less the panel and the shortcut strip), the panel's fit (``panel``: its content
        height against its window height, imgui's scroll range, the open sections), the
        font's pixel size; the mean ms of a frame's parts (``parts_ms``: the iterations,
        the canvases, the rest is the window's own work; with ``--timing`` each part
        waits for the GPU), how the light reached the screen (``display``: ``backend``
        when every frame was drawn from the GL backend's textures) and how often the
        light was read back (``reads``: the backend's ``read_light`` and
        ``read_previous`` calls over the run)."""
        skip = min(5, max(0, len(self.all_frame_times) - 1))
        times = np.array(self.all_frame_times[skip:])
        session = self.session
        parts = {name: float(np.mean(values[skip:]) * 1e3) if values[skip:] else 0.0 for name, values in self.part_times.items()}
        if self.ctx is not None:
            size = list(self.ctx.screen.size)
        else:
            size = []
        return {
            "event": event,
            "frames": self.frame,
            "fps": float(len(times) / times.sum()) if times.size and times.sum() > 0 else 0.0,
            "ms_per_frame": float(times.mean() * 1e3) if times.size else 0.0,
            "backend": self.backend_label,
            "cells": list(session.painting.shape) if session else [],
            "iterations": session.sim.iterations if session and session.sim is not None else 0,
            "canvas": [list(r) for r in self.canvas_rects],
            "screenshots": self.screenshots,
            "message": session.message if session else "",
            "status": session.status if session else "",
            "restored": str(session.restored_from) if session and session.restored_from else None,
            "window": size,
            "free": list(self.free_rect),
            "panel": dict(self.panel_fit),
            "font_px": self.font_px,
            "parts_ms": parts,
            "timing": bool(self.args.timing),
            "display": "backend" if self.frame and self.direct_frames >= self.frame else ("readback" if not self.direct_frames else "mixed"),
            "direct_frames": self.direct_frames,
            "reads": dict(session.reads) if session else {},
        }

    def state(self) -> dict:
        """What ``--state`` writes at the end of every frame, after this frame's input
        has been handled: the frame counter; the pointer as this frame saw it (window
        pixels from the top left) and whether the left button was down; whether a
        stroke is open; the undo and redo depths; the painting's checksum
        (:meth:`Painting.checksum`); whether Ctrl is held, how many shortcuts the
        keyboard gave and the last one; the canvas rectangles; the autosave restored at
        the start, if any."""
        painting = self.session.painting
        if self._checksum[0] != painting.version:
            self._checksum = (painting.version, painting.checksum())
        x, y, down = self.pointer
        return {
            "frame": self.frame,
            "pointer": [x, y],
            "button": down,
            "stroke_open": painting.stroke_open,
            "undo": painting.undo_depth,
            "redo": painting.redo_depth,
            "checksum": self._checksum[1],
            "ctrl": self.ctrl_down,
            "keys_pressed": self.keys_pressed,
            "last_key": self.last_key,
            "canvas": [list(r) for r in self.canvas_rects],
            "restored": str(self.session.restored_from) if self.session.restored_from else None,
        }

    def write_state(self, path: Path) -> None:
        """Replace ``path`` by :meth:`state` as JSON, atomically (:func:`flowlight.apps.scripts.write_state`)."""
        failed = write_state(path, self.state())
        if failed:
            self.session.status = f"state file failed: {failed}"
