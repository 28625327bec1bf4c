"""The renderer: walls and objects lit by the light volume, per pixel or the way the
talk's fixed-function console would (DESIGN.md "Sampling the volume", "Fixed-function
emulation"); docs/render.md tells the whole story.

- ``mode="pixel"``: every fragment samples the volume with the normal rule at its own
  surface point (``shaders/render/pixel.frag`` with ``shaders/render/sample_volume.glsl``):
  ``colour = albedo * (Ss + F (Sn - Ss)) + emission``.
- ``mode="fixed-function"``: the walls get one colour per vertex, sampled on the host
  with :func:`flowlight.light.sampling.sample` and interpolated across each triangle
  (Gouraud); a dynamic object is lit by at most eight directional lights and an ambient
  colour from :func:`flowlight.light.fixedfunction.reconstruct`, evaluated per vertex in
  ``shaders/render/ff_object.vert``. The fragment shader (``shaders/render/ff.frag``) reads
  no volume texture.
- A 2D scene is drawn as its light field, sampled bilinearly per pixel, with the walls'
  outlines and the objects' outlines on top.

The walls are the unmerged faces of :func:`flowlight.render.meshes.wall_mesh` (one quad per
cell face) in both modes: each quad carries the albedo and emission of its solid cell,
and in fixed-function mode the vertex colours stay faithful to the volume.

The camera orbits a target: ``Camera(yaw, pitch, distance, target)``, written
``--camera yaw,pitch,distance[,tx,ty,tz]`` (degrees, degrees, cells; the target
defaults to the grid's centre). yaw 0 looks along +z; positive yaw swings the camera
towards +x; positive pitch raises it (towards y = 0, the ceiling) to look down.

The tone map is :func:`flowlight.io.images.tone_map`'s, done in the fragment shader:
``x = L * 2**exposure``, ``d = 1 - exp(-x)``, sRGB encoded; ``exposure="auto"`` picks it
from the light at the open cells. EXR output is the linear colour before the tone map.

Command line: ``flowlight render SCENE ...`` (:func:`add_arguments`, :func:`run`), or
``python -m flowlight.render SCENE ...``; ``python -m flowlight.render --ff-errors
SCENE`` measures the eight-light reconstruction's error at every open cell.
"""

from __future__ import annotations

import functools

import argparse
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flowlight.light import fixedfunction
from flowlight.model.atlas import atlas_columns, to_atlas
from flowlight.model.errors import FlowlightError
from flowlight.model.objects import Box, Sphere
from flowlight.render.meshes import wall_mesh, wall_outlines
from flowlight.io.images import WALL_COLOUR, auto_exposure, write_image
from flowlight import resources
from flowlight.light.sampling import sample

MODES = ("pixel", "fixed-function")
OBJECT_ALBEDO = (0.8, 0.8, 0.8)
WALL_LINE_COLOUR = (0.92, 0.92, 0.88)  # display space, 2D outlines
OBJECT_LINE_COLOUR = (1.0, 0.8, 0.2)
BACKGROUND = (0.0, 0.0, 0.0)
GLSL_VERSION = "#version 430"
SAMPLER_TYPES = {0x8B5D, 0x8B5E, 0x8B5F, 0x8B60, 0x8B62, 0x8DC1, 0x9108}  # GL_SAMPLER_1D.. 2D_ARRAY, 2D_MULTISAMPLE


