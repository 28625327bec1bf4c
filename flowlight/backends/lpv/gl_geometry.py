"""The lpv's geometry volume built on the GL device, :class:`GLGeometry`: DESIGN.md's
"Occlusion, the geometry volume" steps 1 to 3 (the host's
:mod:`flowlight.model.geometry`, bit for bit) as three passes of
``shaders/lpv/geometry.frag`` from a transmittance texture on the lpv's atlas:

1. the face differences ``Delta`` onto a texture of the corner grid (n + 1 per axis, on
   its own sliced atlas), one component per world axis;
2. the potential ``(G0, Gx, Gy[, Gz])`` at every corner, onto a second such texture;
3. ``Phi`` of every face of every cell onto the lpv's geometry textures (the layout
   :class:`~flowlight.backends.lpv.gl.GLLpvBackend` reads: faces 0..3 in the first,
   faces 4, 5 in the second's r, g in 3D).

The resident frame runs it when the objects move (the device's T changed), so the host
never sees T. The two corner textures are the memory it adds (8 floats a corner).
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.gl.context import program
from flowlight.model.atlas import atlas_shape
from flowlight.model.errors import ResourceLimitError
from flowlight.model.geometry import weights

import moderngl


class GLGeometry:
    """Phi from T on one context, for a grid of ``shape`` on the lpv's atlas of ``cols``
    tile columns, into the textures ``targets``."""

    def __init__(self, ctx, shape: tuple[int, ...], cols: int, targets: list):
        self.ctx = ctx
        dims = len(shape)
        corners = tuple(n + 1 for n in shape)
        if dims == 3:
            height, width, corner_cols = atlas_shape(corners)
        else:
            (height, width), corner_cols = corners, 1
        if max(width, height) > ctx.info["GL_MAX_TEXTURE_SIZE"]:
            raise ResourceLimitError(f"scene: the geometry volume's {width}x{height} corner texture is beyond this GL's limit")
        self._size = (width, height)
        self._target_size = targets[0].size
        self._made: list = []
        self._faces, self._corners = (self._keep(ctx.texture(self._size, 4, dtype="f4")) for _ in range(2))
        for texture in (self._faces, self._corners):
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._fbos = [self._keep(ctx.framebuffer(color_attachments=[self._faces])),
                      self._keep(ctx.framebuffer(color_attachments=[self._corners])),
                      self._keep(ctx.framebuffer(color_attachments=list(targets)))]
        quad = self._keep(ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32).tobytes()))
        self._programs = [program(ctx, "lpv/cover.vert", "lpv/geometry.frag",
                                  {"DIMS": dims, "COLS": cols, "CCOLS": corner_cols, "PASS": p}) for p in (1, 2, 3)]
        self._vaos = [self._keep(ctx.vertex_array(prog, [(quad, "2f", "in_position")])) for prog in self._programs]
        nx, ny, nz = (tuple(reversed(shape)) + (1,))[:3]
        self._grid = (nx, ny, nz)
        self._cgrid = (nx + 1, ny + 1, nz + 1 if dims == 3 else 1)
        g0, g1 = weights(dims, np.float32)
        self._uniforms = {"g0": float(g0), "g1": float(g1), "inv": float(np.float32(1.0 / 2 ** (dims - 1)))}

    def _keep(self, obj):
        self._made.append(obj)
        return obj

    def build(self, transmittance) -> None:
        """Queue the three passes: Phi of the T in ``transmittance`` (its .x, on the lpv's
        atlas) into the targets. The program is shared on the context: its uniforms are
        set on every run."""
        inputs = [("transmittance", transmittance), ("faces", self._faces), ("corners", self._corners)]
        for prog, vao, fbo, (name, texture) in zip(self._programs, self._vaos, self._fbos, inputs):
            for uniform, value in dict(self._uniforms, grid=self._grid, cgrid=self._cgrid).items():
                if uniform in prog:
                    prog[uniform].value = value
            prog[name].value = 0
            texture.use(0)
            fbo.use()
            self.ctx.viewport = (0, 0) + (self._target_size if fbo is self._fbos[2] else self._size)
            vao.render(moderngl.TRIANGLE_STRIP)

    def release(self) -> None:
        for obj in reversed(self._made):
            obj.release()
        self._made = []
