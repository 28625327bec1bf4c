"""Corrupt, truncated and hostile image and scene files: each refused with a clear
error; none crashes the process or allocates without bound."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from flowlight import FlowlightError, load_scene
from helpers import python_script

HERE = Path(__file__).parent


LIMITS = {"AS": 6 * 2**30}
"""6 GiB of address space for each fuzzing child: a load that tried to allocate without
bound fails there. The children are forked from the session's fork server
(tests/helpers.py's ``python_script``), each with this limit set first."""
SLOW = os.environ.get("FLOWLIGHT_SLOW") == "1"


def fuzz(child: str, count: int, timeout: float, env=None):
    """Run tests/CHILD.py COUNT (hypothesis examples) under :data:`LIMITS`; fail unless
    it ran to its last line, ``fuzz: done``."""
    done = python_script(HERE / child, count, cwd=HERE, env=env, timeout=timeout, limits=LIMITS)
    last = done.stdout.strip().splitlines()[-1:] or ["(nothing)"]
    assert done.returncode == 0, f"exit {done.returncode} after: {last[0]}\n{done.stderr[-3000:]}"
    assert last[0] == "fuzz: done"


def test_the_fuzzing_children_get_the_memory_cap(tmp_path):
    # what the fuzzers rely on: past LIMITS, an allocation fails in the child (never touched)
    script = tmp_path / "allocate.py"
    script.write_text("import numpy as np\ntry:\n    np.empty(LIMIT, np.uint8)\n    print('allocated')\n"
                      "except MemoryError:\n    print('refused')\n".replace("LIMIT", str(LIMITS["AS"] + 2**30)))
    done = python_script(script, limits=LIMITS)
    assert (done.returncode, done.stdout) == (0, "refused\n"), done.stderr


def test_fuzzed_files_are_refused_cleanly():
    fuzz("fuzz_child.py", 250, timeout=240)


def test_hostile_files_through_the_command_line():
    """tests/fuzz_cli_child.py: hostile files through ``flowlight run``, in a child with
    a memory cap and FLOWLIGHT_MEMORY_LIMIT; bounded in count (120, 1500 with
    FLOWLIGHT_SLOW=1) and in time (30 s a case, and the whole run)."""
    fuzz("fuzz_cli_child.py", 1500 if SLOW else 120, timeout=3000 if SLOW else 300, env={"FLOWLIGHT_MEMORY_LIMIT": "512M"})


def test_hostile_json_inputs_are_one_line():
    """tests/fuzz_inputs_child.py: hostile view and paint scripts, saved view states and
    benchmark JSON (hostile values, mutated bytes, deep brackets, NaN) through their
    readers, numpy warnings as errors, in a child with a memory cap: 12 of each by
    default, 300 with FLOWLIGHT_SLOW=1."""
    fuzz("fuzz_inputs_child.py", 300 if SLOW else 12, timeout=1800 if SLOW else 180)


def test_many_channels_are_refused(tmp_path):
    import OpenImageIO as oiio

    path = tmp_path / "wide.tif"
    spec = oiio.ImageSpec(4, 4, 40, "uint8")
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec)
    assert out.write_image(np.zeros((4, 4, 40), np.uint8))
    out.close()
    with pytest.raises(FlowlightError, match="image has 40 channels"):
        load_scene(path)


def test_huge_metadata_is_harmless(tmp_path):
    from flowlight.io.images import write_image

    path = tmp_path / "meta.png"
    write_image(path, np.full((3, 3, 3), 255, np.uint8), attributes={"ImageDescription": "x" * 2_000_000})
    assert load_scene(path).shape == (3, 3)
