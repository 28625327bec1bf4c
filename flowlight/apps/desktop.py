"""Opening a desktop window for a demo: hello_imgui's runner, set up once for the paint
demo and the 3D view alike (GL 4.3 core on the window's own context, no idling or vsync
so the demo's own frame timer measures the work, imgui's layout kept out of the user's
home, the text scaled, the demo's callbacks wired in).

May import: :mod:`flowlight.model` (its errors); imgui-bundle is imported when a window
opens.
"""

from __future__ import annotations

from flowlight.model.errors import FlowlightError


def run_window(window, *, title: str, size, font_scale: float, fullscreen: bool = False) -> int:
    """Run ``window`` (an object with ``post_init``, ``background``, ``gui``,
    ``before_swap`` and ``before_exit``) in a window titled ``flowlight TITLE`` of
    ``size`` (width, height) pixels until it quits; a window that cannot open is one
    :class:`FlowlightError` naming the demo."""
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
    params.callbacks.post_init = window.post_init
    params.callbacks.custom_background = window.background
    params.callbacks.show_gui = window.gui
    params.callbacks.before_swap = window.before_swap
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
    return 0
