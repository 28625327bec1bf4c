"""The view's cascades (``flowlight view --cascades L``, issue 23 item 3): the light
computed by :class:`flowlight.light.cascades.Cascades`, and X showing their extents.

This module owns :class:`ViewCascades`, which stands for both the session's simulation
and its frame (``session.sim`` and ``session.dyn``) where ``Settings.cascades`` is set:
``L`` levels of :func:`level_cells` cells per axis around the camera's target (the
scene's centre until a pan moves it: :func:`follow`), the session's moving light and objects given
to :meth:`Cascades.frame <flowlight.light.cascades.Cascades.frame>`, and as the volume
drawn the blended :meth:`~flowlight.light.cascades.Cascades.light` plus the direct light
of the whole scene (host arrays, uploaded as a read-back volume is). It also owns the
extents: :func:`boxes` (each level's computed box and whole grid, for the state report),
:func:`press` (X: the boxes drawn or not, with a status line) and :class:`Extents`, which
outlines the boxes over the 3D view with :class:`~flowlight.apps.view.outline.Outline`.
The flow only: the lpv's view draws its coefficients, which the cascades do not blend.
"""

from __future__ import annotations

import math

import numpy as np

from flowlight.apps.view.outline import Outline
from flowlight.apps.window import model_options
from flowlight.backends.models import get_model
from flowlight.light.cascades import Cascades, scene_centre
from flowlight.light.direct import direct_light
from flowlight.light.dynamic import light_dtype
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import with_objects

COLOURS = ((1.0, 0.85, 0.25, 0.9), (0.3, 0.9, 1.0, 0.9), (1.0, 0.4, 0.8, 0.9), (0.5, 1.0, 0.4, 0.9))
"""Each level's box (display RGBA, the finest first; more levels repeat them): yellow,
cyan, magenta, green."""
STATUS_ON = "cascades' extents: each level's computed box outlined, finest yellow, then cyan, magenta, green"
STATUS_OFF = "cascades' extents off"
STATUS_NONE = "cascades' extents: none here (start the view with --cascades L)"


def level_cells(shape, levels: int) -> int:
    """Cells per axis of every level for a scene of ``shape`` (numpy order): the
    coarsest level's grid covers the scene with a cell to spare on each side (its
    placement snaps to its own cells), ``2 * ceil(n / 2**L) + 2`` for the scene's longest
    side n, at least 8."""
    return max(8, 2 * math.ceil(max(shape) / 2**levels) + 2)


def check(settings) -> None:
    """A one-line FlowlightError for what the view's cascades do not take: a model
    drawn from its coefficients (the lpv)."""
    if settings.cascades and get_model(settings.model).coefficients:
        raise FlowlightError(f"cascades: the view draws the flow's cascades; the {settings.model} is drawn from its coefficients, "
                             "which the cascades do not blend (leave out --cascades, or --model flow)")


class ViewCascades:
    """The cascades of ``scene`` as the session's simulation and frame (see the module):
    ``settings.cascades`` levels on ``backend`` with the settings' model and kernel, each
    level ``settings.iterations_per_frame`` iterations a frame (what the session passes)."""

    cascaded = True
    """The window draws a cascade's light from the host (no resident display)."""
    scheme = "carry"

    def __init__(self, scene, backend: str, options, settings, lights, objects):
        check(settings)
        self.scene = scene
        self.cascades = Cascades(scene, levels=settings.cascades, cells=level_cells(scene.shape, settings.cascades), backend=backend,
                                 model=settings.model, kernel=settings.kernel, options=model_options(settings.model, backend, options),
                                 iterations=settings.iterations_per_frame, lights=lights, objects=objects)
        self._direct = None
        self._moved = None  # the lights and objects the direct light was traced for (their repr)

    # the Simulation's side (session.sim)
    @property
    def backend(self):
        return self  # session.sim.backend.finish()

    def finish(self) -> None:
        self.cascades.finish()

    @property
    def model(self) -> str:
        return self.cascades.model

    @property
    def variant(self):
        return self.cascades.sims[0].variant

    @property
    def config(self):
        return self.cascades.sims[0].config

    @property
    def iterations(self) -> int:
        """The finest level's iterations."""
        return self.cascades.sims[0].iterations

    def reset(self) -> None:
        """Every level's light back to dark."""
        for sim in self.cascades.sims:
            sim.reset()

    # the DynamicSimulation's side (session.dyn)
    @property
    def path(self) -> str:
        return self.cascades.path

    def move(self, lights=None, objects=None) -> None:
        self.cascades.move(lights=lights, objects=objects)
        moved = repr((self.cascades.lights, self.cascades.objects))  # their values, not the objects' identities
        if moved != self._moved:
            self._moved, self._direct = moved, None

    def frame(self, iterations: int, *, lights=None, objects=None) -> None:
        self.move(lights=lights, objects=objects)
        self.cascades.frame(int(iterations))

    def total_light(self, dtype=np.float64) -> np.ndarray:
        """The blended indirect light plus the direct light at the scene's open cells
        (traced on the host once after the lights or objects moved), float64 or, with
        ``dtype=np.float32``, rounded to what the view draws (as
        :meth:`~flowlight.light.dynamic.DynamicSimulation.total_light`)."""
        dtype = light_dtype(dtype)
        if self._direct is None:
            c = self.cascades
            self._direct = direct_light(with_objects(self.scene, c.objects) if c.objects else self.scene, c.lights)[0]
        return (self.cascades.light() + self._direct).astype(dtype, copy=False)

    def transmittance(self):
        raise FlowlightError("lag: the overlay solves one grid's steady state; this view computes cascades")

    def boxes(self) -> list[dict]:
        """Each level, finest first: its index, cell width, cells, computed box and
        whole grid ((low, high) in scene cells, x, y, z)."""
        out = []
        for level in self.cascades.levels:
            (low, high), (grid_low, grid_high) = level.box(), level.extent()
            out.append({"level": level.index, "scale": level.scale, "cells": level.cells, "box": [low.tolist(), high.tolist()],
                        "grid": [grid_low.tolist(), grid_high.tolist()]})
        return out

    def release(self) -> None:
        self.cascades.release()  # twice is harmless: the session releases sim and dyn


