"""Direct light and bounce (the talk's "combining with direct lighting"); the frame loop
that feeds them, with the scratchpad, to a simulation is :mod:`flowlight.light.frame`.

The exact rules (also in ``docs/bounce.md``):

**Direct light.** Point, spot and directional lights, each with a colour and an
intensity. The light reaching a point q from a light is its intensity times colour,
times the transmittance of the straight path (every cell crossed passes ``T**l`` of the
light for a length l inside it, by :mod:`flowlight.light.traversal`, the physical
reference's rule, so fractional occlusion casts partial shadows; a sun's path starts
where its ray enters the grid, first cell included; a point light's own cell is not
counted), times the spread ``1/(2 pi r)`` (2D) or ``1/(4 pi r^2)`` (3D) for point and
spot lights, times the spot's cone factor. At an open cell, q is the cell's
centre and that is the *direct light of the cell*. On a face of a solid cell, q is the
face's centre, and the received light is also multiplied by ``max(0, n . l)``, n the
face's normal (into the open cell), l the unit vector towards the light. The wall's
own cell is not counted on its faces' paths.

**Bounce.** Every exposed face of a solid cell s, in front of the open cell o = s + n,
casts ``albedo(s) * received(face)`` into o: that is added to o's emission for the
frame's iterations, and never to the wall itself (which would leak to its far side).

**Further bounces.** Optionally, each face also casts back the light the volume brings
to it: ``albedo(s) * wn * L(o)``, the share of o's light that the iteration would move
into the wall (wn the neighbour weight), evaluated on the host from the light at the
start of each frame. With albedo < 1 (checked by the scene) the combined iteration loses
light at every wall and converges.

**Scratchpad.** A map cleared at the start of every frame; anything written into it is
added to that frame's emission only.

Everything is computed on the host, once per frame, into the emission that the backend
then iterates with, so every backend computes bounce identically, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flowlight.light.traversal import Faces, exposed_faces, optical_depth, optical_depths
from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError
from flowlight.model.frame import FLOAT32_MAX, listed, number, vector
from flowlight.model.scene import Scene


@dataclass
class PointLight:
    """A light at ``position`` ((x, y[, z]) cell units) shining in every direction."""

    position: tuple
    colour: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0


@dataclass
class SpotLight:
    """A point light limited to a cone around ``direction`` (half-angle ``angle`` degrees,
    with a smooth edge of ``softness`` degrees)."""

    position: tuple
    direction: tuple
    angle: float = 30.0
    softness: float = 5.0
    colour: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0


@dataclass
class DirectionalLight:
    """A sun: parallel light travelling along ``direction``, no fall-off."""

    direction: tuple
    colour: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0


CONE_MARGIN = 1e-3
"""Degrees by which a spot's cone reaches past its edge (docs/bounce.md, DESIGN.md "The
lit frame"): a direction exactly on the edge is inside, on every engine, although each
rounds the angle its own way (float32: within 1e-4 degrees)."""


@dataclass(frozen=True)
class CheckedLight:
    """A light as every path computes with it, from :func:`check_light`: ``kind``
    ("point", "spot" or "sun"), ``colour`` (C,) times the intensity, ``position``
    (dims,) (point and spot), ``direction`` (dims,) unit (a spot's axis; a sun's: the
    vector towards it) and, for a spot, ``cone`` = (outer, width) in degrees: the
    factor is ``clip((outer - angle) / width, 0, 1)``."""

    kind: str
    colour: np.ndarray
    position: np.ndarray | None = None
    direction: np.ndarray | None = None
    cone: tuple[float, float] | None = None


def light_colour(light, channels: int) -> np.ndarray:
    """The light's colour times its intensity, (channels,) float64, checked."""
    try:
        c = np.atleast_1d(np.asarray(light.colour, np.float64)).ravel()
    except (TypeError, ValueError):
        c = None
    if c is not None and channels == 1 and c.size:
        c = np.array([c.mean()])
    elif c is not None and c.size == 1:
        c = np.repeat(c, 3)
    if c is None or c.size != channels or (c < 0).any() or not np.isfinite(c).all():
        raise FlowlightError(f"colour: {light.colour!r} is not {channels} finite values >= 0")
    out = c * number(light.intensity, "intensity")
    if not (out <= FLOAT32_MAX).all():
        raise FlowlightError(f"intensity: {light.intensity!r} times the colour is beyond float32's range")
    return out


def check_light(light, dims: int, channels: int) -> CheckedLight:
    """The one check of a light, for the host's direct light and the device's records
    alike: a :class:`PointLight`, :class:`SpotLight` or :class:`DirectionalLight` of
    this scene's dimensions, every number finite and within float32 (a spot's angle
    and softness >= 0), as a :class:`CheckedLight`."""
    if not isinstance(light, (PointLight, SpotLight, DirectionalLight)):
        raise FlowlightError(f"lights: {type(light).__name__} is not a PointLight, SpotLight or DirectionalLight")
    colour = light_colour(light, channels)
    if isinstance(light, DirectionalLight):
        d = vector(light.direction, dims, "direction", nonzero=True)
        return CheckedLight("sun", colour, direction=-d / np.linalg.norm(d))
    p = vector(light.position, dims, "position")
    if not isinstance(light, SpotLight):
        return CheckedLight("point", colour, position=p)
    axis = vector(light.direction, dims, "direction", nonzero=True)
    angle = number(light.angle, "angle", high=180.0)
    width = max(number(light.softness, "softness", high=360.0), 1e-9)
    return CheckedLight("spot", colour, p, axis / np.linalg.norm(axis), (angle + width / 2 + CONE_MARGIN, width))


