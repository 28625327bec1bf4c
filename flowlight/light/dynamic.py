"""The frame of a dynamic scene with everything resident on the backend:
:class:`DynamicSimulation`, the successor of :class:`~flowlight.light.frame.LitSimulation`.

Each frame takes only what moves: the lights, the dynamic objects (spheres and boxes)
and the scratchpad's few cells. On a backend with a resident frame (OpenCL, GL:
:meth:`flowlight.backends.base.Backend.resident_frame`) they go to the device as a few
float32 records (:mod:`flowlight.model.frame`), and the device writes the objects into
the transmittance, computes the direct light of every exposed face by the exact grid
traversal, gathers the bounce into the open cells, adds the further bounces and the
scratchpad, and iterates: the host's work per frame does not grow with the grid. On
the numpy reference, in OpenCL float64, on GL's packed layout
(:meth:`~flowlight.backends.base.Backend.no_resident_frame` says why), or with
``path="host"``, the same frame is computed on the host
by today's path (``with_objects``, :func:`~flowlight.light.direct.direct_light`,
:class:`~flowlight.light.frame.LitSimulation`'s emission, an upload): the reference
the device path is tested against and the baseline of ``benchmarks/frame.py``.

An lpv simulation (``Simulation(model="lpv")``) has its resident frame too, on OpenCL
(float32) and GL (:mod:`flowlight.backends.lpv.opencl_frame`, ``gl_frame``): the flow's
device frame (objects, direct light, the isotropic bounce E, the scratchpad), then the
lpv's injection on the device, the lit faces' directional part and its further bounce
included (DESIGN.md "The lit frame"); :meth:`DynamicSimulation.directional` and
:meth:`~DynamicSimulation.injection` read what it made. Its host path is
:mod:`flowlight.light.lpv_frame`'s. What this needs of the simulation is
:class:`~flowlight.light.protocol.SimulationLike` (its resident frame included).

``scheme`` says what a frame does with the volume (:data:`SCHEMES`): ``carry`` (every
model; the volume carried across frames, ``iterations`` more a frame) or, for the lpv
only, ``accumulate`` (Kaplanyan and Dachsbacher's operating point, DESIGN.md "The
accumulated frame"): each frame starts from that frame's injection J and runs
``iterations`` propagation steps, the frame's volume the sum of the steps, J included,
``sum over i <= N of P^i J``; nothing of the last frame is kept but what the further
bounces read from it. The volume is set dark (on the device where the frame is
resident) and one iteration makes J (with a sky, J and the sky's first step), so a
frame counts ``iterations + 1`` iterations on either path. Under the geometry volume
(``LpvModel(occlusion="geometry")``) the volume is set to J instead and the frame runs
``iterations`` (the first propagation of J free of the geometry volume): the host path
writes J; a resident frame's ``start()`` sets the frame's start on the device and returns
the iterations it owes before the N (1 from dark, 0 from J). The geometry volume
itself is the engine's, rebuilt from T whenever the objects move.

    sim = Simulation(scene, backend="opencl")
    dyn = DynamicSimulation(sim, lights=[PointLight((16, 28, 16), intensity=1e4)])
    for t in range(200):
        dyn.frame(4, lights=[PointLight((16 + 8 * sin(t / 20), 28, 16), intensity=1e4)],
                  objects=[Sphere((16, 10 + t / 20, 16), 3.0)])

Layer: :mod:`flowlight.light`; drives a :class:`flowlight.solve.Simulation`.
"""

from __future__ import annotations

import time

import numpy as np

from flowlight.light import lpv_frame
from flowlight.light.direct import check_lights, direct_light
from flowlight.light.frame import LitSimulation, scratch_entry
from flowlight.light.protocol import SimulationLike
from flowlight.light.traversal import exposed_faces
from flowlight.model.errors import FlowlightError
from flowlight.model.frame import (
    LIGHT_FIELDS,
    LIGHT_POINT,
    LIGHT_SPOT,
    LIGHT_SUN,
    LIGHT_WIDTH,
    check_objects,
    listed,
    object_records,
    scratch_records,
)
from flowlight.model.lpv import injection as lpv_injection
from flowlight.model.objects import with_objects

