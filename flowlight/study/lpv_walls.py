"""Energy at the walls for the lpv: one propagation step (DESIGN.md's rule, the exact
operator :func:`flowlight.model.lpv.lpv_matrix`) from one lit wall face, its injection a
clamped-cosine lobe (the lpv's, :func:`flowlight.model.lpv.directional_from_faces`) or
isotropic (the flow's and the lpv with its faces isotropic). The power that reaches the
room's cells, the power sent into the wall (which the wall, T = 0, discards), both over
the face's injected power b. Each face neighbour gets the isotropic part's 1/(2d) share
plus the directional part's, signed: a two-band lobe sends negative light into the wall,
so discarding it creates light in the room. docs/lpv.md, "Energy at the walls".
"""

from __future__ import annotations

import numpy as np

from flowlight.model.lpv import LpvConfig, constants, directional_from_faces, injection, lpv_matrix
from flowlight.model.scene import Scene

INJECTIONS = ("lobe", "isotropic")


def wall_step(dims: int, lobe: bool = True, b: float = 1.0, steps: int = 1) -> dict:
    """One lit face of a floor (numpy axis 0's first plane solid, the rest open space with
    room for ``steps`` steps from the face): ``room``, the power in the open cells after
    one step, and ``wall``, the power sent into the floor (the same step with the floor
    open, less ``room``), each over ``b``; ``kept``, per step 1 .. ``steps``, the power
    after the step over that before it (the first is ``room``)."""
    lateral = 2 * steps + 3
    shape = (steps + 2,) + (lateral,) * (dims - 1)
    lit = (1,) + (lateral // 2,) * (dims - 1)
    t = np.ones(shape, np.float32)
    t[0] = 0.0
    e = np.zeros(shape + (1,), np.float32)
    e[lit] = b  # the isotropic part: the flow's emission b in front of the face
    normal = np.zeros(dims)
    normal[dims - 1] = 1.0  # (x, y[, z]) order: numpy axis 0 is the last world axis
    flat = np.ravel_multi_index(lit, shape)
    directional = directional_from_faces(shape, 1, [flat], [normal], [[b]]) if lobe else None
    config = LpvConfig(dims, 1, precision="float64")
    y0 = constants(dims)["Y0"]
    cells = int(np.prod(shape))

    def powers(transmittance, count: int) -> list[float]:
        scene = Scene(transmittance=transmittance, emission=e)
        matrix, _ = lpv_matrix(scene, config)
        v = injection(scene, config, directional)[0].ravel()
        out = [float(y0 * v[:cells].sum())]
        for _ in range(count):
            v = matrix @ v
            out.append(float(y0 * v[:cells].sum()))
        return out

    walled = powers(t, steps)
    room = walled[1]
    return dict(room=room / b, wall=(powers(np.ones(shape, np.float32), 1)[1] - room) / b,
                kept=[after / before for before, after in zip(walled, walled[1:])])


def measure_lpv_walls(steps: int = 4) -> dict:
    """``{d}d-{injection}``: :func:`wall_step` for 2D and 3D, lobe and isotropic, over
    ``steps`` steps."""
    return {f"{dims}d-{kind}": wall_step(dims, lobe=kind == "lobe", steps=steps) for dims in (2, 3) for kind in INJECTIONS}
