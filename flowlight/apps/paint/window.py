"""The classroom paint-walls demo: ``flowlight paint [SCENE]`` (docs/paint.md).

Paint walls, grey occluders and coloured lamps into a 2D grid with the mouse while the
light flows through it one cell per iteration, shown large enough for the back of a
classroom. The painting *is* a painted image by DESIGN.md's legend (black solid, grey
open with that transmittance, coloured an emitter times one HDR intensity), held as
8-bit RGB, so saving and loading it round-trip exactly.

The code is in three layers, so that the scripted mode runs the same paths as a person:

- :class:`Painting`: the legend image, brush strokes (capsules between mouse samples,
  so fast strokes leave no gaps) and undo/redo per stroke;
- :class:`PaintSession`: the painting, its :class:`~flowlight.Simulation` (any backend,
  by name) and every action a key or a button triggers (:meth:`PaintSession.press`);
- :class:`PaintWindow`: the imgui-bundle window, moderngl drawing on the window's own
  GL context, mouse and keyboard, and the script player (:func:`load_script`).

The painting is autosaved (atomically) at every stroke's end and on exit to
:func:`autosave_path` and restored at the next start.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flowlight.io.builtins import builtin_scene
from flowlight.model.errors import FlowlightError, NotConvergentError
from flowlight.io.images import WALL_COLOUR, auto_exposure, read_image, srgb_encode, write_image
from flowlight.model.scene import Scene
from flowlight.io.scenefiles import GREY_TOLERANCE, scene_from_pixels

STATE_ENV = "FLOWLIGHT_STATE_DIR"
INTENSITY_ATTRIBUTE = "flowlight:intensity"
DEFAULT_INTENSITY = 100.0
STARTERS = ("room", "maze", "empty")
BOUNDARIES = ("dark", "clamp", "sky")
SKY = "sky:0.2,0.3,0.5"
MAX_UNDO = 200
RESIDUAL_EVERY = 4
"""Frames between residual measurements (and auto exposure updates)."""
EMPTY_SHAPE = (64, 96)


# --------------------------------------------------------------------------- places
def state_dir() -> Path:
    """Where the autosave lives: ``$FLOWLIGHT_STATE_DIR``, else
    ``$XDG_STATE_HOME/flowlight``, else ``~/.local/state/flowlight``."""
    if os.environ.get(STATE_ENV):
        return Path(os.environ[STATE_ENV])
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "flowlight"


def autosave_path() -> Path:
    """The autosaved painting (a painted PNG by the legend)."""
    return state_dir() / "autosave.png"


# --------------------------------------------------------------------------- painting
def lamp_colour(rgb) -> np.ndarray:
    """An 8-bit colour that the legend reads as a lamp: a grey pick (which would read as
    open space) is nudged just past :data:`GREY_TOLERANCE`, keeping its look."""
    c = np.clip(np.round(np.asarray(rgb, np.float64) * 255.0), 0, 255).astype(np.int64)
    if c.max() - c.min() <= round(GREY_TOLERANCE * 255):
        c = np.array([c.max(), c.max(), c.max()]) if c.max() >= 8 else np.array([8, 8, 8])
        c[2] -= 4  # a faintly warm white: spread 4/255 > 2/255
    return c.astype(np.uint8)


class Painting:
    """The legend image, ``pixels`` uint8 ``(h, w, 3)`` as stored, plus the lamps'
    intensity, with undo and redo per stroke."""

    def __init__(self, pixels: np.ndarray, intensity: float = DEFAULT_INTENSITY, name: str = ""):
        pixels = np.asarray(pixels)
        if pixels.ndim != 3 or pixels.shape[2] != 3 or pixels.dtype != np.uint8:
            raise FlowlightError(f"painting: expected uint8 pixels (h, w, 3), got {pixels.dtype} {pixels.shape}")
        self.pixels = np.ascontiguousarray(pixels).copy()
        self.intensity = float(intensity)
        self.name = name
        self._undo: list[np.ndarray] = []
        self._redo: list[np.ndarray] = []
        self._before: np.ndarray | None = None
        self.version = 0  # bumps at every change, so views know to refresh

    # ------------------------------------------------------------------ making
    @classmethod
    def blank(cls, shape=EMPTY_SHAPE, intensity: float = DEFAULT_INTENSITY) -> "Painting":
        return cls(np.full(tuple(shape) + (3,), 255, np.uint8), intensity, "empty")

    @classmethod
    def from_scene(cls, scene: Scene) -> "Painting":
        """The legend image of a 2D scene: T as grey, lamps as their colour scaled to
        the brightest lamp (whose channel maximum becomes the intensity)."""
        if scene.dims != 2:
            raise FlowlightError(f"paint: scenes are 2D, {scene.name or 'this one'} is {scene.dims}D")
        t = np.round(scene.transmittance * 255.0).astype(np.uint8)
        pixels = np.repeat(t[..., None], 3, axis=-1)
        e = scene.with_channels(3).dense_emission() if scene.channels == 1 else scene.dense_emission()
        lit = e.any(axis=-1)
        intensity = float(e.max()) if lit.any() else DEFAULT_INTENSITY
        if lit.any():
            colours = srgb_encode(e[lit] / intensity)
            pixels[lit] = np.stack([lamp_colour(c) for c in colours])
        return cls(pixels, intensity, scene.name)

    @classmethod
    def from_image(cls, path, intensity: float | None = None) -> "Painting":
        """A painted image (any format OpenImageIO reads); the intensity comes from the
        file's ``flowlight:intensity`` attribute when it has one. Float images are
        quantised to 8 bits; alpha 0 is open space."""
        path = Path(path)
        pixels = read_image(path)
        c = pixels.shape[2]
        rgb = np.repeat(pixels[..., :1], 3, axis=-1) if c < 3 else pixels[..., :3].copy()
        if c in (2, 4):
            rgb[pixels[..., -1] <= 0] = 1.0
        if intensity is None:
            intensity = _read_intensity(path)
        quantised = np.round(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)
        return cls(quantised, DEFAULT_INTENSITY if intensity is None else intensity, path.stem)

    def save(self, path) -> None:
        """Write the legend image atomically (PNG: 8 bits, exact), with the intensity."""
        write_image(Path(path), self.pixels, attributes={INTENSITY_ATTRIBUTE: f"{self.intensity!r}"})

    # ------------------------------------------------------------------ the scene
    @property
    def shape(self) -> tuple[int, int]:
        return self.pixels.shape[:2]

    def scene(self) -> Scene:
        """The scene the legend gives (3 channels; sparse lamps)."""
        t, e = scene_from_pixels(self.pixels.astype(np.float32) / np.float32(255.0), self.intensity, 3, "painting")
        return Scene(transmittance=t, emission=e, name=self.name).as_sparse()

    # ------------------------------------------------------------------ strokes
    def begin_stroke(self) -> None:
        if self._before is None:
            self._before = self.pixels.copy()

    def paint_segment(self, p0, p1, radius: float, colour) -> None:
        """Fill every cell whose centre lies within ``radius`` cells of the segment
        p0-p1 (positions in cell units, x first, DESIGN's cell centres)."""
        self.begin_stroke()
        h, w = self.shape
        (x0, y0), (x1, y1) = (map(float, p0)), (map(float, p1))
        r = max(0.5, float(radius))
        lo_x, hi_x = max(0, int(math.floor(min(x0, x1) - r))), min(w, int(math.ceil(max(x0, x1) + r)) + 1)
        lo_y, hi_y = max(0, int(math.floor(min(y0, y1) - r))), min(h, int(math.ceil(max(y0, y1) + r)) + 1)
        if lo_x >= hi_x or lo_y >= hi_y:
            return
        cx = np.arange(lo_x, hi_x) + 0.5
        cy = (np.arange(lo_y, hi_y) + 0.5)[:, None]
        dx, dy = x1 - x0, y1 - y0
        length2 = dx * dx + dy * dy
        s = np.zeros((1, 1)) if length2 == 0 else np.clip(((cx - x0) * dx + (cy - y0) * dy) / length2, 0.0, 1.0)
        d2 = (cx - (x0 + s * dx)) ** 2 + (cy - (y0 + s * dy)) ** 2
        mask = d2 <= r * r
        if mask.any():
            self.pixels[lo_y:hi_y, lo_x:hi_x][mask] = np.asarray(colour, np.uint8)
            self.version += 1

    def end_stroke(self) -> bool:
        """Close the stroke; True when it changed the painting (then it can be undone)."""
        before, self._before = self._before, None
        if before is None or np.array_equal(before, self.pixels):
            return False
        self._undo.append(before)
        del self._undo[:-MAX_UNDO]
        self._redo.clear()
        return True

    def replace_pixels(self, pixels: np.ndarray, intensity: float | None = None, name: str | None = None) -> None:
        """A whole new picture (a load or a starter scene), undoable like a stroke."""
        self._undo.append(self.pixels.copy())
        self._redo.clear()
        self.pixels = np.ascontiguousarray(pixels, np.uint8).copy()
        if intensity is not None:
            self.intensity = float(intensity)
        if name is not None:
            self.name = name
        self.version += 1

    def undo(self) -> bool:
        if not self._undo:
            return False
        self._redo.append(self.pixels)
        self.pixels = self._undo.pop()
        self.version += 1
        return True

    def redo(self) -> bool:
        if not self._redo:
            return False
        self._undo.append(self.pixels)
        self.pixels = self._redo.pop()
        self.version += 1
        return True


def _read_intensity(path: Path) -> float | None:
    from flowlight.io.images import image_attribute

    try:
        value = image_attribute(path, INTENSITY_ATTRIBUTE)
    except FlowlightError:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) and value >= 0 else None


