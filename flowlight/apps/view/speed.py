"""The windows' speed on the machine they run on (issue 24), for ``benchmarks/view_fps.py``
``--table parts`` and ``--table targets``: a benchmark's measures, never a test's.

- :func:`draw_costs`: the 3D view's draw on a headless context (the same driver as the
  window's: Mesa llvmpipe without a GPU) at the view's size, then with parts of the
  per-pixel program taken away (the second sample of the normal rule, the tone map, the
  whole sample: a constant colour), at an 8 x 8 view (what the triangles cost whatever
  the pixels), and llvmpipe's simplest draws at the window's size (a clear, one
  full-window triangle of one colour): where a pixel's time goes.
- :func:`bare_window` (``python -m flowlight.apps.view.speed bare WxH FRAMES``): the
  simplest frame a window of this toolkit has, hello_imgui's runner clearing the window
  and swapping with nothing drawn: the limit below which no window frame goes here.
- :func:`window_run`, :func:`paint_run`: one run of ``flowlight view`` or ``flowlight
  paint`` in its scripted mode, its exit report.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np

from flowlight.model.errors import FlowlightError

VARIANTS = {
    "one sample (Ss only)": ("vec3 sn = sample_volume(p + n);", "vec3 sn = ss;"),
    "no tone map": ("write_outputs(linear, tone_map(linear), v_position, n);", "write_outputs(linear, linear, v_position, n);"),
    "constant colour (no sample)": ("precise vec3 linear = v_albedo * sample_normal_rule(v_position, n, u_fudge) + v_emission;",
                                    "vec3 linear = v_albedo * texelFetch(u_volume, ivec2(0), 0).rgb + v_emission;"),
}
"""A per-pixel program with a part taken away: (what the shader has, what replaces it)."""


def _best_ms(run, repeat: int) -> float:
    run()  # compiled, uploaded
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def draw_costs(scene, size, repeat: int = 5) -> dict:
    """The 3D view of ``scene`` (its walls and a sphere, a light volume of noise) drawn
    per pixel into a ``size`` (w, h) framebuffer of one RGBA8 attachment, as the window
    draws it (``outputs=1``, the walls as merged faces: :func:`~flowlight.apps.view.walls.scene_walls`),
    best of ``repeat`` ms, waiting for the GPU; then the same with one quad per cell
    face (the walls before they were merged), each of :data:`VARIANTS`, the draw at
    8 x 8 pixels, the four-output program (the renderer's, ``outputs=4``), and a clear
    and one full-window triangle at 1280 x 800."""
    import moderngl

    from flowlight.backends.gl.context import null_framebuffer
    from flowlight.model.objects import Sphere
    from flowlight.render import Renderer
    from flowlight.render.camera import Camera
    from flowlight.render.drawer import MeshDrawer
    from flowlight.render.renderer import GLSL_VERSION
    from flowlight.apps.view.walls import scene_walls
    from flowlight.render.surfaces import OBJECT_ALBEDO
    from flowlight.resources import glsl

    renderer = Renderer()
    ctx = renderer.ctx
    nz, ny, nx = scene.shape
    walls, pixel_walls = scene_walls(scene)
    volume = np.random.default_rng(0).random(scene.shape + (3,)).astype(np.float32)
    sphere = Sphere((nx / 3, ny * 0.72, nz * 0.42), 0.145 * min(scene.shape))
    drawers = []
    for merged in (pixel_walls, None):  # the window's (the walls as merged faces), and one quad per cell face
        drawers.append(MeshDrawer(renderer, walls, merged))
        drawers[-1].set_volume(volume)
        drawers[-1].set_objects([sphere], OBJECT_ALBEDO)
    drawer, cells = drawers
    out = {"size": list(size), "wall_triangles": int(len(walls.triangles)), "merged_triangles": int(len(pixel_walls.triangles))}
    made = []

    def target(dims):
        texture, depth = ctx.texture(dims, 4), ctx.depth_renderbuffer(dims)
        fbo = ctx.framebuffer(color_attachments=[texture], depth_attachment=depth)
        made.extend([fbo, depth, texture])
        return fbo

    def draw(dims, outputs=1, by=drawer):
        fbo = target(dims)

        def run():
            fbo.use()
            by.draw((0, 0, *dims), Camera(), "pixel", 1.0, 0.0, outputs=outputs)
            ctx.finish()
        return run

    with renderer.current():
        try:
            out["view"] = _best_ms(draw(tuple(size)), repeat)
            out["view, one quad per cell face"] = _best_ms(draw(tuple(size), by=cells), repeat)
            out["view, four outputs"] = _best_ms(draw(tuple(size), outputs=4), repeat)
            out["view at 8 x 8"] = _best_ms(draw((8, 8)), repeat)
            source = glsl("render/pixel.frag", version=GLSL_VERSION, defines={"DIMS": 3, "OUTPUTS": 1})
            vertex = glsl("render/pixel.vert", version=GLSL_VERSION)
            for name, (old, new) in VARIANTS.items():
                if old not in source:
                    raise FlowlightError(f"draw costs: render/pixel.frag no longer has {old!r}")
                program = ctx.program(vertex_shader=vertex, fragment_shader=source.replace(old, new))
                made.append(program)
                drawer.pixel_override = program
                try:
                    out[name] = _best_ms(draw(tuple(size)), repeat)
                finally:
                    drawer.pixel_override = None
            window = target((1280, 800))
            flat = ctx.program(vertex_shader=glsl("render/field2d.vert", version=GLSL_VERSION),
                               fragment_shader=f"{GLSL_VERSION}\nout vec4 colour;\nvoid main() {{ colour = vec4(0.5); }}\n")
            triangle = ctx.vertex_array(flat, [])
            made += [flat, triangle]

            def clear():
                window.use()
                window.clear(0.1, 0.1, 0.1, 1.0)
                ctx.finish()

            def full():
                window.use()
                ctx.viewport = (0, 0, 1280, 800)
                ctx.disable(moderngl.DEPTH_TEST)
                triangle.render(moderngl.TRIANGLES, vertices=3)
                ctx.finish()
            out["clear 1280 x 800"] = _best_ms(clear, repeat)
            out["one triangle 1280 x 800"] = _best_ms(full, repeat)
        finally:
            null_framebuffer(ctx).use()
            for obj in made:
                obj.release()
            for each in drawers:
                each.release()
    renderer.release()
    return out


class _BareWindow:
    """The simplest window frame: the window cleared, nothing drawn, swapped."""

    failed_writes: list = []

    def __init__(self, frames: int):
        self.frames, self.times, self.ctx = frames, [], None

    def post_init(self) -> None:
        import moderngl

        self.ctx = moderngl.create_context()

    def background(self) -> None:
        self.times.append(time.perf_counter())
        self.ctx.screen.use()
        self.ctx.clear(0.08, 0.08, 0.1)

    def gui(self) -> None:
        if len(self.times) >= self.frames:
            from imgui_bundle import hello_imgui

            hello_imgui.get_runner_params().app_shall_exit = True

    def before_swap(self) -> None:
        pass

    def before_exit(self) -> None:
        pass


def bare_window(size, frames: int) -> float:
    """:class:`_BareWindow` for ``frames`` frames at ``size`` (w, h): its mean ms a
    frame, the first five left out."""
    from flowlight.apps.desktop import run_window

    window = _BareWindow(frames)
    run_window(window, title="bare", size=size, font_scale=1.0)
    gaps = np.diff(window.times)[5:]
    return float(gaps.mean() * 1e3)


def _report(command, env, cwd, what: str) -> dict:
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=cwd)
    if done.returncode:
        raise FlowlightError(f"{what} failed: {done.stderr[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.startswith("{")][-1])


def bare_run(env, cwd, size: str, frames: int) -> float:
    """:func:`bare_window` in a process of its own (a window per process): ms a frame."""
    return float(_report([sys.executable, "-m", "flowlight.apps.view.speed", "bare", size, str(frames)], env, cwd, "the bare window")["ms"])


def moving_script(n: int, frames: int, paused: bool = False) -> list[dict]:
    """The light orbits (O) and the sphere moves to a new place every frame, along a
    small circle on the floor (``paused``: the light held, the sphere still moves)."""
    actions = [{"set": {"orbit": True, "paused": paused}}]
    for i in range(frames):
        angle = 2 * math.pi * i / 120
        actions.append({"object": [n / 3 + 0.1 * n * math.cos(angle), n * 0.72, n * 0.42 + 0.1 * n * math.sin(angle)]})
    return actions


def window_run(env, folder, scene: str, n: int, frames: int, extra=()) -> dict:
    """One ``flowlight view`` run on ``scene`` (``n`` cells a side) with the light and the
    sphere moving for ``frames`` frames, ``--fresh``, a state folder of its own; its
    exit report."""
    path = folder / "moving.json"
    path.write_text(json.dumps(moving_script(n, frames)))
    command = [sys.executable, "-m", "flowlight.apps.view", scene, "--script", str(path), "--report", "--fresh", *extra]
    return _report(command, dict(env, FLOWLIGHT_STATE_DIR=str(folder)), folder, f"the view ({' '.join(extra)})")


def paint_script(frames: int) -> list[dict]:
    """A wall painted a little further every frame, along a circle (cells), then erased
    along it again: the scene changes every frame, as when a class paints."""
    actions = []
    for i in range(frames):
        a, b = 2 * math.pi * i / 60, 2 * math.pi * (i + 1) / 60
        tool = "wall" if (i // 60) % 2 == 0 else "eraser"
        actions.append({"stroke": [[40 + 20 * math.cos(a), 40 + 20 * math.sin(a)], [40 + 20 * math.cos(b), 40 + 20 * math.sin(b)]],
                        "tool": tool, "size": 2})
    return actions


def paint_run(env, folder, frames: int, extra=()) -> dict:
    """One ``flowlight paint`` run on ``room`` painting every frame (:func:`paint_script`),
    its state kept apart; its exit report."""
    path = folder / "painting.json"
    path.write_text(json.dumps(paint_script(frames)))
    command = [sys.executable, "-m", "flowlight.apps.paint", "room", "--fresh", "--script", str(path), "--report", *extra]
    return _report(command, dict(env, FLOWLIGHT_STATE_DIR=str(folder / "paint-state")), folder, f"paint ({' '.join(extra)})")


if __name__ == "__main__" and len(sys.argv) == 4 and sys.argv[1] == "bare":
    w, h = (int(v) for v in sys.argv[2].split("x"))
    print(json.dumps({"ms": bare_window((w, h), int(sys.argv[3]))}), flush=True)
