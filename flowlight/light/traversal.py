"""Optical depth and the exact grid traversal: what the direct light, the bounce and the
physical reference all share.

- :func:`optical_depth`: ``-ln T`` per cell (solid cells effectively infinite);
- :func:`optical_depths`: the optical depth along segments, by an exact grid traversal
  (Amanatides and Woo): every cell a segment crosses adds ``tau * length inside it``, so
  a path passes ``T**l`` of the light for each length l it spends in a cell;
- :func:`exposed_faces`: the faces between solid cells and their open neighbours, which
  receive direct light and cast bounce (:mod:`flowlight.model.faces`'s, imported here for
  the light layer).

Layer: :mod:`flowlight.light`; imports only :mod:`flowlight.model`.
"""

from __future__ import annotations

import numpy as np

from flowlight.model.faces import Faces, exposed_faces  # noqa: F401 (re-exported: the one rule is the model layer's, which the backends share)

_BLOCKED = np.float32(1e30)  # optical depth of a solid cell


def optical_depth(transmittance: np.ndarray) -> np.ndarray:
    """-ln T per cell, float32, with solid cells effectively infinite."""
    t = transmittance.astype(np.float64)
    with np.errstate(divide="ignore"):
        tau = np.where(t > 0, -np.log(np.maximum(t, 1e-300)), _BLOCKED)
    return tau.astype(np.float32)


def clip_to_grid(p: np.ndarray, q: np.ndarray, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The part inside the grid box [0, shape] (numpy axis order) of each segment from
    ``p[i]`` to ``q[i]`` (n, d): ``(start, end, meets)``, ``meets[i]`` False where the
    segment misses the box. Measured back from the end (the target, on the grid), so a
    start far outside (1e30) costs no precision."""
    extent = np.asarray(shape, np.float64)
    d = q - p
    length = np.sqrt((d**2).sum(axis=1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        u = d / np.where(length > 0, length, 1.0)[:, None]
        # q - s u lies in [0, extent] along axis k for s between a and b
        a = np.where(u > 0, (q - extent) / u, np.where(u < 0, q / u, -np.inf))
        b = np.where(u > 0, q / u, np.where(u < 0, (q - extent) / u, np.inf))
    flat = u == 0
    a = np.where(flat & ((q < 0) | (q > extent)), np.inf, a)
    s_lo = np.maximum(a.max(axis=1), 0.0)
    s_hi = np.minimum(b.min(axis=1), length)
    meets = s_lo <= s_hi
    s_lo, s_hi = np.where(meets, s_lo, 0.0), np.where(meets, s_hi, 0.0)
    return q - s_hi[:, None] * u, q - s_lo[:, None] * u, meets


def optical_depths(tau: np.ndarray, shape: np.ndarray, p: np.ndarray, targets: np.ndarray, skip: np.ndarray | None = None, *,
                   count_start: bool = False, stats: dict | None = None) -> np.ndarray:
    """The optical depth from p to each target point, by an exact grid traversal
    (Amanatides and Woo): every cell a segment crosses adds tau * (length inside it).
    ``p`` is one point (d,) or one per target (n, d). ``skip[i]`` (a flat cell index)
    adds nothing to segment i. The cell that holds a segment's start adds nothing
    unless ``count_start``: a light source sits inside its own cell (a lamp may be set in
    a wall), while a path that starts on a cell boundary (a sun's ray where it enters
    the grid, a wall face's centre) crosses the first cell like any other. Outside the
    grid nothing absorbs: a start outside the grid box is first moved along its segment
    to where it enters the box (:func:`clip_to_grid`; a start inside is used as it is),
    so the work is the cells crossed inside, however far the light, and such a start
    has no cell of its own. ``stats`` (a dict): ``steps`` (passes of the traversal)
    and ``cells`` (cell visits) are added to it."""
    dims = len(shape)
    strides = np.array([int(np.prod(shape[k + 1 :])) for k in range(dims)])
    n = len(targets)
    p = np.broadcast_to(np.asarray(p, np.float64), targets.shape)
    targets = np.asarray(targets, np.float64)
    outside = ~((p >= 0) & (p <= np.asarray(shape))).all(axis=1)
    if outside.any():
        p, targets = p.copy(), targets.copy()
        p[outside], targets[outside], meets = clip_to_grid(p[outside], targets[outside], shape)
        p[np.flatnonzero(outside)[~meets]] = targets[np.flatnonzero(outside)[~meets]]  # no length: no depth
    d = targets - p
    length = np.sqrt((d**2).sum(axis=1))
    cell = np.floor(p).astype(np.int64)
    start_flat = np.where(outside, -1, (np.clip(cell, 0, shape - 1) * strides).sum(axis=1))
    skip = np.full(n, -1, np.int64) if skip is None else np.asarray(skip, np.int64)
    step = np.sign(d).astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(d != 0, 1.0 / np.abs(d), np.inf)
        boundary = np.where(step > 0, cell + 1.0, cell.astype(np.float64))
        t_max = np.where(d != 0, (boundary - p) / np.where(d != 0, d, 1.0), np.inf)
    depth = np.zeros(n)
    t_now = np.zeros(n)
    active = length > 0
    rows = np.arange(n)
    steps = visits = 0
    while active.any():
        idx = rows[active]
        steps, visits = steps + 1, visits + len(idx)
        t_next = np.minimum(t_max[idx].min(axis=1), 1.0)
        flat = (np.clip(cell[idx], 0, shape - 1) * strides).sum(axis=1)
        seg = (t_next - t_now[idx]) * length[idx]
        counted = flat != skip[idx]
        if not count_start:
            counted &= flat != start_flat[idx]
        depth[idx] += np.where(counted, tau[flat] * seg, 0.0)
        t_now[idx] = t_next
        done = t_next >= 1.0
        move = idx[~done]
        axis = np.argmin(t_max[move], axis=1)
        cell[move, axis] += step[move, axis]
        t_max[move, axis] += inv[move, axis]
        active[idx[done]] = False
    if stats is not None:
        stats["steps"] = stats.get("steps", 0) + steps
        stats["cells"] = stats.get("cells", 0) + visits
    return depth