def starting_painting(source: str | None, intensity: float | None = None) -> Painting:
    """``room``, ``maze``, ``empty``, ``builtin:NAME`` or a path to a painted image."""
    if source in (None, "", "empty"):
        return Painting.blank(intensity=DEFAULT_INTENSITY if intensity is None else intensity)
    name = source[len("builtin:"):] if source.startswith("builtin:") else source
    if name in STARTERS or source.startswith("builtin:"):
        painting = Painting.from_scene(builtin_scene(name))
        if intensity is not None:
            painting.intensity = float(intensity)
        return painting
    return Painting.from_image(source, intensity)


# --------------------------------------------------------------------------- session
TOOLS = ("wall", "eraser", "light")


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
    kernel: int = 4
    self_weight: float = 0.0
    boundary: str = "dark"
    exposure: float = 0.0
    auto_exposure: bool = True
    paused: bool = False
    compare: bool = False


class PaintSession:
    """The painting, its simulation and every action (window-free, so tests and the
    script player use exactly what the keys and buttons use)."""

    def __init__(self, painting: Painting, backend: str = "numpy", options_factory=None, settings: Settings | None = None):
        self.painting = painting
        self.backend = backend
        self.options_factory = options_factory or (lambda: None)
        self.settings = settings or Settings()
        self.sim = None
        self.message = ""
        self.status = ""
        self.residuals: collections.deque = collections.deque(maxlen=240)
        self.steady: np.ndarray | None = None
        self.steady_version = -1
        self.saved_version = painting.version
        self.save_path: Path | None = None
        self.stroke_last = None
        self._scene_version = -1
        self._frames = 0
        self._exposure = (-1, 0.0)
        self._last_light = np.zeros(painting.shape + (3,), np.float32)
        self.rebuild()

    # ------------------------------------------------------------------ simulation
    def _boundary(self) -> str:
        return SKY if self.settings.boundary == "sky" else self.settings.boundary

    def rebuild(self) -> None:
        """A new simulation for new rule settings; the light so far keeps flowing."""
        from flowlight.solve.simulation import Simulation

        light = self.sim.light if self.sim is not None else None
        if self.sim is not None:
            self.sim.release()
            self.sim = None
        s = self.settings
        try:
            self.sim = Simulation(
                self.painting.scene(), self.backend, kernel=s.kernel, boundary=self._boundary(),
                self_weight=s.self_weight, options=self.options_factory(),
            )
            if light is not None and light.shape == self.sim.light.shape:
                self.sim.set_light(light)
            self.message = ""
        except FlowlightError as exc:
            self.sim = None
            self.message = _explain(exc)
        self._scene_version = self.painting.version
        self.residuals.clear()
        self.steady_version = -1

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
                # reading both light fields back costs on a GPU backend: not every frame
                r = self.sim.residual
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
        from flowlight.model.steady import steady_state

        if self.steady_version != self.painting.version:
            self.steady_version = self.painting.version
            try:
                self.steady = steady_state(
                    self.painting.scene(), kernel=self.settings.kernel, boundary=self._boundary(),
                    self_weight=self.settings.self_weight,
                ).astype(np.float32)
            except FlowlightError as exc:
                self.steady = None
                self.status = "steady state: " + _explain(exc)
        return self.steady

    def exposure(self, light: np.ndarray) -> float:
        """The display exposure: the slider's, or auto (re-measured every few frames)."""
        if not self.settings.auto_exposure:
            return self.settings.exposure
        frame, value = self._exposure
        if frame < 0 or self._frames - frame >= RESIDUAL_EVERY or self._frames < frame:
            value = auto_exposure(light)
            self._exposure = (self._frames, value)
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
        """Extend the stroke to (x, y), cell units (a new stroke when none is open)."""
        start = self.stroke_last if self.stroke_last is not None else (x, y)
        self.painting.paint_segment(start, (x, y), self.settings.brush, self.brush_colour())
        self.stroke_last = (x, y)
        self.sync_scene()

    def end_stroke(self) -> None:
        self.stroke_last = None
        if self.painting.end_stroke():
            self.autosave()

    def stroke(self, points) -> None:
        for x, y in points:
            self.stroke_to(x, y)
        self.end_stroke()

    def autosave(self) -> None:
        try:
            path = autosave_path()
            path.parent.mkdir(parents=True, exist_ok=True)
            self.painting.save(path)
        except (OSError, FlowlightError) as exc:
            self.status = f"autosave failed: {exc}"

    def save(self, path=None) -> None:
        path = Path(path or self.save_path or f"{self.painting.name or 'painting'}.png")
        try:
            self.painting.save(path)
            self.save_path = path
            self.saved_version = self.painting.version
            self.status = f"saved {path}"
        except (OSError, FlowlightError) as exc:
            self.status = f"save failed: {exc}"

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
        """Run a shortcut's action (names as in :data:`SHORTCUTS`); returns what it did."""
        s = self.settings
        if key in ("w", "e", "l"):
            s.tool = {"w": "wall", "e": "eraser", "l": "light"}[key]
        elif key == "[":
            s.brush = max(0.5, s.brush - 0.5)
        elif key == "]":
            s.brush = min(32.0, s.brush + 0.5)
        elif key in ("ctrl+z", "u"):
            self.painting.undo() and self.autosave()
        elif key in ("ctrl+y", "ctrl+shift+z"):
            self.painting.redo() and self.autosave()
        elif key == "space":
            s.paused = not s.paused
        elif key == "n":
            self.sync_scene()
            if self.sim is not None and not self.message:
                self._step(1)
        elif key == "r":
            if self.sim is not None:
                self.sim.reset()
                self.residuals.clear()
        elif key == "k":
            s.kernel = 8 if s.kernel == 4 else 4
            self.rebuild()
        elif key == "b":
            s.boundary = BOUNDARIES[(BOUNDARIES.index(s.boundary) + 1) % len(BOUNDARIES)]
            self.rebuild()
        elif key == "c":
            s.compare = not s.compare
        elif key in ("=", "+"):
            s.auto_exposure, s.exposure = False, s.exposure + 0.5
        elif key == "-":
            s.auto_exposure, s.exposure = False, s.exposure - 0.5
        elif key == "a":
            s.auto_exposure = not s.auto_exposure
        elif key == "up":
            s.iterations_per_frame = min(512, s.iterations_per_frame * 2)
        elif key == "down":
            s.iterations_per_frame = max(1, s.iterations_per_frame // 2)
        elif key == "ctrl+s":
            self.save()
        elif key in ("1", "2", "3"):
            self.load(STARTERS[int(key) - 1])
        else:
            return ""
        return key


SHORTCUTS = (
    ("W E L", "wall, eraser, light"),
    ("[ ]", "brush size"),
    ("Ctrl+Z, U", "undo stroke"),
    ("Ctrl+Y", "redo stroke"),
    ("Space", "pause / run"),
    ("N", "single step"),
    ("R", "reset to dark"),
    ("K", "kernel 4 / 8"),
    ("B", "boundary"),
    ("C", "steady state"),
    ("+ - A", "exposure, auto"),
    ("Up Down", "iterations/frame"),
    ("1 2 3", "room maze empty"),
    ("Ctrl+S", "save painting"),
    ("F12", "screenshot"),
    ("F11", "full screen"),
    ("Esc", "quit (kept)"),
)


def _explain(exc: Exception) -> str:
    text = str(exc)
    if isinstance(exc, NotConvergentError):
        return "cannot converge: " + text
    return text


# --------------------------------------------------------------------------- scripts
SCRIPT_FORMAT = """\
A script is a JSON list of actions, run one per frame, in order:
  {"stroke": [[x, y], ...], "tool": "wall"|"eraser"|"light", "size": R,
   "occlusion": O, "colour": [r, g, b]}   paint through cell positions (x right, y down)
  {"drag": [[x, y], ...]}                 the same through window pixels (the mouse path)
  {"key": "ctrl+z"}                       a shortcut, as named on screen (lower case)
  {"wait": N}                             let N frames run
  {"set": {"iterations_per_frame": 64, "intensity": 50, ...}}  any control
  {"save": "file.png"}  {"load": "room"|"file.png"}  {"screenshot": "file.png"}
  {"quit": true}
"""


def load_script(path) -> list[dict]:
    """Read and check a script (see :data:`SCRIPT_FORMAT`)."""
    path = Path(path)
    try:
        actions = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FlowlightError(f"{path}: not a readable JSON script ({exc})") from None
    if not isinstance(actions, list) or not all(isinstance(a, dict) for a in actions):
        raise FlowlightError(f"{path}: a script is a JSON list of objects")
    known = {"stroke", "drag", "key", "wait", "set", "save", "load", "screenshot", "quit", "tool", "size", "occlusion", "colour"}
    for i, action in enumerate(actions):
        unknown = set(action) - known
        if unknown:
            raise FlowlightError(f"{path}: action {i} has unknown field(s) {', '.join(sorted(unknown))}")
    return actions


# --------------------------------------------------------------------------- window
def _gl_backend_available() -> bool:
    from flowlight.backends import get_backend

    try:
        get_backend("gl")
        return True
    except FlowlightError:
        return False


class PaintWindow:
    """The imgui-bundle window: controls on the left, the grid scaled to the rest."""

    def __init__(self, session_factory, args):
        self.session_factory = session_factory
        self.args = args
        self.session: PaintSession | None = None
        self.ctx = None
        self.script = load_script(args.script) if args.script else []
        self.wait = 0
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

    # ------------------------------------------------------------------ GL
    def post_init(self) -> None:
        import moderngl

        from flowlight import resources

        self.ctx = moderngl.create_context()
        self.program = resources.glsl_program(self.ctx, "paint/display.vert", "paint/display.frag", version="#version 330 core")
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

    def _texture(self, name, data: np.ndarray, dtype: str):
        h, w, c = data.shape
        tex = self.textures.get(name)
        if tex is None or tex.size != (w, h) or tex.dtype != dtype:
            if tex is not None:
                tex.release()
            tex = self.ctx.texture((w, h), c, dtype=dtype)
            tex.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
            self.textures[name] = tex
        tex.write(np.ascontiguousarray(data).tobytes())
        return tex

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
        light = session.light()
        ctx = self.ctx
        ctx.screen.use()  # a GL backend may have left its own framebuffer bound
        w, h = ctx.screen.size
        ctx.viewport = (0, 0, w, h)
        ctx.clear(0.08, 0.08, 0.1)
        views = [light]
        if session.settings.compare:
            steady = session.steady_light()
            views.append(steady if steady is not None else np.zeros_like(light))
        paint_tex = self._texture("painting", session.painting.pixels, "f1")
        exposure = session.exposure(light)
        for i, (rect, view) in enumerate(zip(self.canvas_rects, views)):
            x, y, rw, rh = rect
            tex = self._texture(f"light{i}", view.astype(np.float32), "f4")
            tex.use(0)
            paint_tex.use(1)
            self.program["light"] = 0
            self.program["painting"] = 1
            self.program["exposure_scale"] = float(2.0 ** exposure)
            self.program["wall_colour"] = tuple(float(v) for v in WALL_COLOUR)
            self.program["grid_lines"] = bool(rw / session.painting.shape[1] >= 8)
            ctx.viewport = (int(x), int(h - y - rh), int(rw), int(rh))
            self.vao.render(mode=ctx.TRIANGLE_STRIP, vertices=4)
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
        """The canvas rectangles (window pixels, top-left origin), aspect kept."""
        ny, nx = self.session.painting.shape
        views = 2 if self.session.settings.compare else 1
        gap = 12.0
        area_w = (width - panel - gap * (views + 1)) / views
        area_h = height - 2 * gap
        scale = max(0.1, min(area_w / nx, area_h / ny))
        cw, ch = nx * scale, ny * scale
        top = gap + (area_h - ch) / 2
        self.canvas_rects = [(panel + gap + i * (area_w + gap) + (area_w - cw) / 2, top, cw, ch) for i in range(views)]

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
        width, height = io.display_size.x, io.display_size.y
        panel = min(max(width * 0.34, 360.0), width * 0.6)
        self.layout(width, height - self.keys_height, panel)
        self.run_script()
        self.keyboard(imgui, io)
        self.mouse(imgui, io)

        imgui.set_next_window_pos((0, 0))
        imgui.set_next_window_size((panel, height))
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
        imgui.begin("flowlight paint", None, flags)
        imgui.push_item_width(panel * 0.5)  # room for the labels at a large font
        fps = len(self.frame_times) / sum(self.frame_times) if self.frame_times and sum(self.frame_times) > 0 else 0.0
        ms = 1e3 / fps if fps else 0.0
        iters = session.sim.iterations if session.sim is not None else 0
        imgui.text(f"{session.painting.shape[1]}x{session.painting.shape[0]} cells, backend {self.backend_label}")
        imgui.text(f"iteration {iters}   frame {ms:.1f} ms ({fps:.0f} fps)")
        if session.message:
            imgui.text_colored((1.0, 0.45, 0.35, 1.0), session.message)
        if session.residuals:
            values = np.array(session.residuals, np.float32)
            imgui.plot_lines("##residual", values, overlay_text=f"log10 residual {values[-1]:.2f}",
                             scale_min=-8.0, scale_max=0.0, graph_size=(panel - 30, 80))
        imgui.separator()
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
        imgui.separator()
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
        _, s.exposure = imgui.slider_float("exposure", s.exposure, -12.0, 8.0, "%.1f")
        if imgui.button("run" if s.paused else "pause"):
            session.press("space")
        for label, key in (("step", "n"), ("reset", "r"), ("steady" if not s.compare else "hide steady", "c")):
            imgui.same_line()
            if imgui.button(label):
                session.press(key)
        imgui.separator()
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
            self.pending_screenshot = Path(f"paint-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png")
        if session.status:
            imgui.text_wrapped(session.status)
        imgui.text_wrapped(f"autosave: {autosave_path()}")
        imgui.pop_item_width()
        imgui.end()

        # every shortcut, always on screen, in a strip under the grid
        imgui.set_next_window_pos((panel, height - self.keys_height))
        imgui.set_next_window_size((width - panel, self.keys_height))
        imgui.begin("shortcuts", None, flags | imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_scrollbar)
        columns = 3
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
        if not self.script_busy():
            if (self.args.frames and self.frame >= self.args.frames) or (self.args.script and not self.args.stay and not self.args.frames):
                self.finish()
        if self.quit:
            from imgui_bundle import hello_imgui

            hello_imgui.get_runner_params().app_shall_exit = True

    # ------------------------------------------------------------------ input
    def keyboard(self, imgui, io) -> None:
        if io.want_text_input:
            return
        K = imgui.Key
        ctrl = io.key_ctrl
        shift = io.key_shift
        if imgui.is_key_pressed(K.escape, False):
            self.finish()
        if imgui.is_key_pressed(K.f11, False):
            self.toggle_fullscreen()
        if imgui.is_key_pressed(K.f12, False):
            self.pending_screenshot = Path(f"paint-screenshot-{time.strftime('%Y%m%d-%H%M%S')}.png")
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

    def mouse(self, imgui, io) -> None:
        down = imgui.is_mouse_down(imgui.MouseButton_.left)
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

    # ------------------------------------------------------------------ script
    def script_busy(self) -> bool:
        return bool(self.script) or self.wait > 0

    def run_script(self) -> None:
        """Play one script action per frame, through the same calls as the mouse and keys."""
        if self.wait > 0:
            self.wait -= 1
            return
        if not self.script:
            return
        action = self.script.pop(0)
        session, s = self.session, self.session.settings
        for field_name in ("tool", "size", "occlusion", "colour"):
            if field_name in action:
                value = action[field_name]
                if field_name == "size":
                    s.brush = float(value)
                elif field_name == "colour":
                    s.light_colour = tuple(float(v) for v in value)
                elif field_name == "tool":
                    if value not in TOOLS:
                        raise FlowlightError(f"script: tool {value!r} is not one of {', '.join(TOOLS)}")
                    s.tool = value
                else:
                    s.occlusion = float(value)
        if "stroke" in action:
            session.stroke([(float(x), float(y)) for x, y in action["stroke"]])
        if "drag" in action:
            for mx, my in action["drag"]:
                cell = self.cell_at(float(mx), float(my))
                if cell is not None:
                    session.stroke_to(*cell)
            session.end_stroke()
        if "key" in action:
            key = str(action["key"]).lower()
            if key == "f12":
                self.pending_screenshot = Path("paint-screenshot.png")
            elif key == "esc":
                self.finish()
            elif not session.press(key):
                raise FlowlightError(f"script: key {key!r} is not a shortcut")
        if "wait" in action:
            self.wait = int(action["wait"])
        if "set" in action:
            for name, value in action["set"].items():
                if name == "intensity":
                    session.painting.intensity = float(value)
                    session.painting.version += 1
                elif hasattr(s, name):
                    setattr(s, name, type(getattr(s, name))(value) if not isinstance(getattr(s, name), tuple) else tuple(value))
                    if name in ("kernel", "boundary", "self_weight"):
                        session.rebuild()
                else:
                    raise FlowlightError(f"script: no control called {name!r}")
        if "save" in action:
            session.save(action["save"])
        if "load" in action:
            session.load(action["load"])
        if "screenshot" in action:
            self.pending_screenshot = Path(action["screenshot"])
        if action.get("quit"):
            self.finish()

    def finish(self) -> None:
        if self.args.screenshot:
            self.pending_screenshot = Path(self.args.screenshot)
        self.quit = True

    def before_exit(self) -> None:
        if self.session is not None:
            self.session.end_stroke()
            self.session.autosave()
            if self.session.sim is not None:
                self.session.sim.release()
        if self.args.report:
            print(json.dumps(self.report("exit")), flush=True)

    def report(self, event: str) -> dict:
        """What ``--report`` prints: the frame rate by this window's own frame timer
        (the first frames, which compile shaders, left out), the canvas rectangles in
        window pixels (x, y from the top left, width, height), the message shown."""
        times = np.array(self.all_frame_times[min(5, max(0, len(self.all_frame_times) - 1)):])
        session = self.session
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
        }


