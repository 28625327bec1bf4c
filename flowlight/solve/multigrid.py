"""Faster convergence: multigrid cycles around any backend's own iteration.

The flow iteration L' = M L + E + b is the Jacobi iteration of the linear system
A L = E + b with A = I - M, and its fixed point is the steady state. Plain iteration
removes smooth errors slowly (about N^2 iterations for a region N cells across).
A multigrid cycle removes them on coarser grids:

1. smoothing: ``pre`` steps of the backend's own iteration (on the device), then the
   average of the last two iterates (Jacobi damped by 1/2: the plain 4- or 6-neighbour
   average never damps the odd/even error, and multigrid needs it damped);
2. one more step; the residual of the system at the light before it is exactly that
   step's change, ``r = L_k - L_{k-1}`` (two buffers the backend already holds);
3. a correction ``e = P A_c^-1 R r`` from the coarse grids: Galerkin operators
   ``A_c = R A P`` over factor-2 coarsenings, linear interpolation ``P`` (cell-centred,
   clamped at the edges), ``R = P^T``, weighted-Jacobi smoothing on each coarse level and
   an exact sparse solve on the coarsest, in float64 on the host;
4. ``L_{k-1} + e`` written back, then ``post`` smoothing steps as in 1.

The result is still the contract's fixed point: the cycles only choose a better
starting light for the same iteration, which the final steps run to the tolerance.
The stop is the same estimate as plain iteration's, taken between cycles: with d the
relative max change of the light over a cycle and q the cycle's contraction (from
successive d), the error is about d * q / (1 - q).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flowlight.model.errors import FlowlightError
from flowlight.model.steady import flow_matrix
from flowlight.solve.convergence import ConvergenceMonitor


def _interpolation_1d(n_fine: int) -> sp.csr_matrix:
    """Cell-centred linear interpolation from ceil(n/2) coarse cells to n fine cells."""
    n_coarse = (n_fine + 1) // 2
    i = np.arange(n_fine)
    x = (i + 0.5) / 2.0 - 0.5  # fine centres in coarse index coordinates
    j0 = np.floor(x).astype(np.int64)
    w = x - j0
    lo = np.clip(j0, 0, n_coarse - 1)
    hi = np.clip(j0 + 1, 0, n_coarse - 1)
    rows = np.concatenate([i, i])
    cols = np.concatenate([lo, hi])
    vals = np.concatenate([1.0 - w, w])
    return sp.coo_matrix((vals, (rows, cols)), shape=(n_fine, n_coarse)).tocsr()


def _interpolation(shape) -> tuple[sp.csr_matrix, tuple[int, ...]]:
    p = None
    for n in shape:
        p1 = _interpolation_1d(n) if n > 1 else sp.identity(1, format="csr")
        p = p1 if p is None else sp.kron(p, p1, format="csr")
    return p, tuple((n + 1) // 2 if n > 1 else 1 for n in shape)


@dataclass
class Level:
    a: sp.csr_matrix
    inverse_diagonal: np.ndarray
    p: sp.csr_matrix | None = None  # to this level from the next coarser one
    lu: object | None = None


class CoarseCorrection:
    """The coarse-grid part of the cycle for one scene and rule (host, float64)."""

    def __init__(self, scene, config, coarsest: int = 16, smoothing: int = 2, omega: float = 0.7):
        a = (sp.identity(scene.cells, format="csr") - flow_matrix(scene, config)[0]).tocsr()
        self.smoothing = smoothing
        self.omega = omega
        self.levels: list[Level] = []
        shape = scene.shape
        p, shape = _interpolation(shape)
        self.p0 = p  # from the first coarse level to the fine grid
        a = (p.T @ a @ p).tocsr()
        while True:
            level = Level(a=a, inverse_diagonal=1.0 / a.diagonal())
            self.levels.append(level)
            if max(shape) <= coarsest:
                level.lu = spla.splu(a.tocsc())
                break
            p, shape = _interpolation(shape)
            level.p = p
            a = (p.T @ a @ p).tocsr()

    def _vcycle(self, k: int, r: np.ndarray) -> np.ndarray:
        level = self.levels[k]
        if level.lu is not None:
            return level.lu.solve(r)
        e = np.zeros_like(r)
        d = level.inverse_diagonal[:, None]
        for _ in range(self.smoothing):
            e += self.omega * d * (r - level.a @ e)
        e += level.p @ self._vcycle(k + 1, level.p.T @ (r - level.a @ e))
        for _ in range(self.smoothing):
            e += self.omega * d * (r - level.a @ e)
        return e

    def correction(self, residual: np.ndarray) -> np.ndarray:
        """``P A_c^-1 R r`` (approximately, by one V-cycle), for ``r`` of shape (cells, C)."""
        return self.p0 @ self._vcycle(0, self.p0.T @ residual)


@dataclass
class CycleResult:
    """What :func:`multigrid_run_to` did."""

    cycles: int
    iterations: int
    estimated_error: float
    stopped_by: str
    seconds: float
    setup_seconds: float


def _damped_smoothing(backend, steps: int) -> None:
    """``steps`` of the backend's iteration, then the average of its last two iterates:
    Jacobi damped by 1/2, which also removes the odd/even (checkerboard) error that the
    plain average of 4 or 6 neighbours never damps."""
    backend.step(max(1, steps))
    backend.write_light((backend.read_light().astype(np.float64) + backend.read_previous()) / 2.0)


def multigrid_run_to(sim, tolerance: float, max_cycles: int = 200, pre: int = 2, post: int = 2, coarsest: int = 16) -> CycleResult:
    """Run ``sim`` (a :class:`flowlight.Simulation`, any backend) to ``tolerance`` with
    multigrid cycles around its own iteration (see the module docstring)."""
    if not tolerance > 0:
        raise FlowlightError(f"tolerance: {tolerance} is not positive")
    start = time.perf_counter()
    coarse = CoarseCorrection(sim.scene, sim.config, coarsest=coarsest)
    setup = time.perf_counter() - start
    backend = sim.backend
    shape = sim.scene.shape + (sim.scene.channels,)
    floor = 64 * float(np.finfo(sim.config.storage_dtype).eps)  # changes below this are rounding
    monitor = ConvergenceMonitor(window=4)  # one entry a cycle: the change it made
    previous = backend.read_light().astype(np.float64)
    stopped_by = "max_cycles"
    iterations = 0
    error = float("inf")
    for cycle in range(1, max_cycles + 1):
        _damped_smoothing(backend, pre)
        backend.step(1)
        iterations += max(1, pre) + 1
        light = backend.read_light().astype(np.float64)
        before = backend.read_previous().astype(np.float64)
        residual = (light - before).reshape(-1, shape[-1])
        corrected = before + coarse.correction(residual).reshape(shape)
        np.maximum(corrected, 0.0, out=corrected)  # light is never negative
        backend.write_light(corrected)
        _damped_smoothing(backend, post)
        iterations += max(1, post)
        now = backend.read_light().astype(np.float64)
        top = np.abs(now).max()
        monitor.add(cycle, float(np.abs(now - previous).max() / top) if top > 0 else 0.0)
        previous = now
        if monitor.change <= floor:
            stopped_by, error = "tolerance", monitor.change
            break
        if len(monitor) >= 4:
            # the largest of the last three cycle contractions, to stay on the safe side
            error = monitor.estimate()
            if error <= tolerance:
                stopped_by = "tolerance"
                break
    sim.set_light(backend.read_light())  # the light was written from outside the iteration
    return CycleResult(cycle, iterations, error, stopped_by, time.perf_counter() - start, setup)
