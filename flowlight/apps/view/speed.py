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
    draws it (``outputs=1``), best of ``repeat`` ms, waiting for the GPU; then each of
    :data:`VARIANTS`, the draw at 8 x 8 pixels, the four-output program (the renderer's,
    ``outputs=4``), and a clear and one full-window triangle at 1280 x 800."""
    import moderngl

    from flowlight.backends.gl.context import null_framebuffer
    from flowlight.model.objects import Sphere
    from flowlight.render import Renderer
    from flowlight.render.camera import Camera
    from flowlight.render.drawer import MeshDrawer
    from flowlight.render.renderer import GLSL_VERSION
    from flowlight.render.surfaces import OBJECT_ALBEDO, wall_surfaces
    from flowlight.resources import glsl

    renderer = Renderer()
    ctx = renderer.ctx
    nz, ny, nx = scene.shape
    drawer = MeshDrawer(renderer, wall_surfaces(scene))
    drawer.set_volume(np.random.default_rng(0).random(scene.shape + (3,)).astype(np.float32))
    drawer.set_objects([Sphere((nx / 3, ny * 0.72, nz * 0.42), 0.145 * min(scene.shape))], OBJECT_ALBEDO)
    out = {"size": list(size), "wall_triangles": int(len(drawer.walls.triangles))}
    made = []

    def target(dims):
        texture, depth = ctx.texture(dims, 4), ctx.depth_renderbuffer(dims)
        fbo = ctx.framebuffer(color_attachments=[texture], depth_attachment=depth)
        made.extend([fbo, depth, texture])
        return fbo

    def draw(dims, outputs=1):
        fbo = target(dims)

        def run():
            fbo.use()
            drawer.draw((0, 0, *dims), Camera(), "pixel", 1.0, 0.0, outputs=outputs)
            ctx.finish()
        return run

    with renderer.current():
        try:
            out["view"] = _best_ms(draw(tuple(size)), repeat)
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
            drawer.release()
    renderer.release()
    return out
