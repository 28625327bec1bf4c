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

from flowlight.backends import Backend, backend_names, get_backend
from flowlight.backends.base import changed_fields, relative_residual
from flowlight.backends.lpv import get_lpv_backend
from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError, LightOverflowError
from flowlight.model.limits import check_fits, simulation_bytes
from flowlight.model.lpv import LpvConfig, lpv_bytes
from flowlight.model.scene import Scene
from flowlight.model.steady import check_convergent, iterations_needed, slowest_contraction
from flowlight.solve.result import RunResult

# The models a Simulation computes (DESIGN.md): the flow, and light propagation volumes.
MODELS = ("flow", "lpv")

# How many successive checks whose residual did not shrink make a stall.
_STALL_CHECKS = 3

# The scene edits kept since the last checkpoint for an overflow's replay (at most this
# many, holding at most this many bytes of scenes): past them an edit reads the light
# back for a new checkpoint, as every edit did before the edits were kept.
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
    if isinstance(value, (int, np.integer)):
        n = int(value)
    elif isinstance(value, (float, np.floating)) and math.isfinite(value) and float(value).is_integer():
        n = int(value)
    else:
        raise FlowlightError(f"{name}: {value!r} is not a whole number")
    if n < 0:
        raise FlowlightError(f"{name}: {n} is negative")
    return n