# ------------------------------------------------------------------------------ camera
@dataclass(frozen=True)
class Camera:
    """An orbit camera around ``target`` (x, y, z cell units; None: the grid's centre)."""

    yaw: float = 0.0
    """Degrees about the vertical axis; 0 looks along +z, positive swings towards +x."""
    pitch: float = 12.0
    """Degrees above the target's horizontal plane (y points down in the grid)."""
    distance: float | None = None
    """Cells from the target; None: 1.75 times the grid's largest side."""
    target: tuple | None = None
    fov: float = 45.0
    """Vertical field of view, degrees."""

    def __post_init__(self):
        for name in ("yaw", "pitch", "fov"):
            if not math.isfinite(getattr(self, name)):
                raise FlowlightError(f"camera: {name} must be finite")
        if not -89.0 <= self.pitch <= 89.0:
            raise FlowlightError(f"camera: pitch {self.pitch} is outside [-89, 89] degrees")
        if self.distance is not None and not (math.isfinite(self.distance) and self.distance > 0):
            raise FlowlightError(f"camera: distance {self.distance} must be a positive number of cells")
        if not 1.0 <= self.fov <= 170.0:
            raise FlowlightError(f"camera: fov {self.fov} is outside [1, 170] degrees")
        if self.target is not None and (len(self.target) != 3 or not all(math.isfinite(v) for v in self.target)):
            raise FlowlightError(f"camera: target {self.target} is not three finite numbers")

    @classmethod
    def parse(cls, text: str) -> "Camera":
        """``yaw,pitch,distance`` or ``yaw,pitch,distance,tx,ty,tz``."""
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) not in (3, 6):
            raise FlowlightError(f"camera: {text!r} is not yaw,pitch,distance or yaw,pitch,distance,tx,ty,tz")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise FlowlightError(f"camera: {text!r} has a part that is not a number") from None
        return cls(values[0], values[1], values[2], tuple(values[3:]) if len(values) == 6 else None)

    def eye_and_target(self, grid) -> tuple[np.ndarray, np.ndarray]:
        nz, ny, nx = grid
        target = np.array(self.target if self.target is not None else (nx / 2, ny / 2, nz / 2), np.float64)
        distance = self.distance if self.distance is not None else 1.75 * max(grid)
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        offset = np.array([math.sin(yaw) * math.cos(pitch), -math.sin(pitch), -math.cos(yaw) * math.cos(pitch)])
        return target + distance * offset, target

    def view_projection(self, grid, aspect: float) -> np.ndarray:
        """The 4x4 matrix (row-major numpy) from (x, y, z) cells to clip space."""
        eye, target = self.eye_and_target(grid)
        forward = target - eye
        forward /= np.linalg.norm(forward)
        up = np.array([0.0, -1.0, 0.0])  # y = 0 is the ceiling
        side = np.cross(forward, up)
        side /= np.linalg.norm(side)
        true_up = np.cross(side, forward)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
        view[:3, 3] = -view[:3, :3] @ eye
        distance = np.linalg.norm(target - eye)
        near = max(0.05, distance - 2.0 * max(grid))
        far = distance + 2.0 * max(grid)
        f = 1.0 / math.tan(math.radians(self.fov) / 2)
        proj = np.zeros((4, 4))
        proj[0, 0], proj[1, 1] = f / aspect, f
        proj[2, 2], proj[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        proj[3, 2] = -1.0
        return proj @ view


# ------------------------------------------------------------------------------ meshes
@dataclass
class Surfaces:
    """Triangles with everything a mode needs per vertex: (n, 3) float32 arrays and
    (m, 3) int32 triangles."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    albedo: np.ndarray
    emission: np.ndarray


def wall_surfaces(scene) -> Surfaces:
    """The unmerged wall quads of a 3D scene, each with its solid cell's albedo (1 where
    the scene has none) and emission, as RGB."""
    mesh = wall_mesh(scene.transmittance, merge=False)
    quads = len(mesh.positions) // 4
    corners = mesh.positions.reshape(quads, 4, 3).astype(np.float64)
    normals = mesh.normals.reshape(quads, 4, 3)[:, 0].astype(np.float64)
    # the solid cell lies half a cell behind the face's centre, against the normal
    cell = np.floor(corners.mean(axis=1) - 0.5 * normals).astype(np.int64)
    index = (cell[:, 2], cell[:, 1], cell[:, 0])
    albedo = _rgb(scene.albedo[index]) if scene.albedo is not None else np.ones((quads, 3))
    emission = _rgb(scene.dense_emission()[index])
    return Surfaces(
        mesh.positions,
        mesh.normals,
        mesh.triangles,
        np.repeat(albedo, 4, axis=0).astype(np.float32),
        np.repeat(emission, 4, axis=0).astype(np.float32),
    )


def object_surfaces(obj, albedo=OBJECT_ALBEDO, segments: int = 24) -> Surfaces:
    """A 3D :class:`~flowlight.model.objects.Sphere` (a latitude-longitude mesh) or
    :class:`~flowlight.model.objects.Box` (six quads) with outward normals, wound
    counter-clockwise seen from outside."""
    if isinstance(obj, Sphere):
        if len(obj.centre) != 3:
            raise FlowlightError(f"sphere: centre {obj.centre} is not (x, y, z)")
        if not obj.radius > 0:
            raise FlowlightError(f"sphere: radius {obj.radius} must be positive")
        rings = max(4, segments // 2)
        theta = np.linspace(0.0, np.pi, rings + 1)
        phi = np.linspace(0.0, 2 * np.pi, segments + 1)
        t, p = np.meshgrid(theta, phi, indexing="ij")
        normals = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
        positions = np.asarray(obj.centre, np.float64) + obj.radius * normals
        tris = []
        width = segments + 1
        for r in range(rings):
            for s in range(segments):
                a, b, c, d = r * width + s, r * width + s + 1, (r + 1) * width + s, (r + 1) * width + s + 1
                tris += [(a, c, b), (b, c, d)]
        tris = np.array(tris, np.int32)
        # orient every triangle counter-clockwise seen from outside
        e = np.cross(positions[tris[:, 1]] - positions[tris[:, 0]], positions[tris[:, 2]] - positions[tris[:, 0]])
        outward = positions[tris].mean(axis=1) - np.asarray(obj.centre)
        flip = (e * outward).sum(axis=1) < 0
        tris[flip] = tris[flip][:, ::-1]
        # drop the degenerate triangles at the poles
        area = np.linalg.norm(np.cross(positions[tris[:, 1]] - positions[tris[:, 0]], positions[tris[:, 2]] - positions[tris[:, 0]]), axis=1)
        tris = tris[area > 1e-12 * obj.radius**2]
    elif isinstance(obj, Box):
        low, high = np.asarray(obj.low, np.float64), np.asarray(obj.high, np.float64)
        if low.shape != (3,) or high.shape != (3,):
            raise FlowlightError(f"box: low {obj.low} and high {obj.high} are not (x, y, z)")
        if not (high > low).all():
            raise FlowlightError(f"box: high {obj.high} must exceed low {obj.low} on every axis")
        positions, normals, tris = [], [], []
        for axis in range(3):
            others = [a for a in range(3) if a != axis]
            for side in (-1.0, 1.0):
                quad = []
                for u, v in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    point = np.empty(3)
                    point[axis] = high[axis] if side > 0 else low[axis]
                    point[others[0]] = (low, high)[u][others[0]]
                    point[others[1]] = (low, high)[v][others[1]]
                    quad.append(point)
                n = np.zeros(3)
                n[axis] = side
                base = len(positions)
                positions += quad
                normals += [n] * 4
                q = np.array(quad)
                order = [(0, 1, 2), (0, 2, 3)]
                if np.dot(np.cross(q[1] - q[0], q[2] - q[0]), n) < 0:
                    order = [(0, 2, 1), (0, 3, 2)]
                tris += [(base + a, base + b, base + c) for a, b, c in order]
        positions, normals, tris = np.array(positions), np.array(normals), np.array(tris, np.int32)
    else:
        raise FlowlightError(f"objects: {type(obj).__name__} is not a Sphere or a Box")
    n = len(positions)
    return Surfaces(
        positions.astype(np.float32),
        normals.astype(np.float32),
        tris,
        np.tile(np.asarray(albedo, np.float32), (n, 1)),
        np.zeros((n, 3), np.float32),
    )


def object_centre(obj) -> np.ndarray:
    if isinstance(obj, Sphere):
        return np.asarray(obj.centre, np.float64)
    return (np.asarray(obj.low, np.float64) + np.asarray(obj.high, np.float64)) / 2


def _rgb(values) -> np.ndarray:
    values = np.asarray(values, np.float64)
    if values.shape[-1] == 1:
        values = np.repeat(values, 3, axis=-1)
    if values.shape[-1] != 3:
        raise FlowlightError(f"light: {values.shape[-1]} channels; the renderer draws 1 (grey) or 3 (RGB)")
    return values


def static_vertex_colours(light, surfaces: Surfaces, fudge: float) -> np.ndarray:
    """Fixed-function static colours: the normal rule sampled on the host at each
    vertex, times the albedo, plus the emission: (n, 3) float64."""
    lit = _rgb(sample(light, surfaces.positions.astype(np.float64), surfaces.normals.astype(np.float64), fudge))
    return surfaces.albedo * lit + surfaces.emission


def object_lights(light, obj, strategy: str = "nnls", count: int = fixedfunction.MAX_LIGHTS, fudge: float = 1.0):
    """The ambient and at most eight directional lights for an object, reconstructed
    from the volume at its centre."""
    return fixedfunction.reconstruct(light, object_centre(obj), strategy, count, fudge)


def object_vertex_colours(lights, surfaces: Surfaces) -> np.ndarray:
    """The fixed-function equation at the object's vertices on the host: (n, 3) float64."""
    return _rgb(fixedfunction.evaluate(lights, surfaces.normals.astype(np.float64))) * surfaces.albedo


