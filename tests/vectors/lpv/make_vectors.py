"""Write the LPV conformance vectors with the independent implementation tests/naive_lpv.py.

    PYTHONPATH=tests python tests/vectors/lpv/make_vectors.py

Each case: a small scene (fractional transmittance, a wall, a lamp set in a wall where
noted), its boundary, optionally axis transmittance and a directional injection D, the
propagation weights (``faces``: "centre" unless named, "exact" the exact face integrals of
DESIGN.md) and the coefficients after a number of iterations from zero. Seeds are fixed: rerunning
writes the same files.

The geometry volume's vectors (``occlusion="geometry"``, DESIGN.md "Occlusion, the geometry
volume"; :data:`GEOMETRY_CASES`, listed in ``geometry_cases.json``, kept apart so that the
engines that do not compute it are not asked to): a one-cell wall of fractional
transmittance, cells partly covered (an object's coverage), a free-standing wall, each
precision, and from V = 0 or from V = J (``start``, the accumulated frame's); each file holds
naive_lpv's Phi (``phi``) beside the coefficients.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

import naive_lpv  # noqa: E402

CASES = [
    dict(file="2d_dark.npz", shape=(6, 7), channels=1, boundary="dark", axis=False, directional=False, iterations=9, seed=1),
    dict(file="2d_sky_axis_rgb.npz", shape=(5, 6), channels=3, boundary=[0.25, 0.5, 1.0], axis=True, directional=False, iterations=7, seed=2),
    dict(file="2d_clamp_faces.npz", shape=(6, 5), channels=1, boundary="clamp", axis=False, directional=True, iterations=8, seed=3),
    dict(file="3d_dark_lamp_in_wall.npz", shape=(4, 5, 6), channels=1, boundary="dark", axis=False, directional=False, iterations=6, seed=4),
    dict(file="3d_clamp_axis_rgb.npz", shape=(3, 4, 5), channels=3, boundary="clamp", axis=True, directional=False, iterations=5, seed=5),
    dict(file="3d_sky_faces.npz", shape=(4, 4, 5), channels=1, boundary=[0.5], axis=False, directional=True, iterations=6, seed=6),
    dict(file="2d_exact_sky_axis_faces.npz", shape=(6, 5), channels=1, boundary=[0.5], axis=True, directional=True, iterations=8,
         seed=7, faces="exact"),
    dict(file="3d_exact_clamp_faces_rgb.npz", shape=(3, 4, 5), channels=3, boundary="clamp", axis=False, directional=True,
         iterations=5, seed=8, faces="exact"),
    dict(file="3d_exact_dark_axis.npz", shape=(4, 4, 4), channels=1, boundary="dark", axis=True, directional=False,
         iterations=6, seed=9, faces="exact"),
]


GEOMETRY_CASES = [
    dict(file="2d_geometry_dark_wall.npz", shape=(6, 9), channels=1, boundary="dark", wall=0.5, free=False,
         precision="float32", iterations=9, seed=11),
    dict(file="2d_geometry_sky_free_wall_f64.npz", shape=(8, 8), channels=1, boundary=[0.5], wall=None, free=True,
         precision="float64", iterations=8, seed=12),
    dict(file="2d_geometry_clamp_axis_faces_from_j.npz", shape=(6, 7), channels=3, boundary="clamp", wall=0.25,
         free=False, precision="float32", iterations=7, seed=13, axis=True, directional=True, start="injection"),
    dict(file="3d_geometry_dark_wall.npz", shape=(4, 5, 6), channels=1, boundary="dark", wall=0.5, free=False,
         precision="float32", iterations=6, seed=14),
    dict(file="3d_geometry_sky_free_wall_rgb.npz", shape=(5, 5, 5), channels=3, boundary=[0.25, 0.5, 1.0], wall=None,
         free=True, precision="float32", iterations=5, seed=15),
    dict(file="3d_geometry_dark_wall_exact_from_j_f64.npz", shape=(4, 4, 5), channels=1, boundary="dark", wall=0.0,
         free=False, precision="float64", iterations=5, seed=16, faces="exact", start="injection"),
]
GEOMETRY_KEYS = ("file", "boundary", "iterations", "axis", "directional", "faces", "precision", "start")


def geometry_scene(case):
    """A one-cell wall of transmittance ``wall`` across the grid (numpy's last axis at its
    middle) or a free-standing solid wall inside it (``free``), some cells partly covered,
    a lamp on each side of the wall."""
    rng = np.random.default_rng(case["seed"])
    shape = tuple(case["shape"])
    dims = len(shape)
    t = np.ones(shape, np.float32)
    covered = rng.random(shape) < 0.2
    t[covered] = rng.choice(np.array([0.25, 0.5, 0.9], np.float32), size=int(covered.sum()))
    middle = shape[-1] // 2
    if case["wall"] is not None:
        t[..., middle] = case["wall"]
    if case["free"]:
        t[(slice(1, -2),) * (dims - 1) + (middle,)] = 0.0
    e = np.zeros(shape + (case["channels"],), np.float32)
    for side in (1, shape[-1] - 2):
        cell = tuple(int(rng.integers(n)) for n in shape[:-1]) + (side,)
        e[cell] = rng.uniform(0.5, 2.0, case["channels"]).astype(np.float32)
    data = dict(transmittance=t, emission=e)
    if case.get("axis"):
        data["axis_transmittance"] = rng.uniform(0.3, 1.0, shape + (dims,)).astype(np.float32)
    if case.get("directional"):
        d = np.zeros(shape + (case["channels"], dims))
        mask = rng.random(shape) < 0.3
        d[mask] = rng.uniform(-1.0, 1.0, (int(mask.sum()), case["channels"], dims))
        data["directional"] = d
    return data


def geometry_vector(case):
    """A geometry case's arrays: its scene, naive_lpv's Phi, coefficients and light."""
    data = geometry_scene(case)
    dtype = np.dtype(case["precision"]).type
    data["phi"] = naive_lpv.face_passes(data["transmittance"], dtype)
    v = naive_lpv.run(data["transmittance"], data["emission"], case["iterations"], case["boundary"],
                      a=data.get("axis_transmittance"), d=data.get("directional"), faces=case.get("faces", "centre"),
                      occlusion="geometry", dtype=dtype, start=case.get("start", "zero"))
    data["coefficients"] = v
    data["light"] = naive_lpv.light(v)
    return data


def scene(case):
    rng = np.random.default_rng(case["seed"])
    shape = tuple(case["shape"])
    dims = len(shape)
    t = rng.choice(np.array([0.0, 0.5, 0.9, 1.0], np.float32), size=shape, p=[0.15, 0.15, 0.2, 0.5]).astype(np.float32)
    t.flat[0] = 0.999  # keep a lossy cell even in a clamp box
    e = np.zeros(shape + (case["channels"],), np.float32)
    for _ in range(2):
        cell = tuple(int(rng.integers(n)) for n in shape)
        e[cell] = rng.uniform(0.5, 2.0, case["channels"]).astype(np.float32)
        if case["file"].startswith("3d_dark_lamp"):
            t[cell] = 0.0  # a lamp set in a wall
    data = dict(transmittance=t, emission=e)
    if case["axis"]:
        data["axis_transmittance"] = rng.uniform(0.3, 1.0, shape + (dims,)).astype(np.float32)
    if case["directional"]:
        d = np.zeros(shape + (case["channels"], dims))
        mask = rng.random(shape) < 0.3
        d[mask] = rng.uniform(-1.0, 1.0, (int(mask.sum()), case["channels"], dims))
        data["directional"] = d
    return data


def main():
    out = []
    for case in CASES:
        data = scene(case)
        boundary = case["boundary"]
        v = naive_lpv.run(data["transmittance"], data["emission"], case["iterations"], boundary,
                          a=data.get("axis_transmittance"), d=data.get("directional"), faces=case.get("faces", "centre"))
        data["coefficients"] = v
        data["light"] = naive_lpv.light(v)
        np.savez_compressed(HERE / case["file"], **data)
        out.append({k: case[k] for k in ("file", "boundary", "iterations", "axis", "directional", "faces") if k in case})
    (HERE / "cases.json").write_text(json.dumps(out, indent=1) + "\n")
    out = []
    for case in GEOMETRY_CASES:
        np.savez_compressed(HERE / case["file"], **geometry_vector(case))
        out.append({"occlusion": "geometry", **{k: case[k] for k in GEOMETRY_KEYS if k in case}})
    (HERE / "geometry_cases.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
