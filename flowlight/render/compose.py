"""The high-level API: :func:`render` a scene lit by its light volume into a
:class:`Rendering` (and a PNG or EXR file), with the light computed here when none is
given (:func:`simulate`, or :func:`lit_volume` for direct lights and their bounce).

The tone map is :func:`flowlight.io.images.tone_map`'s, done in the fragment shader:
``x = L * 2**exposure``, ``d = 1 - exp(-x)``, sRGB encoded; ``exposure="auto"`` picks it
from what the walls show (the median wall at mid-grey, :data:`AUTO_LEVEL`) or, in 2D,
from the light at the open cells. EXR output is the linear colour before the tone map;
PNG output is annotated for people (a title, the colour bar, :mod:`flowlight.io.annotate`).

``model="lpv"`` draws the second model (DESIGN.md "Light propagation volumes") from its
coefficients: each surface shows ``albedo * E(n) / pi + emission``, the irradiance
straight from the coefficients (no fudge factor); fixed-function objects get eight
lights fitted to that shading (:mod:`flowlight.light.lpv_sampling`). A 2D lpv scene is
drawn as its light, the mean intensity.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flowlight.backends.models import get_model
from flowlight.io.annotate import PICTURE_ATTRIBUTE, annotate, picture_box
from flowlight.io.images import WALL_COLOUR, auto_exposure, tone_map, write_image
from flowlight.io.scenefiles import load_scene
from flowlight.light import fixedfunction
from flowlight.light.frame import lit_run, settle_further_bounces
from flowlight.light.lpv_sampling import lpv_lights, lpv_vertex_colours
from flowlight.model.errors import FlowlightError
from flowlight.model.lpv import constants
from flowlight.model.objects import with_objects
from flowlight.model.scene import Scene
from flowlight.render.camera import Camera
from flowlight.render.renderer import Renderer, default_renderer
from flowlight.render.surfaces import OBJECT_ALBEDO, Surfaces, as_rgb, object_centre, object_lights, object_surfaces, outline_2d, static_vertex_colours, wall_surfaces
from flowlight.solve.simulation import Simulation

MODES = ("pixel", "fixed-function")
DEFAULT_SIZE = (512, 512)
"""Pixels (width, height) of a 3D image; a 2D one fits inside it with the grid's aspect."""
AUTO_PERCENTILE, AUTO_LEVEL = 50.0, 0.25
"""``exposure="auto"`` in 3D maps the median of the walls' vertex colours (lamps left out)
to x = 0.25: a mid-grey display (0.51 after sRGB). The 99th percentile the rule used
before left builtin:cornell dark (its bright ceiling under the lamp is 100 times the
median wall: the median wall came out at 36 of 255)."""


@dataclass
class Rendering:

    display: np.ndarray
    """(h, w, 3) uint8, tone mapped (what the PNG holds)."""
    linear: np.ndarray
    """(h, w, 3) float32, linear HDR before the tone map (what the EXR holds)."""
    position: np.ndarray
    """(h, w, 4) float32: the surface point (x, y, z) and the object id + 1 (0: background;
    1: walls or the 2D field; 2...: objects in 3D; in 2D 2 the outlines, 3... objects)."""
    normal: np.ndarray
    """(h, w, 4) float32: the normal used and the primitive (triangle) index."""
    exposure: float
    mode: str
    camera: Camera | None
    walls: Surfaces | None = None
    objects: list = field(default_factory=list)
    light_sets: list = field(default_factory=list)
    """The fixed-function mode's light set per object."""
    title: str = ""
    """The PNG's title (see :func:`write_rendering`)."""
    model: str = "flow"
    """The model drawn: ``flow`` or ``lpv``."""


def simulate(scene, iterations: int | None = None, tolerance: float | None = 1e-3, objects=(), model: str = "flow"):
    """The scene's light (with the objects' occlusion written in, the talk's dynamic
    objects): ``iterations`` steps, or run to ``tolerance`` (a FlowlightError if the
    run stops at its iteration limit first). With ``model="lpv"``, the coefficients of
    light propagation volumes instead, grid + (C, d + 1)."""
    if objects:
        scene = with_objects(scene, objects)
    with Simulation(scene, model=model) as sim:
        if iterations is not None:
            if iterations < 0:
                raise FlowlightError(f"iterations: {iterations} is negative")
            sim.run(int(iterations))
        else:
            _check_settled(sim.run_to(1e-3 if tolerance is None else tolerance), "light")
        return sim.coefficients if sim.variant.coefficients else sim.light


