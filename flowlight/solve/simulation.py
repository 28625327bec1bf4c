"""The simulation: a scene, a rule and a backend, stepped toward the steady state.

::

    sim = Simulation(scene, backend="numpy", kernel=4, boundary="dark")
    sim.step(100)
    result = sim.run_to(tolerance=1e-3, max_iterations=50_000)
    light = sim.light            # numpy, grid + (C,)

The residual and the error estimate follow DESIGN.md: the residual r of a step is
max |L' - L| / max |L'|; the contraction rho per iteration is estimated from how the
mean residual sum |L' - L| / sum |L'| shrinks between checks (the max residual is too
coarsely quantised late in a float32 run), and the estimated distance to the steady state,
relative to max |L|, is r * rho / (1 - rho). :meth:`Simulation.run_to` stops on that
estimate, never on the raw residual.
"""

from __future__ import annotations

import math
import time

import numpy as np

from flowlight.backends import Backend
from flowlight.backends.base import ResidentFrame, changed_fields, relative_residual
from flowlight.backends.models import MODELS as _VARIANTS
from flowlight.backends.models import Model, get_model
from flowlight.model.arrays import checked_array
from flowlight.model.display import ShowsItself, grid_text
from flowlight.model.errors import FlowlightError, LightOverflowError
from flowlight.model.scene import Scene
from flowlight.model.steady import check_convergent
from flowlight.model.volume import LightVolume
from flowlight.solve.convergence import ConvergenceMonitor, budget_warning
from flowlight.solve.result import RunResult

# The models a Simulation computes (DESIGN.md; each one object, flowlight.backends.models).
MODELS = tuple(_VARIANTS)

# How many successive checks whose residual did not shrink make a stall.
_STALL_CHECKS = 3

# The scene edits kept since the last checkpoint for an overflow's replay (at most this many, holding
# at most this many bytes of scenes): past them an edit reads the light back for a new checkpoint.
_EDITS_KEPT = 8
_EDIT_BYTES = 256 << 20


def _held_bytes(edits) -> int:
    """The bytes of the distinct arrays the scenes of ``edits`` hold."""
    arrays = {}
    for _, scene, directional in edits:
        for arr in (scene.transmittance, scene.emission, scene.axis_transmittance,
                    scene.emitter_cells, scene.emitter_colours, scene.albedo, directional):
            if arr is not None:
                arrays[id(arr)] = arr.nbytes
    return sum(arrays.values())


def _count(name: str, value) -> int:
    """A whole number >= 0 (an int, or a float with no fraction), else FlowlightError."""
    if isinstance(value, (bool, np.bool_)):
        raise FlowlightError(f"{name}: {value!r} is not a whole number")
    floating = isinstance(value, (float, np.floating)) and math.isfinite(value) and float(value).is_integer()
    if not (isinstance(value, (int, np.integer)) or floating):
        raise FlowlightError(f"{name}: {value!r} is not a whole number")
    n = int(value)
    if n < 0:
        raise FlowlightError(f"{name}: {n} is negative")
    return n


