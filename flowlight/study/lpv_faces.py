"""What the lpv's exact face integrals change (``LpvConfig(faces="exact")``, DESIGN.md
"Exact face integrals", docs/lpv.md): a beam's transport in open space and the lpv study's
measures on one small case, each for ``centre`` and ``exact``, on the exact operator in
float64 (:func:`flowlight.model.lpv.lpv_matrix`, :func:`lpv_steady_state`).

    .venv/bin/python -m flowlight.study.lpv_faces
"""

from __future__ import annotations

import json

import numpy as np

from flowlight.light.physical import fluence
from flowlight.model.lpv import FACES, LpvConfig, constants, lpv_matrix, lpv_steady_state
from flowlight.model.scene import Scene
from flowlight.study.measures import fit_power, model_error, model_mask, radial_profile, ring_anisotropy
from flowlight.study.scenes import open_field, shadow_scene, thin_wall_scene

BEAM_STEPS = 8
"""The authors' operating point: propagation steps a frame."""


def beam(dims: int, faces: str, n: int, steps: int = BEAM_STEPS) -> dict:
    """A unit beam along +x (the lit frame's beam coefficients, mean intensity 1:
    ``v0 = K0``, ``vx = Y1 / Y0^2``) in one cell of an open dark grid of edge n, after
    1 and ``steps`` propagation steps (P^k, not accumulated): the power kept (sum of
    ``Y0 v0``), the power ahead of the source (x greater) over the power, the mean
    advance along x per step and the RMS spread across it, in cells, and the
    directional coefficient's share left on the axis (sum of ``vx`` over the start's)."""
    c = constants(dims, faces)
    shape = (n,) * dims
    scene = Scene(transmittance=np.ones(shape, np.float32), emission=np.zeros(shape + (1,), np.float32))
    matrix, _ = lpv_matrix(scene, LpvConfig(dims, 1, precision="float64", faces=faces))
    cells = scene.cells
    v = np.zeros((dims + 1, cells))
    centre = (n // 2,) * dims
    flat = np.ravel_multi_index(centre, shape)
    v[0, flat] = c["K0"]
    v[1, flat] = c["Y1"] / c["Y0"] ** 2
    coords = np.indices(shape).reshape(dims, -1) - n // 2  # numpy axis order: x is the last
    out = {}
    for k in range(1, steps + 1):
        v = matrix @ v.ravel()
        v = v.reshape(dims + 1, cells)
        if k in (1, steps):
            power = c["Y0"] * v[0]
            total = power.sum()
            x = coords[-1]
            across = coords[:-1]
            out[f"step {k}"] = dict(
                kept=float(total),
                ahead=float(power[x > 0].sum() / total),
                advance=float((power * x).sum() / total / k),
                spread=float(np.sqrt((power * (across**2).sum(axis=0)).sum() / total)),
                direction=float(v[1].sum() / (c["Y1"] / c["Y0"] ** 2)),
            )
    return out


def wall_first_step(dims: int, faces: str) -> dict:
    """One step from a lit wall face's lobe (``v0 = K0 b``, ``v_n = K1 b``, n into the room)
    in open space, as power over b (docs/lpv.md "Energy at the walls"): ``wall`` what the
    iteration sends to the wall's side, ``Y0 (c00 K0 - c0a K1)``, which a wall discards,
    and ``room`` the rest (1 - wall)."""
    c = constants(dims, faces)
    wall = c["Y0"] * (c["c00"] * c["K0"] - c["c0a"] * c["K1"])
    return dict(room=1.0 - wall, wall=wall)


def study_case(faces: str, shadow2d: int = 16, shadow3d: int = 10, open2d: int = 21) -> dict:
    """The lpv study's measures (docs/study.md "Two models", :mod:`flowlight.study.lpv_models`)
    at its quick sizes, for one ``faces``: the free-standing wall's model error (2D, 3D) and
    the light in its shadow, the thin wall's leak (behind over front), the open field's
    fall-off power and ring anisotropy (spread at radius 4)."""
    out = {}
    for dims, n in ((2, shadow2d), (3, shadow3d)):
        scene = shadow_scene(n, dims)
        physical = fluence(scene, source_samples=4 if dims == 2 else 2)
        mask = model_mask(scene)
        shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
        light = _light(scene, faces)
        err, scale = model_error(light, physical, mask)
        out[f"shadow {dims}d"] = dict(l2=err.l2, max=err.max,
                                      shadow_light=float((scale * light[shadow]).mean() / physical[mask].mean()))
    scene = thin_wall_scene(shadow2d)
    v = _light(scene, faces)[..., 0]
    out["thin wall leak"] = float(v[:, shadow2d // 2 + 2:].mean() / v[:, : shadow2d // 2].mean())
    scene = open_field(open2d, 2)
    light = _light(scene, faces)
    centre = (open2d // 2 + 0.5,) * 2
    radii, values = radial_profile(light, centre, max_radius=open2d // 2 - 2)
    keep = radii >= 2
    out["falloff 2d"] = float(fit_power(radii[keep], values[keep])[0])
    out["anisotropy 2d r4"] = float(ring_anisotropy(light, centre, 4)["spread"])
    return out


def _light(scene: Scene, faces: str) -> np.ndarray:
    v = lpv_steady_state(scene, LpvConfig(scene.dims, scene.channels, faces=faces))
    return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)


def measure_lpv_faces() -> dict:
    """Per ``faces``: the beams (2D edge 41, 3D edge 21), the lit face's first step and the study case."""
    return {faces: dict(beam2d=beam(2, faces, 41), beam3d=beam(3, faces, 21),
                        wall2d=wall_first_step(2, faces), wall3d=wall_first_step(3, faces), study=study_case(faces))
            for faces in FACES}


if __name__ == "__main__":
    print(json.dumps(measure_lpv_faces(), indent=1))
