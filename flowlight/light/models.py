"""The light layer's part of each model: :data:`LIGHT_PARTS`, one object per model of
:mod:`flowlight.backends.models` (keyed by its name), with what the light layer adds to
it: how lit wall faces inject (:meth:`LightPart.inject`) and how a surface point reads
the volume out (:meth:`LightPart.readout`). The layers keep these here, above the
model registry (they use the traversal, the direct light and the samplers of this layer);
callers ask ``LIGHT_PARTS[sim.model]``, never test the name.
"""

from __future__ import annotations

import numpy as np

from flowlight.light import lpv_frame
from flowlight.light.direct import bounce_emission, feedback_emission
from flowlight.light.lpv_sampling import lpv_shading
from flowlight.light.protocol import SimulationLike
from flowlight.light.sampling import sample
from flowlight.light.traversal import Faces
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


class LightPart:
    """The interface (see the module)."""

    def inject(self, sim: SimulationLike, e: np.ndarray, scene: Scene, faces: Faces, received: np.ndarray,
               further: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """``e`` (float64, grid + (C,)) with the lit faces' bounce (and, with ``further``,
        the further bounces of the light now) added, and the directional part (None: none)."""
        raise NotImplementedError

    def readout(self, sim: SimulationLike, points, normals, fudge) -> np.ndarray:
        """What a white diffuse surface shows at ``points`` (with ``normals``), (..., C)."""
        raise NotImplementedError


class FlowLight(LightPart):
    """The flow: lit faces inject isotropically; the normal rule reads it out."""

    def inject(self, sim, e, scene, faces, received, further):
        e = e + bounce_emission(scene, faces, received)
        if further:
            e = e + feedback_emission(scene, faces, sim.light, sim.config)
        return e, None

    def readout(self, sim, points, normals, fudge):
        return sample(sim.light, points, normals, 1.0 if fudge is None else fudge)


class LpvLight(LightPart):
    """The lpv: lit faces cast clamped-cosine lobes (b in the emission and D); the
    irradiance straight from the coefficients, no fudge factor."""

    def inject(self, sim, e, scene, faces, received, further):
        b = lpv_frame.face_values(scene, faces, received, sim.coefficients if further else None, sim.config.faces)
        bounce, directional = lpv_frame.frame_injection(scene, faces, b)
        return e + bounce, directional

    def readout(self, sim, points, normals, fudge):
        if fudge is not None:
            raise FlowlightError("fudge: the lpv model reads the irradiance straight from its coefficients, with no fudge factor")
        if normals is None:
            return sample(sim.light, points)
        return lpv_shading(sim.coefficients, points, normals)


LIGHT_PARTS: dict[str, LightPart] = {"flow": FlowLight(), "lpv": LpvLight()}
