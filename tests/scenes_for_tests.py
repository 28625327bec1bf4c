"""Random scenes and parameter matrices shared by the cross-backend tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from flowlight import FlowConfig, Scene

BOUNDARIES = ("dark", "clamp", "sky")


def random_scene(rng: np.random.Generator, shape, channels=1, axis=False, sparse=False, emitters=3) -> Scene:
    """Walls, fractional transmittance and a few emitters (some set in walls)."""
    shape = tuple(shape)
    t = rng.choice(np.array([0.0, 0.35, 0.8, 1.0], np.float32), size=shape, p=[0.2, 0.1, 0.2, 0.5])
    t = t.astype(np.float32)
    # keep some lossless-looking open space but never a closed lossless box
    t.flat[0] = 0.0
    e = np.zeros(shape + (channels,), np.float32)
    for _ in range(emitters):
        cell = tuple(int(rng.integers(0, n)) for n in shape)
        e[cell] = rng.uniform(0.5, 8.0, channels).astype(np.float32)
    a = rng.uniform(0.0, 1.0, shape + (len(shape),)).astype(np.float32) if axis else None
    scene = Scene(transmittance=t, emission=e, axis_transmittance=a)
    return scene.as_sparse() if sparse else scene


def config_for(scene: Scene, kernel: int, boundary: str, self_weight=0.0, precision="float32") -> FlowConfig:
    sky = {1: (0.4,), 3: (0.25, 0.5, 1.0)}[scene.channels]
    return FlowConfig(
        dims=scene.dims,
        channels=scene.channels,
        kernel=kernel,
        boundary=sky if boundary == "sky" else boundary,
        self_weight=self_weight,
        precision=precision,
    )


def scene_strategy(dims: int):
    """A hypothesis strategy drawing a random scene of small shape."""
    sizes = st.integers(1, 9) if dims == 2 else st.integers(1, 6)
    return st.builds(
        lambda seed, shape, channels, axis, sparse: random_scene(
            np.random.default_rng(seed), shape, channels=channels, axis=axis, sparse=sparse
        ),
        seed=st.integers(0, 2**32 - 1),
        shape=st.tuples(*([sizes] * dims)),
        channels=st.sampled_from([1, 3]),
        axis=st.booleans(),
        sparse=st.booleans(),
    )
