"""The LPV conformance vectors (tests/vectors/lpv/, written by tests/naive_lpv.py) as
(case, scene, directional, expected coefficients) for the backend tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flowlight import Scene
from flowlight.model.lpv import LpvConfig

VECTORS = Path(__file__).parent / "vectors" / "lpv"


def load_lpv_cases():
    cases = json.loads((VECTORS / "cases.json").read_text())
    out = []
    for case in cases:
        with np.load(VECTORS / case["file"], allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        scene = Scene(
            transmittance=data["transmittance"],
            emission=data["emission"],
            axis_transmittance=data.get("axis_transmittance"),
        )
        out.append((case, scene, data.get("directional"), data["coefficients"]))
    return out


def lpv_config(case, scene) -> LpvConfig:
    return LpvConfig(scene.dims, scene.channels, boundary=case["boundary"], faces=case.get("faces", "centre"))


def case_id(case) -> str:
    return case["file"].removesuffix(".npz")