class Simulation(ShowsItself):
    """Light flowing through one scene on one backend; a notebook shows its light now."""

    def __init__(
        self,
        scene: Scene,
        backend: str | type[Backend] = "numpy",
        *,
        kernel: int | None = None,
        precision: str = "float32",
        boundary="dark",
        self_weight: float = 0.0,
        options=None,
        model: str = "flow",
    ):
        if not isinstance(scene, Scene):
            raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
        self.variant: Model = get_model(model)
        """The model computed, one object (:mod:`flowlight.backends.models`)."""
        self.config = self.variant.config(scene, kernel=kernel, precision=precision, boundary=boundary, self_weight=self_weight)
        self.variant.check(scene, self.config)
        cls = self.variant.engine(backend)
        self.backend = cls(scene, self.config, options)
        self.scene = scene
        self._monitor = ConvergenceMonitor(window=4)  # (iteration, max residual, mean residual)
        self._keep(0, np.zeros(scene.shape + (scene.channels,), self.config.storage_dtype))

    @property
    def model(self) -> str:
        """The model's name: ``flow`` or ``lpv``."""
        return self.variant.name

    @property
    def engine(self) -> str:
        """The backend's registry name (``numpy``, ``opencl``, ``gl``)."""
        return self.backend.name

    def finish(self) -> None:
        """Wait until every queued iteration (and a resident frame's work) has run."""
        self.backend.finish()

    # ------------------------------------------------------------------ resident frame
    def no_resident_frame(self) -> str | None:
        """Why this simulation computes a lit frame on the host, in one clause that names
        the configuration; None where its backend keeps the frame resident."""
        return self.variant.no_resident_frame(self.backend)

    def resident_frame(self, *, further_bounces: bool = False, record_faces: bool = False) -> ResidentFrame | None:
        """docs/bounce.md's frame of this simulation's scene kept on its backend
        (:meth:`flowlight.backends.base.Backend.resident_frame`), or None where it has
        none (:meth:`no_resident_frame`). While the frame lives it owns the device's
        transmittance and emission: :meth:`set_scene` refuses, and an overflow is
        replayed only where the frame wrote nothing after the checkpoint's iteration
        (what it writes is not kept: :meth:`_refuse_replay`)."""
        if self.no_resident_frame() is not None:
            return None
        return self.backend.resident_frame(self.scene, further_bounces=further_bounces, record_faces=record_faces)

    @property
    def frame_resident(self) -> bool:
        """Whether a resident frame owns the backend's transmittance and emission now."""
        return self.backend.resident is not None

    # ------------------------------------------------------------------ state
    @property
    def iterations(self) -> int:
        """Iterations since the start or the last reset."""
        return self.backend.iterations

    @property
    def light(self) -> np.ndarray:
        """The current light, shape ``grid + (C,)``, in the storage dtype: a plain read.
        Never Inf or NaN: light that overflowed raises :class:`LightOverflowError`
        (:meth:`checkpoint` finds the iteration that made it and goes back before it)."""
        if self.released:
            raise FlowlightError("light: this simulation was released (its backend's memory is freed)")
        return self._finite("light", self.backend.read_light())

    def _finite(self, what: str, values: np.ndarray) -> np.ndarray:
        """``values``, read now; a LightOverflowError where any is Inf or NaN."""
        if not np.isfinite(values).all():
            raise LightOverflowError(
                f"{what}: not finite at iteration {self.iterations} (checkpoint() finds the iteration that "
                "overflowed and keeps the simulation before it)",
                iteration=self.iterations,
            )
        return values

    def checkpoint(self) -> np.ndarray:
        """Read the light, verify it and keep it as the checkpoint an overflow is replayed
        from (:meth:`_verify`): on Inf or NaN, find the first iteration that made them,
        go back to the one before and raise :class:`LightOverflowError`. Returns the light."""
        light = self.backend.read_light()
        self._verify(light)
        return light

    @property
    def coefficients(self) -> np.ndarray:
        """The lpv model's coefficients, grid + (C, d + 1) (DESIGN.md); the flow has none."""
        return self._finite("coefficients", self.variant.read_coefficients(self.backend))

    def set_directional(self, directional) -> None:
        """The lpv model's directional injection D of lit wall faces (grid + (C, d); None:
        none), from :func:`flowlight.model.lpv.directional_from_faces`."""
        if not self.variant.directional:
            self.variant.set_directional(self.backend, directional)  # refuses
        self._make_room()
        self.variant.set_directional(self.backend, directional)
        self._edit()
        self._monitor.clear()

    @property
    def residual(self) -> float:
        """The residual of the last step (0 before the first): a plain read, as :attr:`light`."""
        if not self.iterations:
            return 0.0
        return relative_residual(self.light, self.backend.read_previous())

    # ------------------------------------------------------------------ overflow
    def _directional(self):
        """The lpv model's directional injection on the backend now (None for the flow)."""
        return self.variant.directional_now(self.backend)

    def _state(self, light: np.ndarray) -> np.ndarray:
        """What a checkpoint holds of the state whose light is ``light``: the light for
        the flow; for the lpv model its coefficients (its light is only their mean)."""
        return self.variant.read_state(self.backend, light)

    def _put_state(self, state: np.ndarray) -> None:
        self.variant.write_state(self.backend, state)

    def _keep(self, iteration: int, light: np.ndarray, state: np.ndarray | None = None) -> None:
        """A checkpoint: the state whose light is ``light`` (or ``state`` itself) at
        ``iteration``, under the scene (and the lpv's directional injection) now; the edits
        after it kept as ``_edits``, ``(iteration, scene, directional)``, the first the one
        at the checkpoint."""
        self._checkpoint = (iteration, self._state(light) if state is None else state)
        self._edits = [(iteration, self.scene, self._directional())]
        self._frame_writes = self.backend.frame_writes  # a resident frame's writes until now

    def _bad(self, light: np.ndarray) -> tuple:
        """(state, bad): the checkpoint state of the light just read and where it is not
        finite, grid + (C,) (for the lpv, any of a cell's coefficients)."""
        state = self._state(light)
        return state, self.variant.bad_cells(state)

    def _make_room(self) -> None:
        """Before an edit: past ``_EDITS_KEPT`` edits or ``_EDIT_BYTES`` of them since the
        checkpoint, a new one (the light read and verified under what made it)."""
        if len(self._edits) > _EDITS_KEPT or _held_bytes(self._edits) > _EDIT_BYTES:
            self.checkpoint()

    def _edit(self) -> None:
        """Keep the scene and directional injection just set as an edit at this iteration
        (replacing the last one when no step came between: that one made nothing)."""
        edit = (self.iterations, self.scene, self._directional())
        if self._edits[-1][0] == self.iterations:
            self._edits[-1] = edit
        else:
            self._edits.append(edit)

    def _apply(self, scene, directional) -> None:
        """Put a kept edit's scene and directional injection on the backend (a replay)."""
        if scene is not self.backend.scene:
            self.backend.update_scene(scene)
        self.variant.replay_directional(self.backend, directional)

    def _verify(self, light: np.ndarray) -> None:
        """Keep the last finite light as a checkpoint; on Inf or NaN, find the first
        iteration that made them (replayed from the checkpoint, each edit of the scene or
        the lpv's directional injection since at the iteration it came), report it, and go
        back to the iteration before, under the scene now. A resident frame
        (:meth:`resident_frame`) writes the emission on the device each frame without an
        edit: where it wrote after the checkpoint's iteration the overflow is reported
        without a replay, the simulation back at the checkpoint (:meth:`_refuse_replay`)."""
        state, bad = self._bad(light)
        if not bad.any():
            self._keep(self.iterations, light, state)
            return
        target = self.iterations
        iteration, good = self._checkpoint
        if self.backend.frame_writes != self._frame_writes and self.backend.frame_written_at != iteration:
            self._refuse_replay(iteration, target, bad)  # a frame wrote T or E after the checkpoint's iteration
        edits = list(self._edits)
        now = (self.scene, self._directional())
        backend = self.backend
        self._put_state(good)
        backend.iterations = iteration
        while backend.iterations < target:
            while edits and edits[0][0] <= backend.iterations:
                self._apply(*edits.pop(0)[1:])
            backend.step(1)
            state, bad = self._bad(backend.read_light())
            if bad.any():
                break
            good = state
        self._apply(*now)
        if not bad.any():  # the light was written from outside the iteration: no replay
            raise LightOverflowError(
                f"light became non-finite between iterations {iteration} and {target}", iteration=target
            )
        first = tuple(int(i) for i in np.argwhere(bad)[0])
        kind = "NaN" if np.isnan(state[first]).any() else "Inf"
        count = int(np.count_nonzero(bad.any(axis=-1)))
        at = backend.iterations
        self._put_state(good)
        backend.iterations = at - 1
        self._checkpoint = (at - 1, good)
        self._edits = [(at - 1, self.scene, self._directional())]
        self._monitor.clear()
        names = ("z", "y", "x")[-self.scene.dims :]
        cell = ", ".join(f"{n}={i}" for n, i in zip(names, first[:-1]))
        raise LightOverflowError(
            f"light overflowed {self.config.precision} storage at iteration {at}: {count} cell(s) became {kind}, "
            f"the first at cell ({cell}) channel {first[-1]}; the simulation is kept at iteration {at - 1} "
            f"(lower the emission{' or the sky' if self.config.sky is not None else ''}, "
            f"or use {'float32' if self.config.precision == 'float16' else 'float64'})",
            iteration=at,
            cells=np.argwhere(bad.any(axis=-1)),
        )

    def _refuse_replay(self, iteration: int, target: int, bad: np.ndarray) -> None:
        """An overflow after a resident frame wrote the transmittance or emission past the
        checkpoint's iteration: what it wrote is not kept, so no replay can find the first
        iteration under the right fields. Back to the checkpoint, and say so. (Writes at
        the checkpoint's iteration itself, the next frame's, are what the device holds
        now: a replay from there is exact.)"""
        cells = np.argwhere(bad.reshape(self.scene.shape + (-1,)).any(axis=-1))
        self._put_state(self._checkpoint[1])
        self.backend.iterations = iteration
        self._monitor.clear()
        self._keep(iteration, self.backend.read_light())
        raise LightOverflowError(
            f"light overflowed {self.config.precision} storage between iterations {iteration} and {target} under a "
            f"resident frame ({len(cells)} cell(s)); its emission, written on the device each frame, is not kept for a "
            f"replay: the simulation is kept at iteration {iteration}, its last finite light read (lower the lights)",
            iteration=target, cells=cells,
        )

    @property
    def contraction(self) -> float:
        """The estimated contraction per iteration rho, from the residual history
        (the largest of the last few estimates, to stay on the safe side), or nan. From
        the mean residual (sum |L' - L| / sum |L'|): the max residual is a few units in
        the last place late in a run, too coarse to show how it shrinks."""
        return self._monitor.contraction

    @property
    def estimated_error(self) -> float:
        """The estimated relative distance to the steady state, r * rho / (1 - rho)
        (:class:`~flowlight.solve.convergence.ConvergenceMonitor`)."""
        if self._monitor.last_step != self.iterations:
            self.measure()
        return self._monitor.estimate()

    def measure(self) -> float:
        """Measure the residual now (DESIGN.md's max residual, and the mean residual that
        gives the contraction), verify the light (:meth:`checkpoint`'s overflow rule) and
        keep both for the stop rule; returns the max residual."""
        if self.iterations:
            light = self.checkpoint()
            previous = self.backend.read_previous()
            r = relative_residual(light, previous)
            total = float(np.abs(light).sum(dtype=np.float64))
            mean = float(np.abs(light.astype(np.float64) - previous).sum()) / total if total > 0 else 0.0
        else:
            r = mean = 0.0
        self._monitor.add(self.iterations, r, mean)
        return r

    # ------------------------------------------------------------------ running
    def step(self, n: int = 1) -> "Simulation":
        """Run n iterations."""
        self.backend.step(_count("iterations", n))
        return self

    def run(self, iterations: int, progress=None) -> RunResult:
        """Run a fixed number of iterations; ``progress(done, total)`` is called now and then."""
        iterations = _count("iterations", iterations)
        start = time.perf_counter()
        chunk = self._chunk()
        done = 0
        while done < iterations:
            n = min(chunk, iterations - done)
            self.step(n)
            done += n
            self.measure()
            if progress:
                progress(done, iterations)
        seconds = time.perf_counter() - start
        return self._result(iterations, "iterations", seconds)

    def run_to(self, tolerance: float, max_iterations: int = 1_000_000, progress=None) -> RunResult:
        """Step until the estimated error to the steady state is at most ``tolerance``
        (relative, max norm), or ``max_iterations`` have run, or the light stalls
        (the working precision's rounding floor). With float16 storage the estimate
        cannot be trusted below half a unit in the last place (a stalled light looks
        converged), so a float16 run goes on until it stalls and says so."""
        try:
            tolerance = float(tolerance)
        except (TypeError, ValueError):
            raise FlowlightError(f"tolerance: {tolerance!r} is not a number") from None
        if not (tolerance > 0 and math.isfinite(tolerance)):
            raise FlowlightError(f"tolerance: {tolerance} is not a positive number")
        max_iterations = _count("max_iterations", max_iterations)
        if max_iterations < 1:
            raise FlowlightError(f"max_iterations: {max_iterations} is not positive")
        start = time.perf_counter()
        chunk = self._chunk()
        done = 0
        stopped_by = "max_iterations"
        flat = 0
        eps = float(np.finfo(self.config.storage_dtype).eps)
        while done < max_iterations:
            n = min(chunk, max_iterations - done)
            self.step(n)
            done += n
            previous = self._monitor.change if len(self._monitor) else None  # the max residual
            r = self.measure()
            if progress:
                progress(done, max_iterations)
            if r == 0.0 and self.config.precision == "float16":
                stopped_by = "stalled"
                break
            flat = flat + 1 if previous is not None and r >= previous and r < 64 * eps else 0
            if flat >= _STALL_CHECKS:
                stopped_by = "stalled"
                break
            # float16 storage: below its resolution the estimate cannot be trusted (a
            # stalled light looks converged), so such a run goes on until it stalls.
            if self.config.precision != "float16" and len(self._monitor) >= 3 and self.estimated_error <= tolerance:
                stopped_by = "tolerance"
                break
        seconds = time.perf_counter() - start
        return self._result(done, stopped_by, seconds)

    def budget_warning(self, tolerance: float, max_iterations: int) -> str:
        """A warning, made before running, where ``run_to(tolerance, max_iterations)``
        cannot reach its tolerance (:func:`~flowlight.solve.convergence.budget_warning`)."""
        return budget_warning(self.scene, self.config, tolerance, max_iterations)

    def _chunk(self) -> int:
        # Check the residual a few hundred times over an N^2-iteration run at most.
        return int(min(512, max(16, 2 * max(self.scene.shape))))

    def _result(self, iterations: int, stopped_by: str, seconds: float) -> RunResult:
        note = ""
        if stopped_by == "stalled":
            if self.config.precision == "float16":
                note = (
                    "float16 storage stalled: updates fell below half a unit in the last place, "
                    "so the light stopped short of the steady state (the error left is unknown; use float32)"
                )
            else:
                note = f"the residual reached {self.config.precision}'s rounding floor"
        elif len(self._monitor) and self._monitor.change == 0.0 and iterations:
            note = (
                f"the light reached a fixed point of {self.config.precision} arithmetic; "
                "rounding keeps it a little way (about 1e-6 relative in float32) from the exact steady state"
            )
        residual = self._monitor.change
        error = self.estimated_error if len(self._monitor) else float("inf")
        if stopped_by == "stalled":
            error = float("inf") if self.config.precision == "float16" else error
        return RunResult(
            iterations=iterations,
            total_iterations=self.iterations,
            residual=residual,
            estimated_error=error,
            contraction=self.contraction,
            stopped_by=stopped_by,
            seconds=seconds,
            cells=self.scene.cells,
            note=note,
        )

    # ------------------------------------------------------------------ edits
    def edit(self, **changes) -> None:
        """Change walls, transmittance or lights while the light keeps flowing
        (``transmittance=``, ``emission=``, ``axis_transmittance=``,
        ``emitter_cells=`` with ``emitter_colours=``). A refused edit (bad values, a
        scene that cannot converge) leaves the simulation exactly as it was."""
        grid, channels = self.scene.shape, self.scene.channels
        expected = {
            "transmittance": grid,
            "emission": grid + (channels,),
            "axis_transmittance": grid + (len(grid),),
            "albedo": grid + (channels,),
        }
        unknown = sorted(set(changes) - set(expected) - {"emitter_cells", "emitter_colours", "name"})
        if unknown:
            raise FlowlightError(
                f"edit: no field {', '.join(unknown)} (edit transmittance, emission, axis_transmittance, albedo, emitter_cells with emitter_colours, or name)"
            )
        for name, shape in expected.items():
            if changes.get(name) is not None:
                try:
                    given = np.shape(changes[name])
                except ValueError:
                    raise FlowlightError(f"{name}: not an array (a ragged list?)") from None
                if given != shape:
                    raise FlowlightError(f"{name}: shape {given} does not match the grid {grid}, expected {shape}")
        self.set_scene(self.scene.replace(**changes))

    def set_scene(self, scene: Scene) -> None:
        """Swap in an edited scene of the same grid and channels, keeping the light.

        The light stays on the backend (``Backend.update_scene`` keeps it) and is not
        read back: the edit is kept with the iteration it came at, so that an overflow
        found later is replayed from the last checkpoint under the scene of each
        iteration (:meth:`_verify`). Past ``_EDITS_KEPT`` edits or ``_EDIT_BYTES`` of
        scenes since the checkpoint, the edit reads the light first for a new one."""
        if not isinstance(scene, Scene):
            raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
        if scene.shape != self.scene.shape or scene.channels != self.scene.channels:
            raise FlowlightError(
                f"scene: an edit keeps the grid {self.scene.shape} and {self.scene.channels} channel(s), "
                f"got {scene.shape} with {scene.channels}"
            )
        if self.frame_resident:
            raise FlowlightError(
                "scene: a resident frame owns this simulation's transmittance and emission on the device; "
                "move lights and objects through it, or release it first"
            )
        if changed_fields(self.scene, scene) & {"transmittance", "axis_transmittance"}:
            check_convergent(scene, self.variant.flow_config(self.config))  # emission alone never changes convergence
        self._make_room()
        self.backend.update_scene(scene)
        self.scene = scene
        self._edit()
        self._monitor.clear()

    def set_light(self, light) -> None:
        """Replace the light (a saved state, an initial guess); the iteration count stays."""
        light = checked_array("light", light, dims=self.scene.dims)
        self.backend.write_light(light)
        self._keep(self.iterations, self.backend.read_light())
        self._monitor.clear()

    def set_coefficients(self, coefficients) -> None:
        """The lpv's coefficients (grid + (C, d + 1)), the count kept (the geometry volume's frame starts at J)."""
        self.variant.write_coefficients(self.backend, coefficients)
        self._keep(self.iterations, self.backend.read_light())
        self._monitor.clear()

    def reset(self) -> None:
        """Back to dark (all light zero), iteration count zero."""
        dark = np.zeros(self.scene.shape + (self.scene.channels,), self.config.storage_dtype)
        self.backend.write_light(dark)
        self.backend.iterations = 0
        self._keep(0, dark)
        self._monitor.clear()

    released = False  # True once release() has freed the backend, and its light with it

    def summary(self) -> str:
        """One line: the model, the engine, the grid, the rule and the iterations run."""
        state = "released" if self.released else f"{self.iterations} iterations"
        return f"Simulation({self.model} on {self.engine}, {grid_text(self.scene.shape)}, {self.variant.rule_text(self.config)}, {state})"

    def light_volume(self) -> LightVolume:
        """The light now (:attr:`light`, a plain read) with the scene and how it was made."""
        return LightVolume(self.light, self.scene, model=self.model, engine=self.engine, iterations=self.iterations)

    def picture(self):  # for a notebook (flowlight.model.display): the light now, never a step
        return self.light_volume().picture()

    def release(self) -> None:
        """Free the backend's memory."""
        self.backend.release()
        self.released = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
