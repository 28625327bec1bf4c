"""The 3D view's lag overlay (D): how far the light a frame shows is from the steady
state for the same lights and objects (issue 22, item 6).

A live view runs a few iterations a frame, so while the light or an object moves the
volume lags behind the fixed point it is heading for. This module measures that lag
each frame the light changed and draws it: per cell, the largest channel of
``|indirect light shown - steady state|`` (the direct light is the same in both, so
that is also the difference of what the view draws, direct plus indirect), on the
volume's sliced atlas in false colour, with a colour bar in the scene's units.

The steady state is the exact fixed point of the emission and transmittance the last
frame assembled (its objects written in, the bounce of its lights:
``DynamicSimulation.emission()`` and ``transmittance()``, read back from the device on
GL), the flow's matrix of :func:`flowlight.model.steady.flow_matrix` solved by
BiCGSTAB (:func:`bicgstab`) to a relative residual of :data:`TOLERANCE`, started from
the last solution (:class:`SteadySolver`). It is solved again only when that emission or transmittance
changed (the light or an object moved), and nothing is measured while the overlay is
off. A direct factorisation costs about a second at 24^3 and tens at 32^3, far too
much for a frame; the iterative solve costs tens of milliseconds at the view's 24^3
(docs/view.md, "The lag overlay").

This module owns :class:`SteadySolver`, :class:`Lag` and :func:`measure_lag` (window
free), :func:`lag_picture`, and :class:`LagOverlay` (the texture and the imgui window
in the 3D view's top left; :class:`flowlight.apps.view.overlays.Overlays` drives it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from flowlight.apps.view import colours as palette
from flowlight.io.images import WALL_COLOUR
from flowlight.model.atlas import atlas_columns
from flowlight.model.arrays import digest
from flowlight.model.errors import FlowlightError
from flowlight.model.steady import flow_matrix

FULL_SCALE = 0.1
"""The colour bar's top, as a fraction of the steady state's largest light (indirect,
at the open cells): a cell lagging by a tenth of the brightest light, or more, is red."""
TOLERANCE = 1e-6
"""The steady solve's relative residual: well under what the overlay tells apart (a
thousandth of its scale)."""
MAX_SOLVER_ITERATIONS = 5000
CELL_PIXELS = 4
"""Texels a cell of the lag picture (imgui samples it linearly)."""


def bicgstab(a, b: np.ndarray, x0: np.ndarray | None, tolerance: float, max_iterations: int) -> tuple[np.ndarray, int, bool]:
    """Solve ``a x = b`` by scipy's BiCGSTAB from ``x0`` (None: zeros) to a relative
    residual ``|b - a x| <= tolerance |b|``: (x, iterations, converged). BLAS runs on
    one thread meanwhile (threadpoolctl): a threaded BLAS dot spins on a loaded
    two-core machine, 0.2 CPU-s a 24^3 solve against 0.05 on one thread."""
    iterations = 0

    def counted(_x):
        nonlocal iterations
        iterations += 1

    with threadpool_limits(limits=1, user_api="blas"):
        x, info = spla.bicgstab(a, b, x0=x0, rtol=tolerance, atol=0.0, maxiter=max_iterations, callback=counted)
    return x, iterations, info == 0


class SteadySolver:
    """The steady state of a frame's emission and transmittance (the flow), kept for
    the last ones: the matrix made again when the transmittance or the config changed,
    the solve when the emission did too. ``iterations`` and ``seconds``: the last
    solve's; ``converged``: whether it reached :data:`TOLERANCE`."""

    def __init__(self):
        self._matrix_key = None
        self._matrix = None  # (A kron I_C, b): every channel in one solve
        self._solved_key = None
        self._solution = None
        self.iterations = 0
        self.seconds = 0.0
        self.converged = True

    def steady(self, scene, config) -> tuple[np.ndarray, bool]:
        """The steady state of ``scene`` (its emission and transmittance) under
        ``config``, grid + (C,) float64, and whether it was solved now (False: the
        last one, nothing having changed)."""
        matrix_key = (digest(scene.transmittance), repr(config))
        solved_key = (matrix_key, digest(scene.dense_emission()))
        if solved_key == self._solved_key:
            return self._solution, False
        start = time.perf_counter()
        if matrix_key != self._matrix_key:
            m, b = flow_matrix(scene, config)
            a = sp.identity(scene.cells, format="csr") - m
            self._matrix = (sp.kron(a, sp.identity(scene.channels, format="csr"), format="csr"), b.ravel())
            self._matrix_key = matrix_key
        a, b = self._matrix
        rhs = scene.dense_emission().astype(np.float64).ravel() + b
        shape = scene.shape + (scene.channels,)
        if not rhs.any():
            x, iterations, converged = np.zeros_like(rhs), 0, True
        else:
            start_from = self._solution.ravel() if self._solution is not None and self._solution.shape == shape else None
            x, iterations, converged = bicgstab(a, rhs, start_from, TOLERANCE, MAX_SOLVER_ITERATIONS)
        self._solution, self._solved_key = x.reshape(shape), solved_key
        self.iterations, self.converged = iterations, converged
        self.seconds = time.perf_counter() - start
        return self._solution, True