def check_lights(lights, dims: int, channels: int) -> list[CheckedLight]:
    """Each light of ``lights`` (any list of them) through :func:`check_light`."""
    return [check_light(light, dims, channels) for light in listed(lights, "lights")]


def _reaching(light: CheckedLight, scene: Scene, tau: np.ndarray, points: np.ndarray, normals: np.ndarray | None = None, skip: np.ndarray | None = None):
    """(n, C): the light from one checked light arriving at ``points`` (x, y[, z]);
    with ``normals``, as received by faces (the cosine factor); ``skip``: each path's
    own wall cell."""
    shape = np.array(scene.shape)
    if light.kind == "sun":
        towards = light.direction
        # each path starts where the ray towards the light leaves the grid
        extent = np.asarray(scene.shape[::-1], np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            exits = np.where(towards > 0, (extent - points) / towards, np.where(towards < 0, -points / towards, np.inf))
        sources = points + towards * exits.min(axis=1)[:, None]
        depth = optical_depths(tau, shape, sources[:, ::-1], points[:, ::-1], skip, count_start=True)  # numpy axis order
        spread = np.ones(len(points))
        lvec = np.broadcast_to(towards, points.shape)
    else:
        p = light.position
        depth = optical_depths(tau, shape, p[::-1], points[:, ::-1], skip)  # numpy axis order
        delta = points - p
        r = np.sqrt((delta**2).sum(axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            spread = np.where(r > 0, 1.0 / (2 * math.pi * r) if scene.dims == 2 else 1.0 / (4 * math.pi * r * r), 0.0)
            lvec = np.where(r[:, None] > 0, -delta / r[:, None], 0.0)
        if light.kind == "spot":
            angle = np.degrees(np.arccos(np.clip((-lvec) @ light.direction, -1, 1)))
            outer, width = light.cone
            spread = spread * np.clip((outer - angle) / width, 0.0, 1.0)
    out = (spread * np.exp(-depth))[:, None] * light.colour[None, :]
    if normals is not None:
        out *= np.maximum(0.0, (normals * lvec).sum(axis=1))[:, None]
    return out


def direct_light(scene: Scene, lights, faces: Faces | None = None, cells: bool = True):
    """(cells, received): the direct light at every open cell (grid + (C,); None when
    ``cells`` is False, which the bounce alone does not need) and the light received by
    every exposed face ((n, C), :func:`exposed_faces` order)."""
    faces = exposed_faces(scene.transmittance) if faces is None else faces
    tau = optical_depth(scene.transmittance).astype(np.float64).ravel()
    dims = scene.dims
    checked = check_lights(lights, dims, scene.channels)
    received = np.zeros((len(faces.solid), scene.channels))
    out = None
    if cells:
        centres = (np.indices(scene.shape).reshape(dims, -1).T[:, ::-1] + 0.5).astype(np.float64)
        out = np.zeros((scene.cells, scene.channels))
        open_ = scene.transmittance.ravel() > 0
    for light in checked:
        if cells:
            out[open_] += _reaching(light, scene, tau, centres[open_], None, None)
        if len(faces.solid):
            received += _reaching(light, scene, tau, faces.centres, faces.normals, faces.solid)
    return (None if out is None else out.reshape(scene.shape + (scene.channels,))), received


def bounce_emission(scene: Scene, faces: Faces, received: np.ndarray) -> np.ndarray:
    """The emission the lit faces cast into the open cells in front of them:
    ``albedo(s) * received(face)`` summed per open cell (grid + (C,), float64)."""
    out = np.zeros((scene.cells, scene.channels))
    if scene.albedo is None or not len(faces.solid):
        return out.reshape(scene.shape + (scene.channels,))
    albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)
    np.add.at(out, faces.open, albedo[faces.solid] * received)
    return out.reshape(scene.shape + (scene.channels,))


def feedback_emission(scene: Scene, faces: Faces, light: np.ndarray, config: FlowConfig) -> np.ndarray:
    """Further bounces: each face casts back ``albedo(s) * wn * L(o)`` into o."""
    out = np.zeros((scene.cells, scene.channels))
    if scene.albedo is None or not len(faces.solid):
        return out.reshape(scene.shape + (scene.channels,))
    albedo = scene.albedo.reshape(scene.cells, scene.channels).astype(np.float64)
    wn = (1.0 - config.self_weight) / len(config.offsets)
    lit = np.asarray(light, np.float64).reshape(scene.cells, scene.channels)
    np.add.at(out, faces.open, albedo[faces.solid] * wn * lit[faces.open])
    return out.reshape(scene.shape + (scene.channels,))
