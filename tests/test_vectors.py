"""The numpy reference reproduces shared/vectors bit for bit."""

import pytest

from flowlight.backends import get_backend

from conftest import assert_same_light, load_vector_cases, vector_config

CASES = load_vector_cases()


@pytest.mark.parametrize("case,scene,expected", CASES, ids=[c["file"].removesuffix(".npz") for c, _, _ in CASES])
@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_reference_reproduces_vector(case, scene, expected, sparse):
    if sparse:
        scene = scene.as_sparse()
    config = vector_config(case, scene)
    backend = get_backend("numpy")(scene, config)
    backend.step(case["iterations"])
    assert_same_light(backend.read_light(), expected)
