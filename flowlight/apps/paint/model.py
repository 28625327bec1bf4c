"""The painting of the paint demo: the legend image, its brush strokes and undo/redo.

This module owns :class:`Painting`, the cells as a painted image by DESIGN.md's legend
(black solid, grey open with that transmittance, coloured an emitter times one HDR
intensity), held as 8-bit RGB so that saving and loading round-trip exactly; the
strokes (capsules between mouse samples, so fast strokes leave no gaps); undo and redo
per stroke; the lamp colours the legend reads as lamps; and the starting paintings
(``room``, ``maze``, ``empty``, ``builtin:NAME``, an image). No simulation, no GL, no imgui.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from flowlight.io.builtins import builtin_scene
from flowlight.io.images import check_not_picture, read_image, srgb_encode, write_image
from flowlight.io.scenefiles import DEFAULT_INTENSITY, GREY_TOLERANCE, INTENSITY_ATTRIBUTE, painted_intensity, scene_from_pixels
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene

STARTERS = ("room", "maze", "empty")
MAX_UNDO = 200
EMPTY_SHAPE = (64, 96)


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
        quantised to 8 bits; alpha 0 is open space. A flowlight picture (a preview) is
        refused (:func:`flowlight.io.images.check_not_picture`)."""
        path = Path(path)
        check_not_picture(path)
        pixels = read_image(path)
        c = pixels.shape[2]
        rgb = np.repeat(pixels[..., :1], 3, axis=-1) if c < 3 else pixels[..., :3].copy()
        if c in (2, 4):
            rgb[pixels[..., -1] <= 0] = 1.0
        if intensity is None:
            intensity = read_intensity(path)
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

    def checksum(self) -> str:
        """A short digest of the cells (shape and pixels, not the intensity): two
        paintings with the same checksum show the same picture."""
        digest = hashlib.sha1(repr(self.pixels.shape).encode())
        digest.update(self.pixels.tobytes())
        return digest.hexdigest()[:16]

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

    @property
    def stroke_open(self) -> bool:
        """A stroke has begun and not yet ended."""
        return self._before is not None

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

    @property
    def undo_depth(self) -> int:
        """How many steps :meth:`undo` can take back."""
        return len(self._undo)

    @property
    def redo_depth(self) -> int:
        """How many undone steps :meth:`redo` can bring back."""
        return len(self._redo)

    def undo(self) -> bool:
        """Back one step; False where there is none."""
        return self._step(self._undo, self._redo)

    def redo(self) -> bool:
        """Forward one undone step; False where there is none."""
        return self._step(self._redo, self._undo)

    def _step(self, source: list, keep: list) -> bool:
        """The pixels from ``source``'s top, the present kept on ``keep``."""
        if not source:
            return False
        keep.append(self.pixels)
        self.pixels = source.pop()
        self.version += 1
        return True


def read_intensity(path) -> float | None:
    """The intensity a painted image keeps (:func:`flowlight.io.scenefiles.painted_intensity`)."""
    return painted_intensity(path)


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
