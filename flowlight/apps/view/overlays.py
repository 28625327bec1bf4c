"""The 3D view's overlays: the slice view of the volume, the selected object's eight
lights as arrows, and the eight-light reconstruction's error as a false colour on it
and, with the slice view, per cell on the framed slice.

This module owns the overlay keys (:func:`press`: V, L, ; and ', 8, E, D; the session
passes on the keys it does not know; D's lag overlay is :mod:`flowlight.apps.view.lag`), the measures and pictures behind them, window
free (:func:`object_errors`, :func:`slice_errors`, :func:`false_colour`,
:func:`light_arrows`, :func:`slice_picture`, :func:`slice_error_picture`), and their drawing in the window (:class:`Overlays`: the atlas
as an imgui image from a moderngl texture with the current slice framed, the arrows
on imgui's foreground draw list projected with the camera, the error's scale in the
panel, and :func:`drawn_object_colours`, the fixed-function colours read back from the
very program the window draws the object with).

The overlays show the selected object (:attr:`ViewSession.selected_object`; none
selected: no arrows, no error). They cost nothing while off. The volume may stay on the
device (a :class:`~flowlight.apps.view.draw.DeviceVolume`, the resident display): then
the arrows sample its eight shell points there, the error overlay evaluates the normal
rule at the object's vertices there and reads back only those colours, and the slice
view reads the whole volume back once per changed frame while it is shown
(:func:`host_volume`).

The error is the eight-light study's measure (:mod:`flowlight.render.eightlights`,
:func:`flowlight.light.fixedfunction.reconstruction_error`): the absolute difference
between the fixed-function equation and the normal rule, relative to the largest
normal-rule light; here at each vertex of the object, its own normal the one tested,
the scale the largest light on the object (the per-pixel evaluation at its vertices).
Per cell (E with L), it is the study's own function at the framed slice's open cells.
"""

from __future__ import annotations

import numpy as np

from flowlight.apps.view import cascades as view_cascades
from flowlight.apps.view import colours as palette
from flowlight.apps.view import lag
from flowlight.apps.view import objects as view_objects
from flowlight.io.images import WALL_COLOUR, preview, srgb_decode
from flowlight.light import fixedfunction
from flowlight.model.atlas import atlas_columns
from flowlight.model.objects import Sphere
from flowlight.render import eightlights
from flowlight.render.camera import Camera
from flowlight.render.surfaces import Surfaces, object_vertex_colours, static_vertex_colours

ERROR_FULL_SCALE = 0.5
"""The false colour's top: an error of half the object's largest light (and above) is
red, as the eight-light study's picture (``error_preview``) is white at 0.5."""
ERROR_CELL_PIXELS = 8
"""Texels a cell of the per-cell error picture (imgui samples it linearly)."""
ARROW_LENGTH = 1.5
"""The brightest light's arrow, in object radii beyond the surface."""
SLICE_FRAME = 0xFF40D8FF  # imgui ABGR: the highlighted slice's frame, the light marker's yellow

# the overlay keys (session.SHORTCUTS shows them): key -> Settings field toggled
TOGGLES = {"l": "slices", "8": "arrows", "e": "errors", "d": "lag"}
LAG_REFUSED = "lag: not with cascades (the overlay solves one grid's steady state)"


def press(session, key: str) -> bool:
    """The overlay keys on ``session`` (a ViewSession): V walls per pixel / vertex
    colours, L the slice view, ; and ' the slice down, up (from the selected object's
    slice), 8 the eight-light arrows, E the error overlay, D the lag overlay
    (:mod:`flowlight.apps.view.lag`; the status line says what it shows; refused with
    cascades), X the cascades' extents (:mod:`flowlight.apps.view.cascades`). False for
    another key."""
    s = session.settings
    if key == "x":
        view_cascades.press(session)
    elif key == "d" and view_cascades.active(session) is not None:
        s.lag, session.status = False, LAG_REFUSED
    elif key == "v":
        s.walls = "vertex" if s.walls == "pixel" else "pixel"
    elif key in TOGGLES:
        setattr(s, TOGGLES[key], not getattr(s, TOGGLES[key]))
        if key == "d":
            session.status = lag.STATUS_ON if s.lag else lag.STATUS_OFF
    elif key in (";", "'"):
        nz = session.scene.shape[0]
        s.slice = min(max(shown_slice(session) + (1 if key == "'" else -1), 0), nz - 1)
    else:
        return False
    return True


