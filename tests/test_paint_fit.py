"""The paint window's status line clears as the next action comes (issue 25, item 5),
window-free: the session's shortcuts and the window's own keys. The layout at a
projector's size (the canvas at least 60% of the window, every control inside the panel
with no overlaps) is checked in tests/test_paint.py's projector runs."""

from __future__ import annotations

import argparse

from flowlight.apps.paint import Painting, PaintSession, PaintWindow, add_arguments


def test_the_sessions_status_line_clears_when_the_next_action_comes():
    session = PaintSession(Painting.blank((8, 8)))
    session.status = "screenshot shot.png"
    assert session.press("w") == "w" and session.status == ""
    session.status = "screenshot shot.png"
    session.press("t")  # an action that says what it did: its own line replaces the old one
    assert session.status.startswith("tone:"), session.status
    session.status = "saved a.png"
    assert session.press("z") == "" and session.status == "saved a.png"  # no shortcut, no action


def test_the_windows_keys_clear_it_but_those_that_only_show():
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    window = PaintWindow(None, parser.parse_args([]))
    window.session = PaintSession(Painting.blank((8, 8)))
    for key, kept in (("tab", True), ("f1", True), ("q", True), ("l", False)):
        window.session.status = "screenshot shot.png"
        window.press(key)
        assert (window.session.status == "screenshot shot.png") == kept, (key, window.session.status)
    assert window.panel_open and window.session.settings.tool == "light"  # Tab opened the controls
