"""What a run of a :class:`~flowlight.solve.Simulation` did: :class:`RunResult`, and the
one-line summary the CLI prints.

May import: nothing of flowlight's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class RunResult:
    """What :meth:`Simulation.run_to` (or a fixed number of steps) did."""

    iterations: int
    """Iterations run in this call."""
    total_iterations: int
    """Iterations since the simulation started (or was reset)."""
    residual: float
    """The residual of the last step (DESIGN.md)."""
    estimated_error: float
    """The estimated relative max distance to the steady state (inf when unknown)."""
    contraction: float
    """The estimated contraction per iteration, rho (nan when unknown)."""
    stopped_by: str
    """``tolerance``, ``max_iterations``, ``iterations`` (a fixed count) or ``stalled``."""
    seconds: float
    """Wall time of this call."""
    cells: int
    """Cells in the grid."""
    note: str = ""
    """A warning worth showing, such as a float16 stall."""

    @property
    def seconds_per_iteration(self) -> float:
        return self.seconds / self.iterations if self.iterations else 0.0

    @property
    def cells_per_second(self) -> float:
        return self.cells * self.iterations / self.seconds if self.seconds > 0 else 0.0

    def summary(self, label: str = "", model: str = "") -> str:
        """The one-line summary the CLI prints; ``model`` (``flow`` or ``lpv``) is named
        at its end, after the throughput."""
        err = "unknown" if not math.isfinite(self.estimated_error) else f"{self.estimated_error:.2e}"
        head = f"{label}: " if label else ""
        stop = "stalled" if self.stopped_by == "stalled" else f"stopped by {self.stopped_by}"
        line = (
            f"{head}{self.iterations} iterations, residual {self.residual:.2e}, est. error {err} "
            f"({stop}), {self.seconds_per_iteration * 1e3:.3f} ms/iteration, "
            f"{self.cells_per_second / 1e6:.1f} M cells/s"
        )
        line += f", model {model}" if model else ""
        return line + (f"; {self.note}" if self.note else "")


__all__ = ["RunResult"]
