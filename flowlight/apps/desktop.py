"""Opening a desktop window for a demo, for the paint demo and the 3D view alike:

- :func:`add_window_arguments`, the window options of both commands (``--backend``,
  ``--display``, ``--size``, ``--font-scale``, ``--fullscreen``, the scripted mode's
  ``--script``, ``--frames``, ``--stay``, ``--screenshot``, ``--report``, ``--state``);
- :func:`add_speed_arguments`, a 3D window's ``--render-scale`` and ``--timing``;
- :func:`run_window_command`, their checks before a window opens (the backend, the
  script, a display), then the demo's own opening;
- :func:`window_main`, a window command's stand-alone entry point
  (``python -m flowlight.apps.paint``), with ``flowlight``'s own error handling
  (:func:`flowlight.apps.command.run_command`);
- :func:`run_window`, hello_imgui's runner, set up once (GL 4.3 core on the window's own
  context, no idling or vsync so the demo's own frame timer measures the work, imgui's
  layout kept out of the user's home, the text scaled, the demo's callbacks wired in);
- :func:`private_display`, a private Xvfb server for the tests and the benchmarks
  (:func:`a_display`: the one there is, else a private one).

May import: :mod:`flowlight.model` (its errors), :mod:`flowlight.arguments`,
:mod:`flowlight.io`; imgui-bundle is imported when a window opens.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import select
import subprocess
import sys

from flowlight.apps.command import run_command
from flowlight.apps.pacing import SMALLEST, render_scale
from flowlight.arguments import positive_number, whole_number, window_size
from flowlight.model.errors import FlowlightError

BACKENDS = ("auto", "gl", "opencl", "numpy")
"""A window's ``--backend``: ``auto`` is the window's own choice (the faster of gl on its context
and opencl by a trial of the window's frame, apps.engines; gl, else numpy, where only one builds)."""
DISPLAYS = ("auto", "readback")
"""A window's ``--display``: ``auto`` draws straight from the GL backend's textures
where it runs on the window's context; ``readback`` reads the light back to draw it."""


def add_window_arguments(p: argparse.ArgumentParser, name: str, *, script: str, report: str, state: str, text: str = "") -> None:
    """The options every demo window takes; the words that differ per demo given: what
    a script holds, what ``--report`` and ``--state`` say, and what more the text
    scale does (``text``)."""
    p.add_argument("--backend", default="auto", help=f"auto, gl, opencl or numpy: the engine of the light (docs/{name}.md says what auto chooses)")
    p.add_argument("--display", choices=DISPLAYS, default="auto", help="auto: with the GL backend on the window's context, draw "
                   f"straight from its light textures (docs/{name}.md says what is still read back); readback: read the "
                   "light back and draw that, as the numpy path does (the baseline)")
    p.add_argument("--size", type=functools.partial(window_size, smallest=200), default=(1280, 800),
                   help="window size WIDTHxHEIGHT, at least 200x200 (default 1280x800)")
    p.add_argument("--font-scale", type=positive_number, default=1.6, help=f"UI scale for the back of the room{text} (default 1.6)")
    p.add_argument("--fullscreen", action="store_true", help="start full screen (F11 toggles)")
    p.add_argument("--script", help=f"play a JSON script of {script} (docs/{name}.md)")
    p.add_argument("--frames", type=whole_number, default=0, help="quit after N frames (or when the script ends, if later)")
    p.add_argument("--stay", action="store_true", help="keep the window open when the script ends")
    p.add_argument("--screenshot", help="write the window as PNG when quitting")
    p.add_argument("--report", action="store_true", help=f"print JSON lines at the third frame and at exit: {report}")
    p.add_argument("--state", metavar="FILE", help=f"write the window's state as JSON to FILE at every frame ({state}), "
                   "for programs that drive the window")


def add_speed_arguments(p: argparse.ArgumentParser) -> None:
    """The options of a window that draws a 3D picture: ``--render-scale`` (the fraction
    of the view's pixels it is drawn at, :mod:`flowlight.apps.pacing`) and ``--timing``."""
    p.add_argument("--render-scale", type=render_scale, default="auto", help="auto (default: chosen to hold 30 frames "
                   "a second, shown on screen) or a fixed fraction of the view's pixels the 3D picture is drawn at, "
                   f"{SMALLEST:g} to 1 (1: every pixel, as drawn before render scales)")
    p.add_argument("--timing", action="store_true", help="wait for the GPU after each part of a frame, so that "
                   "--report's parts_ms (light, read-out, 3D view, imgui, swap) hold their GPU work (a little slower)")


def run_window_command(args, name: str, load_script, open_window) -> int:
    """Check a window command's options before its window opens (the backend, the
    script read with ``load_script``, then ``open_window(args)``'s own checks, then
    that a display is there), each problem one :class:`FlowlightError`; then run the
    window ``open_window`` returns (a callable) until it quits."""
    if args.backend not in BACKENDS:
        raise FlowlightError(f"backend: {args.backend!r} is not auto, gl, opencl or numpy")
    if args.script:
        load_script(args.script)  # a bad script fails before a window opens
    start = open_window(args)
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise FlowlightError(f"{name}: no display (DISPLAY is not set); run it on a desktop, or under Xvfb: xvfb-run flowlight {name}")
    return start()


def window_main(argv, *, name: str, description: str, epilog: str, add_arguments, run) -> int:
    """A window command on its own (``python -m flowlight.apps.NAME``): its options,
    then ``run`` under ``flowlight``'s error handling, errors named ``flowlight NAME``."""
    parser = argparse.ArgumentParser(prog=f"flowlight {name}", description=description, epilog=epilog,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run_command(run, parser.parse_args(argv), prog=f"flowlight {name}")


@contextlib.contextmanager
def private_display(size=(1920, 1080), deadline: float = 120.0):
    """A private Xvfb server of ``size`` pixels for the length of the block; its
    display name (``:N``). Xvfb picks a free display number itself (``-displayfd``) and
    writes it once it accepts connections, so parallel runs never collide; one that has
    not within ``deadline`` seconds is a :class:`FlowlightError`."""
    read, write = os.pipe()
    try:
        server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", f"{size[0]}x{size[1]}x24", "-nolisten", "tcp"],
                                  pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError as exc:
        os.close(read)
        raise FlowlightError(f"Xvfb: cannot start it ({exc.strerror or exc})") from None
    finally:
        os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip() if select.select([pipe], [], [], deadline)[0] else ""
    if not number:
        server.kill()
        server.wait()
        raise FlowlightError(f"Xvfb did not start within {deadline:g} s")
    try:
        yield f":{number}"
    finally:
        server.terminate()
        try:
            server.wait(timeout=deadline)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def run_window(window, *, title: str, size, font_scale: float, fullscreen: bool = False) -> int:
    """Run ``window`` (an object with ``post_init``, ``background``, ``gui``,
    ``before_swap`` and ``before_exit``) in a window titled ``flowlight TITLE`` of
    ``size`` (width, height) pixels until it quits; a window that cannot open, or whose
    writes failed (its ``failed_writes``), is one :class:`FlowlightError` naming the demo."""
    from imgui_bundle import hello_imgui, immapp

    params = hello_imgui.RunnerParams()
    params.app_window_params.window_title = f"flowlight {title}"
    params.app_window_params.window_geometry.size = tuple(size)
    params.app_window_params.restore_previous_geometry = False
    if fullscreen:
        params.app_window_params.window_geometry.full_screen_mode = hello_imgui.FullScreenMode.full_monitor_work_area
    # no full-window imgui background over the picture: the demo draws behind the gui
    params.imgui_window_params.default_imgui_window_type = hello_imgui.DefaultImGuiWindowType.no_default_window
    params.ini_folder_type = hello_imgui.IniFolderType.temp_folder
    params.ini_filename = f"flowlight-{title}-imgui.ini"
    params.fps_idling.enable_idling = False
    params.fps_idling.vsync_to_monitor = False
    gl = params.renderer_backend_options.open_gl_options
    gl.major_version, gl.minor_version, gl.use_core_profile, gl.glsl_version = 4, 3, True, "330"
    gl.anti_aliasing_samples = 0  # hello_imgui's default asks 8 (4 on llvmpipe): every clear, draw and swap 4x the memory
    params.callbacks.post_init = window.post_init
    params.callbacks.custom_background = window.background
    params.callbacks.show_gui = window.gui
    params.callbacks.before_swap = window.before_swap
    for name in ("before_imgui_render", "after_swap"):  # a window's frame parts (flowlight.apps.pacing)
        if hasattr(window, name):
            setattr(params.callbacks, name, getattr(window, name))
    params.callbacks.before_exit = window.before_exit

    def setup_style():
        from imgui_bundle import imgui

        style = imgui.get_style()
        style.font_scale_main = font_scale
        style.scale_all_sizes(font_scale)

    params.callbacks.setup_imgui_style = setup_style
    try:
        immapp.run(params)
    except RuntimeError as exc:  # GLFW or the GL context could not start
        raise FlowlightError(f"{title}: the window could not open ({' '.join(str(exc).split())[:200]})") from None
    failed = getattr(window, "failed_writes", [])
    if failed:  # each said so on stderr as it happened; the exit status says it too
        raise FlowlightError(f"{title}: {len(failed)} write{'s' if len(failed) > 1 else ''} failed, the first: {failed[0]}")
    return 0


@contextlib.contextmanager
def a_display(env: dict):
    """For the length of the block, ``env``'s ``DISPLAY``, or where it has none a
    private Xvfb's (:func:`private_display`), put into ``env``."""
    if env.get("DISPLAY"):
        yield env["DISPLAY"]
        return
    with private_display() as name:
        env["DISPLAY"] = name
        yield name