def shown_slice(session) -> int:
    """The slice the slice view highlights: the one chosen, or (-1, none chosen yet)
    the one through the selected object's centre (the middle one, none selected)."""
    nz = session.scene.shape[0]
    if session.settings.slice >= 0:
        return min(session.settings.slice, nz - 1)
    obj = session.selected_object
    z = nz / 2 if obj is None else view_objects.centre(obj)[2]
    return int(min(max(np.floor(z), 0), nz - 1))


def host_volume(session, volume) -> np.ndarray:
    """``volume`` as an array with every cell's light, grid + (C,) float32 (what the slice
    view, the errors and a probe read): itself when read back whole already; read whole
    (:meth:`~flowlight.apps.view.session.ViewSession.whole_volume`) where it holds the
    sampled cells alone; a :class:`~flowlight.apps.view.draw.DeviceVolume` read back
    (the session's total light: the same frame)."""
    if not isinstance(volume, np.ndarray):
        return session.dyn.total_light(np.float32)
    return session.whole_volume() if session.sampled.partial else volume


# ------------------------------------------------------------------ measures
def object_errors(light: np.ndarray, lights: fixedfunction.LightSet, surfaces: Surfaces, fudge: float):
    """The eight-light error at each vertex of an object: the fixed-function equation's
    colour against the per-pixel evaluation there (the normal rule at the vertex, along
    its normal, times the albedo; :func:`static_vertex_colours`), the largest channel's
    absolute difference relative to the largest per-pixel colour on the object.
    Returns (per vertex (n,), max, mean); all 0 on an unlit object. ``light``: the
    volume, or a volume on the device (``light.vertex_colours(surfaces, fudge, keep=False)``:
    the per-pixel evaluation there, only the vertices' colours read back, the mesh not
    kept on the device)."""
    fitted = object_vertex_colours(lights, surfaces)
    if isinstance(light, np.ndarray):
        truth = static_vertex_colours(light, surfaces, fudge).astype(np.float64)
    else:
        truth = light.vertex_colours(surfaces, fudge, keep=False).astype(np.float64)  # a new mesh at each move
    (worst,), (mean,) = fixedfunction.relative_error(fitted[None], truth[None])
    scale = np.abs(truth).max()
    per_vertex = np.abs(fitted - truth).max(axis=1) / scale if scale > 0 else np.zeros(len(truth))
    return per_vertex, float(worst), float(mean)


def false_colour(values, full_scale: float = ERROR_FULL_SCALE) -> np.ndarray:
    """:func:`flowlight.apps.view.colours.false_colour`, its top the eight-light error's."""
    return palette.false_colour(values, full_scale)


def slice_errors(light: np.ndarray, transmittance, z: int, fudge: float):
    """The eight-light error per open cell of slice ``z``: the eight-light study's
    measure (:func:`flowlight.render.eightlights.eight_light_errors`, the ``corners``
    strategy with all eight lights: the reconstruction at the cell's centre against the
    normal rule there over 96 directions, relative to the largest L(n) at the cell), at
    the open cells of that slice alone. ``light``: the volume on the host, grid + (C,);
    ``transmittance``: the scene's. Returns the numpy indices (n, 3) of the cells and
    their max and mean errors, (n,) each."""
    transmittance = np.asarray(transmittance)
    only = np.zeros_like(transmittance)
    only[z] = transmittance[z]
    results = eightlights.eight_light_errors(light, only, strategies=("corners",), counts=(fixedfunction.MAX_LIGHTS,), fudge=fudge)
    return results[("corners", fixedfunction.MAX_LIGHTS)]


