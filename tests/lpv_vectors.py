"""The LPV conformance vectors (tests/vectors/lpv/, written by tests/naive_lpv.py) as
(case, scene, directional, expected coefficients) for the backend tests: those of
``cases.json`` (the cell rule) and those of ``geometry_cases.json`` (the geometry volume,
tests/test_lpv_geometry.py, whose files hold naive_lpv's Phi too: :func:`phi_of`)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np

from flowlight import Scene
from flowlight.model.lpv import LpvConfig

VECTORS = Path(__file__).parent / "vectors" / "lpv"


def vector_maker():
    """tests/vectors/lpv/make_vectors.py, loaded as a module (its CASES, GEOMETRY_CASES and writers)."""
    path = Path(__file__).parent / "vectors" / "lpv" / "make_vectors.py"
    spec = importlib.util.spec_from_file_location("make_lpv_vectors", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def assert_as_committed(maker, spec, data: dict) -> None:
    """The generator's arrays ``data`` are the committed vector's, bit for bit."""
    with np.load(maker.HERE / spec["file"], allow_pickle=False) as z:
        committed = {k: z[k] for k in z.files}
    assert sorted(data) == sorted(committed), spec["file"]
    for name, array in committed.items():
        assert data[name].dtype == array.dtype and np.array_equal(data[name].view(np.uint8), array.view(np.uint8)), (
            f"{spec['file']}: the generator's {name} differs from the committed one")


def load_lpv_cases(listing: str = "cases.json"):
    cases = json.loads((VECTORS / listing).read_text())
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


def load_geometry_cases():
    """The geometry volume's vectors, as :func:`load_lpv_cases`."""
    return load_lpv_cases("geometry_cases.json")


def phi_of(case) -> np.ndarray:
    """naive_lpv's Phi of a geometry case, (2d,) + grid in the case's precision."""
    with np.load(VECTORS / case["file"], allow_pickle=False) as z:
        return z["phi"]


def lpv_config(case, scene) -> LpvConfig:
    boundary = case["boundary"]
    return LpvConfig(scene.dims, scene.channels, boundary=boundary if isinstance(boundary, str) else tuple(boundary),
                     precision=case.get("precision", "float32"), faces=case.get("faces", "centre"),
                     occlusion=case.get("occlusion", "cell"))


def case_id(case) -> str:
    return case["file"].removesuffix(".npz")
