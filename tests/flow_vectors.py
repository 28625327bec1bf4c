"""The flow's conformance vectors (tests/vectors/, copied from the team's shared/vectors)
and their generator: the light of each case computed by tests/naive.py, the independent
cell-by-cell implementation of DESIGN.md's iteration.

    PYTHONPATH=tests python tests/flow_vectors.py     # rewrites tests/vectors/*.npz

The scenes (transmittance, emission, axis transmittance) are the team's data, read from
the committed files; the generator recomputes each case's light from them and writes the
files anew. tests/test_conformance.py checks that it reproduces the committed light bit
for bit, so the vectors stay unchanged and any engine that matches them matches naive.py.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
VECTORS = HERE / "vectors"
sys.path.insert(0, str(HERE))

import naive  # noqa: E402

INPUTS = ("transmittance", "emission", "axis_transmittance")


def cases() -> list[dict]:
    """cases.json: file, kernel, boundary, self_weight, iterations, storage, axis_transmittance."""
    return json.loads((VECTORS / "cases.json").read_text())


def read(case: dict) -> dict:
    """The arrays of one case's file (no pickle)."""
    with np.load(VECTORS / case["file"], allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def light(case: dict, data: dict) -> np.ndarray:
    """The case's light after its iterations from zero, by naive.py: float32 arithmetic,
    stored as float16 after every iteration where the case's storage is float16."""
    boundary = case["boundary"] if isinstance(case["boundary"], str) else tuple(case["boundary"])
    store = np.float16 if case["storage"] == "float16" else None
    return naive.run(data["transmittance"], data["emission"], case["iterations"], case["kernel"], boundary,
                     self_weight=case["self_weight"], a=data.get("axis_transmittance"), store=store)


def main() -> None:
    for case in cases():
        data = read(case)
        inputs = {k: data[k] for k in INPUTS if k in data}
        np.savez_compressed(VECTORS / case["file"], **inputs, light=light(case, data))


if __name__ == "__main__":
    main()