def run_window(args) -> int:
    from imgui_bundle import hello_imgui, immapp

    restored, note = False, ""
    painting = None
    if args.scene:
        painting = starting_painting(args.scene, args.intensity)
    elif autosave_path().is_file() and not args.fresh:
        try:
            painting = Painting.from_image(autosave_path())
            restored = True
        except FlowlightError as exc:  # never refuse to start over an unreadable autosave
            note = f"the autosave could not be read ({exc}); it is left as it was until the first stroke"
    if painting is None:
        painting = starting_painting("room", args.intensity)

    def make_session(backend, options):
        session = PaintSession(painting, backend, options, Settings(iterations_per_frame=args.iterations, boundary=args.boundary, kernel=args.kernel))
        if restored:
            session.status = f"restored the autosaved painting {autosave_path()}"
        elif note:
            session.status = note
        return session

    window = PaintWindow(make_session, args)
    params = hello_imgui.RunnerParams()
    params.app_window_params.window_title = "flowlight paint"
    w, h = args.size
    params.app_window_params.window_geometry.size = (w, h)
    params.app_window_params.restore_previous_geometry = False
    if args.fullscreen:
        params.app_window_params.window_geometry.full_screen_mode = hello_imgui.FullScreenMode.full_monitor_work_area
    # no full-window imgui background over the grid: the canvas is drawn behind the gui
    params.imgui_window_params.default_imgui_window_type = hello_imgui.DefaultImGuiWindowType.no_default_window
    params.ini_folder_type = hello_imgui.IniFolderType.temp_folder
    params.ini_filename = "flowlight-paint-imgui.ini"
    params.fps_idling.enable_idling = False
    params.fps_idling.vsync_to_monitor = False
    gl = params.renderer_backend_options.open_gl_options
    gl.major_version, gl.minor_version, gl.use_core_profile, gl.glsl_version = 4, 3, True, "330"
    params.callbacks.post_init = window.post_init
    params.callbacks.custom_background = window.background
    params.callbacks.show_gui = window.gui
    params.callbacks.before_swap = window.before_swap
    params.callbacks.before_exit = window.before_exit

    def setup_style():
        from imgui_bundle import imgui

        style = imgui.get_style()
        style.font_scale_main = args.font_scale
        style.scale_all_sizes(args.font_scale)

    params.callbacks.setup_imgui_style = setup_style
    try:
        immapp.run(params)
    except RuntimeError as exc:  # GLFW or the GL context could not start
        raise FlowlightError(f"paint: the window could not open ({' '.join(str(exc).split())[:200]})") from None
    return 0