PATHS = ("auto", "device", "host")
SCHEMES = ("carry", "accumulate")
"""What a frame does with the volume: carry it on, or start it again from the frame's
injection (the lpv only; :attr:`flowlight.backends.models.Model.frame_schemes`)."""
PARTS = ("objects", "direct", "emission", "upload", "iterations")
"""The parts of a frame that :meth:`DynamicSimulation.frame` times with ``timed=True``
(the device path fuses the direct light into its emission pass: "direct" stays 0; the
accumulated scheme's start from the injection is in "upload" on the host, "emission"
on the device)."""


def light_records(lights, dims: int, channels: int) -> np.ndarray:
    """(n, LIGHT_WIDTH) float32: each light as :mod:`flowlight.model.frame`'s row,
    checked by :func:`~flowlight.light.direct.check_light`, the host path's one check."""
    checked = check_lights(lights, dims, channels)
    rows = np.zeros((len(checked), LIGHT_WIDTH), np.float32)
    f = LIGHT_FIELDS
    kinds = {"point": LIGHT_POINT, "spot": LIGHT_SPOT, "sun": LIGHT_SUN}
    for row, light in zip(rows, checked):
        row[f["kind"]] = kinds[light.kind]
        row[f["colour"] : f["colour"] + channels] = light.colour
        if light.position is not None:
            row[f["position"] : f["position"] + dims] = light.position
        if light.direction is not None:
            row[f["direction"] : f["direction"] + dims] = light.direction
        if light.cone is not None:
            row[f["cone"] : f["cone"] + 2] = light.cone
    return rows


class SparseScratchpad:
    """Light for one frame only, held as its few cells (no grid on the host): cleared
    after every frame. The same additions as :class:`~flowlight.light.frame.Scratchpad`."""

    def __init__(self, shape, channels: int):
        self.shape = tuple(shape)
        self.channels = channels
        self.values: dict[tuple, np.ndarray] = {}

    def add(self, cell, colour) -> None:
        """Add light at a cell (numpy index order) for this frame."""
        cell, colour = scratch_entry(cell, colour, self.shape, self.channels)
        self.values[cell] = self.values.get(cell, np.zeros(self.channels, np.float32)) + colour

    def replace(self, cells, colours, what: str = "scratchpad") -> None:
        """This frame's light: exactly ``colours`` (n, C) at ``cells`` (n numpy-order
        index tuples inside the grid, each once), checked finite and non-negative at once."""
        colours = np.asarray(colours, np.float32).reshape(-1, self.channels)
        bad = ~np.isfinite(colours) | (colours < 0)
        if bad.any():
            cell = cells[int(np.argwhere(bad.any(axis=1))[0, 0])]
            raise FlowlightError(f"{what}: light at cell {tuple(int(i) for i in cell)} is not a finite, non-negative value")
        self.values = dict(zip(cells, colours))

    def clear(self) -> None:
        self.values = {}


def light_dtype(dtype) -> np.dtype:
    """``total_light``'s ``dtype``, checked: float64 (the default) or float32 (what a
    renderer draws); anything else is refused in one line."""
    dtype = np.dtype(dtype)
    if dtype not in (np.float64, np.float32):
        raise FlowlightError(f"total_light: dtype is float64 or float32, not {dtype}")
    return dtype


