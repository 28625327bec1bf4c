"""The steady state L* = (I - M)^-1 E, and the check that it exists.

The iteration L' = M L + E + b (b: the light a sky boundary adds) is linear with M >= 0.
It converges where M's spectral radius is below 1, that is where every closed set of
open cells loses light somewhere (DESIGN.md). :func:`check_convergent` finds a region
that loses none before anything runs; :func:`steady_state` solves for the fixed point
with a sparse direct solve in float64.

The rows of M: for a cell c with T(c) > 0 ("dynamic"),
``M[c, c+o] += T(c) * wn * a_o(c)`` for each offset o (``c+o`` mapped to the nearest edge
cell under ``clamp``; outside the grid under ``sky`` the term goes into b instead,
under ``dark`` it is dropped), and ``M[c, c] += T(c) * wc``. Cells with T = 0 keep
L = E: their rows are zero.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla
from scipy import ndimage

from flowlight.model.config import FlowConfig
from flowlight.model.errors import FlowlightError, NotConvergentError
from flowlight.model.scene import Scene


def _targets(shape, offset, clamp: bool):  # for flow_matrix (the exact solve, sized like its matrix)
    """For every cell, the flat index of c + offset (mapped under clamp), and a mask of
    the cells whose c + offset lies inside the grid (always all under clamp)."""
    idx = np.indices(shape)
    inside = np.ones(shape, bool)
    coords = []
    for k, (n, d) in enumerate(zip(shape, offset)):
        q = idx[k] + d
        if clamp:
            q = np.clip(q, 0, n - 1)
        else:
            inside &= (q >= 0) & (q < n)
            q = np.clip(q, 0, n - 1)
        coords.append(q)
    return np.ravel_multi_index(coords, shape), inside


def _axis_factor(scene: Scene, offset) -> np.ndarray | None:
    if scene.axis_transmittance is None:
        return None
    a = scene.axis_transmittance.astype(np.float64)
    factor = np.ones(scene.shape)
    for k, step in enumerate(offset):
        if step:
            factor = factor * a[..., k]
    return factor


def _region_text(scene: Scene, cells: np.ndarray, config: FlowConfig) -> str:
    coords = np.unravel_index(cells, scene.shape)
    names = ("z", "y", "x")[-scene.dims :]
    box = ", ".join(f"{n} {int(c.min())}..{int(c.max())}" for n, c in zip(names, coords))
    return (
        f"a region of {len(cells)} open cell(s) ({box}) loses no light "
        f"(transmittance 1 and no wall, {'axis transmittance 1, ' if scene.axis_transmittance is not None else ''}"
        f"boundary {config.boundary_name}): the light there grows without bound and never converges; "
        "use boundary dark or sky, add a wall, or lower its transmittance"
    )


def _neighbour(field: np.ndarray, offset, clamp: bool, outside=False) -> np.ndarray:
    """``field[c + offset]`` for every cell c, as a view of a padded copy: the nearest
    edge cell's value under clamp, ``outside`` beyond the grid otherwise. No index
    arrays: one padded copy of ``field`` per call (1 byte a cell for a mask)."""
    reach = max(1, max(abs(d) for d in offset))
    if clamp:
        padded = np.pad(field, reach, mode="edge")
    else:
        padded = np.pad(field, reach, mode="constant", constant_values=outside)
    return padded[tuple(slice(reach + d, reach + d + n) for d, n in zip(offset, field.shape))]


def _full_axis_factor(scene: Scene, offset) -> np.ndarray | None:
    """Where a_o(c) == 1 (True), as a mask; None where the scene has no axis transmittance."""
    if scene.axis_transmittance is None:
        return None
    moved = [k for k, step in enumerate(offset) if step]
    return np.logical_and.reduce([scene.axis_transmittance[..., k] == 1.0 for k in moved])


def _lossless_cells(scene: Scene, config: FlowConfig) -> np.ndarray:
    """Mask of the cells with T = 1 whose every term reads an open cell with full axis
    factor (no dark or sky boundary, no wall, no A < 1)."""
    dynamic = scene.transmittance > 0
    clamp = config.boundary == "clamp"
    lossless = scene.transmittance == 1.0
    for o in config.offsets:
        if not lossless.any():
            break
        lossless &= _neighbour(dynamic, o, clamp)
        factor = _full_axis_factor(scene, o)
        if factor is not None:
            lossless &= factor
    return lossless


def _open_components(scene: Scene, config: FlowConfig) -> tuple[np.ndarray, int]:
    """Labels (int32, 0 for walls, 1..count) of the connected sets of open cells under
    the kernel's offsets.

    ``ndimage.label`` takes only a 3-wide structure (offsets of one cell); a kernel
    reaching further is labelled through a graph of its open cells instead (index
    arrays of the open cells, one per offset)."""
    open_ = scene.transmittance > 0
    if max((abs(d) for o in config.offsets for d in o), default=1) <= 1:
        structure = np.zeros((3,) * scene.dims, bool)
        structure[(1,) * scene.dims] = True
        for o in config.offsets:
            structure[tuple(1 + d for d in o)] = True
        return ndimage.label(open_, structure=structure)
    nodes = np.flatnonzero(open_)
    position = np.full(scene.cells, -1, np.int64)
    position[nodes] = np.arange(len(nodes))
    coords = np.unravel_index(nodes, scene.shape)
    rows, cols = [], []
    for o in config.offsets:
        moved = [c + d for c, d in zip(coords, o)]
        inside = np.logical_and.reduce([(m >= 0) & (m < n) for m, n in zip(moved, scene.shape)])
        target = position[np.ravel_multi_index([m[inside] for m in moved], scene.shape)]
        keep = target >= 0
        rows.append(np.flatnonzero(inside)[keep])
        cols.append(target[keep])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(nodes), len(nodes))).tocsr()
    count, component = csgraph.connected_components(graph, directed=False)
    labels = np.zeros(scene.shape, np.int32)
    labels.flat[nodes] = component + 1
    return labels, int(count)


def lossless_regions(scene: Scene, config: FlowConfig) -> list[np.ndarray]:
    """The closed regions of open cells that lose no light, each as flat cell indices.

    A cell is lossless when T = 1 and every term of its sum reads an open cell with
    full axis factor (no dark or sky boundary, no wall, no A < 1). A set of lossless
    cells that receives light only from itself keeps all its light: the iteration's
    spectral radius is then 1. Without axis transmittance the coupling is symmetric and
    such sets are whole connected components of the open cells; with it, strongly
    connected components of the lossless cells that no other cell feeds.

    Memory: a few bytes a cell (masks and int32 labels), never index arrays of the
    whole grid, so that it is cheap beside the simulation it guards.
    """
    shape = scene.shape
    lossless = _lossless_cells(scene, config).ravel()
    if not lossless.any():
        return []
    if scene.axis_transmittance is None:
        labels, count = _open_components(scene, config)
        labels = labels.ravel()
        leaky = np.bincount(labels[(labels > 0) & ~lossless], minlength=count + 1)
        return [np.flatnonzero(labels == label) for label in np.flatnonzero(leaky[1:] == 0) + 1]
    # Directed case: strongly connected components of the lossless cells (index arrays
    # of those cells only).
    nodes = np.flatnonzero(lossless)
    coords = np.unravel_index(nodes, shape)
    position = np.full(scene.cells, -1, np.int64)
    position[nodes] = np.arange(len(nodes))
    targets = []
    for o in config.offsets:
        # every lossless cell reads inside the grid (or clamps to it)
        moved = [np.clip(c + d, 0, n - 1) for c, d, n in zip(coords, o, shape)]
        targets.append(np.ravel_multi_index(moved, shape))
    rows, cols = [], []
    for tgt in targets:
        dst_pos = position[tgt]
        keep = dst_pos >= 0
        rows.append(np.arange(len(nodes))[keep])
        cols.append(dst_pos[keep])
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(nodes), len(nodes))).tocsr()
    count, labels = csgraph.connected_components(graph, directed=True, connection="strong")
    # An SCC is open when one of its cells reads a cell outside it.
    open_ = np.zeros(count, bool)
    for tgt in targets:
        dst_pos = position[tgt]
        outside = (dst_pos < 0) | (labels[np.maximum(dst_pos, 0)] != labels)
        open_[labels[outside]] = True
    return [nodes[labels == label] for label in np.flatnonzero(~open_)]


def slowest_contraction(scene: Scene, config: FlowConfig) -> float:
    """A lower bound on the iteration's spectral radius rho: for any set S of cells,
    rho >= the smallest row sum of M restricted to S (Collatz-Wielandt, M >= 0). Taken
    over each connected set of open cells and maximised. Near 1 it means that the
    slowest region keeps almost all its light each iteration, and converges slowly."""
    t = scene.transmittance
    dynamic = t > 0
    if not dynamic.any():
        return 0.0
    clamp = config.boundary == "clamp"
    wn = (1.0 - config.self_weight) / len(config.offsets)
    reach = np.zeros(scene.shape, np.float64)
    for o in config.offsets:
        term = _neighbour(dynamic, o, clamp).astype(np.float64)
        if scene.axis_transmittance is not None:
            for k, step in enumerate(o):
                if step:
                    term *= scene.axis_transmittance[..., k]
        reach += term
    rows = t * (wn * reach + config.self_weight)
    del reach
    labels, count = _open_components(scene, config)
    lowest = ndimage.minimum(rows, labels, index=np.arange(1, count + 1))
    return float(np.max(lowest)) if count else 0.0


def iterations_needed(rho: float, tolerance: float) -> float:
    """About how many iterations take the estimated error r * rho / (1 - rho) below
    ``tolerance`` when the residual shrinks by rho per iteration from 1 (inf at rho >= 1)."""
    if rho <= 0.0:
        return 1.0
    if rho >= 1.0:
        return float("inf")
    return max(1.0, (np.log(tolerance) + np.log1p(-rho) - np.log(rho)) / np.log(rho))


def _check_arguments(scene, config) -> None:
    if not isinstance(scene, Scene):
        raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
    if not isinstance(config, FlowConfig):
        raise FlowlightError(f"config: expected a flowlight.FlowConfig, got {type(config).__name__}")


def check_convergent(scene: Scene, config: FlowConfig) -> None:
    """Raise :class:`NotConvergentError`, naming the region, where the iteration
    cannot converge."""
    _check_arguments(scene, config)
    regions = lossless_regions(scene, config)
    if regions:
        biggest = max(regions, key=len)
        more = f" ({len(regions) - 1} more such region(s))" if len(regions) > 1 else ""
        raise NotConvergentError(_region_text(scene, biggest, config) + more)


def flow_matrix(scene: Scene, config: FlowConfig) -> tuple[sp.csr_matrix, np.ndarray]:
    """M (float64, cells x cells) and b (cells x C, the sky's contribution)."""
    shape = scene.shape
    n = scene.cells
    t = scene.transmittance.astype(np.float64).ravel()
    wn = (1.0 - config.self_weight) / len(config.offsets)
    clamp = config.boundary == "clamp"
    rows, cols, vals = [], [], []
    b = np.zeros((n, config.channels))
    cell = np.arange(n)
    for o in config.offsets:
        tgt, inside = _targets(shape, o, clamp)
        weight = t * wn
        factor = _axis_factor(scene, o)
        if factor is not None:
            weight = weight * factor.ravel()
        inside = inside.ravel()
        keep = inside & (weight != 0)
        rows.append(cell[keep])
        cols.append(tgt.ravel()[keep])
        vals.append(weight[keep])
        if config.sky is not None:
            out = ~inside
            b[out] += weight[out, None] * np.asarray(config.sky)[None, :]
    if config.self_weight > 0:
        rows.append(cell)
        cols.append(cell)
        vals.append(t * config.self_weight)
    m = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    return m, b


def steady_state(scene: Scene, config: FlowConfig | None = None, **settings) -> np.ndarray:
    """The exact fixed point of the iteration, float64, shape ``grid + (C,)``.

    ``config`` (or ``kernel=``, ``boundary=``, ``self_weight=`` as keywords) gives the
    rule; precision does not matter here: the solve is float64 on the scene's values.
    Raises :class:`NotConvergentError` where the fixed point does not exist.
    """
    if not isinstance(scene, Scene):
        raise FlowlightError(f"scene: expected a flowlight.Scene, got {type(scene).__name__}")
    if config is None:
        allowed = {"kernel", "boundary", "self_weight", "precision"}
        unknown = sorted(set(settings) - allowed)
        if unknown:
            raise FlowlightError(f"steady_state: no setting {', '.join(unknown)} (choose from {', '.join(sorted(allowed))})")
        settings.setdefault("precision", "float64")
        config = FlowConfig(dims=scene.dims, channels=scene.channels, **settings)
    check_convergent(scene, config)
    m, b = flow_matrix(scene, config)
    e = scene.dense_emission().astype(np.float64).reshape(scene.cells, scene.channels)
    rhs = e + b
    a = (sp.identity(scene.cells, format="csc") - m.tocsc())
    solve = spla.splu(a)
    x = solve.solve(np.ascontiguousarray(rhs))
    return x.reshape(scene.shape + (scene.channels,))