def lit_volume(scene, lights, tolerance: float = 1e-3, further_bounces: bool = False, max_frames: int = 200, model: str = "flow"):
    """The volume lit by direct lights (:mod:`flowlight.light.direct`): the flow of the
    scene's own emission plus the bounce of the lights off its walls (albedo), run to
    ``tolerance``, plus the direct light at every open cell: direct plus indirect.
    ``model="lpv"``: light propagation volumes lit the same way
    (:mod:`flowlight.light.lpv_frame`), returned as coefficients, grid + (C, d + 1), the
    direct light added as beams.

    With ``further_bounces`` the walls cast the volume's light again each frame, so the
    light is run frame by frame (4 x the grid's largest side iterations each) until the
    estimated distance to the steady state is at most ``tolerance``: ``d rho / (1 - rho)``,
    d the frame's change relative to the largest light, rho how much d shrank over the
    frame (DESIGN.md "Steady state and convergence"). A FlowlightError says, with the
    estimate, when ``max_frames`` frames do not get there."""
    sim = Simulation(scene, model=model)
    try:
        if further_bounces:
            lit = settle_further_bounces(sim, lights, tolerance, max_frames)
        else:
            result, lit = lit_run(sim, lights, lambda sim: sim.run_to(tolerance))
            _check_settled(result, "point-light")
        total = lit.total()
        return total.astype(np.float32)
    finally:
        sim.release()


def _check_settled(result, what: str) -> None:
    """A run to a tolerance that ran out of iterations first is an error, not a light."""
    if result.stopped_by == "max_iterations":
        raise FlowlightError(f"{what}: {result.iterations} iterations did not reach the tolerance (estimated error {result.estimated_error:.2e})")


