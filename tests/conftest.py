"""Shared fixtures and helpers for flowlight's tests."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from display import display, wait_for  # noqa: F401  (the window tests' Xvfb and wait: tests/display.py)
from flowlight import Scene
from helpers import DEADLINE, flowlight
from flowlight.model.compare import compare

VECTORS = Path(__file__).parent / "vectors"
SLOW = os.environ.get("FLOWLIGHT_SLOW") == "1"
"""FLOWLIGHT_SLOW=1: the longer variants run too (tests marked ``slow``)."""


def pytest_collection_modifyitems(config, items):
    """A test marked ``slow`` (a longer variant of what the default suite proves) runs
    only with FLOWLIGHT_SLOW=1; otherwise it is deselected, as ``-m "not slow"`` would
    (counted as deselected, never as a skip: a skip in this suite means something that
    should have run did not)."""
    if SLOW:
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]


def load_vector_cases():
    """(case, scene) pairs from the conformance vectors copied from shared/vectors."""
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
        out.append((case, scene, data["light"]))
    return out


def vector_config(case, scene):
    """The FlowConfig a conformance vector case was computed with."""
    from flowlight import FlowConfig

    return FlowConfig(
        dims=scene.dims,
        channels=scene.channels,
        kernel=case["kernel"],
        boundary=case["boundary"],
        self_weight=case["self_weight"],
        precision=case["storage"],
    )


def assert_same_light(actual, expected, *, atol=0.0, context=""):
    """Assert two light fields agree (bit for bit unless ``atol`` says otherwise),
    reporting how many cells differ and the worst one; ``context`` (such as the seed
    of a random scene) leads the failure message, so that the case can be replayed."""
    result = compare(actual, expected, atol=atol)
    assert result.ok, f"{context}: {result}" if context else str(result)


@pytest.fixture(scope="session")
def cl_context():
    """The one OpenCL context of the test session (the default device: PoCL's CPU)."""
    import pyopencl as cl

    from flowlight.backends.opencl import select_device

    return cl.Context([select_device()])


@pytest.fixture(scope="session")
def float_atol(cl_context):
    """DESIGN.md's tolerance for float32 on the session's OpenCL device: bit-identical,
    except 2^-120 where the device flushes subnormals."""
    import pyopencl as cl

    from flowlight.model.compare import SUBNORMAL_SLACK

    device = cl_context.devices[0]
    return 0.0 if device.single_fp_config & cl.device_fp_config.DENORM else SUBNORMAL_SLACK


@pytest.fixture(scope="session")
def gl_context():
    """The one GL context of the test session (headless EGL; Mesa llvmpipe without a
    GPU), GL 4.3 so that the renderer and the GL backend both run on it."""
    from flowlight.backends.gl import create_context

    ctx = create_context(require=430)
    yield ctx
    ctx.release()


QUICK_STUDY = ("flowlight", "study", "--out", "report", "--quick")
"""The README's study command in its quick form (tests/test_doc_commands.py's
``quick_form``): the one quick study of the session."""


@pytest.fixture(scope="session")
def quick_study_run(tmp_path_factory):
    """``flowlight study --out report --quick`` run once for the session, by the forked
    command runner, in an empty folder: (folder, completed process). test_study reads
    its report; test_doc_commands checks, as for every command of the docs, that it
    wrote what it says and nothing else (the quick study is the suite's costliest
    command: it is not run twice)."""
    folder = tmp_path_factory.mktemp("quick-study")
    return folder, flowlight(*QUICK_STUDY[1:], cwd=folder, timeout=4 * DEADLINE)