def simulate(scene, backend: str, options, settings, lights, objects):
    """:func:`flowlight.apps.view.models.simulate` for cascades: the one object as both."""
    cascades = ViewCascades(scene, backend, options, settings, lights, objects)
    return cascades, cascades


def active(session) -> ViewCascades | None:
    """The session's cascades, or None where it computes one grid."""
    return session.sim if getattr(session.sim, "cascaded", False) else None


def follow(session) -> list[int]:
    """Before a frame: the cascades placed around the camera's target (the scene's
    centre while it has none) where it moved (:meth:`Cascades.recentre
    <flowlight.light.cascades.Cascades.recentre>`: a level whose origin moves by whole
    cells of its own is made again, its light carried over); the levels made again."""
    cascades = active(session)
    if cascades is None:
        return []
    target = session.camera.target
    centre = scene_centre(session.scene) if target is None else tuple(float(v) for v in target)
    if centre == cascades.cascades.centre:
        return []
    return cascades.cascades.recentre(centre)


def state(session) -> dict:
    """The report's and state's ``cascades``: the levels (0: none), the extents shown
    and each level's boxes (:meth:`ViewCascades.boxes`)."""
    cascades = active(session)
    if cascades is None:
        return {"levels": 0, "extents": False}
    return {"levels": len(cascades.cascades.levels), "extents": session.settings.extents, "boxes": cascades.boxes()}


def press(session) -> None:
    """X: the cascades' extents drawn or not (the status line says what shows)."""
    if active(session) is None:
        session.settings.extents = False
        session.status = STATUS_NONE
        return
    session.settings.extents = not session.settings.extents
    session.status = STATUS_ON if session.settings.extents else STATUS_OFF


def box_edges(low, high) -> np.ndarray:
    """(12, 2, 3) float32: the edges of the box from ``low`` to ``high`` (x, y, z)."""
    corners = np.array([[high[a] if (i >> a) & 1 else low[a] for a in range(3)] for i in range(8)], np.float32)
    pairs = [(i, i | 1 << a) for i in range(8) for a in range(3) if not (i >> a) & 1]
    return corners[np.array(pairs)]


class Extents:
    """The levels' computed boxes outlined over the 3D view (X), not depth tested: a
    box shows through the walls it lies behind. Made again when the boxes change."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.outlines: list[Outline] = []
        self._drawn = None
        self.shown = 0  # the boxes the last draw outlined (the window's report)

    def draw(self, viewport, session) -> None:
        cascades = active(session)
        self.shown = 0
        if cascades is None or not session.settings.extents:
            return
        boxes = cascades.boxes()
        if boxes != self._drawn:
            self.release()
            self.outlines = [Outline(self.renderer, edges=box_edges(*b["box"]), colour=COLOURS[i % len(COLOURS)], depth=False)
                             for i, b in enumerate(boxes)]
            self._drawn = boxes
        for outline in self.outlines:
            outline.draw(viewport, session.camera, session.scene.shape)
        self.shown = len(self.outlines)

    def release(self) -> None:
        for outline in self.outlines:
            outline.release()
        self.outlines, self._drawn = [], None


__all__ = ["COLOURS", "Extents", "ViewCascades", "active", "box_edges", "check", "follow", "level_cells", "press", "simulate", "state"]
