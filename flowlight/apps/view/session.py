"""The 3D view's session: a scene, its dynamic simulation and every action on them.

This module owns :class:`ViewSession`: the :class:`~flowlight.light.dynamic.DynamicSimulation`
of the scene (any backend, by name; on GL its resident frame, on the window's own
context), the moving point light, the dynamic objects (spheres and boxes, one of them selected:
what Shift and the keys move, :mod:`flowlight.apps.view.objects`), the orbit camera,
the :class:`Settings` the controls set, the exposure, and every action a key triggers
(:meth:`ViewSession.press`). Window-free, so that tests and the script player run
exactly what the keys run; the drawing is :mod:`flowlight.apps.view.draw`'s.

Positions are (x, y, z) in cell units (DESIGN.md "Sampling the volume"); y points
down (y = 0 is the ceiling).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from flowlight.apps import explain
from flowlight.apps.view import cascades as view_cascades, models, objects as view_objects
from flowlight.apps.view import overlays
from flowlight.apps.view.sampled import SampledRead, whole_light
from flowlight.apps.view.placement import default_light, default_sphere, open_position
from flowlight.apps.view.walls import exposure_sample, scene_walls
from flowlight.apps.shortcuts import Shortcut, actions, press
from flowlight.io.images import auto_exposure
from flowlight.io.tone import DEFAULT_TONE, TONES, Tone, auto_stops
from flowlight.light import fixedfunction
from flowlight.light.direct import PointLight
from flowlight.light.sampling import sample
from flowlight.model.config import KERNELS
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Sphere
from flowlight.model.scene import Scene
from flowlight.render.camera import Camera
from flowlight.render.compose import MODES
from flowlight.render.surfaces import static_vertex_colours

ORBIT_FRAMES = 240
"""Frames for one turn of the light's orbit (O)."""
# Every shortcut, as shown on screen (and as a script's "key" names them).
SHORTCUTS = (
    Shortcut("Left, Right", "light along x", ("left", "right"), repeat=True, do="move_key"),
    Shortcut("Up, Down", "light along z", ("up", "down"), repeat=True, do="move_key"),
    Shortcut("PgUp, PgDn", "light up, down", ("pageup", "pagedown"), repeat=True, do="move_key"),
    Shortcut("Shift + those", "move the selected object", tuple(f"shift+{k}" for k in ("left", "right", "up", "down", "pageup", "pagedown")),
             repeat=True, do="move_key"),
    Shortcut("Ctrl, Shift + drag", "move the light, the object"),
    Shortcut("click, Tab", "select an object, the next", ("tab",), do="next_key"),
    Shortcut("S, B, Del", "add a sphere, a box; remove", ("s", "b", "delete"), do="objects_key"),
    Shortcut("drag, right drag", "orbit, pan"),
    Shortcut("wheel", "zoom"),
    Shortcut("C", "camera back home", ("c",), do="camera_key"),
    Shortcut("O", "light orbits", ("o",), do="orbit_key"),
    Shortcut("M", "object: per pixel / eight lights", ("m",), do="mode_key"),
    Shortcut("K", "kernel " + " / ".join(map(str, KERNELS[3])) + " (from dark)", ("k",), do="kernel_key"),
    Shortcut("P", "model: " + " / ".join(models.VIEW_MODELS) + " (from dark)", ("p",), do="model_key"),
    Shortcut("[ and ]", "fudge -, +", ("[", "]"), repeat=True, do="fudge_key"),
    Shortcut(", and .", "iterations /2, x2", (",", "."), do="iterations_key"),
    Shortcut("Space", "pause or run", ("space",), do="pause_key"),
    Shortcut("N", "one frame", ("n",), repeat=True, do="step_key"),
    Shortcut("R", "reset light to dark", ("r",), do="reset_key"),
    Shortcut("+ (=), -, A", "exposure, auto", ("+", "=", "-", "a"), do="exposure_key"),
    Shortcut("T", "tone: log / linear", ("t",), do="tone_key"),
    # the overlays (flowlight.apps.view.overlays)
    Shortcut("V", "walls: per pixel / vertex colours", ("v",), do="overlay_key"),
    Shortcut("L", "slice view", ("l",), do="overlay_key"),
    Shortcut("; and '", "slice -, +", (";", "'"), do="overlay_key"),
    Shortcut("8", "eight-light arrows", ("8",), do="overlay_key"),
    Shortcut("E", "eight-light error", ("e",), do="overlay_key"),
    Shortcut("D", "lag: difference from the steady state", ("d",), do="overlay_key"),
    Shortcut("X", "cascades' extents (--cascades)", ("x",), do="overlay_key"),
    Shortcut("F11", "full screen or window", ("f11",)),
    Shortcut("F12", "screenshot", ("f12",)),
    Shortcut("Esc", "quit", ("esc",)),
)
"""The view's keys, each in one row: what the strip under the view shows, the names the
keyboard and a script's ``key`` press (:mod:`flowlight.apps.shortcuts`) and the
:class:`ViewSession` method that does it (Esc, F11 and F12: the window's own)."""
ACTIONS = actions(SHORTCUTS)

