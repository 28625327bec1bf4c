"""DESIGN.md's stop rule, once: :class:`ConvergenceMonitor`.

The distance to the steady state, relative to the largest light, is estimated from the
change r of the last step and the contraction rho per step as ``r * rho / (1 - rho)``;
rho is how much a measure of the change shrank between successive entries, per step (the
largest of the last few estimates, to stay on the safe side). A change of 0 is converged;
a contraction that is unknown (nan) or at least 1 gives an infinite estimate.

Its users: :meth:`flowlight.solve.Simulation.run_to` (entries every chunk of iterations,
rho from the mean residual), :func:`flowlight.solve.multigrid.multigrid_run_to` (entries
every cycle) and :func:`flowlight.render.compose.lit_volume` with further bounces
(entries every frame).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse.csgraph import connected_components

from flowlight.model.config import FlowConfig
from flowlight.model.steady import flow_matrix, iterations_needed, slowest_contraction


class ConvergenceMonitor:
    """Entries ``(step, change, rate)``: ``change`` the r of the estimate, ``rate`` the
    measure whose shrinking gives rho (the change itself unless given); rho from the last
    ``window`` entries."""

    def __init__(self, window: int):
        if window < 2:
            raise ValueError("window: at least two entries make a contraction")
        self.window = window
        self.entries: list[tuple[int, float, float]] = []

    def __len__(self) -> int:
        return len(self.entries)

    def clear(self) -> None:
        self.entries.clear()

    def add(self, step: int, change: float, rate: float | None = None) -> None:
        """Keep the change at ``step`` (replacing an entry of the same step)."""
        entry = (step, change, change if rate is None else rate)
        if self.entries and self.entries[-1][0] == step:
            self.entries[-1] = entry
        else:
            self.entries.append(entry)

    @property
    def last_step(self) -> int | None:
        return self.entries[-1][0] if self.entries else None

    @property
    def change(self) -> float:
        """The last change r (0 before the first entry)."""
        return self.entries[-1][1] if self.entries else 0.0

    @property
    def contraction(self) -> float:
        """rho per step: the largest of the last ``window - 1`` ratios, or nan."""
        rhos = []
        last = [(step, rate) for step, _, rate in self.entries[-self.window :]]
        for (i0, r0), (i1, r1) in zip(last[:-1], last[1:]):
            if r0 > 0 and r1 > 0 and i1 > i0:
                rhos.append((r1 / r0) ** (1.0 / (i1 - i0)))
            elif r1 == 0:
                rhos.append(0.0)
        return max(rhos) if rhos else math.nan

    def estimate(self) -> float:
        """``r * rho / (1 - rho)``: 0 where the last change is 0, inf where rho is not below 1."""
        r = self.change
        if r == 0.0:
            return 0.0
        rho = self.contraction
        if not (rho < 1.0):  # nan or >= 1
            return math.inf
        return r * rho / (1.0 - rho)


POWER_STEPS = 64
"""Power iterations that sharpen the up-front bound on rho (:func:`contraction_bound`)."""
POWER_ENTRIES = 4_000_000
"""The largest iteration matrix (its nonzero entries, about 12 bytes each) that
:func:`contraction_bound` builds; a larger grid keeps the row-sum bound alone."""


def contraction_bound(scene, config) -> float:
    """A lower bound on the iteration's spectral radius rho, the sharpest of three:
    :func:`flowlight.model.steady.slowest_contraction` (the smallest row sum, 1/2 in
    any room whose walls are one cell away, so it misses ordinary slow runs), and, for
    ``x`` after :data:`POWER_STEPS` power iterations of ``(M + I) / 2`` from all ones
    (the shift keeps every ``x_i`` positive and damps a checkerboard's ``-rho``), the
    Collatz-Wielandt bound ``min_i (M x)_i / x_i`` over the open cells of each connected
    region, and, where ``M = T B`` with ``B`` symmetric (T the transmittances: no axis
    transmittance, no clamped diagonal), the Rayleigh quotient
    ``x' T^-1 M x / x' T^-1 x`` of the symmetric ``T^1/2 B T^1/2``, which is similar to
    M. Each is a true lower bound for any positive ``x``; the power iterations make the
    last close (0.9960 against 0.9978 for ``room``). Grids whose matrix would pass
    :data:`POWER_ENTRIES` entries keep the first bound, and so does the LPV (its
    iteration is not the flow's M: on ``room`` it converges in 1,152 iterations where
    the flow's rho would ask 1,917)."""
    rho = slowest_contraction(scene, config)
    if not isinstance(config, FlowConfig) or scene.cells * len(config.offsets) > POWER_ENTRIES or rho == 0.0:
        return rho
    matrix, _ = flow_matrix(scene, config)
    t = scene.transmittance.ravel().astype(np.float64)
    open_cells = np.flatnonzero(t > 0)
    matrix = matrix[open_cells][:, open_cells].tocsr()
    x = np.ones(open_cells.size)
    for _ in range(POWER_STEPS):
        x = 0.5 * (matrix @ x + x)
        x /= x.max()
    mx = matrix @ x
    count, labels = connected_components(matrix, directed=True, connection="weak")
    rho = max(rho, float(np.max(ndimage.minimum(mx / x, labels, index=np.arange(count)))))
    weight = 1.0 / t[open_cells]
    b = sp.diags(weight) @ matrix
    if abs(b - b.T).max() <= 1e-12 * abs(b).max():
        rho = max(rho, float((weight * x * mx).sum() / (weight * x * x).sum()))
    return min(rho, 1.0)


def budget_warning(scene, config, tolerance: float, max_iterations: int) -> str:
    """A warning, made before running, where a run to ``tolerance`` within
    ``max_iterations`` cannot reach it: the slowest region's contraction (a lower bound,
    :func:`contraction_bound`) needs more iterations than the budget. Empty where the
    budget may do.

    From dark, the change of step k relative to the largest light is about
    ``(1 - rho) rho^k`` once the slowest mode leads (the light then is about its
    amplitude over ``1 - rho``), so the estimate ``r rho / (1 - rho)`` falls to about
    ``rho^(k+1)``: the iterations needed are those of
    :func:`~flowlight.model.steady.iterations_needed` from a change of ``1 - rho``, about
    ``log(tolerance) / log(rho)``. With rho a lower bound, that is an underestimate: the
    warning comes only where the budget is short."""
    def needed(rho: float) -> float:
        return iterations_needed(rho, float(tolerance) / (1.0 - rho)) if rho < 1.0 else math.inf

    # rho <= the largest transmittance (a row of M sums to at most its cell's): where even
    # that fits the budget, no bound is worth its power iterations
    if needed(float(scene.transmittance.max(initial=0.0))) <= max_iterations:
        return ""
    rho = contraction_bound(scene, config)
    need = needed(rho)
    if need <= max_iterations:
        return ""
    about = f"about {need:,.0f}" if math.isfinite(need) else "more than any budget of"
    return (
        f"this run will not reach an estimated error of {float(tolerance):g} within {int(max_iterations):,} iterations: "
        f"the slowest region keeps at least {rho:.7g} of its light per iteration, so it needs {about} iterations "
        "(lower its transmittance, use boundary dark or sky, or raise the iteration budget)"
    )