def slice_error_picture(shape, z: int, index, worst, full_scale: float = ERROR_FULL_SCALE) -> np.ndarray:
    """Slice ``z``'s per-cell errors (:func:`slice_errors`) in :func:`false_colour`,
    a pixel a cell (ny, nx, 3) 8-bit, as its tile in the slice view lies (y down); the
    cells not measured (walls) in the wall colour."""
    errors = eightlights.error_volume(shape, index, worst, worst)[z, ..., 0]
    measured = np.zeros(shape, bool)
    measured[tuple(np.asarray(index).T)] = True
    rgb = false_colour(errors, full_scale)
    rgb[~measured[z]] = WALL_COLOUR
    return np.round(rgb * 255).astype(np.uint8)


def linear_for_display(display, exposure: float) -> np.ndarray:
    """The linear colours that the renderer's tone map (``render/tonemap.glsl``) at
    ``exposure`` shows as ``display`` (in [0, 1), sRGB): so that an overlay goes
    through the fixed-function programs unchanged. (n, 3) float32."""
    d = np.clip(srgb_decode(np.asarray(display, np.float64)), 0.0, 0.996)
    return (-np.log1p(-d) / 2.0**exposure).astype(np.float32)


def light_arrows(lights: fixedfunction.LightSet, obj) -> list:
    """One arrow per directional light: (tail, head) in cells and the display colour.
    The head touches the object's surface on the light's side (a sphere's or a box's),
    the tail lies along the light's direction, its length beyond the surface in
    proportion to the light's brightness (the brightest ARROW_LENGTH radii, a box's
    largest half side); the colour is the light's, scaled to its largest channel."""
    colours = np.asarray(lights.colours, np.float64).reshape(len(lights.directions), -1)
    colours = np.repeat(colours, 3, axis=1) if colours.shape[1] == 1 else colours
    brightness = colours.max(axis=1)
    top = brightness.max() if len(brightness) and brightness.max() > 0 else 1.0
    centre, half = view_objects.centre(obj), view_objects.half_size(obj)
    radius = float(half.max())
    arrows = []
    for d, colour, b in zip(np.asarray(lights.directions, np.float64), colours, brightness):
        if isinstance(obj, Sphere):
            head = centre + radius * d
        else:  # where the ray from the box's centre along d leaves it
            with np.errstate(divide="ignore"):
                head = centre + d * np.min(np.where(np.abs(d) > 0, half / np.abs(d), np.inf))
        tail = head + ARROW_LENGTH * radius * (b / top) * d
        arrows.append((tail, head, colour / b if b > 0 else colour))
    return arrows


def project(camera: Camera, grid, rect, points) -> np.ndarray:
    """Points (n, 3) in cells to window pixels (n, 2) (x, y from the top left) in the
    view rectangle ``rect`` (x, y, w, h); NaN behind the camera."""
    x, y, w, h = rect
    clip = np.c_[np.asarray(points, np.float64), np.ones(len(points))] @ camera.view_projection(grid, w / h).T
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :2] / clip[:, 3:4]
    ndc[clip[:, 3] <= 0] = np.nan
    return np.c_[x + (ndc[:, 0] + 1) / 2 * w, y + (1 - ndc[:, 1]) / 2 * h]


