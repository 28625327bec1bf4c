"""The fixed-function emulation: what the talk's console could do, and no more.

A dynamic object is lit by at most eight directional lights and one ambient colour,
reconstructed from the volume around it, with the fixed-function equation per vertex
(DESIGN.md):

    colour = albedo * (ambient + sum_i max(0, n . d_i) * colour_i)

Two reconstruction strategies, both aiming to reproduce the normal rule
``L(n) = Ss + F * (S(p + n) - Ss)`` at the object's centre p for every normal n:

- ``corners``: the eight cube-corner directions d_i = (+-1, +-1, +-1)/sqrt(3) (in 2D the
  eight compass directions); the ambient is the darkest L(d_i), and each light carries
  what its corner adds above the ambient, divided by the sum of its positive overlaps
  with the others (so that at n = d_i neighbouring lights are not counted twice);
- ``nnls``: a non-negative least-squares fit of the ambient and the lights' colours to
  L(n) over many normals (a Fibonacci sphere, or a circle in 2D), the directions chosen
  greedily from the 26 (3D) or 8 (2D) lattice directions, at most ``count`` of them.

``corners`` is computed once, for many positions at a time (:func:`corner_lights`):
:func:`reconstruct` takes it at one position, :func:`reconstruction_error` (the
eight-light error study) at every probed cell.

Positions and directions are (x, y[, z]) in cell units, like :mod:`flowlight.light.sampling`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from flowlight.model.errors import FlowlightError
from flowlight.light.sampling import sample

MAX_LIGHTS = 8
STRATEGIES = ("corners", "nnls")


@dataclass(frozen=True)
class LightSet:
    """Directional lights and an ambient colour: what fixed-function hardware takes."""

    directions: np.ndarray
    """(k, d) unit vectors pointing from the object towards the light, k <= 8."""
    colours: np.ndarray
    """(k, C) non-negative colours."""
    ambient: np.ndarray
    """(C,) the ambient colour."""

    def __post_init__(self):
        if len(self.directions) > MAX_LIGHTS:
            raise FlowlightError(f"lights: {len(self.directions)} directional lights; fixed-function hardware has at most {MAX_LIGHTS}")
        if len(self.colours) != len(self.directions):
            raise FlowlightError("lights: one colour per direction")


def evaluate(lights: LightSet, normals, albedo=1.0) -> np.ndarray:
    """The fixed-function equation at ``normals`` (..., d): (..., C) float64."""
    normals = np.asarray(normals, np.float64)
    if len(lights.directions) > MAX_LIGHTS:
        raise FlowlightError(f"lights: {len(lights.directions)} directional lights; fixed-function hardware has at most {MAX_LIGHTS}")
    total = _equation(np.asarray(lights.directions, np.float64), np.asarray(lights.colours, np.float64), np.asarray(lights.ambient, np.float64), normals)
    return np.asarray(albedo, np.float64) * total


def _equation(directions, colours, ambient, normals) -> np.ndarray:
    """ambient + sum_i max(0, n . d_i) colour_i. One light set: colours (k, C), ambient
    (C,), normals (..., d) -> (..., C). Light sets that share their directions (k, d):
    colours (n, k, C), ambient (n, C), normals (m, d) -> (n, m, C)."""
    lambert = np.maximum(0.0, normals @ directions.T)  # (..., k)
    if colours.ndim == 2:
        return ambient + lambert @ colours
    return ambient[:, None, :] + np.einsum("mk,nkc->nmc", lambert, colours)


def corner_directions(dims: int) -> np.ndarray:
    """The eight cube corners (3D) or compass directions (2D), unit length, (x, y[, z])."""
    if dims == 3:
        return np.array(list(itertools.product((-1.0, 1.0), repeat=3))) / np.sqrt(3.0)
    angles = np.arange(8) * (np.pi / 4)
    return np.stack([np.cos(angles), np.sin(angles)], axis=1)


def lattice_directions(dims: int) -> np.ndarray:
    """The 26 (3D) or 8 (2D) directions to the neighbouring cells, unit length."""
    dirs = np.array([o for o in itertools.product((-1.0, 0.0, 1.0), repeat=dims) if any(o)])
    return dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def sphere_normals(dims: int, count: int = 64) -> np.ndarray:
    """Evenly spread unit normals: a Fibonacci sphere (3D) or a circle (2D)."""
    if dims == 2:
        a = (np.arange(count) + 0.5) * (2 * np.pi / count)
        return np.stack([np.cos(a), np.sin(a)], axis=1)
    i = np.arange(count) + 0.5
    z = 1 - 2 * i / count
    r = np.sqrt(1 - z * z)
    phi = i * np.pi * (3 - np.sqrt(5))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def normal_rule(light: np.ndarray, position, normals, fudge: float) -> np.ndarray:
    """L(n) at one position for many normals: (m, C)."""
    normals = np.asarray(normals, np.float64)
    points = np.broadcast_to(np.asarray(position, np.float64), normals.shape)
    return sample(light, points, normals, fudge)


def reconstruct(light: np.ndarray, position, strategy: str = "nnls", count: int = MAX_LIGHTS, fudge: float = 1.0, normals=None) -> LightSet:
    """The ambient and at most ``count`` directional lights for an object at ``position``."""
    if strategy not in STRATEGIES:
        raise FlowlightError(f"strategy: {strategy!r} is not one of {', '.join(STRATEGIES)}")
    if not 1 <= count <= MAX_LIGHTS:
        raise FlowlightError(f"count: {count} lights; fixed-function hardware has 1 to {MAX_LIGHTS}")
    dims = np.asarray(light).ndim - 1
    if strategy == "corners":
        dirs, colours, ambient, kept = corner_lights(light, np.asarray(position, np.float64)[None], count, fudge)
        return LightSet(dirs[kept[0]], colours[0, kept[0]], ambient[0])
    fit_normals = sphere_normals(dims) if normals is None else np.asarray(normals, np.float64)
    return fit_lights(normal_rule(light, position, fit_normals, fudge), fit_normals, count)


def fit_lights(target, normals, count: int = MAX_LIGHTS) -> LightSet:
    """The ``nnls`` strategy on any shading: the ambient and at most ``count`` lights
    whose fixed-function equation best fits ``target`` (m, C), the light to reproduce at
    the unit ``normals`` (m, d); the directions chosen greedily from the lattice's."""
    if not 1 <= count <= MAX_LIGHTS:
        raise FlowlightError(f"count: {count} lights; fixed-function hardware has 1 to {MAX_LIGHTS}")
    fit_normals = np.asarray(normals, np.float64)
    target = np.asarray(target, np.float64)
    dims = fit_normals.shape[-1]
    candidates = lattice_directions(dims)
    basis = np.concatenate([np.ones((len(fit_normals), 1)), np.maximum(0.0, fit_normals @ candidates.T)], axis=1)
    chosen: list[int] = []
    for _ in range(count):  # greedy: add the candidate that lowers the fit error most
        best, best_err = None, np.inf
        for j in range(len(candidates)):
            if j in chosen:
                continue
            cols = [0] + [1 + c for c in chosen + [j]]
            err = sum(nnls(basis[:, cols], target[:, c])[1] ** 2 for c in range(target.shape[1]))
            if err < best_err - 1e-15:
                best, best_err = j, err
        if best is None:
            break
        chosen.append(best)
    cols = [0] + [1 + c for c in chosen]
    coef = np.stack([nnls(basis[:, cols], target[:, c])[0] for c in range(target.shape[1])], axis=1)
    return LightSet(candidates[chosen], coef[1:], coef[0])