def render(
    scene,
    light=None,
    *,
    object_light=None,
    mode: str = "pixel",
    camera: Camera | str | None = None,
    fudge: float = 1.0,
    exposure="auto",
    size=None,
    objects=(),
    object_albedo=OBJECT_ALBEDO,
    strategy: str = "nnls",
    lights_per_object: int = fixedfunction.MAX_LIGHTS,
    iterations: int | None = None,
    tolerance: float | None = 1e-3,
    out=None,
    ctx=None,
    renderer: Renderer | None = None,
    title: str | None = None,
    model: str = "flow",
) -> Rendering:
    """Render ``scene`` (a :class:`~flowlight.model.scene.Scene` or a source such as
    ``"builtin:cornell"``) lit by ``light`` (grid + (C,); None: simulated here with the
    objects' occlusion, see :func:`simulate`). In fixed-function mode each object's
    eight lights are reconstructed at its centre from ``object_light`` (None: ``light``,
    or, when the light is simulated here, the light without the objects: an object's own
    occlusion would black out its centre). ``size`` is (width, height) in pixels (None:
    :data:`DEFAULT_SIZE`); a 2D scene is drawn at the largest size inside it that keeps
    the grid's aspect (an 80x48 painting in 512x512 is 512x307). ``out`` (``.png`` or
    ``.exr``) is written with :func:`write_rendering`, the PNG titled ``title`` (None:
    the scene, mode and camera). ``ctx``: a moderngl context to draw on (the default is a
    headless EGL one).

    ``model="lpv"``: ``light`` and ``object_light`` are the coefficients of light
    propagation volumes (grid + (C, d + 1), a ``Simulation(model="lpv")``'s
    ``coefficients``; None: simulated here); there is no fudge factor, and the
    fixed-function lights are fitted (``nnls``) to the lpv shading."""
    if mode not in MODES:
        raise FlowlightError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    lpv = get_model(model).coefficients  # a model drawn from its coefficients (the lpv)
    if lpv and fudge != 1.0:
        raise FlowlightError(f"fudge: the lpv model reads the irradiance straight from its coefficients; it takes no fudge factor (got {fudge})")
    if lpv and strategy != "nnls":
        raise FlowlightError(f"strategy: the lpv model's eight lights are fitted to its shading (nnls), not {strategy!r}")
    if not math.isfinite(fudge):
        raise FlowlightError(f"fudge: {fudge} is not finite")
    if strategy not in fixedfunction.STRATEGIES:
        raise FlowlightError(f"strategy: {strategy!r} is not one of {', '.join(fixedfunction.STRATEGIES)}")
    if not isinstance(lights_per_object, (int, np.integer)) or not 1 <= lights_per_object <= fixedfunction.MAX_LIGHTS:
        raise FlowlightError(f"lights: {lights_per_object} per object; fixed-function hardware has 1 to {fixedfunction.MAX_LIGHTS}")
    try:
        # TypeError: not a sequence, or a part that is not a whole number; ValueError: not two parts
        width, height = (operator.index(v) for v in (DEFAULT_SIZE if size is None else size))
    except (TypeError, ValueError):
        raise FlowlightError(f"size: {size!r} is not (width, height) in whole pixels") from None
    if not (1 <= width <= 8192 and 1 <= height <= 8192):
        raise FlowlightError(f"size: {width}x{height} is outside 1..8192 pixels a side")
    out = Path(out) if out is not None else None
    if out is not None:
        check_image_path(out)
    source = scene if isinstance(scene, (str, Path)) else None
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if scene.dims == 2:
        width, height = fit_aspect(scene.shape, (width, height))
    if isinstance(camera, str):
        camera = Camera.parse(camera)
    objects = list(objects)
    if scene.dims == 3:  # bad objects are refused before any simulation
        surfaces = [object_surfaces(obj, object_albedo) for obj in objects]
    else:
        for obj in objects:
            outline_2d(obj)
    if light is None:
        light = simulate(scene, iterations, tolerance, objects, model)
        if objects and mode == "fixed-function" and object_light is None:
            object_light = simulate(scene, iterations, tolerance, model=model)
    light = np.asarray(light)
    object_light = light if object_light is None else np.asarray(object_light)
    for name, value in (("light", light), ("object_light", object_light)):
        if lpv:
            if value.shape[: scene.dims] != scene.shape or value.ndim != scene.dims + 2 or value.shape[-1] != scene.dims + 1:
                raise FlowlightError(f"{name}: shape {value.shape} does not fit the scene's grid {scene.shape} + (channels, {scene.dims + 1}) (the lpv model's coefficients)")
            as_rgb(value[(0,) * scene.dims][:, 0])  # 1 or 3 channels
        else:
            if value.shape[:-1] != scene.shape or value.ndim != scene.dims + 1:
                raise FlowlightError(f"{name}: shape {value.shape} does not fit the scene's grid {scene.shape} + (channels,)")
            as_rgb(value[(0,) * (value.ndim - 1)])  # 1 or 3 channels
    coefficients = light if lpv else None
    if lpv:
        # what the 2D view shows and the grid the 3D one reads: the mean intensity Y0 v0,
        # which is the shading of isotropic light (r0 = Y0)
        light = np.float32(constants(scene.dims)["Y0"]) * light[..., 0].astype(np.float32)
    walls = wall_surfaces(scene) if scene.dims == 3 else None
    if exposure == "auto":
        # from what the walls show (the same in both modes), else from the open cells
        # (lamps left out: they would set the exposure for themselves)
        lit = walls is not None and (~walls.emission.any(axis=1)).any()
        if lit:
            shown = lpv_vertex_colours(coefficients, walls) if lpv else static_vertex_colours(light, walls, fudge)
            exposure = auto_exposure(shown[~walls.emission.any(axis=1)], AUTO_PERCENTILE, AUTO_LEVEL)
        else:
            exposure = auto_exposure(light[np.asarray(scene.transmittance) > 0])
    try:
        exposure = float(exposure)
    except (TypeError, ValueError):  # None or a list; a word other than auto
        raise FlowlightError(f"exposure: {exposure!r} is not a number of stops or 'auto'") from None
    if not math.isfinite(exposure):
        raise FlowlightError(f"exposure: {exposure} is not finite")
    if renderer is None:
        renderer = Renderer(ctx) if ctx is not None else default_renderer()
    if scene.dims == 2:
        display, linear, position, normal = renderer.draw_2d(light, scene, objects, (width, height), exposure)
        result = Rendering(_quantise(display), linear[..., :3], position, normal, exposure, mode, None, title=title or _title(source, scene, mode, None, None if lpv else fudge))
    else:
        camera = camera or Camera()
        light_sets = []
        if mode == "fixed-function" and lpv:
            light_sets = [lpv_lights(object_light, object_centre(obj), int(lights_per_object)) for obj in objects]
        elif mode == "fixed-function":
            light_sets = [object_lights(object_light, obj, strategy, int(lights_per_object), fudge) for obj in objects]
        display, linear, position, normal = renderer.draw_3d(light, walls, surfaces, mode, camera, (width, height), fudge, exposure, light_sets, coefficients=coefficients)
        result = Rendering(_quantise(display), linear[..., :3], position, normal, exposure, mode, camera, walls, surfaces, light_sets, title or _title(source, scene, mode, camera, None if lpv else fudge))
    result.model = model
    if out is not None:
        write_rendering(out, result)
    return result