# --------------------------------------------------------------------------- command
def _size(text: str):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT") from None
    if w < 200 or h < 200:
        raise argparse.ArgumentTypeError(f"{text!r} is below 200x200")
    return w, h


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``paint`` subcommand's options."""
    p.add_argument("scene", nargs="?", help="room, maze, empty, builtin:NAME or a painted image "
                   "(default: the autosaved painting, else room)")
    p.add_argument("--backend", default="auto", help="auto (gl on the window's context when built, else numpy), gl or numpy")
    p.add_argument("--intensity", type=float, default=None, help=f"lamp intensity (default: the image's, else {DEFAULT_INTENSITY:g})")
    p.add_argument("--iterations", type=int, default=16, help="iterations per frame (default 16)")
    p.add_argument("--kernel", type=int, choices=(4, 8), default=4)
    p.add_argument("--boundary", choices=BOUNDARIES, default="dark")
    p.add_argument("--size", type=_size, default=(1280, 800), help="window size WIDTHxHEIGHT (default 1280x800)")
    p.add_argument("--font-scale", type=float, default=1.6, help="UI scale for the back of the room (default 1.6)")
    p.add_argument("--fullscreen", action="store_true", help="start full screen (F11 toggles)")
    p.add_argument("--fresh", action="store_true", help="ignore the autosave and start from room")
    p.add_argument("--script", help="play a JSON script of strokes, keys and waits (docs/paint.md)")
    p.add_argument("--frames", type=int, default=0, help="quit after N frames (or when the script ends, if later)")
    p.add_argument("--stay", action="store_true", help="keep the window open when the script ends")
    p.add_argument("--screenshot", help="write the window as PNG when quitting")
    p.add_argument("--report", action="store_true", help="print JSON lines: at the first frame and at exit (frame rate by "
                   "the demo's own frame timer, canvas rectangles, the message shown)")


def run(args) -> int:
    """Run the ``paint`` subcommand."""
    if args.backend not in ("auto", "gl", "numpy"):
        raise FlowlightError(f"backend: {args.backend!r} is not auto, gl or numpy")
    if args.iterations < 1:
        raise FlowlightError(f"iterations: {args.iterations} is not positive")
    if args.script:
        load_script(args.script)  # a bad script fails before a window opens
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise FlowlightError("paint: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight paint")
    return run_window(args)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="flowlight paint", description=__doc__.splitlines()[0],
                                     epilog=SCRIPT_FORMAT, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except FlowlightError as exc:
        print(f"flowlight paint: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
