"""The walls the view draws per pixel: the scene's cell faces merged into larger
rectangles (issue 24, item 2).

:func:`~flowlight.render.surfaces.wall_surfaces` gives one quad per cell face (48 980
triangles for the Cornell box at 64^3), which the vertex colours need (V: a colour at
every cell corner, Gouraud between). Per pixel nothing varies across a face but the
surface point, which is interpolated linearly either way, so the same faces drawn as a
few large rectangles are the same picture within float32 rounding; llvmpipe shades the
pixels of small triangles in partly covered blocks, so the larger ones cost it far
less (docs/view.md, "Speed without a GPU").

This module owns :func:`merged_walls`: the faces of one plane, side, albedo and
emission covered greedily by rectangles, and each rectangle's boundary split at every
corner of another rectangle that lies on it (no T-junction: neighbouring rectangles
share their edges vertex for vertex, so no pixel falls between them);
:func:`scene_walls`, a scene's walls both ways, made once for its cells; and
:func:`exposure_sample`, the wall vertices the auto exposure looks at.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene
from flowlight.render.meshes import rectangles
from flowlight.render.surfaces import Surfaces, wall_surfaces

EXPOSURE_SAMPLE = 4
"""Auto exposure looks at every this many wall vertices (the lamps left out), or fewer
(:data:`EXPOSURE_VERTICES`)."""
EXPOSURE_VERTICES = 4096
"""At most this many wall vertices for the auto exposure: on a large grid a coarser
stride than :data:`EXPOSURE_SAMPLE` (the Cornell box at 64^3: every 24th of its 97 960,
4 082, within a few hundredths of a stop of every fourth's exposure), so that the host's
share of a frame's read-out does not grow with the walls' area; at 24^3 every fourth
(3 102)."""


def _unit_quads(walls: Surfaces):
    """Each quad of ``walls`` as (axis, side, low corner (q, 3) ints); refused unless
    every quad is one cell face (whole-number corners, a unit square, its normal one
    axis)."""
    positions = np.asarray(walls.positions, np.float64)
    quads = len(positions) // 4
    if len(positions) != 4 * quads or len(walls.triangles) != 2 * quads:
        raise FlowlightError("merged walls: the walls are not quads of four vertices and two triangles each")
    corners = positions.reshape(quads, 4, 3)
    normals = np.asarray(walls.normals, np.float64).reshape(quads, 4, 3)[:, 0]
    axis = np.argmax(np.abs(normals), axis=1)
    low = corners.min(axis=1)
    expected = np.ones((quads, 3))
    expected[np.arange(quads), axis] = 0.0
    if not (np.array_equal(corners.max(axis=1) - low, expected) and np.array_equal(low, np.round(low))
            and np.array_equal(np.abs(normals), 1.0 - expected)):
        raise FlowlightError("merged walls: a quad is not one cell face (whole-number corners, one cell a side, normal to an axis)")
    side = np.sign(normals[np.arange(quads), axis]).astype(np.int64)
    return axis, side, low.astype(np.int64)


def _others(a: int) -> tuple[int, int]:
    """The two axes other than ``a``, in order."""
    u, v = [k for k in range(3) if k != a]
    return u, v


def _covered(axis, side, low, keys) -> tuple[list, np.ndarray] | None:
    """The rectangles covering the faces, one group of equal ``keys`` (plane, side,
    albedo, emission) at a time: (axis, side, group, corner (3 ints), (h, w) along the
    two other axes) each; and each group's first face. None where most faces are alone
    in their group (every face its own albedo): merging would buy little."""
    groups, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    if len(groups) > len(keys) // 2:
        return None
    order = np.argsort(inverse.ravel(), kind="stable")
    starts = np.searchsorted(inverse.ravel()[order], np.arange(len(groups)))
    rects = []
    for g, members in enumerate(np.split(low[order], starts[1:])):
        a, s = int(axis[first[g]]), int(side[first[g]])
        if len(members) == 1:  # a face of its own
            rects.append((a, s, g, tuple(int(c) for c in members[0]), (1, 1)))
            continue
        u, v = _others(a)
        origin = members.min(axis=0)
        shape = members.max(axis=0) - origin + 1
        mask = np.zeros((shape[u], shape[v]), bool)
        mask[members[:, u] - origin[u], members[:, v] - origin[v]] = True
        for r, c, h, w in rectangles(mask):
            corner = [int(x) for x in origin]
            corner[u] += r
            corner[v] += c
            rects.append((a, s, g, tuple(corner), (h, w)))
    return rects, first


def _flipped(a: int, s: int) -> bool:
    """Whether the corners (0, 0), (h, 0), (h, w), (0, w) along the two axes other than
    ``a`` run clockwise seen from the open side (normal ``s`` along ``a``)."""
    u, v = _others(a)
    e_u, e_v, normal = np.zeros(3), np.zeros(3), np.zeros(3)
    e_u[u], e_v[v], normal[a] = 1.0, 1.0, s
    return float(np.dot(np.cross(e_u, e_u + e_v), normal)) < 0


def _ring(a: int, s: int, corner: tuple, extent, flip: bool) -> list:
    """A rectangle's four corners (tuples of ints), counter-clockwise seen from the open
    side (normal ``s`` along axis ``a``; ``flip``: :func:`_flipped`)."""
    (u, v), (h, w) = _others(a), extent
    ring = []
    for du, dv in ((0, 0), (h, 0), (h, w), (0, w)):
        p = list(corner)
        p[u] += du
        p[v] += dv
        ring.append(tuple(p))
    return [ring[0], ring[3], ring[2], ring[1]] if flip else ring


def _line(p: tuple, along: int) -> tuple:
    """The key of the line through ``p`` along axis ``along``: the axis and ``p``'s two other coordinates."""
    return (along, *(c for k, c in enumerate(p) if k != along))


def _boundary(ring: list, lines: dict) -> list:
    """``ring``'s corners with every point of ``lines`` (:func:`_line` -> the sorted
    coordinates along it of the rectangles' corners on it) that lies inside one of its
    edges, in order around it."""
    boundary = []
    for p, q in zip(ring, ring[1:] + ring[:1]):
        boundary.append(p)
        along = next(k for k in range(3) if p[k] != q[k])
        lo, hi = sorted((p[along], q[along]))
        if hi - lo < 2:  # no whole number inside
            continue
        on = lines[_line(p, along)]
        inside = on[(on > lo) & (on < hi)]
        for t in (inside if q[along] > p[along] else inside[::-1]):
            point = list(p)
            point[along] = int(t)
            boundary.append(tuple(point))
    return boundary


def merged_walls(walls: Surfaces) -> Surfaces:
    """``walls`` (one quad per cell face, as :func:`~flowlight.render.surfaces.wall_surfaces`
    makes them) with the faces of one plane, side, albedo and emission merged into
    rectangles, watertight (see the module): the same surface, far fewer triangles,
    each wound counter-clockwise seen from the open side as the faces were. A rectangle
    that shares no edge with a smaller neighbour is two triangles; one whose edges hold
    other rectangles' corners is a fan around its centre through all of them. Where
    most faces have no neighbour of their plane, albedo and emission, or the merged
    surface would have as many triangles as ``walls`` or more, ``walls`` as they are."""
    if len(walls.positions) == 0:
        return walls
    axis, side, low = _unit_quads(walls)
    quads = len(axis)
    albedo = np.asarray(walls.albedo, np.float32)[::4]
    emission = np.asarray(walls.emission, np.float32)[::4]
    plane = low[np.arange(quads), axis]
    keys = np.concatenate([axis[:, None], side[:, None], plane[:, None], albedo.view(np.int32), emission.view(np.int32)], axis=1)
    covered = _covered(axis, side, low, keys)
    if covered is None:
        return walls
    rects, first = covered
    flips = {(a, s): _flipped(a, s) for a in range(3) for s in (-1, 1)}
    rings = [_ring(a, s, corner, extent, flips[(a, s)]) for a, s, _, corner, extent in rects]
    lines = defaultdict(set)  # every rectangle's corners, by the line through them along each axis
    for ring in rings:
        for p in ring:
            for along in range(3):
                lines[_line(p, along)].add(p[along])
    lines = {key: np.array(sorted(values)) for key, values in lines.items()}
    positions, normals, albedos, emissions, triangles = [], [], [], [], []
    for (a, s, g, _, _), ring in zip(rects, rings):
        boundary = _boundary(ring, lines)
        base, k = len(positions), len(boundary)
        if k == 4:
            points = boundary
            triangles += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        else:
            points = [*boundary, tuple(float(np.mean([p[i] for p in ring])) for i in range(3))]
            triangles += [(base + k, base + i, base + (i + 1) % k) for i in range(k)]
        normal = [0.0, 0.0, 0.0]
        normal[a] = float(s)
        positions += points
        normals += [normal] * len(points)
        albedos += [first[g]] * len(points)
        emissions += [first[g]] * len(points)
    if len(triangles) >= len(walls.triangles):
        return walls  # the fans around small neighbours outnumber what the merge saved
    return Surfaces(np.array(positions, np.float32), np.array(normals, np.float32), np.array(triangles, np.int32).reshape(-1, 3),
                    albedo[albedos], emission[emissions])


_WALLS: dict = {}
"""The walls of the scenes last opened (:func:`scene_walls`), by their cells' content."""
WALLS_KEPT = 2
"""How many scenes' walls :func:`scene_walls` keeps."""


def scene_walls(scene: Scene) -> tuple[Surfaces, Surfaces]:
    """``scene``'s walls: one quad per cell face (:func:`~flowlight.render.surfaces.wall_surfaces`:
    the vertex colours, the exposure's sample, the outlines) and the same merged into
    larger faces (:func:`merged_walls`: drawn per pixel);
    made once for the scene's cells (its transmittance, albedo and emission) and kept,
    read-only: ``--backend auto``'s trial opens a session per engine on the same scene
    before the window's own (:mod:`flowlight.apps.view.engines`), and the faces take
    seconds to make at 64^3."""
    digest = hashlib.sha1()
    for part in (scene.transmittance, scene.albedo, scene.dense_emission()):
        values = np.ascontiguousarray(np.zeros(0) if part is None else part)
        digest.update(f"{values.shape}{values.dtype}".encode("ascii"))
        digest.update(values.tobytes())
    key = digest.hexdigest()
    if key not in _WALLS:
        walls = wall_surfaces(scene)
        made = (walls, merged_walls(walls))
        for surfaces in made:
            for values in vars(surfaces).values():
                values.setflags(write=False)
        while len(_WALLS) >= WALLS_KEPT:
            _WALLS.pop(next(iter(_WALLS)))
        _WALLS[key] = made
    return _WALLS[key]


def exposure_stride(vertices: int) -> int:
    """The stride through ``vertices`` wall vertices (lamps left out) that the auto
    exposure samples: :data:`EXPOSURE_SAMPLE`, or the smallest that keeps to
    :data:`EXPOSURE_VERTICES`."""
    return max(EXPOSURE_SAMPLE, -(-int(vertices) // EXPOSURE_VERTICES))


def exposure_sample(walls: Surfaces) -> Surfaces:
    """Every :func:`exposure_stride`-th wall vertex that is not a lamp's: what the auto
    exposure looks at, the same in both modes (as ``flowlight render``'s, thinned)."""
    open_walls = np.flatnonzero(~walls.emission.any(axis=1))
    keep = open_walls[::exposure_stride(len(open_walls))]
    return Surfaces(walls.positions[keep], walls.normals[keep], np.zeros((0, 3), np.int32), walls.albedo[keep], walls.emission[keep])


__all__ = ["EXPOSURE_SAMPLE", "EXPOSURE_VERTICES", "exposure_sample", "exposure_stride", "merged_walls", "scene_walls"]