WALLS = ("pixel", "vertex")
"""The walls' lighting (V): per pixel, or vertex colours (the fixed-function way)."""

MOVES = {"left": (0, -1.0), "right": (0, 1.0), "up": (2, 1.0), "down": (2, -1.0), "pageup": (1, -1.0), "pagedown": (1, 1.0)}
"""A movement key: (axis of (x, y, z), direction). Up moves away from the home camera (+z);
PgUp towards the ceiling (-y)."""


LIMITS = {"fudge": (0.0, 4.0), "iterations_per_frame": (1, 512), "exposure": (-64.0, 64.0), "step": (0.01, 64.0), "slice": (-1, 4096),
          "cascades": (0, 8)}
"""The bounds of each numeric setting, inclusive: the command line, the keys, the
sliders, the scripts and the saved state all keep to these (:meth:`Settings.checked`)."""


@dataclass
class Settings:
    """What the controls set; every field is shown in the window. Each value is
    checked (:meth:`checked`) when the settings are made; whatever sets one later (a
    script, the saved state, the command line) checks it the same way first."""

    mode: str = "pixel"
    """The objects' lighting: ``pixel`` or ``fixed-function`` (eight lights; docs/render.md)."""
    walls: str = "pixel"
    """The walls' lighting: ``pixel`` or ``vertex`` (the fixed-function way: vertex
    colours, Gouraud). Apart from ``mode``, so that M changes only the objects."""
    fudge: float = 1.0
    """The normal rule's F: light = Ss + F (Sn - Ss)."""
    iterations_per_frame: int = 8
    kernel: int = 6
    """The 3D kernel the light flows with: 6, 18 or 26 neighbours (DESIGN.md). Set
    through :meth:`ViewSession.set_kernel`, which rebuilds the simulation."""
    paused: bool = False
    auto_exposure: bool = True
    exposure: float = 0.0
    """Stops; set by the auto exposure while that is on."""
    tone: str = DEFAULT_TONE
    """The tone curve (:mod:`flowlight.io.tone`): log, or linear (T switches)."""
    orbit: bool = False
    """The light circles the grid's vertical axis, one turn in ORBIT_FRAMES frames."""
    step: float = 1.0
    """Cells a movement key moves the light or the selected object."""
    # the overlays (flowlight.apps.view.overlays)
    slices: bool = False
    """The slice view: the volume as its atlas, the current slice framed."""
    slice: int = -1
    """The slice framed; -1: the one through the selected object."""
    arrows: bool = False
    """The selected object's eight lights drawn as arrows."""
    errors: bool = False
    """The eight-light error at the selected object's vertices, in false colour."""
    lag: bool = False
    """The lag overlay: each cell's difference from the steady state (flowlight.apps.view.lag)."""
    model: str = "flow"
    """The model computed (:mod:`flowlight.apps.view.models`): flow or lpv (P switches, from dark)."""
    scheme: str = "carry"
    """The lpv's frame scheme (:data:`flowlight.light.dynamic.SCHEMES`): carry, or accumulate (its operating point)."""
    cascades: int = 0
    """Levels of cascades computing the light (0: one grid; :mod:`flowlight.apps.view.cascades`)."""
    extents: bool = False
    """The cascades' boxes outlined over the view (X)."""

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            setattr(self, name, self.checked(name, getattr(self, name)))

    @classmethod
    def checked(cls, name: str, value):
        """``value`` for the field ``name`` (a float field's whole number as a float),
        or a :class:`FlowlightError` in one line naming the field and what it takes:
        the choices of ``mode``, ``walls`` and ``kernel``, true or false for a switch,
        a number within :data:`LIMITS` for the others."""
        field = cls.__dataclass_fields__.get(name)
        if field is None:
            raise FlowlightError(f"{name!r} is no setting (settings: {', '.join(cls.__dataclass_fields__)})")
        choices = {"mode": MODES, "walls": WALLS, "kernel": KERNELS[3], "tone": TONES, "model": models.VIEW_MODELS,
                   "scheme": models.SCHEMES}.get(name)
        kind = type(field.default)
        if choices is not None:
            if isinstance(value, bool) or value not in choices or type(value) is not kind:
                raise FlowlightError(f"{name} {value!r} is not one of {', '.join(map(str, choices))}")
            return value
        if kind is bool:
            if not isinstance(value, bool):
                raise FlowlightError(f"{name} {value!r} is not true or false")
            return value
        low, high = LIMITS[name]
        whole = kind is int
        if isinstance(value, bool) or not isinstance(value, int if whole else (int, float)) or not math.isfinite(value) or not low <= value <= high:
            raise FlowlightError(f"{name} {value!r} is not a {'whole number' if whole else 'number'} in [{low:g}, {high:g}]")
        return kind(value)


