"""The view's window at a render scale (issue 24): the scale and the frame's parts it
reports (and what imgui drew), the render scale key, the option's refusals; the
windows' framebuffer of one sample a pixel; and (slow) the view's scripted
tests again at render scale 1 (tests/test_view.py runs them at the default, automatic
scale). Nothing here times anything: the parts are checked for being there, not fast.
"""

from __future__ import annotations

import argparse
import functools
import math

import pytest

import test_view
from flowlight.apps.view.cli import add_arguments
from flowlight.io.images import read_image

PARTS = {"light", "read-out", "3D view", "controls", "imgui draw", "swap"}
"""The parts of a frame the view's report always has (flowlight.apps.pacing.FrameParts)."""


def test_the_window_reports_its_render_scale_and_its_frames_parts(display, tmp_path):
    """At ``--render-scale 0.5`` with ``--timing`` the exit report has the scale, the
    picture's size (the view's sides at the scale, rounded up) and every part of a
    frame; F9 (a script's key, as the keyboard's) steps to the next scale, 0.35, which
    the screenshot's record and the status line say; the view is drawn, scaled up."""
    shot = tmp_path / "scaled.png"
    script = [{"wait": 6}, {"key": "f9"}, {"wait": 1}, {"screenshot": str(shot)}]
    report, _ = test_view._run_script(display, tmp_path, "scale", script, "--render-scale", "0.5", "--timing")
    assert (report["render_scale"], report["render_scale_auto"], report["timing"]) == (0.35, False, True), report
    x, y, w, h = report["view"]
    assert report["view_pixels"] == [math.ceil(w * 0.35 - 1e-9), math.ceil(h * 0.35 - 1e-9)], (report["view_pixels"], report["view"])
    parts = report["parts_ms"]
    assert PARTS <= set(parts) and all(v >= 0 for v in parts.values()), parts
    drawn = report["imgui"]  # what imgui drew in the last frame: the panel and the strip at least
    assert drawn["draw_lists"] >= 2 and drawn["commands"] >= drawn["draw_lists"] and drawn["indices"] >= drawn["vertices"] > 0, drawn
    assert len(drawn["font_texture"]) == 2 and min(drawn["font_texture"]) > 0, drawn
    assert report["screenshots"][str(shot)]["render_scale"] == 0.35
    picture = read_image(shot)[int(y) + 40:int(y + h), int(x):int(x + w), :3]
    assert picture.max() > 0.2 and picture.std() > 0.02, "the view is not drawn"


def test_the_window_asks_one_sample_a_pixel(monkeypatch):
    """The windows' framebuffer is not multisampled (hello_imgui's default asks 8 samples
    a pixel, which llvmpipe gives as 4: every clear, draw and swap four times over;
    docs/paint.md, "The window's own cost"): the
    runner's GL options as :func:`flowlight.apps.desktop.run_window` sets them, the
    runner itself not started (nor any window)."""
    from imgui_bundle import immapp

    from flowlight.apps.desktop import run_window

    asked = []
    monkeypatch.setattr(immapp, "run", lambda params: asked.append(params.renderer_backend_options.open_gl_options))
    window = argparse.Namespace(**{name: lambda: None for name in ("post_init", "background", "gui", "before_swap", "before_exit")})
    assert run_window(window, title="test", size=(320, 200), font_scale=1.0) == 0
    (gl,) = asked
    assert gl.anti_aliasing_samples == 0, gl.anti_aliasing_samples
    assert (gl.major_version, gl.minor_version, gl.use_core_profile) == (4, 3, True)


@pytest.mark.parametrize("value", ["0", "1.5", "half"])
def test_a_bad_render_scale_is_one_line(capsys, value):
    """``flowlight view``'s parser (its own options and the window's) refuses a render
    scale that is not auto or in [0.1, 1], in argparse's one line."""
    parser = argparse.ArgumentParser(prog="flowlight view")
    add_arguments(parser)
    assert parser.parse_args(["--render-scale", "0.5"]).render_scale == 0.5
    assert parser.parse_args([]).render_scale == "auto"
    with pytest.raises(SystemExit) as stop:
        parser.parse_args(["--render-scale", value])
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"flowlight view: error: argument --render-scale: {value!r} is not auto or a number from 0.1 to 1")


# --------------------------------------------------------------------------- the scripted tests at scale 1 (slow)
@pytest.fixture(scope="module")
def shots(display, tmp_path_factory):
    """tests/test_view.py's scripted run, at ``--render-scale 1``."""
    original = test_view._command
    test_view._command = lambda *args: original("--render-scale", "1", *args)
    try:
        return test_view.shots.__wrapped__(display, tmp_path_factory)
    finally:
        test_view._command = original


def _at_scale_one(test):
    """``test`` (one of tests/test_view.py's on its ``shots``) again on this module's run at scale 1, slow."""

    @pytest.mark.slow
    @functools.wraps(test)
    def again(shots):
        test(shots)

    again.__name__ = again.__qualname__ = f"{test.__name__}_at_scale_1"
    return again


test_moving_the_light_moves_the_lit_side_at_scale_1 = _at_scale_one(test_view.test_moving_the_light_moves_the_lit_side)
test_toggling_the_mode_changes_the_object_not_the_walls_at_scale_1 = _at_scale_one(test_view.test_toggling_the_mode_changes_the_object_not_the_walls)
test_fixed_function_colours_are_the_host_evaluation_at_scale_1 = _at_scale_one(test_view.test_fixed_function_colours_are_the_host_evaluation)
test_overlays_show_the_slices_arrows_and_error_at_scale_1 = _at_scale_one(test_view.test_overlays_show_the_slices_arrows_and_error)
test_an_object_between_the_light_and_a_wall_darkens_the_wall_at_scale_1 = _at_scale_one(test_view.test_an_object_between_the_light_and_a_wall_darkens_the_wall)
test_keys_add_select_and_remove_objects_in_the_window_at_scale_1 = _at_scale_one(test_view.test_keys_add_select_and_remove_objects_in_the_window)


@pytest.mark.slow
def test_the_screenshots_say_their_render_scale(shots):
    """With the run above: every screenshot of the scale-1 run was drawn at 1."""
    assert {info["render_scale"] for info in shots[1]["screenshots"].values()} == {1.0}


# --------------------------------------------------------------------------- the engine trial (issue 24, item 4)
def test_the_trial_times_each_way_alternated_and_keeps_the_fastest():
    """``flowlight.apps.pacing.fastest`` (``--backend auto``'s trial): each way once
    untimed, then the rounds alternated (A B A B), the medians compared, the smaller
    kept, a tie to the first named. A clock that each way advances by its own cost
    stands in for the time, so nothing here is timed."""
    from flowlight.apps.pacing import fastest

    now, order = [0.0], []

    def way(name, costs):
        costs = iter(costs)

        def work():
            order.append(name)
            now[0] += next(costs)
        return work

    # b's median (2 ms) beats a's (3 ms) though a has the fastest single run and b the slowest
    chosen, ms = fastest({"a": way("a", [9e-3, 1e-3, 3e-3, 4e-3]), "b": way("b", [9e-3, 2e-3, 9e-3, 1e-3])}, 3, clock=lambda: now[0])
    assert chosen == "b" and ms == pytest.approx({"a": 3.0, "b": 2.0}), ms
    assert order == ["a", "b"] * 4, order
    tie, _ = fastest({"gl": way("gl", [0, 1e-3]), "opencl": way("opencl", [0, 1e-3])}, 1, clock=lambda: now[0])
    assert tie == "gl"
