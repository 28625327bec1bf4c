"""The representation section: the time per iteration (numpy) of pairs of scenes that
differ in one choice of representation (sparse or dense emission, binary or fractional
transmittance, 1 or 3 channels, with or without axis transmittance): model only what
the scene requires.
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.reference import NumpyOptions
from flowlight.io.builtins import room
from flowlight.study.formatting import md_table, num
from flowlight.study.scenes import Profile
from flowlight.study.timing import time_per_iteration


def _cases(n: int):
    """(label, scene, numpy options) of every case; each scene is a room of n x n cells."""
    base = room(n, n, channels=1)
    fractional = base.replace(transmittance=np.where(base.transmittance > 0, np.float32(0.999), np.float32(0)))
    general = base.replace(axis_transmittance=np.ones(base.shape + (2,), np.float32))
    return [
        ("sparse emitters (added at their cells)", base, NumpyOptions(emission="sparse")),
        ("dense emission (a whole-grid add)", base.as_dense(), NumpyOptions(emission="dense")),
        ("binary transmittance", base, None),
        ("fractional transmittance (0.999)", fractional, None),
        ("1 channel", base, None),
        ("3 channels", room(n, n, channels=3), None),
        ("specialised: no axis transmittance", base, None),
        ("general: axis transmittance of 1 everywhere", general, None),
    ]


def measure_representation(profile: Profile) -> dict:
    """Case label -> seconds per iteration on the room of edge ``profile.timing``."""
    return {label: time_per_iteration(scene, options=options, **profile.timed) for label, scene, options in _cases(profile.timing)}


def markdown_representation(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_representation`'s figures."""
    n = profile.timing
    cells = n * n  # every case is the room of n x n cells
    rows = [[label, num(seconds * 1e3), num(cells / seconds / 1e6)] for label, seconds in data.items()]
    return "\n".join(
        [
            "## Representation: model only what the scene requires",
            "",
            f"Room {n}^2, kernel 4, float32, numpy backend. Each pair differs in one choice; "
            "the results are the same (bit for bit, for the pairs that describe the same "
            "scene), the cost is not. Binary and fractional transmittance cost the same: "
            "the rule multiplies by T either way.",
            "",
            md_table(["representation", "ms / iteration", "M cells / s"], rows),
            "",
        ]
    )
