"""The paint demo's session: a painting, its simulation and every action on them.

This module owns :class:`PaintSession`: the :class:`~flowlight.Simulation` of the
painting (any backend, by name; rebuilt, with its light kept, when the rule changes;
handed each edit with ``set_scene`` so the light keeps flowing), the :class:`Settings`
the controls set, the steady state shown beside, the residual plot, the exposure, every
action a key or a button triggers (:meth:`PaintSession.press`), and the autosave:
writing it after every change, to the file this session claimed
(:mod:`flowlight.apps.paint.autosave`: :func:`autosave_path`, or a window's own where
another window holds it), and restoring it at the next start (:func:`opening_painting`).
Window-free, so tests and the script player run exactly what the keys and buttons run.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flowlight.apps import explain
from flowlight.apps.paint.autosave import Autosave, autosave_path
from flowlight.apps.paint.model import STARTERS, Painting, lamp_colour, starting_painting
from flowlight.apps.shortcuts import Shortcut, actions, press
from flowlight.apps.window import model_options
from flowlight.backends.base import relative_residual
from flowlight.backends.models import MODELS, get_model
from flowlight.io.images import auto_exposure
from flowlight.io.tone import DEFAULT_TONE, LOG_STOPS, TONES, auto_stops
from flowlight.model.config import DEFAULT_KERNEL, KERNELS
from flowlight.model.errors import FlowlightError, NotConvergentError
from flowlight.model.lpv import LpvConfig, constants, lpv_steady_state
from flowlight.model.steady import steady_state
from flowlight.solve.simulation import Simulation

TOOLS = ("wall", "eraser", "light")
BOUNDARIES = ("dark", "clamp", "sky")
SKY = "sky:0.2,0.3,0.5"
PAINT_MODELS = tuple(MODELS)
"""The models the demo offers (P switches, ``--model``): the flow and light propagation volumes."""
KERNEL_CHOICES = KERNELS[2]
"""The kernels the demo offers (K cycles them; the panel's buttons, ``--kernel``)."""
RESIDUAL_EVERY = 4
"""Frames between residual measurements (and auto exposure updates): the one read back
of a display that draws the GL backend's light straight from its textures."""


# --------------------------------------------------------------------------- the autosave
def opening_painting(scene: str | None = None, intensity: float | None = None, fresh: bool = False):
    """The painting a start opens, as ``(painting, restored_from, note)``: the named
    ``scene`` if there is one; else the autosave (unless ``fresh``), and then
    ``restored_from`` is its path; else ``room``. ``note`` says why an autosave that is
    there was not restored ("" otherwise)."""
    if scene:
        return starting_painting(scene, intensity), None, ""
    path, note = autosave_path(), ""
    if path.is_file() and not fresh:
        try:
            return Painting.from_image(path), path, ""
        except FlowlightError as exc:  # never refuse to start over an unreadable autosave
            note = f"the autosave could not be read ({exc}); it is left as it was until the first stroke"
    return starting_painting("room", intensity), None, note


# --------------------------------------------------------------------------- session
def boundary_of(settings: "Settings") -> str:
    """The boundary ``settings`` name, as the simulation takes it (sky: :data:`SKY`)."""
    return SKY if settings.boundary == "sky" else settings.boundary


def simulation(painting: Painting, settings: "Settings", backend: str, options=None) -> Simulation:
    """A simulation of ``painting`` from dark under the rule ``settings`` set (model,
    kernel, boundary, self weight) on ``backend`` with its ``options``: the session's,
    and each one the engine trial times (:mod:`flowlight.apps.paint.engines`)."""
    flow = not get_model(settings.model).coefficients  # the lpv has its face neighbours and no centre weight
    return Simulation(painting.scene(), backend, kernel=settings.kernel if flow else None, boundary=boundary_of(settings),
                      self_weight=settings.self_weight if flow else 0.0, options=model_options(settings.model, backend, options),
                      model=settings.model)


@dataclass
class Settings:
    """What the controls set; every field is shown in the window."""

    tool: str = "wall"
    brush: float = 2.0
    """Brush radius, cells."""
    occlusion: float = 1.0
    """The wall brush's occlusion: 1 solid, 0.5 lets half through (grey level 1 - o)."""
    light_colour: tuple = (1.0, 0.8, 0.4)
    iterations_per_frame: int = 16
    kernel: int = DEFAULT_KERNEL[2]
    self_weight: float = 0.0
    boundary: str = "dark"
    exposure: float = 0.0
    auto_exposure: bool = True
    tone: str = DEFAULT_TONE
    """The display's tone curve (:mod:`flowlight.io.tone`): log, or linear (T switches)."""
    paused: bool = False
    compare: bool = False
    model: str = "flow"
    """The model computed: flow, or lpv (its 2D engine: face neighbours, no kernel or centre weight)."""


class PaintSession:
    """The painting, its simulation and every action (window-free, so tests and the
    script player use exactly what the keys and buttons use)."""

    def __init__(self, painting: Painting, backend: str = "numpy", options=None, settings: Settings | None = None):
        self.painting = painting
        self.backend = backend
        self.options = options
        """The backend's options (every simulation this session makes is made with them)."""
        self.settings = settings or Settings()
        self.sim = None
        self.message = ""
        self.status = ""
        self.residuals: collections.deque = collections.deque(maxlen=240)
        self.steady: np.ndarray | None = None
        self.steady_version = -1
        self.saved_version = painting.version
        self.save_path: Path | None = None
        self.restored_from: Path | None = None
        """The autosave this session's painting was restored from, if it was."""
        self.stroke_last = None
        self._scene_version = -1
        self._frames = 0
        self._exposure = (-1, 0.0, DEFAULT_TONE)
        self.tone_stops = LOG_STOPS
        """The log curve's range, stops: chosen with the auto exposure (kept while it is off)."""
        self._last_light = np.zeros(painting.shape + (3,), np.float32)
        self._sampled: np.ndarray | None = None  # the light read with the last residual
        self.failed_writes: list[str] = []
        """The saves and autosaves that failed (each its status line), for the window to say so."""
        self.engine = None
        """How the window chose the engine the light runs on (its
        :class:`~flowlight.apps.paint.engines.EngineChoice`; None without a window)."""
        self.autosaves = Autosave()
        """Where this session autosaves (:meth:`claim_autosave`)."""
        self.reads = collections.Counter()
        """How often the light was read back from the backend (``read_light``,
        ``read_previous``), over every simulation this session made."""
        self.rebuild()

    # ------------------------------------------------------------------ simulation
    def _boundary(self) -> str:
        return boundary_of(self.settings)

    def rebuild(self) -> None:
        """A new simulation for new rule settings; the light so far keeps flowing."""
        light = self.sim.light if self.sim is not None else None
        if self.sim is not None:
            self.sim.release()
            self.sim = None
        try:
            self.sim = simulation(self.painting, self.settings, self.backend, self.options)
            if light is not None and light.shape == self.sim.scene.shape + (self.sim.scene.channels,):
                self.sim.set_light(light)
            self._count_reads(self.sim.backend)
            self.message = ""
        except FlowlightError as exc:
            self.sim = None
            self.message = _explain(exc)
        self._scene_version = self.painting.version
        self.residuals.clear()
        self.steady_version = -1

    def _count_reads(self, backend) -> None:
        """Count ``backend``'s read backs in :attr:`reads` (its own internal ones too)."""
        for name in ("read_light", "read_previous"):
            method = getattr(backend, name)

            def counted(*args, _method=method, _name=name, **kwargs):
                self.reads[_name] += 1
                return _method(*args, **kwargs)

            setattr(backend, name, counted)

    def sync_scene(self) -> None:
        """Give the simulation the painting's scene (no reset: the light keeps flowing)."""
        if self._scene_version == self.painting.version:
            return
        if self.sim is None or self.sim.scene.shape != self.painting.shape:
            self.rebuild()
            return
        try:
            self.sim.set_scene(self.painting.scene())
            self.message = ""
        except FlowlightError as exc:
            self.message = _explain(exc)
        self._scene_version = self.painting.version

    def advance(self) -> None:
        """One frame's iterations (none while paused)."""
        self.sync_scene()
        if self.sim is not None and not self.settings.paused and not self.message:
            self._step(self.settings.iterations_per_frame)

    def _step(self, n: int) -> None:
        try:
            self.sim.step(n)
            self._frames += 1
            if self._frames % RESIDUAL_EVERY == 0 or n == 1:
                # reading both light fields back costs on a GPU backend: not every frame;
                # the light read is kept for the auto exposure of a display that reads none
                self._sampled = light = self.sim.light
                r = relative_residual(light, self.sim.backend.read_previous())
                self.residuals.append(math.log10(r) if r > 0 else -8.0)
        except FlowlightError as exc:
            self.message = _explain(exc)
            self.settings.paused = True

    def light(self) -> np.ndarray:
        """The light now, ``(h, w, 3)`` float32 (dark when there is no simulation)."""
        if self.sim is None:
            return np.zeros(self.painting.shape + (3,), np.float32)
        try:
            self._last_light = np.ascontiguousarray(self.sim.light, np.float32)
        except FlowlightError as exc:
            self.message = _explain(exc)
        return self._last_light

    def steady_light(self) -> np.ndarray | None:
        """The converged steady state of the current painting (solved when it changed)."""
        if self.steady_version != self.painting.version:
            self.steady_version = self.painting.version
            try:
                self.steady = self._steady(self.painting.scene()).astype(np.float32)
            except FlowlightError as exc:
                self.steady = None
                self.status = "steady state: " + _explain(exc)
        return self.steady

    def _steady(self, scene) -> np.ndarray:
        """The exact steady state of ``scene`` under the model and rule now: the lpv's
        read out of its coefficients (L = Y0 v0), grid + (C,)."""
        s = self.settings
        if get_model(s.model).coefficients:
            v = lpv_steady_state(scene, LpvConfig(scene.dims, scene.channels, self._boundary()))
            return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)
        return steady_state(scene, kernel=s.kernel, boundary=self._boundary(), self_weight=s.self_weight)

    def light_mean(self) -> float:
        """The mean of the light last read to the host (0 before any)."""
        light = self._sampled if self._sampled is not None else self._last_light
        return float(light.mean())

    def exposure(self, light: np.ndarray | None = None) -> float:
        """The display exposure: the slider's, or auto (re-measured every few frames)
        from ``light``, or, without it, from the light last read with the residual
        (a display that draws the backend's textures reads nothing else)."""
        if not self.settings.auto_exposure:
            return self.settings.exposure
        frame, value, tone = self._exposure
        if light is None:
            light = self._sampled
            if light is None:
                return value
        if frame < 0 or self._frames - frame >= RESIDUAL_EVERY or self._frames < frame or tone != self.settings.tone:
            value = auto_exposure(light, tone=self.settings.tone)  # each curve's own (flowlight.io.tone.AUTO)
            self._exposure = (self._frames, value, self.settings.tone)
            self.tone_stops = auto_stops(light)
        return value

    # ------------------------------------------------------------------ painting
    def brush_colour(self) -> np.ndarray:
        s = self.settings
        if s.tool == "eraser":
            return np.array([255, 255, 255], np.uint8)
        if s.tool == "light":
            return lamp_colour(s.light_colour)
        v = int(round((1.0 - s.occlusion) * 255))
        return np.array([v, v, v], np.uint8)

    def stroke_to(self, x: float, y: float) -> None:
        """Extend the stroke to (x, y), cell units (a new stroke when none is open). The
        simulation is given the new scene once, by the next frame's :meth:`advance` or
        :meth:`end_stroke`, however many points a frame adds (a scene is the painting's
        every cell)."""
        start = self.stroke_last if self.stroke_last is not None else (x, y)
        self.painting.paint_segment(start, (x, y), self.settings.brush, self.brush_colour())
        self.stroke_last = (x, y)

    def end_stroke(self) -> None:
        """The stroke closed: the simulation given its scene, the painting autosaved."""
        self.stroke_last = None
        self.sync_scene()
        if self.painting.end_stroke():
            self.autosave()

    def stroke(self, points) -> None:
        for x, y in points:
            self.stroke_to(x, y)
        self.end_stroke()

    def claim_autosave(self) -> str:
        """Claim the autosave for this session (:class:`~flowlight.apps.paint.autosave.Autosave`:
        a window opening claims it at once, else the first autosave does); the note,
        also the status line, where another window holds it and this one autosaves to
        a file of its own ("" otherwise)."""
        note = self.autosaves.claim()
        if note:
            self.status = note
        return note

    def autosave(self) -> None:
        """The painting to this session's autosave; a failure is the status line and
        one of :attr:`failed_writes` (the window says so on stderr and exits 2)."""
        try:
            self.claim_autosave()
            self.painting.save(self.autosaves.path)
        except (OSError, FlowlightError) as exc:
            self.status = f"autosave failed: {exc}"
            self.failed_writes.append(self.status)

    def release(self) -> None:
        """The simulation released and the autosave's lock given back."""
        if self.sim is not None:
            self.sim.release()
        self.autosaves.release()

    def save(self, path=None) -> None:
        path = Path(path or self.save_path or f"{self.painting.name or 'painting'}.png")
        try:
            self.painting.save(path)
            self.save_path = path
            self.saved_version = self.painting.version
            self.status = f"saved {path}"
        except (OSError, FlowlightError) as exc:
            self.status = f"save failed: {exc}"
            self.failed_writes.append(self.status)

    def load(self, source) -> None:
        try:
            new = starting_painting(source)
        except (OSError, FlowlightError) as exc:
            self.status = f"load failed: {_explain(exc)}"
            return
        self.painting.replace_pixels(new.pixels, new.intensity, new.name)
        self.autosave()
        self.status = f"loaded {source}"
        self.rebuild()

    # ------------------------------------------------------------------ keys
    def press(self, key: str) -> str:
        """Run a shortcut's action (names as :data:`SHORTCUTS` lists them): its row's
        method; returns the key, or "" for a key that is no shortcut of the session's.
        The status line clears as the action comes (the action may write a new one)."""
        if key in ACTIONS:
            self.status = ""
        return key if press(self, ACTIONS, key) else ""

    def tool_key(self, key: str) -> None:
        """W, E, L: the wall, eraser, light tool."""
        self.settings.tool = {"w": "wall", "e": "eraser", "l": "light"}[key]

    def brush_key(self, key: str) -> None:
        """[ and ]: the brush half a cell smaller, larger (0.5 to 32 cells)."""
        s = self.settings
        s.brush = max(0.5, s.brush - 0.5) if key == "[" else min(32.0, s.brush + 0.5)

    def undo_key(self, key: str) -> None:
        """Ctrl+Z, U: the last stroke undone (and autosaved so)."""
        self.painting.undo() and self.autosave()

    def redo_key(self, key: str) -> None:
        """Ctrl+Y, Ctrl+Shift+Z: the undone stroke back (and autosaved so)."""
        self.painting.redo() and self.autosave()

    def pause_key(self, key: str) -> None:
        """Space: pause or run."""
        self.settings.paused = not self.settings.paused

    def step_key(self, key: str) -> None:
        """N: one iteration of the current painting."""
        self.sync_scene()
        if self.sim is not None and not self.message:
            self._step(1)

    def reset_key(self, key: str) -> None:
        """R: the light back to dark."""
        if self.sim is not None:
            self.sim.reset()
            self.residuals.clear()

    def kernel_key(self, key: str) -> None:
        """K: the next kernel (:data:`KERNEL_CHOICES`), the light kept flowing."""
        s = self.settings
        s.kernel = KERNEL_CHOICES[(KERNEL_CHOICES.index(s.kernel) + 1) % len(KERNEL_CHOICES)]
        self.changed("kernel")

    def changed(self, what: str) -> None:
        """A control changed the rule (``kernel``, ``boundary``, ``model``): the new
        simulation, the light kept flowing, and the status line saying what changed and
        what to look for (:mod:`flowlight.apps.explain`)."""
        s = self.settings
        lpv = get_model(s.model).coefficients
        if what == "kernel" and lpv:
            self.status = explain.kernel_refused(s.kernel, s.model)
            return
        self.rebuild()
        line = {"kernel": lambda: explain.kernel_line(s.kernel), "boundary": lambda: explain.boundary_line(s.boundary),
                "model": lambda: explain.model_line(s.model)}[what]()
        self.status = self.message or line

    def model_key(self, key: str) -> None:
        """P: the next model (:data:`PAINT_MODELS`), the light kept flowing."""
        s = self.settings
        s.model = PAINT_MODELS[(PAINT_MODELS.index(s.model) + 1) % len(PAINT_MODELS)]
        self.changed("model")

    def boundary_key(self, key: str) -> None:
        """B: the next boundary (:data:`BOUNDARIES`)."""
        s = self.settings
        s.boundary = BOUNDARIES[(BOUNDARIES.index(s.boundary) + 1) % len(BOUNDARIES)]
        self.changed("boundary")

    def compare_key(self, key: str) -> None:
        """C: the steady state beside the live light, or not."""
        self.settings.compare = not self.settings.compare

    def exposure_key(self, key: str) -> None:
        """+ (=) and -: half a stop up, down (the auto exposure off); A: the auto exposure on or off."""
        s = self.settings
        if key == "a":
            s.auto_exposure = not s.auto_exposure
        else:
            s.auto_exposure, s.exposure = False, s.exposure + (-0.5 if key == "-" else 0.5)

    def tone_key(self, key: str) -> None:
        """T: the tone curve, log (a dim room beside a bright one) or linear (1 - exp(-x))."""
        s = self.settings
        s.tone = TONES[(TONES.index(s.tone) + 1) % len(TONES)]
        self.status = f"tone: {s.tone} ({TONE_NOTES[s.tone]})"

    def iterations_key(self, key: str) -> None:
        """Up, Down: iterations per frame doubled, halved (1 to 512)."""
        s = self.settings
        s.iterations_per_frame = min(512, s.iterations_per_frame * 2) if key == "up" else max(1, s.iterations_per_frame // 2)

    def save_key(self, key: str) -> None:
        """Ctrl+S: the painting saved where it was last saved or loaded."""
        self.save()

    def starter_key(self, key: str) -> None:
        """1, 2, 3: the room, the maze, the empty canvas."""
        self.load(STARTERS[int(key) - 1])


TONE_NOTES = {"log": "each stop an equal step of the display: a dim room shows beside a bright one",
              "linear": "1 - exp(-x): the bright room's detail, a dim room black"}
"""What the status line says of each tone curve when T picks it."""

SHORTCUTS = (
    Shortcut("W E L", "wall, eraser, light", ("w", "e", "l"), do="tool_key"),
    Shortcut("[ ]", "brush size", ("[", "]"), repeat=True, do="brush_key"),
    Shortcut("Ctrl+Z, U", "undo stroke", ("ctrl+z", "u"), do="undo_key"),
    Shortcut("Ctrl+Y", "redo stroke", ("ctrl+y", "ctrl+shift+z"), do="redo_key"),
    Shortcut("Space", "pause / run", ("space",), do="pause_key"),
    Shortcut("N", "single step", ("n",), repeat=True, do="step_key"),
    Shortcut("R", "reset to dark", ("r",), do="reset_key"),
    Shortcut("K", "kernel " + " / ".join(map(str, KERNEL_CHOICES)), ("k",), do="kernel_key"),
    Shortcut("B", "boundary", ("b",), do="boundary_key"),
    Shortcut("P", "model: " + " / ".join(PAINT_MODELS), ("p",), do="model_key"),
    Shortcut("C", "steady state", ("c",), do="compare_key"),
    Shortcut("+ - A", "exposure, auto", ("=", "+", "-", "a"), do="exposure_key"),
    Shortcut("T", "tone: log / linear", ("t",), do="tone_key"),
    Shortcut("Up Down", "iterations/frame", ("up", "down"), do="iterations_key"),
    Shortcut("1 2 3", "room maze empty", ("1", "2", "3"), do="starter_key"),
    Shortcut("Ctrl+S", "save painting", ("ctrl+s",), do="save_key"),
    Shortcut("Tab", "controls: open / fold", ("tab",)),
    Shortcut("F12", "screenshot", ("f12",)),
    Shortcut("F11", "full screen", ("f11",)),
    Shortcut("Esc", "quit (kept)", ("esc",)),
)
"""The paint window's keys, each in one row: what the strip under the grid shows, the
names the keyboard and a script's ``key`` press (:mod:`flowlight.apps.shortcuts`) and
the :class:`PaintSession` method that does it (Esc, F11, F12 and Tab: the window's own)."""
ACTIONS = actions(SHORTCUTS)


def _explain(exc: Exception) -> str:
    text = str(exc)
    if isinstance(exc, NotConvergentError):
        return "cannot converge: " + text
    return text