class Simulation:
    """Light flowing through one scene on one backend."""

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
        if model not in MODELS:
            raise FlowlightError(f"model: {model!r} is not one of {', '.join(MODELS)}")
        self.model = model
        if model == "lpv":
            self._init_lpv(scene, backend, kernel, precision, boundary, self_weight, options)
            return
        self.config = FlowConfig(
            dims=scene.dims,
            channels=scene.channels,
            kernel=kernel,
            boundary=boundary,
            self_weight=self_weight,
            precision=precision,
        )
        # the size first: nothing grid-sized (not even the convergence check) before it
        check_fits(
            simulation_bytes(
                scene.shape, scene.channels, self.config.kernel, self.config.compute_dtype.itemsize,
                scene.axis_transmittance is not None,
            ),
            f"a {'x'.join(map(str, scene.shape))} grid with {scene.channels} channel(s)",
        )
        check_convergent(scene, self.config)
        if isinstance(backend, str):
            cls = get_backend(backend)
        elif isinstance(backend, type) and issubclass(backend, Backend):
            cls = backend
        else:
            raise FlowlightError(f"backend: {backend!r} is not a backend name ({', '.join(backend_names())}) or a Backend class")
        self.backend = cls(scene, self.config, options)
        self.scene = scene
        self._history: list[tuple[int, float]] = []
        self._keep(0, np.zeros(scene.shape + (scene.channels,), self.config.storage_dtype))

    def _init_lpv(self, scene, backend, kernel, precision, boundary, self_weight, options):
        """The second model (DESIGN.md, "Light propagation volumes"): face neighbours,
        no centre weight; its convergence check and backends beside the flow's."""
        config = LpvConfig(dims=scene.dims, channels=scene.channels, boundary=boundary, precision=precision)
        if kernel is not None and kernel != config.kernel:
            raise FlowlightError(f"kernel: the lpv model reads the {config.kernel} face neighbours only, not {kernel}")
        if self_weight:
            raise FlowlightError("self_weight: the lpv model has no centre weight (leave it 0)")
        self.config = config
        check_convergent(scene, config.flow_config())
        check_fits(
            lpv_bytes(scene.shape, scene.channels, config.compute_dtype.itemsize, scene.axis_transmittance is not None),
            f"an lpv volume of {'x'.join(map(str, scene.shape))} cells with {scene.channels} channel(s)",
        )
        cls = get_lpv_backend(backend) if isinstance(backend, str) else backend
        self.backend = cls(scene, config, options)
        self.scene = scene
        self._history = []
        self._keep(0, np.zeros(scene.shape + (scene.channels,), config.storage_dtype))

    # ------------------------------------------------------------------ state
    @property
    def iterations(self) -> int:
        """Iterations since the start or the last reset."""
        return self.backend.iterations

    @property
    def light(self) -> np.ndarray:
        """The current light, shape ``grid + (C,)``, in the storage dtype. Never Inf or
        NaN: light that overflowed raises :class:`LightOverflowError` instead."""
        light = self.backend.read_light()
        self._verify(light)
        return light

    @property
    def coefficients(self) -> np.ndarray:
        """The lpv model's coefficients, grid + (C, d + 1) (DESIGN.md); the flow has none."""
        if self.model != "lpv":
            raise FlowlightError("coefficients: only the lpv model has them (this simulation is the flow)")
        self.light  # verified finite
        return self.backend.read_coefficients()

    def set_directional(self, directional) -> None:
        """The lpv model's directional injection D of lit wall faces (grid + (C, d); None:
        none), from :func:`flowlight.model.lpv.directional_from_faces`."""
        if self.model != "lpv":
            raise FlowlightError("directional: only the lpv model takes a directional injection")
        self._make_room()
        self.backend.set_directional(directional)
        self._edit()
        self._history.clear()

    @property
    def residual(self) -> float:
        """The residual of the last step (0 before the first)."""
        if not self.iterations:
            return 0.0
        light = self.backend.read_light()
        self._verify(light)
        return relative_residual(light, self.backend.read_previous())

    # ------------------------------------------------------------------ overflow
    def _directional(self):
        """The lpv model's directional injection on the backend now (None for the flow)."""
        return getattr(self.backend, "directional", None) if self.model == "lpv" else None

    def _state(self, light: np.ndarray) -> np.ndarray:
        """What a checkpoint holds of the state whose light is ``light``: the light for
        the flow; for the lpv model its coefficients (its light is only their mean)."""
        return self.backend.read_coefficients() if self.model == "lpv" else light

    def _put_state(self, state: np.ndarray) -> None:
        if self.model == "lpv":
            self.backend.write_coefficients(state)
        else:
            self.backend.write_light(state)

    def _keep(self, iteration: int, light: np.ndarray, state: np.ndarray | None = None) -> None:
        """A checkpoint: the state whose light is ``light`` (or ``state`` itself) at
        ``iteration``, under the scene (and the lpv's directional injection) now; the edits
        after it kept as ``_edits``, ``(iteration, scene, directional)``, the first the one
        at the checkpoint."""
        self._checkpoint = (iteration, self._state(light) if state is None else state)
        self._edits = [(iteration, self.scene, self._directional())]

    def _bad(self, light: np.ndarray) -> tuple:
        """(state, bad): the checkpoint state of the light just read and where it is not
        finite, grid + (C,) (for the lpv, any of a cell's coefficients)."""
        state = self._state(light)
        bad = ~np.isfinite(state)
        return state, bad.any(axis=-1) if self.model == "lpv" else bad

    def _make_room(self) -> None:
        """Before an edit: past ``_EDITS_KEPT`` edits or ``_EDIT_BYTES`` of them since the
        checkpoint, a new one (the light read and verified under what made it)."""
        if len(self._edits) > _EDITS_KEPT or _held_bytes(self._edits) > _EDIT_BYTES:
            self.light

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
        if self.model == "lpv" and directional is not self.backend.directional:
            self.backend.set_directional(directional)

    def _verify(self, light: np.ndarray) -> None:
        """Keep the last finite light as a checkpoint; on Inf or NaN, find the first
        iteration that made them (replayed from the checkpoint, each edit of the scene or
        the lpv's directional injection since at the iteration it came), report it, and go
        back to the iteration before, under the scene now. A resident frame
        (:class:`~flowlight.light.dynamic.DynamicSimulation` on the device) writes the
        emission on the device each frame without an edit: a replay across its frames
        runs under the last frame's emission."""
        state, bad = self._bad(light)
        if not bad.any():
            self._keep(self.iterations, light, state)
            return
        target = self.iterations
        iteration, good = self._checkpoint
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
        self._history.clear()
        names = ("z", "y", "x")[-self.scene.dims :]
        cell = ", ".join(f"{n}={i}" for n, i in zip(names, first[:-1]))
        raise LightOverflowError(
            f"light overflowed {self.config.precision} storage at iteration {at}: {count} cell(s) became {kind}, "
            f"the first at cell ({cell}) channel {first[-1]}; the simulation is kept at iteration {at - 1} "
            f"(lower the emission, or use {'float32' if self.config.precision == 'float16' else 'float64'})",
            iteration=at,
            cells=np.argwhere(bad.any(axis=-1)),
        )

    @property
    def contraction(self) -> float:
        """The estimated contraction per iteration rho, from the residual history
        (the largest of the last few estimates, to stay on the safe side), or nan."""
        rhos = []
        # From the mean residual (sum |L' - L| / sum |L'|): the max residual is a few
        # units in the last place late in a run, too coarse to show how it shrinks.
        last = [(i, mean) for i, _, mean in self._history[-4:]]
        for (i0, r0), (i1, r1) in zip(last[:-1], last[1:]):
            if r0 > 0 and r1 > 0 and i1 > i0:
                rhos.append((r1 / r0) ** (1.0 / (i1 - i0)))
            elif r1 == 0:
                rhos.append(0.0)
        return max(rhos) if rhos else float("nan")

    @property
    def estimated_error(self) -> float:
        """The estimated relative distance to the steady state, r * rho / (1 - rho)."""
        if not self._history or self._history[-1][0] != self.iterations:
            self._record()
        r = self._history[-1][1]
        if r == 0.0:
            return 0.0
        rho = self.contraction
        if not (rho < 1.0):  # nan or >= 1
            return float("inf")
        return r * rho / (1.0 - rho)

    def _record(self) -> float:
        """Measure and keep the residual (max, DESIGN.md's) and the mean residual."""
        if self.iterations:
            light = self.backend.read_light()
            self._verify(light)
            previous = self.backend.read_previous()
            r = relative_residual(light, previous)
            total = float(np.abs(light).sum(dtype=np.float64))
            mean = float(np.abs(light.astype(np.float64) - previous).sum()) / total if total > 0 else 0.0
        else:
            r = mean = 0.0
        entry = (self.iterations, r, mean)
        if self._history and self._history[-1][0] == self.iterations:
            self._history[-1] = entry
        else:
            self._history.append(entry)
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
            self._record()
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
            previous = self._history[-1][1] if self._history else None  # the max residual
            r = self._record()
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
            if self.config.precision != "float16" and len(self._history) >= 3 and self.estimated_error <= tolerance:
                stopped_by = "tolerance"
                break
        seconds = time.perf_counter() - start
        return self._result(done, stopped_by, seconds)

    def budget_warning(self, tolerance: float, max_iterations: int) -> str:
        """A warning, made before running, where ``run_to(tolerance, max_iterations)``
        cannot reach its tolerance: the slowest region's contraction (a lower bound,
        :func:`flowlight.model.steady.slowest_contraction`) needs more iterations than
        the budget. Empty where the budget may do."""
        rho = slowest_contraction(self.scene, self.config)
        need = iterations_needed(rho, float(tolerance))
        if need <= max_iterations:
            return ""
        about = f"about {need:,.0f}" if math.isfinite(need) else "more than any budget of"
        return (
            f"this run will not reach an estimated error of {float(tolerance):g} within {int(max_iterations):,} iterations: "
            f"the slowest region keeps at least {rho:.7g} of its light per iteration, so it needs {about} iterations "
            "(lower its transmittance, use boundary dark or sky, or raise the iteration budget)"
        )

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
        elif self._history and self._history[-1][1] == 0.0 and iterations:
            note = (
                f"the light reached a fixed point of {self.config.precision} arithmetic; "
                "rounding keeps it a little way (about 1e-6 relative in float32) from the exact steady state"
            )
        residual = self._history[-1][1] if self._history else 0.0
        error = self.estimated_error if self._history else float("inf")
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
        if changed_fields(self.scene, scene) & {"transmittance", "axis_transmittance"}:
            check_convergent(scene, self.config.flow_config() if self.model == "lpv" else self.config)  # emission alone never changes convergence
        self._make_room()
        self.backend.update_scene(scene)
        self.scene = scene
        self._edit()
        self._history.clear()

    def set_light(self, light) -> None:
        """Replace the light (a saved state, an initial guess); the iteration count stays."""
        try:
            light = np.asarray(light)
        except (TypeError, ValueError):
            raise FlowlightError("light: not an array (a ragged list?)") from None
        if light.dtype == bool or not (np.issubdtype(light.dtype, np.floating) or np.issubdtype(light.dtype, np.integer)):
            raise FlowlightError(f"light: dtype {light.dtype} is not a real number type")
        if not np.isfinite(light).all():
            raise FlowlightError("light: values must be finite")
        self.backend.write_light(light)
        self._keep(self.iterations, self.backend.read_light())
        self._history.clear()

    def reset(self) -> None:
        """Back to dark (all light zero), iteration count zero."""
        dark = np.zeros(self.scene.shape + (self.scene.channels,), self.config.storage_dtype)
        self.backend.write_light(dark)
        self.backend.iterations = 0
        self._keep(0, dark)
        self._history.clear()

    def release(self) -> None:
        """Free the backend's memory."""
        self.backend.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