def shell_lights(light: np.ndarray, obj, fudge: float, count: int = fixedfunction.MAX_LIGHTS):
    """An object's ambient and at most eight directional lights, picked from the volume
    around it: the ``corners`` strategy (:func:`flowlight.light.fixedfunction.corner_lights`)
    with the normal rule taken at eight points on the object's surface instead of at
    its centre: ``centre + radius * d_i`` on a sphere, the box's corners on a box (``d_i``
    the cube corner directions). The live volume holds the object's own occlusion, which
    blacks out its centre (``flowlight render`` has the light without the object; a live
    view has only this one), so the lights come from where the light reaches it.
    ``light``: the volume, or a volume on the device (``light.sample(points, normals,
    fudge)``, float32 RGB)."""
    dirs = fixedfunction.corner_directions(3)
    if isinstance(obj, Sphere):
        points = np.asarray(obj.centre, np.float64) + obj.radius * dirs
    else:
        points = view_objects.centre(obj) + view_objects.half_size(obj) * np.sign(dirs)
    # (8, C); a volume on the device (apps.view.draw.DeviceVolume) samples them there
    values = light.sample(points, dirs, fudge).astype(np.float64) if hasattr(light, "sample") else sample(light, points, dirs, fudge)
    ambient = values.min(axis=0)
    overlap = np.maximum(0.0, dirs @ dirs.T).sum(axis=1)
    colours = (values - ambient) / overlap[:, None]
    kept = np.argsort(-colours.sum(axis=1), kind="stable")[:count]
    return fixedfunction.LightSet(dirs[kept], colours[kept], ambient)


