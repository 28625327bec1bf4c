"""The frame loop of a lit dynamic scene: each frame's emission is the scene's own, plus
the bounce of the direct lights, the optional further bounces and the scratchpad (the
rules in :mod:`flowlight.light.direct` and ``docs/bounce.md``); then a few iterations.

An lpv simulation (``Simulation(model="lpv")``) gets the second model's injection
instead (:mod:`flowlight.light.lpv_frame`, DESIGN.md "The lit frame"): the lit faces
cast clamped-cosine lobes (their b in the emission plus the directional part D), the
further bounces are what its iteration carries into the walls, and
:meth:`LitSimulation.total_coefficients` adds the direct light as beams.

Layer: :mod:`flowlight.light`; imports :mod:`flowlight.model` and drives a
:class:`flowlight.solve.Simulation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flowlight.light import lpv_frame
from flowlight.light.direct import check_lights, direct_light
from flowlight.light.models import LIGHT_PARTS
from flowlight.light.protocol import SimulationLike
from flowlight.light.traversal import exposed_faces
from flowlight.model.errors import FlowlightError
from flowlight.model.frame import FLOAT32_MAX, listed
from flowlight.model.scene import Scene
from flowlight.solve.convergence import ConvergenceMonitor


def scratch_entry(cell, colour, shape, channels: int) -> tuple[tuple, np.ndarray]:
    """A scratchpad addition checked: ``(cell, colour)``, the cell as whole numbers
    inside the grid ``shape`` (numpy index order), the colour as (channels,) float32,
    numbers, finite, >= 0 and within float32; else a FlowlightError."""
    try:
        c = np.broadcast_to(np.asarray(colour, np.float64), (channels,))
    except (TypeError, ValueError):
        c = None
    if c is None or (c < 0).any() or not (c <= FLOAT32_MAX).all():
        raise FlowlightError(f"scratchpad: light {colour!r} must be {channels} finite numbers >= 0")
    try:
        index = tuple(int(i) for i in cell)
    except (TypeError, ValueError):
        raise FlowlightError(f"scratchpad: cell {cell!r} is not whole numbers") from None
    if len(index) != len(shape) or not all(0 <= i < n for i, n in zip(index, shape)):
        raise FlowlightError(f"scratchpad: cell {index} is outside the grid {tuple(shape)}")
    return index, c.astype(np.float32)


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
        cell, colour = scratch_entry(cell, colour, self.shape, self.channels)
        self.values[cell] += colour


class LitSimulation:
    """A simulation whose emission, each frame, is the scene's own emission plus the
    bounce of direct lights, the optional further bounces, and the scratchpad (for an
    lpv simulation, with the lit faces' directional injection: see the module)."""

    def __init__(self, sim: SimulationLike, lights=(), further_bounces: bool = False):
        self.sim = sim
        self.base = sim.scene
        self.lights = listed(lights, "lights")
        check_lights(self.lights, self.base.dims, self.base.channels)
        self.further_bounces = further_bounces
        self.faces = exposed_faces(self.base.transmittance)
        self.scratchpad = Scratchpad(self.base.shape, self.base.channels)
        self.direct_cells = None
        self.direct_coefficients = None
        self.received = None

    def set_scene(self, scene: Scene) -> None:
        """New walls or objects: the faces are found again, the light keeps flowing."""
        self.base = scene
        self.faces = exposed_faces(scene.transmittance)
        self.direct_cells = self.direct_coefficients = self.received = None

    def frame_injection(self) -> tuple[np.ndarray, np.ndarray | None]:
        """This frame's emission (grid + (C,), float32) and, for an lpv simulation, the
        lit faces' directional injection D (grid + (C, d), float64; None for the flow)."""
        if self.received is None:
            _, self.received = direct_light(self.base, self.lights, self.faces, cells=False)
        e = self.base.dense_emission().astype(np.float64)
        e, directional = LIGHT_PARTS[self.sim.model].inject(self.sim, e, self.base, self.faces, self.received, self.further_bounces)
        e = e + self.scratchpad.values
        return e.astype(np.float32), directional

    def frame_emission(self) -> np.ndarray:
        """This frame's emission (grid + (C,), float32)."""
        return self.frame_injection()[0]

    def upload(self, emission: np.ndarray, directional: np.ndarray | None = None) -> None:
        """Hand a frame's injection to the simulation: the emission as the scene's and,
        for an lpv simulation, the directional part."""
        self.sim.set_scene(self.base.replace(emission=emission))
        if self.sim.variant.directional:
            self.sim.set_directional(directional)

    def frame(self, iterations: int) -> None:
        """One frame: build the emission, run the iterations, clear the scratchpad."""
        self.upload(*self.frame_injection())
        self.sim.step(iterations)
        self.scratchpad.clear()

    def move_lights(self, lights) -> None:
        """Lights moved: the direct light is computed again next frame (each light
        checked now, by :func:`~flowlight.light.direct.check_light`)."""
        lights = listed(lights, "lights")
        check_lights(lights, self.base.dims, self.base.channels)
        self.lights = lights
        self.direct_cells = self.direct_coefficients = self.received = None

    def total_light(self) -> np.ndarray:
        """Direct plus indirect light at the open cells (what the renderer shows)."""
        if self.direct_cells is None:
            self.direct_cells, self.received = direct_light(self.base, self.lights, self.faces)
        return self.sim.light.astype(np.float64) + self.direct_cells

    def total(self) -> np.ndarray:
        """What the renderer draws: :meth:`total_coefficients` for a model with
        coefficients (the lpv), else :meth:`total_light`."""
        return self.total_coefficients() if self.sim.variant.coefficients else self.total_light()

    def total_coefficients(self) -> np.ndarray:
        """The lpv model's direct plus indirect light as coefficients, grid + (C, d + 1)
        float64: the volume's own plus every light's beam through the open cells
        (:func:`flowlight.light.lpv_frame.direct_coefficients`); what the renderer draws.
        Its mean intensity ``Y0 v0`` is :meth:`total_light`, up to rounding."""
        if not self.sim.variant.coefficients:
            raise FlowlightError(f"coefficients: only the lpv model has them (this simulation is the {self.sim.model})")
        if self.direct_coefficients is None:
            self.direct_coefficients, self.direct_cells, self.received = lpv_frame.direct_coefficients(self.base, self.lights, self.faces)
        return self.sim.coefficients.astype(np.float64) + self.direct_coefficients


def lit_run(sim: SimulationLike, lights, run):
    """The one lit run (``flowlight render --point-light``, ``flowlight run`` and ``demo``
    of a lit scene): the lights' injection uploaded once (the emission and, for an lpv
    simulation, its lit faces' directional part), then ``run(sim)`` (a run to a tolerance
    or for a number of iterations). Returns ``(what run returned, the LitSimulation)``,
    whose :meth:`~LitSimulation.total_light` (or, for the lpv,
    :meth:`~LitSimulation.total_coefficients`) is the light to show."""
    lit = LitSimulation(sim, lights)
    lit.upload(*lit.frame_injection())
    return run(sim), lit


def settle_further_bounces(sim: SimulationLike, lights, tolerance: float, max_frames: int = 200) -> LitSimulation:
    """The lit run with further bounces: the walls cast the volume's light again each
    frame, so the light is run frame by frame (4 x the grid's largest side iterations
    each) until the estimated distance to the steady state is at most ``tolerance``
    (:class:`~flowlight.solve.convergence.ConvergenceMonitor`, one entry a frame: its
    change relative to the largest light). A FlowlightError says, with the estimate, when
    ``max_frames`` frames do not get there. Returns the LitSimulation, as :func:`lit_run`."""
    lit = LitSimulation(sim, lights, further_bounces=True)
    iterations = max(sim.scene.shape) * 4
    change = estimate = math.inf
    monitor = ConvergenceMonitor(window=2)
    for frame in range(max_frames):
        before = sim.light
        lit.frame(iterations)
        after = sim.light
        change = float(np.abs(after - before).max()) / max(float(np.abs(after).max()), 1e-30)
        monitor.add(frame, change)
        estimate = monitor.estimate()
        if estimate <= tolerance:
            return lit
    raise FlowlightError(
        f"point-light: the further bounces did not settle to tolerance {tolerance:g} in {max_frames} frames of {iterations} iterations: "
        f"estimated error {estimate:.2e}, the last frame changed the light by {change:.2e} (relative)"
    )