def corner_lights(light: np.ndarray, positions, count: int = MAX_LIGHTS, fudge: float = 1.0):
    """The ``corners`` strategy at many positions (n, d) at once. Returns the directions
    (8, d), the colours (n, 8, C), the ambient (n, C) and the lights kept, (n, count)
    indices: all eight in the corners' order, or the ``count`` brightest, brightest
    first (ties in the corners' order)."""
    if not 1 <= count <= MAX_LIGHTS:
        raise FlowlightError(f"count: {count} lights; fixed-function hardware has 1 to {MAX_LIGHTS}")
    positions = np.asarray(positions, np.float64)
    dirs = corner_directions(positions.shape[-1])  # (8, d)
    shape = (len(positions), len(dirs), positions.shape[-1])
    values = sample(light, np.broadcast_to(positions[:, None, :], shape), np.broadcast_to(dirs, shape), fudge)  # (n, 8, C)
    ambient = values.min(axis=1)
    overlap = np.maximum(0.0, dirs @ dirs.T).sum(axis=1)  # (8,)
    colours = (values - ambient[:, None, :]) / overlap[:, None]
    if count < len(dirs):
        kept = np.argsort(-colours.sum(axis=2), axis=1, kind="stable")[:, :count]
    else:
        kept = np.broadcast_to(np.arange(len(dirs)), (len(positions), len(dirs)))
    return dirs, colours, ambient, kept


def reconstruction_error(light: np.ndarray, positions, strategy: str = "nnls", count: int = MAX_LIGHTS, fudge: float = 1.0, normals=None, chunk: int = 2048):
    """For each position, the max and mean absolute difference between the eight-light
    equation (albedo 1) and the normal rule over ``normals`` (a sphere by default),
    relative to the largest L(n) there. Returns (max, mean), each of shape (n,).
    ``corners`` is computed for ``chunk`` positions at a time; ``nnls`` fits one
    position at a time."""
    positions = np.asarray(positions, np.float64)
    dims = positions.shape[-1]
    test = sphere_normals(dims, 96) if normals is None else np.asarray(normals, np.float64)
    if strategy == "corners":
        parts = [_corner_error(light, positions[i : i + chunk], count, fudge, test) for i in range(0, len(positions), chunk)]
        return tuple(np.concatenate([p[k] for p in parts]) if parts else np.zeros(0) for k in range(2))
    worst = np.zeros(len(positions))
    mean = np.zeros(len(positions))
    for i, p in enumerate(positions):
        lights = reconstruct(light, p, strategy, count, fudge)
        (worst[i],), (mean[i],) = relative_error(evaluate(lights, test)[None], normal_rule(light, p, test, fudge)[None])
    return worst, mean


def _corner_error(light, positions, count, fudge, test):
    dirs, colours, ambient, kept = corner_lights(light, positions, count, fudge)
    on = np.zeros(colours.shape[:2], bool)  # the lights not kept carry nothing
    np.put_along_axis(on, kept, True, axis=1)
    colours = colours * on[:, :, None]
    shape = (len(positions), len(test), positions.shape[-1])
    truth = sample(light, np.broadcast_to(positions[:, None, :], shape), np.broadcast_to(test, shape), fudge)  # (n, m, C)
    return relative_error(_equation(dirs, colours, ambient, test), truth)


def relative_error(fitted, truth):
    """(max, mean) of |fitted - truth| per position over (n, m, C), relative to the
    largest |truth| there (0 where the light is 0)."""
    n = len(truth)
    diff = np.abs(fitted - truth).reshape(n, -1)
    scale = np.abs(truth).reshape(n, -1).max(axis=1)
    safe = np.where(scale > 0, scale, 1.0)
    return np.where(scale > 0, diff.max(axis=1) / safe, 0.0), np.where(scale > 0, diff.mean(axis=1) / safe, 0.0)