def fit_aspect(grid_shape, size) -> tuple[int, int]:
    """The largest (width, height) inside ``size`` with the aspect of a 2D grid
    ``(ny, nx)``, at least 1 pixel a side."""
    ny, nx = grid_shape
    width, height = size
    if width * ny > height * nx:  # the box is wider than the grid
        return max(1, round(height * nx / ny)), height
    return width, max(1, round(width * ny / nx))


def _title(source, scene: Scene, mode: str, camera: Camera | None, fudge: float | None) -> str:
    """The PNG's title; ``fudge`` None: the lpv model, which takes none (its model named instead)."""
    name = str(source) if source is not None else scene.name or "scene"
    grid = "x".join(str(n) for n in scene.shape[::-1])
    if camera is None:
        return f"{name} ({grid}): the light field"
    view = f"yaw {camera.yaw:g}, pitch {camera.pitch:g}" + (f", distance {camera.distance:g}" if camera.distance is not None else "")
    how = "lpv" if fudge is None else f"fudge {fudge:g}"
    return f"{name} ({grid}): {mode}, {how}, {view}"


def _quantise(display: np.ndarray) -> np.ndarray:
    return np.round(np.clip(display[..., :3], 0.0, 1.0) * 255.0).astype(np.uint8)


def check_image_path(out: Path) -> None:
    """Refuse, before any work, an output that is neither PNG nor EXR or whose folder is missing."""
    if out.suffix.lower() not in (".png", ".exr"):
        raise FlowlightError(f"{out}: expected a file ending in .png or .exr")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise FlowlightError(f"{out}: folder {folder} does not exist")


def annotated(result: Rendering) -> np.ndarray:
    """The display image with its title above and its colour bar below
    (:func:`flowlight.io.annotate.annotate`); the picture at ``picture_box``."""
    legend = [("wall", WALL_COLOUR)] if result.camera is None else []
    units = "colour = albedo x light + emission, in the scene's emission units" if result.camera is not None else None
    return annotate(result.display, result.title, result.exposure, tone_map=tone_map, legend=legend, **({"units": units} if units else {}))


def write_rendering(out, result: Rendering, annotate: bool = True) -> None:
    """PNG: the tone-mapped display image, annotated for people (:func:`annotated`; its
    ``flowlight:picture`` attribute gives the picture's box, which
    :func:`flowlight.io.images.read_picture` reads back), or alone with
    ``annotate=False``; EXR: the linear colour (float), never annotated."""
    out = Path(out)
    check_image_path(out)
    if out.suffix.lower() == ".png":
        if annotate:
            box = picture_box(result.display.shape[1], result.display.shape[0])
            write_image(out, annotated(result), attributes={PICTURE_ATTRIBUTE: " ".join(map(str, box))})
        else:
            write_image(out, result.display)
    else:
        write_image(out, result.linear.astype(np.float32), attributes={"flowlight:mode": result.mode, "flowlight:exposure": str(result.exposure)})
