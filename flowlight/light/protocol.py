"""What the light layer needs of a simulation, declared: :class:`SimulationLike`.

:class:`~flowlight.light.frame.LitSimulation`, :class:`~flowlight.light.dynamic.DynamicSimulation`
and :func:`~flowlight.light.readout.sample_simulation` take any object with these members;
:class:`flowlight.solve.Simulation` is the one that has them. Nothing here reaches past
it to its backend: the resident frame, the wait and the reason a frame stays on the host
are the simulation's own (:meth:`~flowlight.solve.Simulation.resident_frame`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from flowlight.model.scene import Scene
from flowlight.solve.simulation import Model


class SimulationLike(Protocol):
    """A scene's light on an engine, as the light layer drives and reads it."""

    scene: Scene
    """The scene whose light flows now (walls, emission, albedo)."""
    config: object
    """The rule's validated config (a ``FlowConfig`` or an ``LpvConfig``)."""
    variant: Model
    """The model computed, one object (:mod:`flowlight.backends.models`)."""

    @property
    def model(self) -> str:
        """The model's name, the key of the light layer's per-model parts."""

    @property
    def light(self) -> np.ndarray:
        """The light now, grid + (C,): a plain read."""

    @property
    def coefficients(self) -> np.ndarray:
        """The lpv model's coefficients, grid + (C, d + 1)."""

    def step(self, n: int = 1) -> object:
        """Queue ``n`` iterations."""

    def set_scene(self, scene: Scene) -> None:
        """Swap in an edited scene of the same grid (the host frame's emission)."""

    def set_light(self, light) -> None:
        """Replace the state by isotropic light ``light`` (grid + (C,)): dark, for the
        lpv's accumulated frame (:mod:`flowlight.light.dynamic`)."""

    def set_coefficients(self, coefficients) -> None:
        """Replace the lpv model's coefficients (grid + (C, d + 1)): J, where the accumulated
        frame starts under the geometry volume."""

    def set_directional(self, directional) -> None:
        """The lpv model's directional injection of lit faces (grid + (C, d); None: none)."""

    def resident_frame(self, *, further_bounces: bool = False, record_faces: bool = False):
        """The frame kept on the engine (a ``ResidentFrame``), or None."""

    def no_resident_frame(self) -> str | None:
        """Why the frame is computed on the host (one clause), or None."""

    def finish(self) -> None:
        """Wait for the queued work (for timing)."""


def members(protocol=SimulationLike) -> set[str]:
    """The names a protocol declares (its attributes, properties and methods)."""
    return set(protocol.__annotations__) | {name for name in vars(protocol) if not name.startswith("_")}
