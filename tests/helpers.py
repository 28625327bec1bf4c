"""Helpers the test modules share: the one ``flowlight`` command runner and the one
tolerance comparison with a report of the worst value.

(The session's fixtures are in conftest.py; the Xvfb display and ``wait_for`` are in
display.py.)"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

DEADLINE = 120
"""Seconds a flowlight command may take before the runner calls it a hang."""


def flowlight(*args, cwd=None, env=None, timeout=DEADLINE, preexec=None) -> subprocess.CompletedProcess:
    """Run ``python -m flowlight ARGS`` in a child process, as a user would: its exit
    status, stdout and stderr (text). ``env`` adds to this process's environment;
    ``preexec`` runs in the child before the exec (tests/smallfs.py's mounts). A child
    that outlives ``timeout`` is killed and the test fails, naming the command."""
    full_env = dict(os.environ, **(env or {}))
    command = [sys.executable, "-m", "flowlight", *map(str, args)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                            env=full_env, preexec_fn=preexec)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"flowlight {' '.join(map(str, args))} did not finish in {timeout} s (a hang)")
    return subprocess.CompletedProcess(command, proc.returncode, stdout, stderr)


def assert_close(actual, expected, *, rtol: float, atol: float, what: str, where=None):
    """Every value within ``atol + rtol * |expected|``; else say how many differ, the
    worst index (and, given ``where``, the point of its first axis there), both values
    and the relative error."""
    actual = np.asarray(actual, np.float64)
    expected = np.asarray(expected, np.float64)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    error = np.abs(actual - expected)
    excess = error - (atol + rtol * np.abs(expected))
    bad = ~(excess <= 0)  # a NaN on either side counts as a difference
    if bad.any():
        worst = np.unravel_index(np.argmax(np.where(bad, np.nan_to_num(excess, nan=np.inf), -np.inf)), error.shape)
        at = "" if where is None or not worst else f" at {np.asarray(where)[worst[0]]}"
        raise AssertionError(
            f"{what}: {int(bad.sum())} of {bad.size} values differ beyond atol={atol:g} rtol={rtol:g}; worst at "
            f"{tuple(int(i) for i in worst)}{at}: {actual[worst]!r} vs {expected[worst]!r} "
            f"(relative {error[worst] / max(abs(expected[worst]), 1e-300):.3g})"
        )
