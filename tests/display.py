"""The window tests' helpers, made available to every test module by conftest.py: one
private Xvfb server per module (:func:`display`), started with a deadline, and one
:func:`wait_for` that polls what a window writes every frame (its ``--state`` file) until
it reports what a test awaits.

Nothing here waits a guessed time: a slow machine makes a window test slower, never red;
a window that never reports what is awaited fails at the deadline, saying what it was
and the last state seen."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from flowlight.apps.desktop import private_display

DEADLINE = 180.0
"""Seconds to wait for a window (or Xvfb) to report something: generous, so that a loaded
machine is slow, not red."""
SCREEN = (1920, 1080)
"""The private screen's size, pixels; a test module may set its own ``SCREEN``."""


@pytest.fixture(scope="module")
def display(request):
    """A private Xvfb server for this module's windows, of the module's ``SCREEN`` size
    (else :data:`SCREEN`); its display name. Xvfb picks a free display number itself,
    so parallel runs on one machine never collide."""
    with private_display(getattr(request.module, "SCREEN", SCREEN), deadline=DEADLINE) as name:
        yield name


def wait_for(proc, state_file: Path, what: str, holds, deadline: float = DEADLINE) -> dict:
    """The window's ``--state`` (replaced atomically every frame, never half written)
    once ``holds(state)`` is true; fails, saying what was awaited and the last state
    seen, if the window ``proc`` exits first or ``deadline`` seconds pass."""
    end, state = time.monotonic() + deadline, None
    while True:
        try:
            state = json.loads(Path(state_file).read_text(encoding="utf-8"))
        except FileNotFoundError:
            pass
        if state is not None and holds(state):
            return state
        assert proc.poll() is None, f"the window exited ({proc.returncode}) before {what}; last state {state}"
        assert time.monotonic() < end, f"no {what} within {deadline:g} s; last state {state}"
        time.sleep(0.02)  # the polling interval, not a guess at how long the window takes