@dataclass
class Lag:
    """One frame's lag (:func:`measure_lag`)."""

    per_cell: np.ndarray
    """grid float64: the largest channel of |indirect light shown - steady state|."""
    max: float
    """The largest of :attr:`per_cell` over the open cells, in the scene's units."""
    mean: float
    """Its mean over the open cells."""
    steady_max: float
    """The steady state's largest light (indirect) at the open cells."""
    scale: float
    """The colour bar's top: :data:`FULL_SCALE` of :attr:`steady_max` (1 where that is 0)."""
    open: np.ndarray
    """grid bool: the open cells (transmittance > 0, the objects written in)."""
    solved: bool
    """Whether the steady state was solved for this frame (False: the last one held)."""
    solve_seconds: float
    solver_iterations: int
    converged: bool

    @property
    def relative(self) -> float:
        """:attr:`max` over :attr:`steady_max` (0 on a dark steady state)."""
        return self.max / self.steady_max if self.steady_max > 0 else 0.0


def measure_lag(session, solver: SteadySolver) -> Lag:
    """The lag of ``session``'s (a ViewSession) last frame: its light against the steady
    state of that frame's emission and transmittance (``solver``'s, solved again only
    where they changed). The flow's only (the view's model): a FlowlightError for
    another."""
    if session.sim.variant.directional:
        raise FlowlightError(f"lag: the overlay solves the flow's steady state; this simulation is the {session.sim.model}")
    dyn = session.dyn
    transmittance = dyn.transmittance()
    scene = dyn.base.replace(transmittance=transmittance, emission=dyn.emission())
    steady, solved = solver.steady(scene, session.sim.config)
    per_cell = np.abs(session.sim.light.astype(np.float64) - steady).max(axis=-1)
    open_cells = transmittance > 0
    top = float(steady.max(axis=-1)[open_cells].max()) if open_cells.any() else 0.0
    worst = float(per_cell[open_cells].max()) if open_cells.any() else 0.0
    mean = float(per_cell[open_cells].mean()) if open_cells.any() else 0.0
    return Lag(per_cell, worst, mean, top, FULL_SCALE * top if top > 0 else 1.0, open_cells, solved,
               solver.seconds if solved else 0.0, solver.iterations, solver.converged)


