"""The LPV's numpy reference: DESIGN.md's rule, one ufunc call per operation.

The oracle of the LPV backends. Per face offset o, in the order of K, the five weights'
products and sums of DESIGN.md, each a numpy ufunc that rounds once; the coefficients
live in two padded planar buffers ``(C, d + 1) + padded_shape(grid, 1)`` whose halo
holds the boundary value, so every neighbour is a slice.

With ``occlusion="geometry"`` the geometry volume's Phi (:func:`transmission_for`, one
grid-shaped array per face offset) is rebuilt from T on every transmittance upload, and
J is held padded with a zero halo too, so the source's ``J(s)`` is the same slice as its
``V(s)``; with ``cell`` neither is held.
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.lpv import register_lpv
from flowlight.backends.base import host_pair
from flowlight.backends.lpv.base import LpvBackend
from flowlight.model.config import fill_clamp_halo, interior, padded_shape
from flowlight.model.geometry import transmission_for
from flowlight.model.lpv import LpvConfig
from flowlight.model.scene import Scene


@register_lpv
class NumpyLpvBackend(LpvBackend):
    """The LPV reference backend, on the CPU with numpy."""

    name = "numpy"
    options_type = type(None)
    occlusions = ("cell", "geometry")

    def __init__(self, scene: Scene, config: LpvConfig, options=None):
        super().__init__(scene, config, options)
        dtype = config.compute_dtype
        grid = scene.shape
        dims = scene.dims
        m = config.coefficients
        self._buffers, self._interior = host_pair((scene.channels, m), grid, config.halo, dtype)
        self._current = 0
        # per face offset: its neighbour slice, numpy axis k, coefficient index a, sign
        self._terms = []
        for o in config.offsets:
            k = next(i for i, step in enumerate(o) if step)
            nb = interior(grid, config.halo, o)
            self._terms.append((nb, k, 1 + (dims - 1 - k), -o[k]))
        w = {name: config.weight(name) for name in ("c00", "c0a", "ca0", "caa", "ctt")}
        self._w = w
        self._signed = {sg: (dtype.type(sg) * w["c0a"], dtype.type(sg) * w["ca0"]) for sg in (-1, 1)}
        shape = (scene.channels,) + grid
        self._sum = np.empty((scene.channels, m) + grid, dtype)
        self._p = np.empty((scene.channels, m) + grid, dtype)
        self._tmp = np.empty(shape, dtype)
        self._geometry = config.occlusion == "geometry"
        if self._geometry:
            # J with a zero halo (J(s) is 0 outside the grid) and the travelled light u - j
            self._padded_injection = np.zeros((scene.channels, m) + padded_shape(grid, config.halo), dtype)
            self._travelled = np.empty((scene.channels, m) + grid, dtype)
        sky = config.sky_coefficient()
        if sky is not None:
            for buf in self._buffers:
                for c, value in enumerate(sky):
                    buf[c, 0][...] = value
                buf[self._interior] = 0
        self._upload({"transmittance", "axis_transmittance", "emission"})

    def _upload(self, fields: set[str]) -> None:
        dtype = self.config.compute_dtype
        if "transmittance" in fields:
            self._transmittance = self.scene.transmittance.astype(dtype)
            if self._geometry:
                self._phi = transmission_for(self.scene.transmittance, dtype)
        if "axis_transmittance" in fields:
            a = self.scene.axis_transmittance
            self._axis = None if a is None else [a[..., k].astype(dtype) for k in range(self.scene.dims)]
        if "emission" in fields:
            self._injection = self.injection()
            if self._geometry:
                self._padded_injection[self._interior] = self._injection

    def _iterate(self) -> None:
        src = self._buffers[self._current]
        dst = self._buffers[1 - self._current]
        if self.config.boundary == "clamp":
            fill_clamp_halo(src, self.scene.dims, self.config.halo)
        w = self._w
        s, p, tmp = self._sum, self._p, self._tmp
        m = self.config.coefficients
        for index, (nb, k, a, sg) in enumerate(self._terms):
            u = src[(slice(None), slice(None)) + nb]
            if self._geometry:
                u = self._occluded(u, self._padded_injection[(slice(None), slice(None)) + nb], self._phi[index])
            c0a, ca0 = self._signed[sg]
            # p0 = c00 * u0 + (sg c0a) * u_a ; p_a = (sg ca0) * u0 + caa * u_a ; p_t = ctt * u_t
            np.multiply(w["c00"], u[:, 0], out=p[:, 0])
            np.multiply(c0a, u[:, a], out=tmp)
            np.add(p[:, 0], tmp, out=p[:, 0])
            np.multiply(ca0, u[:, 0], out=p[:, a])
            np.multiply(w["caa"], u[:, a], out=tmp)
            np.add(p[:, a], tmp, out=p[:, a])
            for t in range(1, m):
                if t != a:
                    np.multiply(w["ctt"], u[:, t], out=p[:, t])
            if self._axis is not None:
                np.multiply(self._axis[k], p, out=p)
            if index == 0:
                np.copyto(s, p)
            else:
                np.add(s, p, out=s)
        out = dst[self._interior]
        np.multiply(self._transmittance, s, out=out)
        np.add(out, self._injection, out=out)
        self._current = 1 - self._current

    def _occluded(self, u: np.ndarray, j: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """``j + Phi_o * (u - j)``: the injection's free first step, the travelled light
        attenuated by the geometry volume (each operation rounded once)."""
        w = self._travelled
        np.subtract(u, j, out=w)
        np.multiply(phi, w, out=w)
        np.add(j, w, out=w)
        return w

    def _step(self, n: int) -> None:
        for _ in range(n):
            self._iterate()

    def _read_planar(self, previous: bool) -> np.ndarray:
        buf = self._buffers[1 - self._current if previous else self._current]
        return buf[self._interior].copy()

    def _write_planar(self, planar: np.ndarray) -> None:
        for buf in self._buffers:
            buf[self._interior] = planar

    def release(self) -> None:
        self._buffers = []
