"""The per-frame parameters of a dynamic scene as the device sees them: a few float32
records, never a grid.

A resident frame (:mod:`flowlight.light.dynamic`) hands a backend each frame only its
lights, its dynamic objects and the scratchpad's few cells; the backend keeps the
scene, the transmittance, the emission and the light in its own memory. These records
are the whole of that hand-over, one row per light or object, so that the bytes sent
per frame do not grow with the grid:

- :data:`LIGHT_FIELDS`: a light's row (point, spot or sun), written by
  :func:`flowlight.light.dynamic.light_records` from the light dataclasses;
- :data:`OBJECT_FIELDS`: a sphere's or box's row, :func:`object_records`;
- the scratchpad: flat cell indices and their colours, :func:`scratch_records`.

Positions and directions are in (x, y, z) cell units (z = 0 in 2D), as
:mod:`flowlight.model.objects` and :mod:`flowlight.light.direct` take them. The kernels
(``kernels/frame.cl``) and shaders (``shaders/flow/frame*.frag``) read the fields at
these offsets through the ``#define``s of :func:`frame_defines`, never as literals, so
that a field moved or a light kind added here reaches both.
"""

from __future__ import annotations

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.faces import exposed_faces
from flowlight.model.objects import Box, Sphere

LIGHT_POINT, LIGHT_SPOT, LIGHT_SUN = 0, 1, 2
LIGHT_FIELDS = {
    "kind": 0,  # LIGHT_POINT, LIGHT_SPOT or LIGHT_SUN
    "position": 1,  # x, y, z (point and spot)
    "direction": 4,  # spot: its unit axis; sun: the unit vector towards the sun
    "colour": 7,  # colour times intensity, per channel (grey: channel 0)
    "cone": 10,  # spot: half-angle + softness / 2 + CONE_MARGIN (1e-3), softness (degrees, softness >= 1e-9)
}
LIGHT_WIDTH = 16  # floats per light (the rest unused: 64-byte rows)

OBJECT_SPHERE, OBJECT_BOX = 0, 1
OBJECT_FIELDS = {
    "kind": 0,  # OBJECT_SPHERE or OBJECT_BOX
    "opacity": 1,
    "a": 2,  # sphere: centre x, y, z; box: low x, y, z
    "b": 5,  # sphere: radius, radius^2, unused; box: high x, y, z
}
OBJECT_WIDTH = 8
COVERAGE_SAMPLES = 4  # per axis, as flowlight.model.objects.with_objects by default


def frame_defines() -> dict[str, int]:
    """The records' layout as ``#define``s for ``kernels/frame.cl`` and
    ``shaders/flow/frame*.frag``: ``LIGHT_WIDTH`` and ``OBJECT_WIDTH`` (floats a row),
    each field's offset (``LIGHT_KIND``, ``LIGHT_POSITION``, ..., ``OBJECT_B``), the kind
    codes (``LIGHT_POINT``, ``LIGHT_SPOT``, ``LIGHT_SUN``, ``OBJECT_SPHERE``,
    ``OBJECT_BOX``) and ``COVERAGE_SAMPLES``. The GLSL reads a row as ``WIDTH / 4``
    vec4s (std140), so both widths stay multiples of 4."""
    defines = {"LIGHT_WIDTH": LIGHT_WIDTH, "OBJECT_WIDTH": OBJECT_WIDTH, "COVERAGE_SAMPLES": COVERAGE_SAMPLES}
    for prefix, fields in (("LIGHT", LIGHT_FIELDS), ("OBJECT", OBJECT_FIELDS)):
        defines.update({f"{prefix}_{name.upper()}": offset for name, offset in fields.items()})
    defines.update(LIGHT_POINT=LIGHT_POINT, LIGHT_SPOT=LIGHT_SPOT, LIGHT_SUN=LIGHT_SUN)
    defines.update(OBJECT_SPHERE=OBJECT_SPHERE, OBJECT_BOX=OBJECT_BOX)
    return defines


FLOAT32_MAX = float(np.finfo(np.float32).max)


def listed(values, what: str) -> list:
    """``values`` as a list: any iterable but text; else a FlowlightError naming ``what``."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise FlowlightError(f"{what}: {values!r} is not a list")
    return list(values)


def number(value, what: str, *, low: float = 0.0, high: float = FLOAT32_MAX) -> float:
    """``value`` as a float: a real number (not text, not a bool) in [low, high],
    finite (so within float32, as the device holds it); else a FlowlightError."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise FlowlightError(f"{what}: {value!r} is not a number")
    v = float(value)
    if not (np.isfinite(v) and low <= v <= high):
        raise FlowlightError(f"{what}: {value!r} is not a finite number in [{low:g}, {high:g}]")
    return v


