"""The numpy reference: DESIGN.md's iteration, operation by operation.

This is the oracle every other backend is compared with. Each operation of the rule is
one numpy ufunc call that rounds once, in the contract's order:

    s  = a_0 * L(c + o_0);  s = s + a_k * L(c + o_k)  for k = 1 .. |K|-1
    G  = s * wn  (+ L(c) * wc when wc > 0)
    L' = T * G + E

The light lives in two padded planar buffers, shape ``(C,) + padded_shape(grid, halo)``,
whose halo (``config.halo`` cells, the kernel's reach) holds the boundary value, so every neighbour is a slice of the
padded source (no ``np.roll``, no copy per offset, no Python loop over cells).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.config import FlowConfig, fill_clamp_halo, interior
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene
from flowlight.backends import register
from flowlight.backends.base import Backend, PingPongReads, host_pair


def axis_products(axis_transmittance: np.ndarray, offsets, dtype) -> list[np.ndarray]:
    """a_o(c) for each offset: the product, over the axes o moves along in increasing
    order, of ``A[c, k]``, each multiplication rounded once in ``dtype``."""
    a = axis_transmittance.astype(dtype)
    cache: dict[tuple[int, ...], np.ndarray] = {}
    out = []
    for o in offsets:
        axes = tuple(k for k, step in enumerate(o) if step)
        if axes not in cache:
            prod = a[..., axes[0]].copy()
            for k in axes[1:]:
                np.multiply(prod, a[..., k], out=prod)
            cache[axes] = prod
        out.append(cache[axes])
    return out


@dataclass(frozen=True)
class NumpyOptions:
    """Options of the numpy reference (they change its speed, never its result)."""

    emission: str = "auto"
    """How E is added: ``dense`` (one array add), ``sparse`` (at the emitter cells only),
    or ``auto`` (sparse when fewer than one cell in eight emits)."""

    def __post_init__(self):
        if self.emission not in ("auto", "dense", "sparse"):
            raise FlowlightError(f"emission: {self.emission!r} is not one of auto, dense, sparse")


@register
class NumpyBackend(PingPongReads, Backend):
    """The reference backend, on the CPU with numpy."""

    name = "numpy"
    options_type = NumpyOptions

    def __init__(self, scene: Scene, config: FlowConfig, options=None):
        super().__init__(scene, config, options)
        dtype = config.compute_dtype
        grid = scene.shape
        channels = scene.channels
        halo = config.halo
        self._dtype = dtype
        self._buffers, self._interior = host_pair((channels,), grid, halo, dtype)
        self._current = 0
        self._neighbours = [(slice(None),) + interior(grid, halo, o) for o in config.offsets]
        self._sum = np.empty((channels,) + grid, dtype)
        self._term = np.empty((channels,) + grid, dtype)
        self._half = np.empty((channels,) + grid, np.float16) if config.precision == "float16" else None
        self._wn = config.neighbour_weight
        self._wc = config.centre_weight if config.self_weight > 0 else None
        if config.sky is not None:
            for buf in self._buffers:
                for c, value in enumerate(config.sky):
                    buf[c][...] = dtype.type(value)
                buf[self._interior] = 0
        self._upload(scene, {"transmittance", "axis_transmittance", "emission"})

    def _upload(self, scene: Scene, fields: set[str]) -> None:
        dtype = self._dtype
        if "transmittance" in fields:
            self._transmittance = scene.transmittance.astype(dtype)
        if "axis_transmittance" in fields:
            a = scene.axis_transmittance
            self._axis = None if a is None else axis_products(a, self.config.offsets, dtype)
        if "emission" in fields:
            # Sparse emitters are added where they are: adding 0 elsewhere changes nothing.
            cells, colours = scene.sparse_emitters()
            mode = self.options.emission
            if mode == "sparse" or (mode == "auto" and len(cells) * 8 < scene.cells):
                self._emit_index = (slice(None),) + tuple(cells.T)
                self._emit_values = colours.T.astype(dtype)
                self._emission = None
            else:
                self._emission = np.moveaxis(scene.dense_emission(), -1, 0).astype(dtype)
        self.scene = scene

    # ------------------------------------------------------------------ iteration
    def _iterate(self) -> None:
        src = self._buffers[self._current]
        dst = self._buffers[1 - self._current]
        if self.config.boundary == "clamp":
            fill_clamp_halo(src, self.scene.dims, self.config.halo)
        s, term, axis = self._sum, self._term, self._axis
        for k, nb in enumerate(self._neighbours):
            if axis is None:
                if k == 0:
                    np.copyto(s, src[nb])
                else:
                    np.add(s, src[nb], out=s)
            elif k == 0:
                np.multiply(axis[0], src[nb], out=s)
            else:
                np.multiply(axis[k], src[nb], out=term)
                np.add(s, term, out=s)
        np.multiply(s, self._wn, out=s)
        if self._wc is not None:
            np.multiply(src[self._interior], self._wc, out=term)
            np.add(s, term, out=s)
        out = dst[self._interior]
        np.multiply(self._transmittance, s, out=out)
        if self._emission is not None:
            np.add(out, self._emission, out=out)
        else:
            out[self._emit_index] += self._emit_values
        if self._half is not None:
            # float16 storage: round the stored light to half, nearest even.
            np.copyto(self._half, out, casting="same_kind")
            np.copyto(out, self._half)
        self._current = 1 - self._current

    def step(self, n: int = 1) -> None:
        # Overflow to Inf (and the NaN that 0 * Inf makes) is the Simulation's to find
        # and report; numpy's warnings would only repeat it, once per operation.
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(int(n)):
                self._iterate()
        self.iterations += int(n)

    # ------------------------------------------------------------------ transfer
    def _read(self, buf: np.ndarray) -> np.ndarray:
        return np.moveaxis(buf[self._interior], 0, -1).astype(self.config.storage_dtype)

    def write_light(self, light: np.ndarray) -> None:
        light = self._check_light(light)
        planar = np.moveaxis(light, -1, 0).astype(self.config.storage_dtype).astype(self._dtype)
        for buf in self._buffers:
            buf[self._interior] = planar

    def update_scene(self, scene: Scene) -> None:
        changed = self._check_edit(scene)
        self._upload(scene, changed)

    def release(self) -> None:
        self._buffers = []