class ViewSession:
    """The scene, its dynamic simulation, the light, the objects and the camera.

    ``objects`` is the list of spheres and boxes (at most
    :data:`~flowlight.apps.view.objects.MAX_OBJECTS`), ``selected`` the index of the one
    the keys and Shift + drag move (None when there is none)."""

    def __init__(self, scene: Scene, backend: str = "numpy", options=None, settings: Settings | None = None):
        if scene.dims != 3:
            raise FlowlightError(f"scene: {scene.name or 'this scene'} is {scene.dims}D; flowlight view draws 3D scenes (2D: flowlight paint)")
        self.scene = scene
        self.settings = settings or Settings()
        self.tone = Tone(self.settings.tone)  # the curve drawn: the setting's, its range chosen with the auto exposure
        self.backend_name, self.options = backend, options  # kept: a new kernel or model is made with them (apps.view.models)
        self.home_light = default_light(scene)
        self.light = self.home_light
        self.objects: list = [default_sphere(scene)]
        self.selected: int | None = 0
        # the model's simulation and frame (flowlight.apps.view.models: the lpv's options, kernel and scheme)
        self.sim, self.dyn = models.simulate(scene, backend, options, self.settings, [self.light], self.objects)
        self.walls, self.pixel_walls = scene_walls(scene)  # the cell faces, and the same walls as larger faces drawn per pixel
        self._exposure_walls = exposure_sample(self.walls)
        self.camera = Camera()
        self.orbit_angle = 0.0
        self.frames = 0  # frames the light was computed in
        self.sim_seconds = 0.0  # the last computed frame's, waited for
        self.status = ""
        self.engine = None  # how the window chose the engine (an apps.engines.EngineChoice; None without a window)
        self._volume = None
        self.coefficients = None  # the lpv's volume as drawn (grid + (C, 4)); None for the flow
        self._light_mean, self.sampled = None, SampledRead()  # the mean last read (light_mean); the read-out at the sampled cells
        self._step_once = False

    # ------------------------------------------------------------------ per frame
    def advance(self) -> bool:
        """One frame of light when running (or a single step was asked for): move
        what moved, iterate. True when the light changed."""
        s = self.settings
        if s.paused and not self._step_once:
            return False
        self._step_once = False
        if s.orbit:
            self.orbit_angle += 2 * math.pi / ORBIT_FRAMES
            nz, ny, nx = self.scene.shape
            radius = 0.3 * min(nx, nz)
            _, y, _ = self.light.position
            self._set_light((nx / 2 + radius * math.sin(self.orbit_angle), y, nz / 2 - radius * math.cos(self.orbit_angle)))
        start = time.perf_counter()
        view_cascades.follow(self)  # cascades around the camera's target
        self.dyn.frame(int(s.iterations_per_frame), lights=[self.light], objects=list(self.objects))
        self.sim.backend.finish()
        self.sim_seconds = time.perf_counter() - start
        self.frames += 1
        self._volume = None
        return True

    def volume(self, display=None):
        """Direct plus indirect light at the cells, grid + (C,) float32: what is drawn
        (read back once after each change). With ``display`` (a
        :class:`~flowlight.apps.view.draw.ResidentDisplay`) it stays on the device: the
        :class:`~flowlight.apps.view.draw.DeviceVolume` that ``display.update()`` draws,
        of which the auto exposure reads back only its wall vertices' colours."""
        if self._volume is None or (self.sampled.partial and not self.sampled.applies(self)):  # or an overlay reading all came on
            self.sampled.partial = False
            walls, fudge = self._exposure_walls, self.settings.fudge
            if self.sim.variant.coefficients:  # the lpv: drawn from its coefficients (apps.view.models)
                self.coefficients, self._volume, colours = models.lpv_volume(self.dyn, walls)
            else:
                self.coefficients = None
                self._volume = self.sampled.read(self) if display is None else display.update()
            self._light_mean = float(self._volume.mean()) if isinstance(self._volume, np.ndarray) and not self.sampled.partial else None
            if self.settings.auto_exposure:
                if self.coefficients is None:
                    colours = static_vertex_colours(self._volume, walls, fudge) if display is None else self._volume.vertex_colours(walls, fudge)
                self.settings.exposure = auto_exposure(colours, tone=self.settings.tone)
                self.tone = Tone(self.settings.tone, auto_stops(colours))
        return self._volume

    def whole_volume(self, display=None):
        """:meth:`volume` with every cell's light (a probe's): read again if only the sampled cells were."""
        volume = self.volume(display)
        return whole_light(self.dyn) if self.sampled.partial else volume

    @property
    def light_mean(self):
        """The mean of the volume last read to the host (None: drawn from the device; only the sampled cells read: all read when asked)."""
        if self._light_mean is None and self.sampled.partial:
            self._light_mean = float(whole_light(self.dyn).mean())
        return self._light_mean

    def refresh(self) -> None:
        """Read the light again before the next draw (a setting changed what is shown)."""
        self._volume = None

    def light_sets(self, volume: np.ndarray) -> list:
        """Each object's eight lights for the fixed-function mode, in the order of
        :attr:`objects`."""
        return [shell_lights(volume, obj, self.settings.fudge) for obj in self.objects]

    def object_lights(self, volume, index: int):
        """The eight lights of the object at ``index`` alone (the overlays' arrows and
        error on the selected object)."""
        return shell_lights(volume, self.objects[index], self.settings.fudge)

    def set_kernel(self, kernel: int) -> None:
        """Flow with ``kernel`` (6, 18 or 26) from now on: a new Simulation and
        DynamicSimulation on the same backend (and context), the old ones released;
        the light, the objects, the camera and the settings kept, the light from dark
        (the status line says so and what to look for: :mod:`flowlight.apps.explain`).
        A kernel the scene cannot converge with is refused (FlowlightError) with the old
        simulation left running. With the lpv the kernel is kept for the flow
        (:func:`flowlight.apps.view.models.set_kernel`)."""
        if kernel not in KERNELS[3]:
            raise FlowlightError(f"kernel: {kernel!r} is not a 3D kernel (choose from {', '.join(map(str, KERNELS[3]))})")
        models.set_kernel(self, kernel)

    # ------------------------------------------------------------------ moving things
    def _inside(self, position, margin: float) -> tuple:
        nz, ny, nx = self.scene.shape
        return tuple(float(min(max(v, margin), n - margin)) for v, n in zip(position, (nx, ny, nz)))

    def _set_light(self, position) -> None:
        self.light = PointLight(self._inside(position, 1.5), self.light.colour, self.light.intensity)
        self.dyn.move(lights=[self.light])
        self._volume = None  # the direct light moved with it

    def move_light(self, delta) -> None:
        self._set_light(np.asarray(self.light.position, np.float64) + np.asarray(delta, np.float64))

    @property
    def selected_object(self):
        """The selected sphere or box, or None."""
        return None if self.selected is None else self.objects[self.selected]

    def set_objects(self, objects, selected: int | None) -> None:
        """Replace the objects (spheres and boxes) and the selection."""
        self.objects = list(objects)
        self.selected = selected if self.objects else None
        self.dyn.move(objects=list(self.objects))
        self._volume = None

    def place_object(self, new_centre) -> bool:
        """Put the selected object's centre at ``new_centre`` (kept inside the grid).
        False when nothing is selected."""
        if self.selected is None:
            return False
        objects = list(self.objects)
        objects[self.selected] = view_objects.moved(objects[self.selected], new_centre, self.scene.shape)
        self.set_objects(objects, self.selected)
        return True

    def move_object(self, delta) -> bool:
        """Move the selected object by ``delta`` (x, y, z cells); False when nothing is
        selected."""
        obj = self.selected_object
        return obj is not None and self.place_object(view_objects.centre(obj) + np.asarray(delta, np.float64))

    def add_object(self, kind: str) -> bool:
        """Add a ``sphere`` or a ``box`` (sized to the grid, placed by
        :mod:`flowlight.apps.view.objects`, beside the objects there already:
        :func:`~flowlight.apps.view.objects.clear_spot`) and select it; False (and a status line)
        when the view holds its most objects already."""
        if len(self.objects) >= view_objects.MAX_OBJECTS:
            self.status = f"at most {view_objects.MAX_OBJECTS} objects"
            return False
        obj = {"sphere": view_objects.new_sphere, "box": view_objects.new_box}[kind](self.scene.shape)
        # where an object stands at the new one's place already, the new one goes to the nearest clear spot
        obj = view_objects.clear_spot(obj, self.objects, self.scene.shape)
        self.set_objects(self.objects + [obj], len(self.objects))
        return True

    def remove_object(self) -> bool:
        """Remove the selected object; the next one (or the last) is selected."""
        if self.selected is None:
            return False
        objects = [o for i, o in enumerate(self.objects) if i != self.selected]
        self.set_objects(objects, min(self.selected, len(objects) - 1) if objects else None)
        return True

    def select(self, index: int | None) -> None:
        """Select the object at ``index`` (None: none)."""
        if index is not None and not 0 <= index < len(self.objects):
            raise FlowlightError(f"select: object {index} does not exist (the view holds {len(self.objects)})")
        self.selected = index

    def pick(self, ndc, aspect: float) -> int | None:
        """Select the nearest object under the point ``ndc`` (x, y in [-1, 1], y up)
        of the view, whose width over height is ``aspect``; the index, or None (and
        the selection kept) where the ray from the camera meets no object, or the point
        lies outside the view (a script's click at 1e308: no ray, no numpy warning)."""
        if not all(math.isfinite(v) and -1.0 <= v <= 1.0 for v in (float(ndc[0]), float(ndc[1]))):
            return None
        origin, direction = self.camera.ray(self.scene.shape, aspect, ndc)
        index = view_objects.pick(self.objects, origin, direction)
        if index is not None:
            self.selected = index
        return index

    def orbit_camera(self, yaw: float = 0.0, pitch: float = 0.0, zoom: float = 1.0, pan=(0.0, 0.0, 0.0)) -> None:
        """Turn (degrees), zoom (a factor on the distance) and pan (cells) the camera."""
        c = self.camera
        grid = self.scene.shape
        distance = (c.distance or 1.75 * max(grid)) * zoom
        distance = min(max(distance, 0.2 * max(grid)), 8.0 * max(grid))
        target = np.array(c.target if c.target is not None else (grid[2] / 2, grid[1] / 2, grid[0] / 2)) + np.asarray(pan)
        self.camera = Camera((c.yaw + yaw + 180.0) % 360.0 - 180.0, min(max(c.pitch + pitch, -89.0), 89.0), distance,
                             tuple(float(v) for v in target))

    # ------------------------------------------------------------------ keys
    def press(self, key: str) -> bool:
        """Do what the shortcut ``key`` does (names as :data:`SHORTCUTS` lists them, lower
        case: ``left``, ``shift+pageup``, ``m``, ``[``, ``space``...): its row's action.
        False for a key that is no shortcut of the session's."""
        return press(self, ACTIONS, key)

    def move_key(self, key: str) -> None:
        """An arrow or PgUp/PgDn moves the light a step (:data:`MOVES`); with Shift the selected object."""
        shift = key.startswith("shift+")
        axis, sign = MOVES[key[len("shift+"):] if shift else key]
        delta = [0.0, 0.0, 0.0]
        delta[axis] = sign * self.settings.step
        if shift:
            self.move_object(delta)
        else:
            self.move_light(delta)

    def objects_key(self, key: str) -> None:
        """S adds a sphere, B a box, Del removes the selected object."""
        if key == "delete":
            self.remove_object()
        else:
            self.add_object("sphere" if key == "s" else "box")

    def next_key(self, key: str) -> None:
        """Tab selects the next object."""
        if self.objects:
            self.selected = 0 if self.selected is None else (self.selected + 1) % len(self.objects)

    def mode_key(self, key: str) -> None:
        """M: the objects' next lighting mode."""
        s = self.settings
        s.mode = MODES[(MODES.index(s.mode) + 1) % len(MODES)]
        self.status = explain.mode_line(s.mode)

    def kernel_key(self, key: str) -> None:
        """K: the next kernel, from dark (the status line says why where it cannot)."""
        kernels = KERNELS[3]
        try:
            self.set_kernel(kernels[(kernels.index(self.settings.kernel) + 1) % len(kernels)])
        except FlowlightError as exc:
            self.status = f"kernel not changed: {exc}"

    def model_key(self, key: str) -> None:
        """P: the next model (flow, lpv), from dark (:func:`flowlight.apps.view.models.next_model`)."""
        models.next_model(self)

    def fudge_key(self, key: str) -> None:
        """[ and ]: the fudge factor down, up by 0.1, within its limits."""
        s = self.settings
        low, high = LIMITS["fudge"]
        s.fudge = round(min(max(s.fudge + (0.1 if key == "]" else -0.1), low), high), 2)
        self.status = explain.fudge_line(s.fudge, s.model)
        self._volume = None  # the auto exposure samples with the fudge

    def iterations_key(self, key: str) -> None:
        """, and .: iterations per frame halved, doubled, within their limits."""
        s = self.settings
        low, high = LIMITS["iterations_per_frame"]
        s.iterations_per_frame = min(max(s.iterations_per_frame * 2 if key == "." else s.iterations_per_frame // 2, low), high)

    def pause_key(self, key: str) -> None:
        """Space: pause or run."""
        self.settings.paused = not self.settings.paused

    def step_key(self, key: str) -> None:
        """N: held, one frame of light."""
        self.settings.paused = True
        self._step_once = True

    def reset_key(self, key: str) -> None:
        """R: the light back to dark."""
        self.sim.reset()
        self._volume = None

    def orbit_key(self, key: str) -> None:
        """O: the light orbits (from where it is) or stops."""
        s = self.settings
        s.orbit = not s.orbit
        if s.orbit:
            x, _, z = self.light.position
            nz, _, nx = self.scene.shape
            self.orbit_angle = math.atan2(x - nx / 2, -(z - nz / 2))

    def camera_key(self, key: str) -> None:
        """C: the camera back home."""
        self.camera = Camera()

    def exposure_key(self, key: str) -> None:
        """+ (=) and -: half a stop up, down (the auto exposure off); A: the auto exposure on."""
        s = self.settings
        if key == "a":
            s.auto_exposure = True
            self._volume = None
        else:
            s.auto_exposure, s.exposure = False, s.exposure + (-0.5 if key == "-" else 0.5)

    def tone_key(self, key: str) -> None:
        """T: the tone curve, log or linear (flowlight.io.tone); the auto exposure measured again for it."""
        s = self.settings
        s.tone, self.status, self._volume = TONES[1 - TONES.index(s.tone)], f"tone: {TONES[1 - TONES.index(s.tone)]}", None
        self.tone = Tone(s.tone, self.tone.stops)

    def overlay_key(self, key: str) -> None:
        """V, L, ; and ', 8, E, D, X: the overlays' keys (:func:`overlays.press`)."""
        overlays.press(self, key)

    def state(self) -> dict:
        """Plain data: what the window reports of the session."""
        s = self.settings
        c = self.camera
        return {
            "mode": s.mode,
            "walls": s.walls,
            "fudge": s.fudge,
            "iterations_per_frame": s.iterations_per_frame,
            "kernel": s.kernel,
            "paused": s.paused,
            "orbit": s.orbit,
            "auto_exposure": s.auto_exposure,
            "exposure": s.exposure,
            "tone": s.tone,
            "model": self.sim.model,
            "scheme": self.dyn.scheme,
            "light_mean": self.light_mean,
            "iterations": self.sim.iterations,
            "light_frames": self.frames,
            "light": list(self.light.position),
            "objects": [view_objects.as_data(o) for o in self.objects],
            "selected": self.selected,
            "camera": c.as_data(),
            "path": self.dyn.path,
        }

    def release(self) -> None:
        self.dyn.release()
        self.sim.release()


__all__ = ["LIMITS", "MODES", "SHORTCUTS", "WALLS", "Settings", "ViewSession", "default_light", "default_sphere", "open_position", "shell_lights"]
