"""A light volume that knows where it came from: :class:`LightVolume`.

``Simulation.light`` and the light layer's reads (``total_light()``, ``steady_state``)
stay plain numpy arrays, as a numpy user expects of them. A :class:`LightVolume` wraps
one such array with its scene and how it was made (the model, the engine, the
iterations, or a label such as "steady state"), so that in a notebook it shows itself:
the light with its walls, a 3D volume as the atlas, and a one-line summary
(:mod:`flowlight.model.display`). ``np.asarray(volume)`` is the array itself.

    fl.LightVolume(fl.steady_state(scene), scene, label="steady state")
    sim.light_volume()       # the light now, a plain read
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.display import Picture, ShowsItself, count_text, grid_text
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


@dataclass(frozen=True, eq=False, repr=False)
class LightVolume(ShowsItself):
    """Light ``values`` (grid + (C,)) on ``scene``'s grid, and where they came from."""

    values: np.ndarray
    """The light, shape ``scene.shape + (C,)`` (any float dtype; not copied)."""
    scene: Scene
    """The scene whose walls the picture draws (its transmittance and emission)."""
    label: str = ""
    """What the light is, in a few words ("steady state", "direct + bounce"); empty: none."""
    model: str = ""
    """The model that computed it (``flow``, ``lpv``); empty where not known."""
    engine: str = ""
    """The backend that computed it (``numpy``, ``opencl``, ``gl``); empty where not known."""
    iterations: int | None = None
    """The iterations run to make it; None where not counted (a steady state)."""

    def __post_init__(self):
        if not isinstance(self.scene, Scene):
            raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(self.scene).__name__}")
        values = np.asarray(self.values)
        grid = self.scene.shape
        if values.ndim != len(grid) + 1 or values.shape[:-1] != grid or values.shape[-1] not in (1, 3):
            raise FlowlightError(f"values: shape {values.shape} is not the light of the scene's grid, {grid} + (1 or 3,)")
        if not np.issubdtype(values.dtype, np.floating):
            raise FlowlightError(f"values: dtype {values.dtype} is not a float")
        object.__setattr__(self, "values", values)

    def __array__(self, dtype=None, copy=None):
        if copy:
            return np.array(self.values, dtype=dtype, copy=True)
        return self.values if dtype is None else self.values.astype(dtype, copy=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """The values' shape, grid + (C,)."""
        return self.values.shape

    def finite(self) -> bool:
        """Whether every value is finite (its least and largest: no grid-sized temporary)."""
        return bool(np.isfinite(self.values.min()) and np.isfinite(self.values.max()))

    def summary(self) -> str:
        """``LightVolume('steady state', flow on numpy, 1200 iterations, 2D, 128x64 cells
        (x by y), 1 channel, max 3.1e+01)``."""
        parts = [repr(self.label)] if self.label else []
        if self.model or self.engine:
            parts.append(" on ".join(p for p in (self.model, self.engine) if p))
        if self.iterations is not None:
            parts.append(f"{self.iterations} iterations")
        top = f"max {float(self.values.max()):.3g}" if self.finite() else "not finite"
        parts += [grid_text(self.scene.shape), count_text(self.values.shape[-1], "channel"), top]
        return f"LightVolume({', '.join(parts)})"

    def picture(self) -> Picture:
        """The light with the scene's walls (a 3D grid as the atlas, by the drawer)."""
        if not self.finite():
            raise FlowlightError("values: not finite (no picture of Inf or NaN light)")
        made = " on ".join(p for p in (self.model, self.engine) if p)
        words = [self.label or "light", made, f"{self.iterations} iterations" if self.iterations is not None else ""]
        title = ", ".join(w for w in words if w)
        if self.scene.name:
            title = f"{self.scene.name}: {title}"
        return Picture(self.values, self.scene.transmittance, self.scene.dense_emission(), title)