# ---------------------------------------------------------------------- GL: the renderer
def _gl():
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a dependency
        raise FlowlightError(f"render: moderngl is not available ({exc})") from None
    return moderngl


def create_context():
    """A headless OpenGL 4.3+ context through EGL (Mesa llvmpipe on a machine without a GPU)."""
    from flowlight.backends.gl import create_context as create_headless

    return create_headless(require=430)


def _current(method):
    """Run a Renderer method with its context current (only the outermost call enters)."""

    @functools.wraps(method)
    def run(self, *args, **kwargs):
        if self._depth:
            return method(self, *args, **kwargs)
        self._depth += 1
        try:
            with self.ctx:
                return method(self, *args, **kwargs)
        finally:
            self._depth -= 1

    return run


class Renderer:
    """Programs and uploads on one GL context (its own headless one, or the one passed
    in, such as the classroom demo's window). Programs are compiled once per
    specialisation. Each public method makes the context current for its duration
    (``with ctx:``, once at the outermost call: moderngl's ``with`` leaves no context
    current on exit, as the GL backend's calls do too); a draw binds the previously
    bound framebuffer again when it ends."""

    def __init__(self, ctx=None):
        self._owns_context = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        self._programs = {}
        self._depth = 0
        with self.ctx:
            self._init_gl()

    def _init_gl(self):
        # a headless EGL context has no complete default framebuffer, and a draw, even
        # a transform feedback one with rasterisation off, needs one bound
        self._scratch = self.ctx.simple_framebuffer((1, 1))

    @_current
    def program(self, vertex: str, fragment: str | None = None, defines: dict | None = None, varyings=()):
        key = (vertex, fragment, tuple(sorted((defines or {}).items())), tuple(varyings))
        if key not in self._programs:
            self._programs[key] = resources.glsl_program(self.ctx, vertex, fragment, version=GLSL_VERSION, defines=defines, varyings=varyings)
        return self._programs[key]

    # -- uploads: one place where arrays go to the device
    @_current
    def upload_volume(self, light, transmittance=None, emission=None):
        """The light as one RGBA32F texture: a 2D field as is, a 3D volume as the DESIGN
        atlas (no gutters); alpha is the wall mask (solid and not emitting). Returns
        (texture, grid (nx, ny, nz), columns)."""
        light = np.asarray(light)
        if light.ndim not in (3, 4):
            raise FlowlightError(f"light: expected a 2D or 3D field with channels, got shape {light.shape}")
        if not np.isfinite(light).all():
            raise FlowlightError("light: has Inf or NaN values")
        rgba = np.zeros(light.shape[:-1] + (4,), np.float32)
        rgba[..., :3] = _rgb(light)
        if transmittance is not None:
            wall = np.asarray(transmittance) == 0
            if emission is not None:
                wall &= ~np.asarray(emission).any(axis=-1)
            rgba[..., 3] = wall
        if light.ndim == 4:
            nz, ny, nx = light.shape[:3]
            columns = atlas_columns(nz)
            image = to_atlas(rgba, columns)
        else:
            (ny, nx), nz, columns = light.shape[:2], 1, 1
            image = rgba
        limit = self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384)
        if max(image.shape[:2]) > limit:
            raise FlowlightError(f"light: the atlas is {image.shape[1]}x{image.shape[0]}, over this GL's {limit} texels")
        texture = self.ctx.texture((image.shape[1], image.shape[0]), 4, np.ascontiguousarray(image).tobytes(), dtype="f4")
        moderngl = _gl()
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return texture, (nx, ny, nz), columns

    def _buffer(self, array, dtype="f4"):
        return self.ctx.buffer(np.ascontiguousarray(array, dtype=dtype).tobytes())

    def _vao(self, program, arrays: dict, triangles=None):
        """A vertex array from named float32 attribute arrays (only those the program uses)."""
        content, buffers = [], []
        for name, array in arrays.items():
            if name not in program:
                continue
            array = np.asarray(array, np.float32)
            buf = self._buffer(array)
            buffers.append(buf)
            content.append((buf, f"{array.shape[1]}f", name))
        index = self._buffer(triangles, "i4") if triangles is not None else None
        if index is not None:
            buffers.append(index)
        vao = self.ctx.vertex_array(program, content, index_buffer=index, index_element_size=4)
        return vao, buffers

    def _framebuffer(self, size):
        textures = [self.ctx.texture(size, 4, dtype="f4") for _ in range(4)]
        depth = self.ctx.depth_renderbuffer(size)
        return self.ctx.framebuffer(color_attachments=textures, depth_attachment=depth), textures + [depth]

    def _restore(self, previous):
        """Bind back what was bound before a draw (the window's screen when a context is
        passed in), so the caller's state survives and our framebuffer is unbound."""
        (previous if previous is not None else self._scratch).use()

    @staticmethod
    def _read(fbo, size):
        out = []
        for attachment in range(4):
            data = np.frombuffer(fbo.read(attachment=attachment, components=4, dtype="f4"), np.float32)
            out.append(np.flipud(data.reshape(size[1], size[0], 4)).copy())  # row 0 at the top
        return out

    @staticmethod
    def _set(program, name, value):
        if name in program:
            program[name].value = value

    # -- sampling points (tests, cross-checks)
    @_current
    def sample_points(self, light, points, normals=None, fudge: float = 1.0) -> np.ndarray:
        """The GLSL sampler (``render/sample_volume.glsl``) at ``points`` (n, d), with the normal
        rule when ``normals`` are given; read back by transform feedback: (n, 3) float32."""
        light = np.asarray(light)
        dims = light.ndim - 1
        points = np.asarray(points, np.float32).reshape(-1, dims)
        if normals is None:  # fudge 0: Ss + 0 (Sn - Ss) is Ss exactly
            normals, fudge = np.zeros_like(points), 0.0
        normals = np.asarray(normals, np.float32).reshape(-1, dims)
        program = self.program("render/sample_probe.vert", defines={"DIMS": dims}, varyings=("out_value",))
        texture, grid, columns = self.upload_volume(light)
        vao, buffers = self._vao(program, {"in_point": points, "in_normal": normals})
        result = self.ctx.buffer(reserve=max(1, len(points)) * 12)
        try:
            program["u_volume"].value = 0
            self._set(program, "u_grid", grid)
            self._set(program, "u_columns", columns)
            self._set(program, "u_fudge", float(fudge))
            texture.use(0)
            self._scratch.use()
            vao.transform(result, mode=_gl().POINTS, vertices=len(points))
            return np.frombuffer(result.read(), np.float32).reshape(-1, 3)[: len(points)].copy()
        finally:
            for obj in buffers + [vao, result, texture]:
                obj.release()

    @_current
    def ff_object_colours(self, lights, surfaces: Surfaces) -> np.ndarray:
        """The fixed-function vertex shader's colours at the object's vertices, read back
        by transform feedback: (n, 3) float32."""
        program = self.program("render/ff_object.vert", defines={"MAX_LIGHTS": fixedfunction.MAX_LIGHTS}, varyings=("v_colour",))
        vao, buffers = self._vao(program, {"in_position": surfaces.positions, "in_normal": surfaces.normals})
        result = self.ctx.buffer(reserve=len(surfaces.positions) * 12)
        try:
            self._set_lights(program, lights, surfaces.albedo[0])
            self._scratch.use()
            vao.transform(result, mode=_gl().POINTS, vertices=len(surfaces.positions))
            return np.frombuffer(result.read(), np.float32).reshape(-1, 3).copy()
        finally:
            for obj in buffers + [vao, result]:
                obj.release()

    @_current
    def pixel_colours_at_vertices(self, light, surfaces: Surfaces, fudge: float = 1.0) -> np.ndarray:
        """The per-pixel fragment shader evaluated exactly at each vertex (each vertex
        drawn as a one-pixel point, ``render/probe.vert``): (n, 3) float32 linear."""
        n = len(surfaces.positions)
        width = min(n, 1024)
        size = (width, -(-n // width))
        program = self.program("render/probe.vert", "render/pixel.frag", defines={"DIMS": 3})
        texture, grid, columns = self.upload_volume(light)
        vao, buffers = self._vao(
            program,
            {"in_position": surfaces.positions, "in_normal": surfaces.normals, "in_albedo": surfaces.albedo, "in_emission": surfaces.emission},
        )
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        try:
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            self.ctx.disable(_gl().DEPTH_TEST | _gl().CULL_FACE)
            program["u_volume"].value = 0
            self._set(program, "u_grid", grid)
            self._set(program, "u_columns", columns)
            self._set(program, "u_fudge", float(fudge))
            self._set(program, "u_exposure", 0.0)
            self._set(program, "u_object_id", 0.0)
            self._set(program, "u_probe_size", size)
            texture.use(0)
            vao.render(mode=_gl().POINTS, vertices=n)  # no index buffer use: one point per vertex
            linear = np.frombuffer(fbo.read(attachment=1, components=4, dtype="f4"), np.float32).reshape(size[1], size[0], 4)
            return linear.reshape(-1, 4)[:n, :3].copy()
        finally:
            self._restore(previous)  # never release the bound framebuffer
            for obj in buffers + attachments + [vao, fbo, texture]:
                obj.release()

    def _set_lights(self, program, lights, albedo):
        directions = np.asarray(lights.directions, np.float64)
        if len(directions) > fixedfunction.MAX_LIGHTS:
            raise FlowlightError(f"lights: {len(directions)} directional lights; fixed-function hardware has at most {fixedfunction.MAX_LIGHTS}")
        if directions.ndim != 2 or (len(directions) and directions.shape[1] != 3):
            raise FlowlightError(f"lights: directions of shape {directions.shape} are not (k, 3)")
        k = len(directions)
        d = np.zeros((fixedfunction.MAX_LIGHTS, 3), np.float32)
        c = np.zeros((fixedfunction.MAX_LIGHTS, 3), np.float32)
        d[:k] = directions
        c[:k] = _rgb(np.asarray(lights.colours, np.float64).reshape(k, -1)) if k else 0.0
        self._set(program, "u_light_count", k)
        program["u_light_directions"].write(d.tobytes())
        program["u_light_colours"].write(c.tobytes())
        self._set(program, "u_ambient", tuple(float(v) for v in _rgb(np.asarray(lights.ambient, np.float64).reshape(1, -1))[0]))
        self._set(program, "u_albedo", tuple(float(v) for v in albedo))

    # -- whole images
    @_current
    def draw_3d(self, light, walls: Surfaces, objects: list, mode: str, camera: Camera, size, fudge: float, exposure: float, light_sets=None):
        """Render walls and objects; returns the four attachments (h, w, 4) float32, row 0
        at the top: display, linear, position + id, normal + primitive id."""
        moderngl = _gl()
        grid = light.shape[:3]
        matrix = camera.view_projection(grid, size[0] / size[1]).T.astype(np.float32).tobytes()  # column-major
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        released = list(attachments)
        texture = None
        try:
            fbo.use()
            fbo.clear(*BACKGROUND, 0.0, depth=1.0)
            self.ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            self.ctx.front_face = "ccw"
            self.ctx.cull_face = "back"
            if mode == "pixel":
                program = self.program("render/pixel.vert", "render/pixel.frag", defines={"DIMS": 3})
                texture, grid_uniform, columns = self.upload_volume(light)
                released.append(texture)
                texture.use(0)
                program["u_volume"].value = 0
                self._set(program, "u_grid", grid_uniform)
                self._set(program, "u_columns", columns)
                self._set(program, "u_fudge", float(fudge))
                self._set(program, "u_exposure", float(exposure))
                program["u_view_projection"].write(matrix)
                for object_id, surf in enumerate([walls] + objects):
                    if len(surf.triangles) == 0:
                        continue
                    vao, buffers = self._vao(
                        program,
                        {"in_position": surf.positions, "in_normal": surf.normals, "in_albedo": surf.albedo, "in_emission": surf.emission},
                        surf.triangles,
                    )
                    released += buffers + [vao]
                    self._set(program, "u_object_id", float(object_id))
                    vao.render(moderngl.TRIANGLES)
            else:
                static = self.program("render/ff_static.vert", "render/ff.frag")
                static["u_view_projection"].write(matrix)
                self._set(static, "u_exposure", float(exposure))
                self._set(static, "u_object_id", 0.0)
                if len(walls.triangles):
                    colours = static_vertex_colours(light, walls, fudge)
                    vao, buffers = self._vao(static, {"in_position": walls.positions, "in_normal": walls.normals, "in_colour": colours}, walls.triangles)
                    released += buffers + [vao]
                    vao.render(moderngl.TRIANGLES)
                dynamic = self.program("render/ff_object.vert", "render/ff.frag", defines={"MAX_LIGHTS": fixedfunction.MAX_LIGHTS})
                dynamic["u_view_projection"].write(matrix)
                self._set(dynamic, "u_exposure", float(exposure))
                for object_id, (surf, lights) in enumerate(zip(objects, light_sets), start=1):
                    self._set_lights(dynamic, lights, surf.albedo[0])
                    self._set(dynamic, "u_object_id", float(object_id))
                    vao, buffers = self._vao(dynamic, {"in_position": surf.positions, "in_normal": surf.normals}, surf.triangles)
                    released += buffers + [vao]
                    vao.render(moderngl.TRIANGLES)
            return self._read(fbo, size)
        finally:
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            self._restore(previous)  # never release the bound framebuffer
            for obj in released + [fbo]:
                obj.release()

    @_current
    def draw_2d(self, light, scene, objects: list, size, exposure: float):
        """The 2D view: the field, the walls' outlines, the objects' outlines."""
        moderngl = _gl()
        previous = self.ctx.fbo
        fbo, attachments = self._framebuffer(size)
        released = list(attachments)
        try:
            fbo.use()
            fbo.clear(*BACKGROUND, 0.0, depth=1.0)
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            field_program = self.program("render/field2d.vert", "render/field2d.frag", defines={"DIMS": 2})
            texture, grid, columns = self.upload_volume(light, scene.transmittance, scene.dense_emission())
            released.append(texture)
            texture.use(0)
            field_program["u_volume"].value = 0
            self._set(field_program, "u_grid", grid)
            self._set(field_program, "u_columns", columns)
            self._set(field_program, "u_exposure", float(exposure))
            self._set(field_program, "u_viewport", (float(size[0]), float(size[1])))
            self._set(field_program, "u_wall_colour", tuple(float(v) for v in WALL_COLOUR))
            self._set(field_program, "u_object_id", 0.0)
            vao = self.ctx.vertex_array(field_program, [])
            released.append(vao)
            vao.render(moderngl.TRIANGLES, vertices=3)
            lines = self.program("render/lines.vert", "render/lines.frag")
            self._set(lines, "u_grid_size", (float(grid[0]), float(grid[1])))
            outlines = [(wall_outlines(scene.transmittance).reshape(-1, 2), WALL_LINE_COLOUR, 1.0)]
            for object_id, obj in enumerate(objects, start=2):
                outlines.append((_outline_2d(obj), OBJECT_LINE_COLOUR, float(object_id)))
            for points, colour, object_id in outlines:
                if len(points) == 0:
                    continue
                self._set(lines, "u_colour", colour)
                self._set(lines, "u_object_id", object_id)
                vao, buffers = self._vao(lines, {"in_point": points})
                released += buffers + [vao]
                vao.render(moderngl.LINES)
            return self._read(fbo, size)
        finally:
            self._restore(previous)  # never release the bound framebuffer
            for obj in released + [fbo]:
                obj.release()

    @_current
    def release(self):
        for program in self._programs.values():
            program.release()
        self._programs.clear()
        self._scratch.release()
        if self._owns_context:
            self.ctx.release()


def _outline_2d(obj, segments: int = 48) -> np.ndarray:
    """Line-segment end points (2k, 2) of a 2D object's outline."""
    if isinstance(obj, Sphere):
        if len(obj.centre) != 2:
            raise FlowlightError(f"sphere: centre {obj.centre} is not (x, y) in a 2D scene")
        a = np.linspace(0, 2 * np.pi, segments + 1)
        ring = np.asarray(obj.centre, np.float64) + obj.radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    elif isinstance(obj, Box):
        (x0, y0), (x1, y1) = obj.low, obj.high
        ring = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], np.float64)
    else:
        raise FlowlightError(f"objects: {type(obj).__name__} is not a Sphere or a Box")
    return np.stack([ring[:-1], ring[1:]], axis=1).reshape(-1, 2)