class DynamicSimulation:
    """A simulation whose frames take lights and objects and keep everything else on
    the backend (see the module). ``path``: ``auto`` (the device where the backend
    has a resident frame, else the host), ``device`` (refused where it has none) or
    ``host`` (today's path, the reference). ``scheme``: ``carry`` or, for the lpv,
    ``accumulate`` (:data:`SCHEMES`, the module)."""

    def __init__(self, sim: SimulationLike, lights=(), objects=(), *, further_bounces: bool = False, path: str = "auto",
                 record_faces: bool = False, scheme: str = "carry"):
        if path not in PATHS:
            raise FlowlightError(f"path: {path!r} is not one of {', '.join(PATHS)}")
        if scheme not in SCHEMES:
            raise FlowlightError(f"scheme: {scheme!r} is not one of {', '.join(SCHEMES)}")
        if scheme not in sim.variant.frame_schemes:
            raise FlowlightError(f"scheme: the {sim.model} model carries its volume across frames "
                                 f"({', '.join(sim.variant.frame_schemes)} only); {scheme!r} is the lpv's")
        self.scheme = scheme
        self.sim = sim
        self._from_injection = scheme == "accumulate" and getattr(sim.config, "occlusion", "cell") == "geometry"
        """The accumulated frame starts from V = J (not from dark and one iteration)."""
        self.base = sim.scene
        self.further_bounces = further_bounces
        self.scratchpad = SparseScratchpad(self.base.shape, self.base.channels)
        self.engine = None
        if path == "device" and sim.no_resident_frame() is not None:
            raise FlowlightError(f"path: {sim.no_resident_frame()}; use path='host' (or 'auto')")
        if path != "host":
            self.engine = sim.resident_frame(further_bounces=further_bounces, record_faces=record_faces)
        self.path = "host" if self.engine is None else "device"
        self._lit = LitSimulation(sim, (), further_bounces) if self.engine is None else None
        self.lights: list = []
        self.objects: list = []
        self.timings: dict[str, float] = {}
        self._emission = self._directional = self._beams = None
        self.released = False
        try:
            self.move(lights=lights, objects=objects)
        except BaseException:
            self.release()  # a refused light or object: the backend gets its scene back
            raise

    def _usable(self, what: str) -> None:
        if self.released:
            raise FlowlightError(f"{what}: this DynamicSimulation was released; make a new one from the simulation")

    # ------------------------------------------------------------------ per frame
    def move(self, lights=None, objects=None) -> None:
        """New lights and/or objects (None: unchanged) for the next frame; both paths
        check them the same way (:func:`~flowlight.model.frame.check_objects`,
        :func:`~flowlight.light.direct.check_light`)."""
        self._usable("move")
        dims, channels = self.base.dims, self.base.channels
        if lights is not None or objects is not None:
            self._beams = None
        if objects is not None:
            objects = check_objects(objects, dims)
            if self.engine is not None:
                self.engine.set_objects(object_records(objects, dims), objects)
            elif objects != self.objects:
                self._lit.set_scene(with_objects(self.base, objects) if objects else self.base)
            self.objects = objects
        if lights is not None:
            lights = listed(lights, "lights")
            if self.engine is not None:
                self.engine.set_lights(light_records(lights, dims, channels))
            else:
                self._lit.move_lights(lights)
            self.lights = lights

    def frame(self, iterations: int, *, lights=None, objects=None, timed: bool = False) -> None:
        """One frame: move what moved, assemble the emission, run ``iterations``
        iterations, clear the scratchpad. ``timed``: wait after each part and keep
        its seconds in :attr:`timings` (:data:`PARTS`)."""
        self._usable("frame")
        times = dict.fromkeys(PARTS, 0.0)
        mark = time.perf_counter()

        def lap(part):
            nonlocal mark
            if timed:
                if self.engine is not None:
                    self.engine.finish()
                else:
                    self.sim.finish()
            now = time.perf_counter()
            times[part] += now - mark
            mark = now

        self.move(lights=lights, objects=objects)
        if self.engine is not None:
            self.engine.set_scratch(*scratch_records(self.scratchpad.values, self.base.shape, self.base.channels))
            lap("objects")
            self.engine.assemble()
            if self.scheme == "accumulate":  # the frame's start on the device: V = 0 (or J under geometry)
                self.sim.step(self.engine.start())  # the iterations owed before the N: 1 from dark (it makes J), 0 from J
            lap("emission")
        else:
            lit = self._lit
            lap("objects")
            if lit.received is None:
                _, lit.received = direct_light(lit.base, lit.lights, lit.faces, cells=False)
            lap("direct")
            if self.scratchpad.values:  # each cell checked when it was added, once: one add (a cascade's ring feeds thousands)
                np.add.at(lit.scratchpad.values, tuple(np.array(list(self.scratchpad.values)).T), np.array(list(self.scratchpad.values.values())))
            self._emission, self._directional = lit.frame_injection()
            lit.scratchpad.clear()
            lap("emission")
            lit.upload(self._emission, self._directional)
            if self._from_injection:  # the geometry volume's start: V = J itself
                self.sim.set_coefficients(self.injection())
            elif self.scheme == "accumulate":  # from dark, one iteration makes J: the frame starts there
                self.sim.set_light(np.zeros(self.base.shape + (self.base.channels,), np.float32))
                self.sim.step(1)
            lap("upload")
        self.sim.step(iterations)
        lap("iterations")
        self.scratchpad.clear()
        if timed:
            self.timings = times

    # ------------------------------------------------------------------ reads
    def emission(self) -> np.ndarray:
        """The emission of the last frame (before its first: the next one's on the
        device), ``grid + (C,)`` float32."""
        self._usable("emission")
        if self.engine is not None:
            return self.engine.read_emission()
        if self._emission is None:
            self._emission, self._directional = self._lit.frame_injection()
        return self._emission

    def directional(self) -> np.ndarray:
        """The lpv's directional injection D of the last frame's lit faces (before its
        first: the next one's), ``grid + (C, d)``: float64 on the host path (DESIGN.md
        "Injection"). A FlowlightError for the flow."""
        self._usable("directional")
        if not self.sim.variant.directional:
            raise FlowlightError(f"directional: only the lpv model has a directional injection (this simulation is the {self.sim.model})")
        if self.engine is not None:
            return self.engine.read_directional()
        if self._emission is None:
            self._emission, self._directional = self._lit.frame_injection()
        return self._directional

    def injection(self) -> np.ndarray:
        """The lpv's injection J of the last frame (before its first: the next one's),
        ``grid + (C, d + 1)`` in the working precision: what every iteration adds
        (:func:`flowlight.model.lpv.injection` of :meth:`emission` and :meth:`directional`)."""
        self._usable("injection")
        directional = self.directional()
        if self.engine is not None:
            return self.engine.read_injection()
        planar = lpv_injection(self._lit.base.replace(emission=self.emission()), self.sim.config, directional)
        return np.moveaxis(planar, (0, 1), (-2, -1))

    def transmittance(self) -> np.ndarray:
        """The transmittance with the objects written in, ``grid`` float32."""
        self._usable("transmittance")
        if self.engine is not None:
            return self.engine.read_transmittance()
        return self._lit.base.transmittance

    def total_light(self, dtype=np.float64, *, wanted=None) -> np.ndarray:
        """Direct plus indirect light at the open cells (what the renderer shows),
        float64, or with ``dtype=np.float32`` what the renderer draws: the float64 sum
        rounded to float32, the same numbers as the float32 sum of the two float32 parts
        (float64's 53 bits are over twice float32's 24 plus 2: rounding twice, to float64
        then to float32, rounds as once, Figueroa 1995),
        which a backend's resident frame may make on the device and read back once
        (:meth:`~flowlight.backends.base.ResidentFrame.display_light`). ``wanted``
        (bool, grid; None: every cell): with float32, the cells the caller reads (the
        view's samples, :mod:`flowlight.apps.view.sampled`); a resident frame that reads
        the sum back may trace the direct light only there, the other cells then holding
        the flow's light alone (the wanted cells' numbers are the same either way)."""
        self._usable("total_light")
        dtype = light_dtype(dtype)
        if self.engine is None:
            return self._lit.total_light().astype(dtype, copy=False)
        if dtype == np.float32:  # the frame says where it sums on the device (not for the lpv's coefficients)
            shown = self.engine.display_light(wanted)
            if shown is not None:
                return shown
        return (self.sim.light.astype(np.float64) + self.engine.direct_cells()).astype(dtype, copy=False)

    def total_light_texture(self):
        """:meth:`total_light` without the read back, for a renderer in the GL backend's
        own context: ``(texture, grid (nx, ny, nz), columns)``, the renderer's volume
        texture of it made on the device (:meth:`~flowlight.backends.base.ResidentFrame.total_atlas`),
        owned by the frame and valid until the next frame. None on the host path, for the
        lpv (whose display draws :meth:`total_coefficients`) and on backends without one
        (then read :meth:`total_light`)."""
        self._usable("total_light_texture")
        return None if self.engine is None else self.engine.total_atlas()

    def total_coefficients(self) -> np.ndarray:
        """The lpv model's direct plus indirect light as coefficients, grid + (C, d + 1)
        float64 (:meth:`~flowlight.light.frame.LitSimulation.total_coefficients`; on the
        device path the volume read back plus the direct light as beams, traced on the
        host once after the lights or objects moved)."""
        self._usable("total_coefficients")
        if self.engine is None:
            return self._lit.total_coefficients()
        if not self.sim.variant.coefficients:
            raise FlowlightError(f"coefficients: only the lpv model has them (this simulation is the {self.sim.model})")
        if self._beams is None:  # the direct light as beams, traced on the host once the lights or objects moved
            scene = with_objects(self.base, self.objects) if self.objects else self.base
            self._beams = lpv_frame.direct_coefficients(scene, self.lights, exposed_faces(scene.transmittance))[0]
        return self.sim.coefficients.astype(np.float64) + self._beams

    def release(self) -> None:
        """Give the backend its own scene back (the simulation stays usable; this frame
        API does not: any later call is a FlowlightError)."""
        if self.engine is not None:
            self.engine.release()
            self.engine = None
        self.released = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