def vector(values, dims: int, what: str, *, nonzero: bool = False) -> np.ndarray:
    """``values`` as a float64 (dims,) vector of finite numbers within float32's range
    (``nonzero``: not all 0); else a FlowlightError naming ``what``."""
    try:
        v = np.asarray(values, np.float64).ravel()
    except (TypeError, ValueError):
        v = None
    kind = f"a nonzero {dims}D vector" if nonzero else f"a finite {dims}D vector"
    if v is None or v.shape != (dims,) or not (np.abs(v) <= FLOAT32_MAX).all() or (nonzero and not np.any(v)):
        raise FlowlightError(f"{what}: {values!r} is not {kind} (finite numbers within float32's range)")
    return v


def check_object(obj, dims: int) -> None:
    """The one check of a dynamic object, for the device's records and the host's
    ``with_objects`` alike: a :class:`Sphere` or :class:`Box` of this scene's
    dimensions, its opacity in [0, 1], a sphere's radius finite and >= 0 (its square
    within float32), a box's corners finite."""
    if isinstance(obj, Sphere):
        vector(obj.centre, dims, "centre")
        number(obj.radius, "radius", high=float(np.sqrt(FLOAT32_MAX)))
    elif isinstance(obj, Box):
        vector(obj.low, dims, "low")
        vector(obj.high, dims, "high")
    else:
        raise FlowlightError(f"objects: {type(obj).__name__} is not a Sphere or a Box")
    number(obj.opacity, "opacity", high=1.0)


def check_objects(objects, dims: int) -> list:
    """The objects as a list, each through :func:`check_object`."""
    objects = listed(objects, "objects")
    for obj in objects:
        check_object(obj, dims)
    return objects


def object_records(objects, dims: int) -> np.ndarray:
    """(n, OBJECT_WIDTH) float32: each :class:`Sphere` or :class:`Box` as its row,
    checked by :func:`check_object`."""
    objects = check_objects(objects, dims)
    rows = np.zeros((len(objects), OBJECT_WIDTH), np.float32)
    pad = np.zeros(3 - dims)
    for row, obj in zip(rows, objects):
        row[OBJECT_FIELDS["opacity"]] = obj.opacity
        a, b = OBJECT_FIELDS["a"], OBJECT_FIELDS["b"]
        if isinstance(obj, Sphere):
            radius = float(obj.radius)
            row[OBJECT_FIELDS["kind"]] = OBJECT_SPHERE
            row[a : a + 3] = np.concatenate([vector(obj.centre, dims, "centre"), pad])
            row[b : b + 2] = radius, radius * radius
        else:
            row[OBJECT_FIELDS["kind"]] = OBJECT_BOX
            row[a : a + 3] = np.concatenate([vector(obj.low, dims, "low"), pad])
            row[b : b + 3] = np.concatenate([vector(obj.high, dims, "high"), pad])
    return rows


def object_bounds(objects, shape) -> tuple[tuple[int, int], ...] | None:
    """The cells, per numpy axis as (first, stop), that the objects can touch: the
    device rewrites only these (None: no object touches the grid)."""
    dims = len(shape)
    low = np.full(dims, np.inf)
    high = np.full(dims, -np.inf)
    for obj in objects:
        if isinstance(obj, Sphere):
            c = np.asarray(obj.centre, np.float64)[::-1]
            lo, hi = c - obj.radius, c + obj.radius
        else:
            lo, hi = np.asarray(obj.low, np.float64)[::-1], np.asarray(obj.high, np.float64)[::-1]
        low, high = np.minimum(low, lo), np.maximum(high, hi)
    if not objects:
        return None
    first = np.clip(np.floor(low) - 1, 0, np.array(shape)).astype(int)
    stop = np.clip(np.floor(high) + 2, 0, np.array(shape)).astype(int)
    if (stop <= first).any():
        return None
    return tuple((int(f), int(s)) for f, s in zip(first, stop))


def scratch_records(values: dict, shape, channels: int) -> tuple[np.ndarray, np.ndarray]:
    """(cells int32 flat indices, colours float32 (n, C)) from a {cell: colour} map."""
    if not values:
        return np.zeros(0, np.int32), np.zeros((0, channels), np.float32)
    cells = np.ravel_multi_index(np.array(list(values)).T, shape).astype(np.int32)  # one call: a cascade's ring has thousands
    colours = np.array(list(values.values()), np.float32).reshape(len(values), channels)
    return cells, colours


def exposed_cells(transmittance: np.ndarray) -> np.ndarray:
    """int32 flat indices, increasing, of the open cells (T > 0) with a solid face
    neighbour (T == 0) inside the grid: the cells in front of an exposed face
    (:func:`~flowlight.model.faces.exposed_faces`' open cells). A resident frame
    gathers the bounce only at these (and where objects can have changed T), since
    objects only ever lower T."""
    return np.unique(exposed_faces(transmittance).open).astype(np.int32)