def slice_picture(light, scene, exposure: float):
    """The volume as ``flowlight run``'s preview lays it out (the sliced atlas, the walls
    in the wall colour; :func:`flowlight.io.images.preview` without its labels): 8-bit
    RGB, and the pixel rectangle (x, y, w, h) of each slice's tile."""
    picture = preview(light, scene.transmittance, scene.dense_emission(), exposure=exposure, annotate=False)
    nz, ny, nx = scene.shape
    columns = atlas_columns(nz)
    scale = picture.shape[1] // (columns * nx)
    tiles = [((z % columns) * nx * scale, (z // columns) * ny * scale, nx * scale, ny * scale) for z in range(nz)]
    return picture, tiles


def drawn_object_colours(drawer, index: int, lights: fixedfunction.LightSet) -> np.ndarray:
    """The fixed-function colours at the ``index``-th object's vertices from the very
    program the window draws it with, its uniforms set as its draw sets them (the
    renderer's upload of ``lights``, the light set it was drawn with), read back by
    transform feedback: (n, 3) float32, linear."""
    import moderngl

    mesh = drawer.object_mesh(index)
    parts, n = mesh.parts, len(mesh.surfaces.positions)
    with drawer.renderer.current():
        drawer.renderer.set_lights(drawer.dynamic, lights, mesh.surfaces.albedo[0])
        vao = drawer.ctx.vertex_array(drawer.dynamic, [(parts["in_position"], "3f", "in_position"), (parts["in_normal"], "3f", "in_normal")])
        result = drawer.ctx.buffer(reserve=n * 12)
        try:
            vao.transform(result, mode=moderngl.POINTS, vertices=n)
            return np.frombuffer(result.read(), np.float32).reshape(n, 3).copy()
        finally:
            vao.release()
            result.release()


# ------------------------------------------------------------------ in the window
class Overlays:
    """The overlays' state in a window: what was measured for the frame shown, the
    slice view's texture."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.texture = None
        self._picture_key = (None, None)
        self.tiles: list = []
        self.lights = None  # the selected object's light set in the frame shown (fixed-function, arrows or errors)
        self.errors = None  # (per vertex, max, mean) when the error overlay is on and an object is selected
        self.error_texture = None  # the shown slice's per-cell error, with E and L both on
        self._error_key = (None, None, None)
        self.slice_error = None  # (slice, max, mean of the per-cell max) of that picture
        self._host = (None, None)  # (volume, its host array): read back once per volume shown
        self.lag = lag.LagOverlay(ctx)  # D: the frame's difference from the steady state

    def measure(self, session, volume, drawer) -> dict:
        """What this frame's draw needs (``drawer``: its objects set for this frame):
        each object's light set in the fixed-function mode, the selected object's when
        the arrows or the errors need it, and, with E, the per-vertex colours of the
        error overlay on the selected object, and with D the lag (measured again only
        where the light changed). Nothing measured while all is off."""
        s = session.settings
        if s.lag and view_cascades.active(session) is not None:  # a script's set: as D refuses it
            s.lag, session.status = False, LAG_REFUSED
        self.lag.measure(session)
        if not (s.slices and s.errors):  # the picture is made again when both are on again
            self.slice_error, self._error_key = None, (None, None, None)
        light_sets = session.light_sets(volume) if s.mode == "fixed-function" else None
        index, obj = session.selected, session.selected_object
        self.lights = self.errors = None
        if obj is not None and (light_sets is not None or s.arrows or s.errors):
            self.lights = light_sets[index] if light_sets is not None else session.object_lights(volume, index)
        colours = None
        if s.errors and self.lights is not None and drawer.object_mesh(index) is not None:
            self.errors = object_errors(volume, self.lights, drawer.object_mesh(index).surfaces, s.fudge)
            colours = {index: linear_for_display(false_colour(self.errors[0]), s.exposure)}
        return {"light_sets": light_sets, "object_colours": colours}

    def state(self, session) -> dict:
        """Plain data for the window's report and state."""
        s = session.settings
        out = {"walls": s.walls, "slices": s.slices, "slice": shown_slice(session), "arrows": s.arrows, "errors": s.errors}
        if self.errors is not None:
            out["error_max"], out["error_mean"] = self.errors[1], self.errors[2]
        if self.slice_error is not None:
            out["slice_error"] = {"slice": self.slice_error[0], "max": self.slice_error[1], "mean": self.slice_error[2]}
        out["lag"] = self.lag.state()
        out["cascades"] = view_cascades.state(session)
        if self.lights is not None:
            out["lights"] = {"directions": np.asarray(self.lights.directions).tolist(), "colours": np.asarray(self.lights.colours).tolist(),
                             "ambient": np.asarray(self.lights.ambient).tolist()}
        return out

    def panel(self, imgui, session) -> None:
        """The overlay lines of the controls panel, each short enough for a narrow
        panel: the walls' lighting, the toggles, the error's figures and its colour
        scale (0 to its top, the scale's meaning in its tooltip)."""
        s = session.settings
        on = {True: "on", False: "off"}
        imgui.text(f"walls {'per pixel' if s.walls == 'pixel' else 'vertex colours'} (V)")
        imgui.text(f"slices (L) {on[s.slices]}, lag (D) {on[s.lag]}")
        imgui.text(f"arrows (8) {on[s.arrows]}, error (E) {on[s.errors]}")
        if view_cascades.active(session) is not None:
            imgui.text(f"cascades {s.cascades} levels, extents (X) {on[s.extents]}")
        if self.errors is not None:
            imgui.text(f"error max {self.errors[1]:.3f}, mean {self.errors[2]:.3f}")
            top = f"{ERROR_FULL_SCALE:g}+"
            imgui.text("0")
            imgui.same_line()
            spacing = imgui.get_style().item_spacing.x
            palette.colour_scale(imgui, imgui.get_content_region_avail().x - imgui.calc_text_size(top).x - spacing, ERROR_FULL_SCALE)
            if imgui.is_item_hovered():
                imgui.set_tooltip(f"the eight-light error, 0 to {ERROR_FULL_SCALE:g} (and above) of the object's largest light")
            imgui.same_line()
            imgui.text(top)

    def slice_window(self, imgui, session, volume, rect, flags, left: float | None = None) -> None:
        """The slice view: the atlas, fitted into the top right of the 3D view below its
        mode line (at most 40% of its width, right of ``left`` where given, and as tall
        as leaves room, with E, for the framed slice's per-cell error and its scale
        under it), the shown slice framed."""
        s = session.settings
        if self._picture_key[0] is not volume or self._picture_key[1] != s.exposure:  # the volume itself held: no id reused
            picture, self.tiles = slice_picture(self._host_volume(session, volume), session.scene, s.exposure)
            self.texture = palette.nearest_texture(self.ctx, picture, self.texture)
            self._picture_key = (volume, s.exposure)
        x, y, w, h = rect
        style, z = imgui.get_style(), shown_slice(session)
        pad, gap = style.window_padding, style.item_spacing.x
        nz, ny, nx = session.scene.shape
        title = f"slices (L): slice {z}###slices (L)"
        line = imgui.get_text_line_height_with_spacing()
        if s.errors:
            self._slice_error_texture(session, volume, z)
            head = f"slice {z}: error per cell"
            texts = (f"0 {'':>3} {ERROR_FULL_SCALE / 2:g} {'':>3} {ERROR_FULL_SCALE:g}+", f"max {self.slice_error[1]:.3f}", f"mean {self.slice_error[2]:.3f}")
            group = max(imgui.calc_text_size(t).x for t in texts)
            error_size = ((4 * line - style.item_spacing.y) * nx / ny, 4 * line - style.item_spacing.y)  # beside the scale and three lines
            below, wide = 5 * line, max(imgui.calc_text_size(head).x, error_size[0] + gap + group)
        else:
            below, wide = 0.0, 0.0
        wide = max(wide, imgui.calc_text_size(title.split("###")[0]).x + 2 * style.frame_padding.x)
        tw, th = self.texture.size
        chrome = imgui.get_frame_height() + 2 * pad.y  # the title bar and the padding
        room = min(0.4 * w, x + w - 8 - (x if left is None else left) - 2 * pad.x)
        fit = max(min(room / tw, (h - 48.0 - chrome - below) / th), 1e-3)
        size = (tw * fit, th * fit)
        width = max(size[0], wide) + 2 * pad.x
        imgui.set_next_window_pos((x + w - width - 8, y + 40))
        imgui.set_next_window_size((width, size[1] + below + chrome))
        imgui.begin(title, None, flags)
        origin = imgui.get_cursor_screen_pos()
        imgui.image(imgui.ImTextureRef(self.texture.glo), size)
        tx, ty, tw_, th_ = self.tiles[z]
        draw = imgui.get_window_draw_list()
        draw.add_rect((origin.x + tx * fit, origin.y + ty * fit), (origin.x + (tx + tw_) * fit, origin.y + (ty + th_) * fit), SLICE_FRAME, 0.0, 3.0)
        if s.errors:  # with E: the framed slice's per-cell eight-light error beside its scale
            imgui.text(head)
            imgui.image(imgui.ImTextureRef(self.error_texture.glo), error_size)
            imgui.same_line()
            imgui.begin_group()
            palette.colour_scale(imgui, group, ERROR_FULL_SCALE)
            for text in texts:
                imgui.text(text)
            imgui.end_group()
        imgui.end()

    def _host_volume(self, session, volume) -> np.ndarray:
        """:func:`host_volume`, read back once per volume shown (the slice picture and
        the per-cell error share it)."""
        if self._host[0] is not volume:
            self._host = (volume, host_volume(session, volume))
        return self._host[1]

    def _slice_error_texture(self, session, volume, z: int) -> None:
        """The per-cell error of slice ``z`` (:func:`slice_errors`) as a texture, made
        again when the volume, the slice or the fudge changed."""
        fudge = session.settings.fudge
        if self._error_key[0] is volume and self._error_key[1:] == (z, fudge) and self.error_texture is not None and self.slice_error is not None:
            return
        index, worst, _ = slice_errors(self._host_volume(session, volume), session.scene.transmittance, z, fudge)
        picture = slice_error_picture(session.scene.shape, z, index, worst)
        picture = np.repeat(np.repeat(picture, ERROR_CELL_PIXELS, axis=0), ERROR_CELL_PIXELS, axis=1)  # sharp cells under imgui's linear filter
        self.error_texture = palette.nearest_texture(self.ctx, picture, self.error_texture)
        self._error_key = (volume, z, fudge)
        self.slice_error = (z, float(worst.max()) if len(worst) else 0.0, float(worst.mean()) if len(worst) else 0.0)

    def foreground(self, imgui, session, rect) -> None:
        """The lag overlay's window and the eight lights as arrows over the 3D view
        (when on)."""
        self.lag.window(imgui, rect)
        obj = session.selected_object
        if not session.settings.arrows or self.lights is None or obj is None:
            return
        draw = imgui.get_foreground_draw_list()
        arrows = light_arrows(self.lights, obj)
        ends = project(session.camera, session.scene.shape, rect, np.array([p for tail, head, _ in arrows for p in (tail, head)]))
        for i, (_, _, colour) in enumerate(arrows):
            tail, head = ends[2 * i], ends[2 * i + 1]
            if not np.isfinite(ends[2 * i : 2 * i + 2]).all():
                continue
            colour = palette.imgui_colour(colour)
            draw.add_line(tuple(tail), tuple(head), 0xFF000000, 5.0)
            draw.add_line(tuple(tail), tuple(head), colour, 3.0)
            along = head - tail
            length = np.linalg.norm(along)
            if length > 1:
                back, side = along / length * min(12.0, length / 2), np.array([-along[1], along[0]]) / length * 6.0
                draw.add_triangle_filled(tuple(head), tuple(head - back + side), tuple(head - back - side), colour)

    def release(self) -> None:
        self.lag.release()
        for texture in (self.texture, self.error_texture):
            if texture is not None:
                texture.release()
        self.texture = self.error_texture = None
        self._picture_key, self._error_key, self._host = (None, None), (None, None, None), (None, None)


__all__ = ["ERROR_FULL_SCALE", "Overlays", "drawn_object_colours", "false_colour", "light_arrows", "linear_for_display",
           "host_volume", "object_errors", "press", "project", "shown_slice", "slice_error_picture", "slice_errors", "slice_picture"]
