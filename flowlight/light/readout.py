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

from flowlight.light.lpv_sampling import lpv_shading
from flowlight.light.protocol import SimulationLike
from flowlight.light.sampling import sample
from flowlight.model.errors import FlowlightError


def _flow_readout(sim: SimulationLike, points, normals, fudge):
    return sample(sim.light, points, normals, 1.0 if fudge is None else fudge)


def _lpv_readout(sim: SimulationLike, points, normals, fudge):
    if fudge is not None:
        raise FlowlightError("fudge: the lpv model reads the irradiance straight from its coefficients, with no fudge factor")
    if normals is None:
        return sample(sim.light, points)
    return lpv_shading(sim.coefficients, points, normals)


READOUTS = {"flow": _flow_readout, "lpv": _lpv_readout}
"""The light layer's read-out of each model (:mod:`flowlight.backends.models`), by its name."""


def sample_simulation(sim: SimulationLike, points, normals=None, fudge: float | None = None) -> np.ndarray:
    """The light of ``sim`` (a :class:`flowlight.Simulation`) at ``points`` (..., d), in
    (x, y[, z]) cell units; with unit ``normals`` (same shape), what a white diffuse
    surface there shows. ``fudge`` is the flow's normal-rule factor (default 1); the lpv
    model takes none. Returns (..., C) float64."""
    return READOUTS[sim.model](sim, points, normals, fudge)
