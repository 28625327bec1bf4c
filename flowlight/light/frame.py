"""The frame loop of a lit dynamic scene: each frame's emission is the scene's own, plus
the bounce of the direct lights, the optional further bounces and the scratchpad (the
rules in :mod:`flowlight.light.direct` and ``docs/bounce.md``); then a few iterations.

Layer: :mod:`flowlight.light`; imports :mod:`flowlight.model` and drives a
:class:`flowlight.solve.Simulation`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flowlight.light.direct import bounce_emission, direct_light, feedback_emission
from flowlight.light.traversal import exposed_faces
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


@dataclass
class Scratchpad:
    """Light for one frame only: cleared at the start of every frame."""

    shape: tuple
    channels: int
    values: np.ndarray = field(init=False)

    def __post_init__(self):
        self.values = np.zeros(tuple(self.shape) + (self.channels,), np.float32)

    def clear(self) -> None:
        self.values[...] = 0

    def add(self, cell, colour) -> None:
        """Add light at a cell (numpy index order) for this frame."""
        colour = np.asarray(colour, np.float32)
        if (colour < 0).any() or not np.isfinite(colour).all():
            raise FlowlightError(f"scratchpad: light {colour} must be finite and >= 0")
        self.values[tuple(cell)] += colour


class LitSimulation:
    """A simulation whose emission, each frame, is the scene's own emission plus the
    bounce of direct lights, the optional further bounces, and the scratchpad."""

    def __init__(self, sim, lights=(), further_bounces: bool = False):
        self.sim = sim
        self.base = sim.scene
        self.lights = list(lights)
        self.further_bounces = further_bounces
        self.faces = exposed_faces(self.base.transmittance)
        self.scratchpad = Scratchpad(self.base.shape, self.base.channels)
        self.direct_cells = None
        self.received = None

    def set_scene(self, scene: Scene) -> None:
        """New walls or objects: the faces are found again, the light keeps flowing."""
        self.base = scene
        self.faces = exposed_faces(scene.transmittance)
        self.direct_cells = self.received = None

    def frame_emission(self) -> np.ndarray:
        """This frame's emission (grid + (C,), float32)."""
        if self.received is None:
            _, self.received = direct_light(self.base, self.lights, self.faces, cells=False)
        e = self.base.dense_emission().astype(np.float64)
        e = e + bounce_emission(self.base, self.faces, self.received)
        if self.further_bounces:
            e = e + feedback_emission(self.base, self.faces, self.sim.light, self.sim.config)
        e = e + self.scratchpad.values
        return e.astype(np.float32)

    def frame(self, iterations: int) -> None:
        """One frame: build the emission, run the iterations, clear the scratchpad."""
        emission = self.frame_emission()
        self.sim.set_scene(self.base.replace(emission=emission))
        self.sim.step(iterations)
        self.scratchpad.clear()

    def move_lights(self, lights) -> None:
        """Lights moved: the direct light is computed again next frame."""
        self.lights = list(lights)
        self.direct_cells = self.received = None

    def total_light(self) -> np.ndarray:
        """Direct plus indirect light at the open cells (what the renderer shows)."""
        if self.direct_cells is None:
            self.direct_cells, self.received = direct_light(self.base, self.lights, self.faces)
        return self.sim.light.astype(np.float64) + self.direct_cells
