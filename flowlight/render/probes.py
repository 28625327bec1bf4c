"""The renderer's sampler at a few points of a volume that is already on the device:
:class:`VolumeProbes`.

A volume texture (``(texture, grid (nx, ny, nz), columns)``: what
:meth:`~flowlight.render.renderer.Renderer.upload_volume` returns, or what a GL backend
in the same context makes, :meth:`flowlight.light.dynamic.DynamicSimulation.total_light_texture`)
is sampled by transform feedback (``render/sample_probe.vert``, ``render/sample_colour.vert``,
both on ``render/sample_volume.glsl``): no volume crosses, only the points' values come
back, or nothing at all where they go straight into a vertex buffer (the fixed-function
walls' colours). The values are the per-pixel fragment shader's at those points, so
they equal :func:`flowlight.render.surfaces.static_vertex_colours` and
:func:`flowlight.light.sampling.sample` in float32 given the same volume.
"""

from __future__ import annotations

import numpy as np

from flowlight.render.surfaces import Surfaces


class VolumeProbes:
    """Sampling a volume texture on a :class:`~flowlight.render.renderer.Renderer`'s
    context. The surfaces whose colours are asked for are uploaded once and kept (by
    identity: pass the same :class:`Surfaces` object again)."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        self._surfaces: dict[int, tuple] = {}  # id -> (surfaces, vertex array, buffers, result)

    def _bind(self, program, volume, fudge: float) -> None:
        texture, grid, columns = volume
        texture.use(0)
        program["u_volume"].value = 0
        for name, value in (("u_grid", tuple(grid)), ("u_columns", int(columns)), ("u_fudge", float(fudge))):
            if name in program:
                program[name].value = value

    def _transform(self, vao, target, count: int) -> None:
        import moderngl

        previous = self.ctx.fbo
        self.renderer._scratch.use()  # a draw needs a framebuffer bound, even with rasterisation off
        try:
            vao.transform(target, mode=moderngl.POINTS, vertices=count)
        finally:
            self.renderer._restore(previous)  # the caller's framebuffer (the window's screen) bound again

    def write_colours(self, volume, surfaces: Surfaces, fudge: float, into=None):
        """The per-pixel colour (linear, float32 RGB) at every vertex of ``surfaces``
        into the buffer ``into`` (n * 12 bytes, e.g. the fixed-function walls'
        ``in_colour``) or into the probes' own; returns that buffer. Nothing is read back."""
        with self.renderer.current():
            program = self.renderer.program("render/sample_colour.vert", defines={"DIMS": 3}, varyings=("out_colour",))
            entry = self._surfaces.get(id(surfaces))
            if entry is None or entry[0] is not surfaces:
                arrays = {"in_position": surfaces.positions, "in_normal": surfaces.normals,
                          "in_albedo": surfaces.albedo, "in_emission": surfaces.emission}
                buffers = [self.ctx.buffer(np.ascontiguousarray(arrays[name], np.float32).tobytes())
                           for name in arrays if name in program]
                content = [(b, "3f", name) for b, name in zip(buffers, [n for n in arrays if n in program])]
                vao = self.ctx.vertex_array(program, content)
                result = self.ctx.buffer(reserve=max(1, len(surfaces.positions)) * 12)
                entry = (surfaces, vao, buffers, result)
                self._surfaces[id(surfaces)] = entry
            _, vao, _, result = entry
            self._bind(program, volume, fudge)
            target = result if into is None else into
            self._transform(vao, target, len(surfaces.positions))
            return target

    def colours(self, volume, surfaces: Surfaces, fudge: float) -> np.ndarray:
        """The per-pixel colour at every vertex of ``surfaces``, read back: (n, 3) float32."""
        buffer = self.write_colours(volume, surfaces, fudge)
        with self.renderer.current():
            return np.frombuffer(buffer.read(), np.float32).reshape(-1, 3)[: len(surfaces.positions)].copy()

    def sample(self, volume, points, normals, fudge: float) -> np.ndarray:
        """The normal rule at ``points`` (n, 3) along ``normals`` (n, 3), cell units:
        (n, 3) float32 RGB, read back (a few points: the sphere's eight shell points)."""
        points = np.ascontiguousarray(points, np.float32).reshape(-1, 3)
        normals = np.ascontiguousarray(normals, np.float32).reshape(-1, 3)
        with self.renderer.current():
            program = self.renderer.program("render/sample_probe.vert", defines={"DIMS": 3}, varyings=("out_value",))
            made = [self.ctx.buffer(points.tobytes()), self.ctx.buffer(normals.tobytes())]
            made.append(self.ctx.vertex_array(program, [(made[0], "3f", "in_point"), (made[1], "3f", "in_normal")]))
            result = self.ctx.buffer(reserve=max(1, len(points)) * 12)
            made.append(result)
            try:
                self._bind(program, volume, fudge)
                self._transform(made[2], result, len(points))
                return np.frombuffer(result.read(), np.float32).reshape(-1, 3)[: len(points)].copy()
            finally:
                for obj in made:
                    obj.release()

    def release(self) -> None:
        with self.renderer.current():
            for _, vao, buffers, result in self._surfaces.values():
                for obj in [vao, *buffers, result]:
                    obj.release()
        self._surfaces = {}
