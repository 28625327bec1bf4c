"""The view's wall outlines (W): the walls' crease edges drawn as thin lines over the 3D
view, depth tested against it, so that the shape of a room shows where no light reaches
it (an unlit room is otherwise black on the black background).

This module owns :func:`crease_edges` (the edges of the walls' triangles where two faces
of different normals meet, or where a face ends: arithmetic on
:class:`~flowlight.render.surfaces.Surfaces`) and :class:`Outline`, which draws them on
the drawer's context after the 3D view (``shaders/view/outline.*``), in the view's
colour :data:`COLOUR`.
"""

from __future__ import annotations

import numpy as np

from flowlight.render.surfaces import Surfaces

COLOUR = (0.42, 0.46, 0.56, 0.55)
"""The outlines' colour (display RGB, alpha blended): the paint demo's walls' grey-blue."""


def crease_edges(walls: Surfaces) -> np.ndarray:
    """(n, 2, 3) float32: each edge of the walls' triangles (by position) that only one
    triangle has or where triangles of different normals meet: the walls' outline, the
    diagonals of their quads and the seams between coplanar faces left out."""
    tris = np.asarray(walls.triangles, np.int64)
    if not len(tris):
        return np.zeros((0, 2, 3), np.float32)
    # each vertex as one whole number (its position in 1/64 cells, within 2**18 a side)
    cells = np.round(np.asarray(walls.positions, np.float64) * 64.0).astype(np.int64) + (1 << 17)
    point = (cells[:, 0] << 38) | (cells[:, 1] << 19) | cells[:, 2]
    normal = np.round(np.asarray(walls.normals, np.float64)[tris[:, 0]] * 4.0).astype(np.int64) + 4
    code = np.tile((normal[:, 0] * 9 + normal[:, 1]) * 9 + normal[:, 2], 3)  # a triangle's normal, one number
    ends = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])  # (3m, 2) vertex indices
    keys = np.sort(point[ends], axis=1)  # an edge, its ends in one order
    _, first, inverse, count = np.unique(np.ascontiguousarray(keys).view("V16").ravel(), return_index=True, return_inverse=True,
                                         return_counts=True)
    low = np.full(len(first), code.max() + 1)
    high = np.full(len(first), -1)
    np.minimum.at(low, inverse.ravel(), code)
    np.maximum.at(high, inverse.ravel(), code)
    crease = (low != high) | (count == 1)
    return np.asarray(walls.positions, np.float32)[ends[first[crease]]]


class Outline:
    """The walls' crease edges on ``renderer``'s context, drawn with :meth:`draw`; or
    other ``edges`` ((n, 2, 3), the cascades' boxes: :mod:`flowlight.apps.view.cascades`)
    in ``colour``, depth tested or not (``depth``)."""

    def __init__(self, renderer, walls: Surfaces | None = None, *, edges=None, colour=COLOUR, depth: bool = True):
        self.renderer, self.ctx = renderer, renderer.ctx
        self.edges = crease_edges(walls) if edges is None else np.asarray(edges, np.float32).reshape(-1, 2, 3)
        self.colour, self.depth = tuple(colour), depth
        self.vao = self.buffer = None
        with renderer.current():
            self.program = renderer.program("view/outline.vert", "view/outline.frag")
            if len(self.edges):
                self.buffer = self.ctx.buffer(np.ascontiguousarray(self.edges, np.float32).tobytes())
                self.vao = self.ctx.vertex_array(self.program, [(self.buffer, "3f", "in_position")])

    def draw(self, viewport, camera, grid) -> None:
        """Draw the outlines into ``viewport`` (x, y, w, h: GL pixels) of the bound
        framebuffer, depth tested against what the 3D view drew there (``grid``: the
        scene's shape, as the camera takes it)."""
        if self.vao is None:
            return
        import moderngl

        x, y, w, h = (int(v) for v in viewport)
        if w < 1 or h < 1:
            return
        ctx = self.ctx
        self.program["u_view_projection"].write(camera.view_projection(tuple(grid), w / h).T.astype(np.float32).tobytes())
        self.program["u_colour"].value = self.colour
        ctx.viewport = ctx.scissor = (x, y, w, h)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.BLEND if self.depth else moderngl.BLEND)
        ctx.depth_func = "<="
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        try:
            self.vao.render(moderngl.LINES)
        finally:
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
            ctx.scissor = None

    def release(self) -> None:
        for obj in (self.vao, self.buffer):
            if obj is not None:
                obj.release()
        self.vao = self.buffer = None


__all__ = ["COLOUR", "Outline", "crease_edges"]
