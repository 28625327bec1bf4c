"""Reading a simulation out at surface points, whichever model computed it.

:func:`sample_simulation` is ``flowlight.sample_simulation``: the light a white diffuse
surface at each point shows, in the units of the simulation's light.

- the flow (``model="flow"``): the normal rule, ``Ss + F (Sn - Ss)``
  (:func:`flowlight.light.sampling.sample`, DESIGN.md "Sampling the volume");
- light propagation volumes (``model="lpv"``): the irradiance straight from the
  coefficients divided by pi (2 in 2D), no fudge factor
  (:func:`flowlight.light.lpv_sampling.lpv_shading`); isotropic light of mean intensity L
  shows L in both models.

Without normals both give the interpolated light (the lpv's mean intensity Y0 v0).
"""

from __future__ import annotations

import numpy as np

from flowlight.light.models import LIGHT_PARTS
from flowlight.light.protocol import SimulationLike


def sample_simulation(sim: SimulationLike, points, normals=None, fudge: float | None = None) -> np.ndarray:
    """The light of ``sim`` (a :class:`flowlight.Simulation`) at ``points`` (..., d), in
    (x, y[, z]) cell units; with unit ``normals`` (same shape), what a white diffuse
    surface there shows. ``fudge`` is the flow's normal-rule factor (default 1); the lpv
    model takes none. Returns (..., C) float64."""
    return LIGHT_PARTS[sim.model].readout(sim, points, normals, fudge)