def lag_picture(lag: Lag) -> np.ndarray:
    """The lag per cell in :func:`~flowlight.apps.view.colours.false_colour` (0 blue,
    :attr:`Lag.scale` and above red), laid out as the volume's sliced atlas (slice z at
    column z mod c, row z // c, y down, as the slice view shows it), the walls in the
    wall colour: (rows * ny, c * nx, 3) 8-bit, a pixel a cell."""
    nz, ny, nx = lag.per_cell.shape
    rgb = palette.false_colour(lag.per_cell, lag.scale)
    rgb[~lag.open] = WALL_COLOUR
    columns = atlas_columns(nz)
    rows = -(-nz // columns)
    picture = np.zeros((rows * ny, columns * nx, 3))
    picture[...] = WALL_COLOUR
    for z in range(nz):
        r, c = divmod(z, columns)
        picture[r * ny : (r + 1) * ny, c * nx : (c + 1) * nx] = rgb[z]
    return np.round(picture * 255).astype(np.uint8)


def describe(lag: Lag) -> str:
    """The overlay's line: what it shows, in numbers."""
    return (f"lag max {lag.max:.3g} ({100 * lag.relative:.2f}% of the steady light's max {lag.steady_max:.3g}), "
            f"mean {lag.mean:.3g}")


STATUS_ON = ("lag overlay on (D): each cell's |light shown - steady state for these lights and objects|, "
             "its largest channel, in the scene's units (the colour bar)")
STATUS_OFF = "lag overlay off"


class LagOverlay:
    """The lag overlay in a window: measured each frame the light changed while it is
    on (:meth:`measure`), drawn as an imgui window over the 3D view's top left
    (:meth:`window`)."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.solver = SteadySolver()
        self.lag: Lag | None = None
        self.texture = None
        self.rect = None  # the picture's window pixels (x, y, w, h), top left origin, as last drawn
        self.seconds = 0.0  # the last measure's: read back, solve (when needed), picture, texture
        self.costs: list[float] = []  # each measure's seconds while on
        self.solves: list[float] = []  # each steady solve's seconds
        self._key = None

    def measure(self, session) -> None:
        """Measure the lag where the overlay is on and the light changed since the last
        measure (a frame ran, the light was reset, the kernel changed); off, forget it."""
        if not session.settings.lag:
            self.lag, self._key, self.rect = None, None, None
            return
        key = (session.dyn, session.sim.iterations, session.frames)
        if key == self._key:
            return
        start = time.perf_counter()
        self.lag = measure_lag(session, self.solver)
        picture = np.repeat(np.repeat(lag_picture(self.lag), CELL_PIXELS, axis=0), CELL_PIXELS, axis=1)
        if self.ctx is not None:
            self.texture = palette.nearest_texture(self.ctx, picture, self.texture)
        self._key = key
        self.seconds = time.perf_counter() - start
        self.costs.append(self.seconds)
        if self.lag.solved:
            self.solves.append(self.lag.solve_seconds)

    def state(self) -> dict:
        """Plain data for the window's report and state: off, or the last measure's
        figures (``ms``: its whole cost, ``solve_ms``: the steady solve's part, 0 where
        the last steady state held; ``ms_mean``, ``solve_ms_mean``: their means, the
        first measure left out: it makes the matrix) and the picture's rectangle."""
        if self.lag is None:
            return {"on": False}
        lag = self.lag
        costs, solves = self.costs[1:] or self.costs, self.solves[1:] or self.solves
        return {"on": True, "max": lag.max, "relative": lag.relative, "mean": lag.mean, "steady_max": lag.steady_max,
                "scale": lag.scale, "ms": self.seconds * 1e3, "ms_mean": float(np.mean(costs) * 1e3) if costs else 0.0,
                "solve_ms": lag.solve_seconds * 1e3, "solve_ms_mean": float(np.mean(solves) * 1e3) if solves else 0.0,
                "solves": len(self.solves), "solver_iterations": lag.solver_iterations, "converged": lag.converged,
                "measures": len(self.costs), "rect": None if self.rect is None else list(self.rect)}

    def window(self, imgui, view_rect) -> None:
        """The lag picture, its colour bar in the scene's units and its figures, in a
        window at the 3D view's top left."""
        if self.lag is None or self.texture is None:
            return
        x, y, w, h = view_rect
        tw, th = self.texture.size
        fit = min(0.35 * w / tw, 0.45 * h / th)
        size = (tw * fit, th * fit)
        flags = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
                 | imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_focus_on_appearing)
        imgui.set_next_window_pos((x + 8, y + 40))
        imgui.begin("lag (D): |shown - steady| per cell", None, flags)
        origin = imgui.get_cursor_screen_pos()
        imgui.image(imgui.ImTextureRef(self.texture.glo), size)
        self.rect = (float(origin.x), float(origin.y), float(size[0]), float(size[1]))
        palette.colour_scale(imgui, size[0] * 0.8, self.lag.scale)
        scale = self.lag.scale
        imgui.text(f"0 {'':>6} {scale / 2:.3g} {'':>6} {scale:.3g}+ (scene units)")
        imgui.text(describe(self.lag))
        if not self.lag.converged:
            imgui.text(f"the steady solve stopped at {self.lag.solver_iterations} iterations")
        imgui.end()

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
        self.texture, self.lag, self._key = None, None, None


__all__ = ["FULL_SCALE", "Lag", "bicgstab", "LagOverlay", "STATUS_OFF", "STATUS_ON", "SteadySolver", "describe", "lag_picture", "measure_lag"]