_DEFAULT: Renderer | None = None


def default_renderer() -> Renderer:
    """One renderer on a headless context, made on first use and kept."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Renderer()
    return _DEFAULT


# ----------------------------------------------------------------------------- render()
@dataclass
class Rendering:
    """A rendered image and what it was made from."""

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


def simulate(scene, iterations: int | None = None, tolerance: float | None = 1e-3, objects=()):
    """The scene's light (with the objects' occlusion written in, the talk's dynamic
    objects): ``iterations`` steps, or run to ``tolerance``."""
    from flowlight.model.objects import with_objects
    from flowlight.solve.simulation import Simulation

    if objects:
        scene = with_objects(scene, objects)
    with Simulation(scene) as sim:
        if iterations is not None:
            if iterations < 0:
                raise FlowlightError(f"iterations: {iterations} is negative")
            sim.run(int(iterations))
        else:
            sim.run_to(1e-3 if tolerance is None else tolerance)
        return sim.light


def lit_volume(scene, lights, tolerance: float = 1e-3, further_bounces: bool = False):
    """The volume lit by direct lights (:mod:`flowlight.light.direct`): the flow of the
    scene's own emission plus the bounce of the lights off its walls (albedo), run to
    ``tolerance``, plus the direct light at every open cell: direct plus indirect."""
    from flowlight.light.frame import LitSimulation
    from flowlight.solve.simulation import Simulation

    lit = LitSimulation(Simulation(scene), lights, further_bounces=further_bounces)
    if further_bounces:
        for _ in range(200):
            before = lit.sim.light
            lit.frame(max(scene.shape) * 4)
            if np.abs(lit.sim.light - before).max() <= tolerance * max(float(np.abs(before).max()), 1e-30):
                break
    else:
        lit.sim.set_scene(scene.replace(emission=lit.frame_emission()))
        lit.sim.run_to(tolerance)
    total = lit.total_light().astype(np.float32)
    lit.sim.release()
    return total


def render(
    scene,
    light=None,
    *,
    object_light=None,
    mode: str = "pixel",
    camera: Camera | str | None = None,
    fudge: float = 1.0,
    exposure="auto",
    size=(512, 512),
    objects=(),
    object_albedo=OBJECT_ALBEDO,
    strategy: str = "nnls",
    lights_per_object: int = fixedfunction.MAX_LIGHTS,
    iterations: int | None = None,
    tolerance: float | None = 1e-3,
    out=None,
    ctx=None,
    renderer: Renderer | None = None,
) -> Rendering:
    """Render ``scene`` (a :class:`~flowlight.model.scene.Scene` or a source such as
    ``"builtin:cornell"``) lit by ``light`` (grid + (C,); None: simulated here with the
    objects' occlusion, see :func:`simulate`). In fixed-function mode each object's
    eight lights are reconstructed at its centre from ``object_light`` (None: ``light``,
    or, when the light is simulated here, the light without the objects: an object's own
    occlusion would black out its centre). ``size`` is (width, height) in pixels. ``out`` (``.png`` or
    ``.exr``) is written with :func:`flowlight.io.images.write_image`. ``ctx``: a moderngl
    context to draw on (the default is a headless EGL one)."""
    from flowlight.model.scene import Scene
    from flowlight.io.scenefiles import load_scene

    if mode not in MODES:
        raise FlowlightError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    if not math.isfinite(fudge):
        raise FlowlightError(f"fudge: {fudge} is not finite")
    if strategy not in fixedfunction.STRATEGIES:
        raise FlowlightError(f"strategy: {strategy!r} is not one of {', '.join(fixedfunction.STRATEGIES)}")
    if not isinstance(lights_per_object, (int, np.integer)) or not 1 <= lights_per_object <= fixedfunction.MAX_LIGHTS:
        raise FlowlightError(f"lights: {lights_per_object} per object; fixed-function hardware has 1 to {fixedfunction.MAX_LIGHTS}")
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise FlowlightError(f"size: {size!r} is not (width, height)") from None
    if not (1 <= width <= 8192 and 1 <= height <= 8192):
        raise FlowlightError(f"size: {width}x{height} is outside 1..8192 pixels a side")
    out = Path(out) if out is not None else None
    if out is not None:
        _check_out(out)
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if isinstance(camera, str):
        camera = Camera.parse(camera)
    objects = list(objects)
    if scene.dims == 3:  # bad objects are refused before any simulation
        surfaces = [object_surfaces(obj, object_albedo) for obj in objects]
    else:
        for obj in objects:
            _outline_2d(obj)
    if light is None:
        light = simulate(scene, iterations, tolerance, objects)
        if objects and mode == "fixed-function" and object_light is None:
            object_light = simulate(scene, iterations, tolerance)
    light = np.asarray(light)
    object_light = light if object_light is None else np.asarray(object_light)
    for name, value in (("light", light), ("object_light", object_light)):
        if value.shape[:-1] != scene.shape or value.ndim != scene.dims + 1:
            raise FlowlightError(f"{name}: shape {value.shape} does not fit the scene's grid {scene.shape} + (channels,)")
        _rgb(value[(0,) * (value.ndim - 1)])  # 1 or 3 channels
    walls = wall_surfaces(scene) if scene.dims == 3 else None
    if exposure == "auto":
        # from what the walls show (the same in both modes), else from the open cells
        # (lamps left out: they would set the exposure for themselves)
        lit = walls is not None and (~walls.emission.any(axis=1)).any()
        seen = static_vertex_colours(light, walls, fudge)[~walls.emission.any(axis=1)] if lit else light[np.asarray(scene.transmittance) > 0]
        exposure = auto_exposure(seen)
    try:
        exposure = float(exposure)
    except (TypeError, ValueError):
        raise FlowlightError(f"exposure: {exposure!r} is not a number of stops or 'auto'") from None
    if not math.isfinite(exposure):
        raise FlowlightError(f"exposure: {exposure} is not finite")
    if renderer is None:
        renderer = Renderer(ctx) if ctx is not None else default_renderer()
    if scene.dims == 2:
        display, linear, position, normal = renderer.draw_2d(light, scene, objects, (width, height), exposure)
        result = Rendering(_quantise(display), linear[..., :3], position, normal, exposure, mode, None)
    else:
        camera = camera or Camera()
        light_sets = []
        if mode == "fixed-function":
            light_sets = [object_lights(object_light, obj, strategy, int(lights_per_object), fudge) for obj in objects]
        display, linear, position, normal = renderer.draw_3d(light, walls, surfaces, mode, camera, (width, height), fudge, exposure, light_sets)
        result = Rendering(_quantise(display), linear[..., :3], position, normal, exposure, mode, camera, walls, surfaces, light_sets)
    if out is not None:
        write_rendering(out, result)
    return result


def _quantise(display: np.ndarray) -> np.ndarray:
    return np.round(np.clip(display[..., :3], 0.0, 1.0) * 255.0).astype(np.uint8)


def _check_out(out: Path) -> None:
    if out.suffix.lower() not in (".png", ".exr"):
        raise FlowlightError(f"{out}: expected a file ending in .png or .exr")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise FlowlightError(f"{out}: folder {folder} does not exist")


def write_rendering(out, result: Rendering) -> None:
    """PNG: the tone-mapped display image; EXR: the linear colour (float)."""
    out = Path(out)
    _check_out(out)
    if out.suffix.lower() == ".png":
        write_image(out, result.display)
    else:
        write_image(out, result.linear.astype(np.float32), attributes={"flowlight:mode": result.mode, "flowlight:exposure": str(result.exposure)})


# ------------------------------------------------------------------ the eight-light error
def corner_errors(light, positions, count: int = fixedfunction.MAX_LIGHTS, fudge: float = 1.0, normals=None):
    """:func:`flowlight.light.fixedfunction.reconstruction_error` for the ``corners`` strategy,
    vectorised over positions (n, 3): (max, mean) relative errors, each (n,)."""
    positions = np.asarray(positions, np.float64)
    dims = positions.shape[-1]
    test = fixedfunction.sphere_normals(dims, 96) if normals is None else np.asarray(normals, np.float64)
    dirs = fixedfunction.corner_directions(dims)  # (8, d)
    pts = positions[:, None, :]
    values = sample(light, np.broadcast_to(pts, (len(positions), len(dirs), dims)), np.broadcast_to(dirs, (len(positions), len(dirs), dims)), fudge)  # (n, 8, C)
    ambient = values.min(axis=1)  # (n, C)
    overlap = np.maximum(0.0, dirs @ dirs.T).sum(axis=1)
    colours = (values - ambient[:, None]) / overlap[None, :, None]  # (n, 8, C)
    lambert = np.maximum(0.0, test @ dirs.T)  # (m, 8)
    if count < len(dirs):
        # keep the brightest ``count`` lights (stable order, like reconstruct's argsort)
        order = np.argsort(-colours.sum(axis=2), axis=1, kind="stable")
        keep = np.zeros(colours.shape[:2], bool)
        np.put_along_axis(keep, order[:, :count], True, axis=1)
        colours = colours * keep[:, :, None]
    fitted = ambient[:, None, :] + np.einsum("mk,nkc->nmc", lambert, colours)  # (n, m, C)
    truth = sample(light, np.broadcast_to(pts, (len(positions), len(test), dims)), np.broadcast_to(test, (len(positions), len(test), dims)), fudge)
    diff = np.abs(fitted - truth)
    scale = np.abs(truth).reshape(len(positions), -1).max(axis=1)
    safe = np.where(scale > 0, scale, 1.0)
    worst = np.where(scale > 0, diff.reshape(len(positions), -1).max(axis=1) / safe, 0.0)
    mean = np.where(scale > 0, diff.reshape(len(positions), -1).mean(axis=1) / safe, 0.0)
    return worst, mean


def open_cell_centres(transmittance, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The numpy indices (n, d) and (x, y[, z]) centres (n, d) of the open cells, every
    ``stride``-th cell along each axis."""
    t = np.asarray(transmittance)
    mask = t > 0
    if stride > 1:
        keep = np.zeros_like(mask)
        keep[tuple(slice(None, None, stride) for _ in range(t.ndim))] = True
        mask &= keep
    index = np.argwhere(mask)
    return index, index[:, ::-1] + 0.5


def eight_light_errors(light, transmittance, strategies=fixedfunction.STRATEGIES, counts=range(1, 9), fudge: float = 1.0, nnls_stride: int = 2, chunk: int = 2048):
    """The reconstruction's error against the normal rule at the open cells, per strategy
    and number of lights. ``corners`` is measured at every open cell (vectorised);
    ``nnls`` (a greedy fit per cell, much slower) at every ``nnls_stride``-th cell along
    each axis. Returns {(strategy, count): (index, max, mean)}."""
    results = {}
    for strategy in strategies:
        stride = 1 if strategy == "corners" else nnls_stride
        index, centres = open_cell_centres(transmittance, stride)
        for count in counts:
            if strategy == "corners":
                parts = [corner_errors(light, centres[i : i + chunk], count, fudge) for i in range(0, len(centres), chunk)]
                worst = np.concatenate([p[0] for p in parts])
                mean = np.concatenate([p[1] for p in parts])
            else:
                worst, mean = fixedfunction.reconstruction_error(light, centres, strategy, count, fudge)
            results[(strategy, count)] = (index, worst, mean)
    return results


def error_volume(shape, index, worst, mean) -> np.ndarray:
    """The errors as a volume grid + (2,): channel 0 the max, 1 the mean; cells not
    measured (solid, or skipped by the stride) are 0."""
    vol = np.zeros(tuple(shape) + (2,), np.float32)
    vol[tuple(index.T)] = np.stack([worst, mean], axis=1)
    return vol


def error_table(results, cells: dict) -> str:
    """Markdown: one table per strategy, a row per number of lights."""
    lines = []
    for strategy in sorted({s for s, _ in results}):
        lines += [f"**{strategy}** ({cells[strategy]} open cells measured)", "", "| lights | max error | mean of the per-cell max | mean error | worst cell (z, y, x) |", "|---:|---:|---:|---:|---|"]
        for (s, count), (index, worst, mean) in sorted(results.items()):
            if s != strategy:
                continue
            w = int(np.argmax(worst))
            lines.append(f"| {count} | {worst.max():.4f} | {worst.mean():.4f} | {mean.mean():.4f} | {tuple(int(v) for v in index[w])} |")
        lines.append("")
    return "\n".join(lines)


def error_preview(scene, results, strategies=fixedfunction.STRATEGIES, full_scale: float = 0.5, strides=None) -> np.ndarray:
    """An 8-bit picture of the eight-light max error per cell, one atlas per strategy side
    by side: grey from 0 (black) to ``full_scale`` (white, and above), walls in the wall
    colour. A strategy measured at every ``strides[strategy]``-th cell shows each
    unmeasured open cell with the value of the measured cell at the corner of its
    stride block (nearest below), dark blue where that one is not open. Each cell 4 x 4
    pixels."""
    panels = []
    for strategy in strategies:
        index, worst, mean = results[(strategy, fixedfunction.MAX_LIGHTS)]
        vol = error_volume(scene.shape, index, worst, mean)[..., 0]
        measured = np.zeros(scene.shape, bool)
        measured[tuple(index.T)] = True
        stride = (strides or {}).get(strategy, 1)
        if stride > 1:
            source = tuple((np.indices(scene.shape) // stride) * stride)
            vol = np.where(measured[source], vol[source], 0.0)
            measured = measured[source]
        grey = np.clip(vol / full_scale, 0.0, 1.0)
        rgb = np.repeat(grey[..., None], 3, axis=-1)
        rgb[(np.asarray(scene.transmittance) > 0) & ~measured] = (0.05, 0.05, 0.2)
        rgb[np.asarray(scene.transmittance) == 0] = WALL_COLOUR
        image = to_atlas(rgb) if scene.dims == 3 else rgb
        panels.append(np.pad(image, ((0, 0), (0, 2), (0, 0)), constant_values=1.0))
    image = np.concatenate(panels, axis=1)
    image = np.repeat(np.repeat(image, 4, axis=0), 4, axis=1)
    return np.round(image * 255).astype(np.uint8)


def ff_errors_command(source_name: str, atlas_dir: Path | None, doc: Path | None, fudge: float = 1.0, nnls_stride: int = 2, tolerance: float = 1e-3, png: Path | None = None) -> str:
    """Measure and report; the atlases go to ``atlas_dir`` as
    ``<scene>-ff-errors-<strategy>.exr`` (the 8-light max and mean per cell, channels
    ``max`` and ``mean``, laid out as the DESIGN atlas), a picture of the max errors to
    ``png``, the tables replace the part of ``doc`` between the ff-errors markers."""
    import time

    from flowlight.io.scenefiles import load_scene

    if atlas_dir is not None and not Path(atlas_dir).is_dir():
        raise FlowlightError(f"{atlas_dir}: no such folder")
    if png is not None:
        _check_out(Path(png))
    scene = load_scene(source_name)
    label = scene.name or "scene"
    start = time.perf_counter()
    light = simulate(scene, tolerance=tolerance)
    results = eight_light_errors(light, scene.transmittance, fudge=fudge, nnls_stride=nnls_stride)
    seconds = time.perf_counter() - start
    cells = {s: len(results[(s, 8)][0]) for s in fixedfunction.STRATEGIES}
    if atlas_dir is not None:
        atlas_dir = Path(atlas_dir)
        for strategy in fixedfunction.STRATEGIES:
            index, worst, mean = results[(strategy, 8)]
            vol = error_volume(scene.shape, index, worst, mean)
            pixels = to_atlas(vol, atlas_columns(scene.shape[0])) if scene.dims == 3 else vol
            write_image(
                atlas_dir / f"{label}-ff-errors-{strategy}.exr",
                pixels,
                attributes={"flowlight:shape": ",".join(map(str, scene.shape)), "flowlight:cols": str(atlas_columns(scene.shape[0])) if scene.dims == 3 else "1"},
                channel_names=("max", "mean"),
            )
    if png is not None:
        write_image(png, error_preview(scene, results, strides={"nnls": nnls_stride}))
    text = (
        f"Scene `{source_name}` {'x'.join(map(str, scene.shape))}, light from `Simulation(scene).run_to({tolerance})`, "
        f"fudge {fudge}, errors relative to the largest L(n) at each cell over 96 Fibonacci normals; "
        f"nnls at one cell in {nnls_stride} along each axis; {seconds:.0f} s (2 CPU cores).\n\n" + error_table(results, cells)
    )
    if doc is not None:
        doc = Path(doc)
        body = doc.read_text(encoding="utf-8") if doc.exists() else ""
        begin, end = "<!-- ff-errors:begin -->", "<!-- ff-errors:end -->"
        if begin in body and end in body:
            body = body[: body.index(begin) + len(begin)] + "\n" + text + "\n" + body[body.index(end) :]
        else:
            body += f"\n{begin}\n{text}\n{end}\n"
        from flowlight.io.files import atomic_path

        with atomic_path(doc) as tmp:
            Path(tmp).write_text(body, encoding="utf-8")
    return text


# ------------------------------------------------------------------------ command line
def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not finite")
    return value


def _exposure(text: str):
    return "auto" if text == "auto" else _float(text)


def _numbers(count: tuple, what: str):
    def parse(text: str):
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {what}") from None
        if len(values) not in count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{text!r}: {what}")
        return values

    return parse


def _size(text: str):
    match = re.fullmatch(r"(\d+)x(\d+)", text)
    if not match:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT")
    return int(match.group(1)), int(match.group(2))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``flowlight render`` options."""
    parser.add_argument("scene", help="builtin:NAME or a scene file")
    parser.add_argument("--camera", help="orbit camera yaw,pitch,distance[,tx,ty,tz] (degrees, degrees, cells; default 0,12,1.75 x the grid's side)")
    parser.add_argument("--mode", choices=MODES, default="pixel", help="per-pixel lookups, or the fixed-function emulation")
    parser.add_argument("--fudge", type=_float, default=1.0, help="the normal rule's fudge factor F (default 1)")
    parser.add_argument("--exposure", type=_exposure, default="auto", help="stops, or auto (default)")
    how = parser.add_mutually_exclusive_group()
    how.add_argument("--iterations", type=int, help="run this many iterations")
    how.add_argument("--tolerance", type=_float, help="run to this estimated error (default 1e-3)")
    parser.add_argument("--size", type=_size, default=(512, 512), help="WIDTHxHEIGHT pixels (default 512x512)")
    parser.add_argument("--sphere", type=_numbers((3, 4), "a sphere is x,y,r (2D) or x,y,z,r (3D)"), action="append", default=[], help="a dynamic sphere x,y[,z],r (repeatable)")
    parser.add_argument("--box", type=_numbers((4, 6), "a box is x0,y0,x1,y1 (2D) or x0,y0,z0,x1,y1,z1 (3D)"), action="append", default=[], help="a dynamic box x0,y0[,z0],x1,y1[,z1] (repeatable)")
    parser.add_argument("--strategy", choices=fixedfunction.STRATEGIES, default="nnls", help="fixed-function light reconstruction (default nnls)")
    parser.add_argument("--lights", type=int, default=fixedfunction.MAX_LIGHTS, help="directional lights per object, 1..8 (default 8)")
    parser.add_argument("--point-light", type=_numbers((4,), "a point light is x,y,z,intensity (cells)"), action="append", default=[],
                        help="light the scene with a white point light x,y,z,intensity (repeatable): its bounce off the walls' albedo flows through the volume, and the image shows direct plus indirect light")
    parser.add_argument("--bounces", action="store_true", help="with --point-light: further bounces (the volume's light cast again by the walls)")
    parser.add_argument("--out", type=Path, required=True, help="image.png (tone mapped) or image.exr (linear)")


def objects_from_args(args) -> list:
    objects = [Sphere(tuple(v[:-1]), v[-1]) for v in args.sphere]
    for v in args.box:
        half = len(v) // 2
        objects.append(Box(tuple(v[:half]), tuple(v[half:])))
    return objects


def run(args) -> int:
    """``flowlight render``: render and write; prints one line."""
    if args.iterations is not None and args.iterations < 0:
        raise FlowlightError(f"iterations: {args.iterations} is negative")
    if args.tolerance is not None and not args.tolerance > 0:
        raise FlowlightError(f"tolerance: {args.tolerance} must be positive")
    light = None
    scene = args.scene
    if args.point_light:
        from flowlight.light.direct import PointLight
        from flowlight.io.scenefiles import load_scene

        scene = load_scene(args.scene)
        if scene.dims != 3:
            raise FlowlightError("point-light: direct lights light 3D scenes here")
        lights = [PointLight(position=tuple(v[:3]), intensity=float(v[3])) for v in args.point_light]
        light = lit_volume(scene, lights, args.tolerance or 1e-3, further_bounces=args.bounces)
    result = render(
        scene,
        light,
        mode=args.mode,
        camera=args.camera,
        fudge=args.fudge,
        exposure=args.exposure,
        size=args.size,
        objects=objects_from_args(args),
        strategy=args.strategy,
        lights_per_object=args.lights,
        iterations=args.iterations,
        tolerance=args.tolerance if args.tolerance is not None else 1e-3,
        out=args.out,
    )
    print(f"{args.scene}: {result.mode} {result.display.shape[1]}x{result.display.shape[0]}, exposure {result.exposure:+.2f} -> {args.out}")
    return 0


def main(argv=None) -> int:
    """``python -m flowlight.render SCENE ...`` (as ``flowlight render``), or
    ``python -m flowlight.render --ff-errors SCENE [--atlas-dir DIR] [--doc FILE]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if "--ff-errors" in argv:
            parser = argparse.ArgumentParser(prog="python -m flowlight.render --ff-errors")
            parser.add_argument("--ff-errors", dest="scene", required=True, help="builtin:NAME or a scene file")
            parser.add_argument("--atlas-dir", type=Path, help="folder for SCENE-ff-errors-<strategy>.exr")
            parser.add_argument("--png", type=Path, help="a picture of the eight-light max error per cell, per strategy")
            parser.add_argument("--doc", type=Path, help="Markdown file whose ff-errors section is replaced")
            parser.add_argument("--fudge", type=_float, default=1.0)
            parser.add_argument("--nnls-stride", type=int, default=2, help="measure nnls at every Nth cell along each axis (default 2)")
            args = parser.parse_args(argv)
            if args.nnls_stride < 1:
                raise FlowlightError(f"nnls-stride: {args.nnls_stride} must be >= 1")
            print(ff_errors_command(args.scene, args.atlas_dir, args.doc, args.fudge, args.nnls_stride, png=args.png))
            return 0
        parser = argparse.ArgumentParser(prog="python -m flowlight.render")
        add_arguments(parser)
        return run(parser.parse_args(argv))
    except FlowlightError as exc:
        print(f"flowlight: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
