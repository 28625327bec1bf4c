"""The motion section's sweep (issue 22, items 1 and 5): every scripted motion run on
every engine and both models, at a range of iterations a frame, kernels and starts,
with the lag error, the model error in motion and the milliseconds a frame of each
run in one run; the speed v; and the frame's time at a large grid for the 60 fps
answer. The driver is :mod:`flowlight.study.motion`; the Markdown and charts are
:mod:`flowlight.study.motion_report`'s, from these figures alone.

A row (:meth:`Sweep.run`) is one run: ``motion`` (a key of
:data:`~flowlight.study.motion.SCRIPTS`), ``scene``, ``model``, ``engine``, ``kernel``
(None: the model's default), ``start`` (:data:`STARTS`), ``iterations`` a frame, then
:func:`~flowlight.study.motion.summary`'s figures.
"""

from __future__ import annotations

from flowlight.backends import get_backend
from flowlight.model.config import KERNELS
from flowlight.model.errors import BackendUnavailableError
from flowlight.solve.simulation import Simulation
from flowlight.study.motion import ITERATIONS, SCRIPTS, SPEEDS, Motion, PhysicalReferences, SteadyStates, frame_ms, run_frames, summary
from flowlight.study.scenes import Profile

ENGINES = ("numpy", "opencl", "gl")
MODELS = ("flow", "lpv")
BUDGET_MS = 1e3 / 60
"""A frame's budget at 60 fps, milliseconds."""
STARTS = {"warm": (True, "carry"), "dark": (False, "carry"), "accumulate": (True, "accumulate")}
"""A run's start -> (warm, the frame's scheme): ``warm``, the volume carried across
frames; ``dark``, each frame from no light (the flow); ``accumulate``, the lpv's frame
from its own injection, N propagation steps summed (the paper's operating point,
``DynamicSimulation(scheme="accumulate")``)."""
FEW = (1, 4, 32)
"""Iterations a frame of the sphere and the switched light (the quick profile: 4)."""


def engines_here(model: str) -> dict:
    """engine -> None where it may run here, else why not."""
    out = {}
    for engine in ENGINES:
        try:
            get_backend(engine, model)
            out[engine] = None
        except BackendUnavailableError as exc:
            out[engine] = str(exc)
    return out


class Sweep:
    """The runs of one measurement: the steady states every run shares, the engines that
    could not run here (engine -> why), each engine's ``describe()``, and the rows."""

    def __init__(self):
        self.steady = SteadyStates()
        self.not_run: dict = {}
        self.devices: dict = {}
        self.rows: list = []
        self.engines = {model: [e for e, why in engines_here(model).items() if not self._refused(e, why)] for model in MODELS}

    def _refused(self, engine: str, why) -> bool:
        if why:
            self.not_run.setdefault(engine, why)
        return bool(why)

    def simulation(self, scene, engine: str, model: str, kernel):
        """A simulation, or None (the reason kept in ``not_run``)."""
        try:
            sim = Simulation(scene, backend=engine, kernel=kernel, model=model)
        except BackendUnavailableError as exc:
            self.not_run.setdefault(engine, str(exc))
            return None
        self.devices.setdefault(engine, sim.backend.describe())
        return sim

    def run(self, motion: Motion, key: str, engine: str, model: str, kernel, iterations: int, start: str,
            physical: PhysicalReferences | None = None, trace: bool = False, keep: bool = True) -> dict | None:
        """One run through ``motion`` (its script ``key``) as a row, kept in ``rows``
        with ``keep``; ``trace``: the row keeps each frame's lag (max) as ``frames_max``."""
        sim = self.simulation(motion.scene, engine, model, kernel)
        if sim is None:
            return None
        try:
            warm, scheme = STARTS[start]
            frames = run_frames(sim, motion, iterations, warm=warm, scheme=scheme, steady=self.steady, physical=physical)
        except BackendUnavailableError as exc:
            self.not_run.setdefault(engine, str(exc))
            return None
        finally:
            sim.release()
        row = dict(motion=key, scene=motion.describe(), model=model, engine=engine, kernel=kernel,
                   start=start, iterations=iterations, **summary(frames))
        if trace:
            row["frames_max"] = frames["max"]
        if keep:
            self.rows.append(row)
        return row

    def sweep(self, motion: Motion, key: str, *, kernels, iterations, dark_kernels=(), physical=None, trace=(), engines=ENGINES,
              lpv_iterations=None) -> None:
        """``motion`` on each of ``engines`` (those that run here) for both models: the
        flow at ``kernels``, warm, and from dark at ``dark_kernels`` (numpy only: the
        engines agree on the lag, and a frame from dark costs what a warm one does); the lpv carried
        (warm) and accumulated from each frame's injection; every count of ``iterations`` a
        frame (the lpv's: ``lpv_iterations``, default the same). ``trace``: the
        iterations a frame whose numpy rows keep each frame's lag."""
        for model in MODELS:
            counts = iterations if model == MODELS[0] or lpv_iterations is None else lpv_iterations
            for engine in (e for e in self.engines[model] if e in engines):
                for kernel, start in _plan(model, kernels, dark_kernels if engine == ENGINES[0] else ()):
                    for k in counts:
                        if self.run(motion, key, engine, model, kernel, k, start, physical, trace=engine == "numpy" and k in trace) is None:
                            break


