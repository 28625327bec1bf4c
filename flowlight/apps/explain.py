"""What the windows say when a control changes the simulation: one status line for each
change of kernel, boundary, fudge, model or mode, saying what changed and what to look
for on screen (docs/view.md, docs/paint.md "The status line"). Plain text, no window:
the view's and the paint demo's sessions set it as their status line.

The iteration counter counts the iterations of the simulation now running: a change that
makes a new simulation (a kernel, a boundary, a model) restarts it from 0, and its line
says so (:data:`RESTARTS`).
"""

from __future__ import annotations

from flowlight.backends.models import get_model

RESTARTS = "the iteration count starts again"
"""The clause a line ends with where its change made a new simulation."""

KERNEL_NOTES = {
    4: "light goes to the 4 side neighbours: a diagonal gap stops it",
    8: "light now passes diagonal gaps and spreads rounder",
    6: "light goes to the 6 face neighbours: a diagonal gap stops it",
    18: "edges too: light now passes diagonal gaps, spreads rounder",
    26: "edges and corners too: light passes every diagonal gap",
}
"""What each kernel does that the one before it did not (DESIGN.md, the kernels)."""

BOUNDARY_NOTES = {
    "dark": "light leaving the grid is lost: the edges darken",
    "clamp": "the edge cells repeat outward: the edges stay bright",
    "sky": "a blue sky outside the grid: light comes in at open edges",
}
"""What each boundary does with the grid's edges."""

MODE_NOTES = {
    "pixel": "the objects lit per pixel from the volume, as the walls are",
    "fixed-function": "eight directional lights from the volume around each object: look for flat facets (E: their error)",
}
"""What each of the view's object lighting modes (M) shows."""

MODEL_NOTES = {
    "flow": "light flows from cell to cell by the kernel's weights (K changes the kernel)",
    "lpv": "light propagation volumes: each cell's light has a direction, moves to face neighbours: sharper shadows",
}
"""What each model computes (:mod:`flowlight.backends.models`)."""

SCHEME_NOTES = {
    "carry": "the volume carried on across frames",
    "accumulate": "each frame from its own injection: a moving light leaves no trail",
}
"""What each frame scheme of the lpv does (:data:`flowlight.light.dynamic.SCHEMES`)."""


def kernel_line(kernel: int, restarted: bool = True, light: str = "") -> str:
    """The status line of a new kernel: ``kernel 8: light now passes diagonal gaps ...``;
    ``light`` says what became of the light (``"the light from dark"``)."""
    return _line(f"kernel {kernel}", KERNEL_NOTES.get(kernel, ""), light, restarted)


def boundary_line(boundary: str, restarted: bool = True, light: str = "") -> str:
    """The status line of a new boundary."""
    return _line(f"boundary {boundary}", BOUNDARY_NOTES.get(boundary, ""), light, restarted)


def model_line(model: str, restarted: bool = True, light: str = "", scheme: str = "") -> str:
    """The status line of a new model (and the lpv's frame scheme, where given)."""
    head = f"model {model}" + (f", {scheme} frames ({SCHEME_NOTES[scheme]})" if scheme and len(get_model(model).frame_schemes) > 1 else "")
    return _line(head, MODEL_NOTES.get(model, ""), light, restarted)


def mode_line(mode: str) -> str:
    """The status line of the view's object lighting mode (M)."""
    return _line(f"objects {mode}", MODE_NOTES.get(mode, ""), "", False)


def fudge_line(fudge: float, model: str = "flow") -> str:
    """The status line of a new fudge factor: what the normal rule does with it; for the
    lpv, that it takes none."""
    if get_model(model).coefficients:  # the lpv: no fudge
        return f"fudge {fudge:.2f}: no effect on the lpv (its light comes straight from its coefficients)"
    return f"fudge {fudge:.2f}: higher lights the faces turned to the light more, 0 lights every face alike"


def kernel_refused(kernel: int, model: str) -> str:
    """The status line where the model has no kernel choice (the lpv's face neighbours)."""
    return f"kernel {kernel} kept for the flow: the {model} goes to face neighbours only (P: the model)"


def _line(head: str, note: str, light: str, restarted: bool) -> str:
    parts = [part for part in (note, light, RESTARTS if restarted else "") if part]
    return f"{head}: " + "; ".join(parts) if parts else head


__all__ = ["BOUNDARY_NOTES", "KERNEL_NOTES", "MODEL_NOTES", "MODE_NOTES", "RESTARTS", "SCHEME_NOTES", "boundary_line", "fudge_line",
           "kernel_line", "kernel_refused", "mode_line", "model_line"]
