"""Shared fixtures and helpers for flowlight's tests."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import cpu_profile
from display import display, wait_for  # noqa: F401  (the window tests' Xvfb and wait: tests/display.py)
from flowlight import Scene
from helpers import DEADLINE, flowlight
from flowlight.model.compare import compare

VECTORS = Path(__file__).parent / "vectors"
SLOW = os.environ.get("FLOWLIGHT_SLOW") == "1"
"""FLOWLIGHT_SLOW=1: the longer variants run too (tests marked ``slow``)."""


def pytest_configure(config):
    """FLOWLIGHT_CPU_PROFILE=1: the CPU time of every test, fixture and file, children
    included, into build/cpu-profile.tsv (tests/cpu_profile.py)."""
    cpu_profile.register(config)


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
    command: it is not run twice). It is forked from the server that has imported
    altair (tests/test_lessons.py's answers use it too), which the study imports for its
    charts: 3 CPU-s in a child of the plain one."""
    folder = tmp_path_factory.mktemp("quick-study")
    return folder, flowlight(*QUICK_STUDY[1:], cwd=folder, timeout=4 * DEADLINE, preload=("altair",))


@dataclass
class Executed:
    """One lesson executed: the notebook, what the kernel process wrote on its stderr
    meanwhile, the notebook as HTML (nbconvert) and the folder its figures went to."""

    notebook: object
    kernel_stderr: str
    html: str
    out: Path


@pytest.fixture(scope="session")
def executed(tmp_path_factory):
    """``executed(path)``: the lesson at ``path`` executed once a session (quick) in a
    Jupyter kernel and exported to HTML, an :class:`Executed`; tests/test_lessons.py
    checks it and tests/test_docs_site.py builds the site from it. By default the
    lessons share one kernel, reset between them
    (:class:`~flowlight.apps.lessons.SharedKernel`: its start and the imports cost
    about 3 CPU-s a lesson); with FLOWLIGHT_SLOW=1 each has a fresh one, as a student's."""
    from flowlight.apps.lessons import SharedKernel, execute, to_html

    done: dict[Path, Executed] = {}
    with tempfile.TemporaryFile(mode="w+") as stderr:
        kernel = None if SLOW else SharedKernel(stderr=stderr)

        def run(path: Path) -> Executed:
            if path not in done:
                out = tmp_path_factory.mktemp(path.stem)
                start = stderr.seek(0, os.SEEK_END)
                notebook = execute(path, quick=True, timeout=300, env={"FLOWLIGHT_LESSON_OUT": str(out)}, stderr=stderr,
                                   kernel=kernel)
                stderr.seek(start)
                kernel_stderr = stderr.read()
                html = to_html(notebook, out / f"{path.stem}.html").read_text(encoding="utf-8")
                done[path] = Executed(notebook, kernel_stderr, html, out)
            return done[path]

        try:
            yield run
        finally:
            if kernel is not None:
                kernel.close()