def _plan(model: str, kernels, dark_kernels=()) -> list:
    """(kernel, start) of a model's runs: the flow warm at ``kernels`` and from dark at
    ``dark_kernels``; the lpv carried and accumulated."""
    if model == MODELS[0]:
        return [(k, "warm") for k in kernels] + [(k, "dark") for k in dark_kernels]
    return [(None, "warm"), (None, "accumulate")]


def physical_frames(profile: Profile, frames: int, dims: int) -> PhysicalReferences:
    """The frames measured against the physical reference (seconds each), spread over the
    second half: ``profile.motion_physical`` of them in 3D (none for 0), twice as many in
    2D (at least one, the last)."""
    half = list(range(frames // 2, frames))
    count = profile.motion_physical if dims == 3 else max(1, 2 * profile.motion_physical)
    if count <= 0:
        return PhysicalReferences(())
    step = max(1, len(half) // count)
    return PhysicalReferences(half[::-1][::step][:count])


def measure_large(profile: Profile, sweep: Sweep, iterations=ITERATIONS) -> dict:
    """The milliseconds a frame of the moving light in the Cornell box at
    ``profile.motion_large``^3 (a few frames, no error: its steady state and reference
    cost too much to solve): each engine, model, kernel (6 and 26) and start, at each of
    ``iterations`` a frame while the frame fits the 60 fps budget (one more iteration
    only costs more)."""
    n = profile.motion_large
    motion = SCRIPTS["cornell"](n, 3, 1.0)
    rows = []
    for model in MODELS:
        for engine in sweep.engines[model]:
            for kernel, start in _plan(model, (6, 26)):
                for k in iterations:
                    sim = sweep.simulation(motion.scene, engine, model, kernel)
                    if sim is None:
                        break
                    try:
                        warm, scheme = STARTS[start]
                        ms, path = frame_ms(sim, motion, k, warm=warm, scheme=scheme)
                    finally:
                        sim.release()
                    rows.append(dict(engine=engine, model=model, kernel=kernel, start=start, iterations=k, ms=ms, path=path))
                    if ms > BUDGET_MS:
                        break
    return dict(grid=n, scene=motion.describe(), rows=rows)


def measure_motion(profile: Profile) -> dict:
    """The section's figures (plain data). ``runs``: every row (:class:`Sweep`): the
    moving light through the Cornell box and through the two rooms at v = 1 (every
    engine, model, kernel and iterations a frame; warm and dark), the sphere and the
    switched light (a few iterations a frame); ``speed``: the lag against v (numpy,
    kernel 6, warm, 4 iterations a frame); ``large``: :func:`measure_large`;
    ``budget_ms``; ``not_run``: engine -> why it did not run here; ``devices``: engine ->
    its ``describe()``. Model errors where :func:`physical_frames` measures them. Sizes
    from ``profile.cornell``, ``motion_frames``, ``motion_physical``, ``motion_large``."""
    n, frames = profile.cornell, profile.motion_frames
    quick = frames < 12  # the same code paths on fewer engines and iterations a frame
    iterations = (ITERATIONS[0], ITERATIONS[-1]) if quick else ITERATIONS
    few = (4,) if quick else FEW
    others = ENGINES[:1] if quick else ENGINES  # the engines of every motion but the Cornell box's
    sweep = Sweep()
    three = KERNELS[3][:1] if quick else KERNELS[3]
    two = KERNELS[2][:1] if quick else KERNELS[2]
    cornell = SCRIPTS["cornell"](n, frames, 1.0)
    sweep.sweep(cornell, "cornell", kernels=three, dark_kernels=tuple(dict.fromkeys((three[0], three[-1]))), iterations=iterations,
                physical=physical_frames(profile, frames, 3), trace=(4,), lpv_iterations=few if quick else None)
    rooms = SCRIPTS["rooms"](2 * n, frames, 1.0)
    sweep.sweep(rooms, "rooms", kernels=two, dark_kernels=two[:1], iterations=iterations, physical=physical_frames(profile, frames, 2),
                trace=(4,), engines=others)
    for key in ("sphere", "switch"):
        motion = SCRIPTS[key](n, frames, 1.0)
        sweep.sweep(motion, key, kernels=three[:1], iterations=few, physical=physical_frames(profile, frames, 3), trace=(4,), engines=others)
    speed = []
    for v in (SPEEDS[1], SPEEDS[-1]) if quick else SPEEDS:
        speed.append(dict(v=v, **sweep.run(SCRIPTS["cornell"](n, frames, v), "cornell", ENGINES[0], MODELS[0], 6, 4, "warm", keep=False)))
    large = measure_large(profile, sweep, iterations)
    return dict(scene=cornell.describe(), frames=frames, devices=sweep.devices, runs=sweep.rows, speed=speed, large=large,
                budget_ms=BUDGET_MS, not_run=sweep.not_run)
