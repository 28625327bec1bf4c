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


def set_uniform(program, name: str, value) -> None:
    """``program[name] = value`` where the program has that uniform (a specialisation
    may have compiled it out)."""
    if name in program:
        program[name].value = value


def bind_volume(program, volume, fudge: float | None = None) -> None:
    """A volume texture ``(texture, grid (nx, ny, nz), columns)`` on unit 0 for a program
    that reads it with ``render/sample_volume.glsl`` (``u_volume``, ``u_grid``,
    ``u_columns``), and the normal rule's ``fudge`` where given."""
    texture, grid, columns = volume
    texture.use(0)
    program["u_volume"].value = 0
    set_uniform(program, "u_grid", tuple(grid))
    set_uniform(program, "u_columns", int(columns))
    if fudge is not None:
        set_uniform(program, "u_fudge", float(fudge))


class VolumeProbes:
    """Sampling a volume texture on a :class:`~flowlight.render.renderer.Renderer`'s
    context. The surfaces whose colours are written are uploaded once and kept (by
    identity: pass the same :class:`Surfaces` object again), :attr:`kept`; an
    object's mesh, made again at each move, is read with ``colours(..., keep=False)``."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        self._surfaces: dict[int, tuple] = {}  # id -> (surfaces, vertex array, buffers, result)

    def _transform(self, vao, target, count: int) -> None:
        import moderngl

        if count == 0:  # no surfaces (a scene without wall faces): nothing to sample
            return
        previous = self.ctx.fbo
        self.renderer.scratch.use()  # a draw needs a framebuffer bound, even with rasterisation off
        try:
            vao.transform(target, mode=moderngl.POINTS, vertices=count)
        finally:
            self.renderer.restore(previous)  # the caller's framebuffer (the window's screen) bound again

    def _upload(self, program, surfaces: Surfaces) -> tuple:
        """A vertex array of ``surfaces``' attributes that ``program`` reads, and its buffers;
        none (None, []) for surfaces without vertices: GL has no empty buffer."""
        if len(surfaces.positions) == 0:
            return None, []
        arrays = {"in_position": surfaces.positions, "in_normal": surfaces.normals,
                  "in_albedo": surfaces.albedo, "in_emission": surfaces.emission}
        names = [name for name in arrays if name in program]
        buffers = [self.ctx.buffer(np.ascontiguousarray(arrays[name], np.float32).tobytes()) for name in names]
        return self.ctx.vertex_array(program, [(b, "3f", name) for b, name in zip(buffers, names)]), buffers

    def _program(self):
        return self.renderer.program("render/sample_colour.vert", defines={"DIMS": 3}, varyings=("out_colour",))

    def write_colours(self, volume, surfaces: Surfaces, fudge: float, into=None):
        """The per-pixel colour (linear, float32 RGB) at every vertex of ``surfaces``
        into the buffer ``into`` (n * 12 bytes, e.g. the fixed-function walls'
        ``in_colour``) or into the probes' own; returns that buffer. Nothing is read
        back. ``surfaces`` is uploaded once and kept until :meth:`release`: pass only
        long-lived ones (the walls, the exposure's sample); :meth:`colours` with
        ``keep=False`` for a mesh that changes (an object that moves)."""
        with self.renderer.current():
            program = self._program()
            entry = self._surfaces.get(id(surfaces))
            if entry is None:  # the entry holds the surfaces: their id is not reused while it is kept
                vao, buffers = self._upload(program, surfaces)
                result = self.ctx.buffer(reserve=max(1, len(surfaces.positions)) * 12)
                entry = (surfaces, vao, buffers, result)
                self._surfaces[id(surfaces)] = entry
            _, vao, _, result = entry
            bind_volume(program, volume, fudge)
            target = result if into is None else into
            self._transform(vao, target, len(surfaces.positions))
            return target

    def colours(self, volume, surfaces: Surfaces, fudge: float, keep: bool = True) -> np.ndarray:
        """The per-pixel colour at every vertex of ``surfaces``, read back: (n, 3)
        float32. ``keep``: the surfaces stay uploaded (:meth:`write_colours`); else they
        are uploaded for this call alone and released."""
        if keep:
            buffer = self.write_colours(volume, surfaces, fudge)
            with self.renderer.current():
                return np.frombuffer(buffer.read(), np.float32).reshape(-1, 3)[: len(surfaces.positions)].copy()
        n = len(surfaces.positions)
        with self.renderer.current():
            program = self._program()
            vao, buffers = self._upload(program, surfaces)
            result = self.ctx.buffer(reserve=max(1, n) * 12)
            try:
                bind_volume(program, volume, fudge)
                self._transform(vao, result, n)
                return np.frombuffer(result.read(), np.float32).reshape(-1, 3)[:n].copy()
            finally:
                for obj in [vao, *buffers, result]:
                    if obj is not None:
                        obj.release()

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
                bind_volume(program, volume, fudge)
                self._transform(made[2], result, len(points))
                return np.frombuffer(result.read(), np.float32).reshape(-1, 3)[: len(points)].copy()
            finally:
                for obj in made:
                    obj.release()

    @property
    def kept(self) -> int:
        """How many surfaces are uploaded and kept."""
        return len(self._surfaces)

    def release(self) -> None:
        with self.renderer.current():
            for _, vao, buffers, result in self._surfaces.values():
                for obj in [vao, *buffers, result]:
                    if obj is not None:
                        obj.release()
        self._surfaces = {}
