"""The lpv's directional geometry volume: DESIGN.md's "Occlusion, the geometry volume".

With ``LpvConfig(occlusion="geometry")`` the light crossing a face is attenuated by the
blocking potential of the surfaces around that face, evaluated in the direction of
travel, as Kaplanyan and Dachsbacher's geometry volume does. Here the surfaces are the
faces between cells of different transmittance (the walls' faces and the dynamic
objects, which are written into T first), each a clamped-cosine lobe about its normal
weighted by the drop in transmittance across it, projected on the two bands and held at
the cell corners (the half-cell offset).

Three steps, each in the working precision and in DESIGN.md's order, so every engine
that follows them gets the same bits:

- :func:`face_differences`: ``Delta_k`` across every face of numpy axis k;
- :func:`geometry_volume`: the potential ``(G0, Gx, Gy[, Gz])`` at every corner;
- :func:`face_transmission`: what the propagation reads, ``Phi_o(c)``, the fraction of
  the light from ``c + o`` that crosses into ``c`` (one grid-shaped array per face
  offset o of the rule, in its order).

:func:`transmission_for` runs the three from a scene's transmittance.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from flowlight.model.config import neighbourhood
from flowlight.model.errors import FlowlightError

OCCLUSIONS = ("cell", "geometry")
"""How the lpv's light is occluded (DESIGN.md): ``cell``, the transmittance of the cell
entered; ``geometry``, that and the directional geometry volume at the face crossed."""


def lobe_constants(dims: int) -> tuple[float, float]:
    """(kappa0, kappa1) in float64: the two-band projection of a clamped cosine
    ``max(0, n . w)`` evaluates to ``kappa0 + kappa1 (n . w)``: 3D 1/4 and 1/2 (spherical
    harmonics), 2D 1/pi and 1/2 (circular harmonics)."""
    if dims == 3:
        return 0.25, 0.5
    if dims == 2:
        return 1.0 / math.pi, 0.5
    raise FlowlightError(f"dims: {dims} is not 2 or 3")


def weights(dims: int, dtype) -> tuple:
    """(g0, g1) rounded once to ``dtype``: ``kappa0 / N`` and ``-kappa1 / N`` with
    N = 2^(d-1), the corners a face has (3D 1/16 and -1/8, exact; 2D 1/(2 pi) and -1/4)."""
    k0, k1 = lobe_constants(dims)
    n = 2 ** (dims - 1)
    dtype = np.dtype(dtype)
    return dtype.type(k0 / n), dtype.type(-k1 / n)


def face_differences(transmittance: np.ndarray, dtype) -> list[np.ndarray]:
    """``Delta_k = T(c) - T(c - e_k)`` for every face of numpy axis k, one subtraction
    rounded once; the faces on the grid's border are 0. Entry k has n_k + 1 face planes
    along axis k and the cells along the others."""
    t = np.asarray(transmittance).astype(dtype)
    out = []
    for k in range(t.ndim):
        shape = list(t.shape)
        shape[k] += 1
        d = np.zeros(shape, dtype)
        inner = [slice(None)] * t.ndim
        inner[k] = slice(1, -1)
        high = [slice(None)] * t.ndim
        high[k] = slice(1, None)
        low = [slice(None)] * t.ndim
        low[k] = slice(None, -1)
        np.subtract(t[tuple(high)], t[tuple(low)], out=d[tuple(inner)])
        out.append(d)
    return out


def _corner_offsets(dims: int, k: int):
    """The 2^(d-1) offsets over the axes other than k, lexicographic in numpy axis order."""
    others = [j for j in range(dims) if j != k]
    for deltas in itertools.product((0, 1), repeat=dims - 1):
        yield dict(zip(others, deltas))


def geometry_volume(transmittance: np.ndarray, dtype) -> np.ndarray:
    """The blocking potential at every corner, shape ``(d + 1,) + (n + 1 per axis)``,
    ordered (G0, Gx, Gy[, Gz]) by world axis as the lpv's coefficients (numpy axis k at
    index 1 + d-1-k): ``B(w) = G0 + G . w`` (DESIGN.md).

    For corner q and numpy axis k, over the N faces of axis k that touch q (the face
    plane q_k, the cells q_j - 1 and q_j along each other axis j, lexicographic; a face
    outside the grid is 0): ``s_k`` the sum of their Delta and ``a_k`` the sum of their
    |Delta|, left to right. Then ``G0 = g0 * (a_0 + a_1 [+ a_2])`` (numpy axis order) and
    ``G_k = g1 * s_k``, each sum and product rounded once."""
    t = np.asarray(transmittance)
    dims = t.ndim
    dtype = np.dtype(dtype)
    g0, g1 = weights(dims, dtype)
    corners = tuple(n + 1 for n in t.shape)
    out = np.zeros((dims + 1,) + corners, dtype)
    total_abs = None
    for k, delta in enumerate(face_differences(t, dtype)):
        # pad the other axes by one zero face each side: cell q_j - 1 + delta_j sits at q_j + delta_j
        pad = [(0, 0) if j == k else (1, 1) for j in range(dims)]
        padded = np.pad(delta, pad)
        s = None
        a = None
        for offs in _corner_offsets(dims, k):
            index = tuple(slice(None) if j == k else slice(offs[j], offs[j] + corners[j]) for j in range(dims))
            term = padded[index]
            s = term.copy() if s is None else np.add(s, term)
            a = np.abs(term) if a is None else np.add(a, np.abs(term))
        np.multiply(g1, s, out=out[1 + dims - 1 - k])
        total_abs = a if total_abs is None else np.add(total_abs, a)
    np.multiply(g0, total_abs, out=out[0])
    return out


def face_transmission(volume: np.ndarray, dtype) -> np.ndarray:
    """``Phi_o(c)`` for every face offset o of the lpv's rule (neighbourhood order) and
    cell c, shape ``(2d,) + grid``: the light from the source ``c + o`` crossing the face
    between it and c, travelling ``-o`` (sign sg along numpy axis k), passes

        b0 = sum of G0, bk = sum of G_k over the face's N corners (lexicographic),
        B = (b0 + sg * bk) * (1 / N),     Phi = 1 - min(max(B, 0), 1),

    each sum, product and difference rounded once (``sg * bk`` and ``* (1/N)`` are exact)."""
    volume = np.asarray(volume)
    dims = volume.ndim - 1
    dtype = np.dtype(dtype)
    grid = tuple(n - 1 for n in volume.shape[1:])
    inv = dtype.type(1.0 / 2 ** (dims - 1))
    one = dtype.type(1.0)
    zero = dtype.type(0.0)
    offsets = neighbourhood(dims, 2 * dims)
    out = np.empty((len(offsets),) + grid, dtype)
    for i, o in enumerate(offsets):
        k = next(j for j, step in enumerate(o) if step)
        sg = -o[k]
        plane = 1 if o[k] > 0 else 0  # the face of c towards the source: plane c_k or c_k + 1
        b0 = bk = None
        for offs in _corner_offsets(dims, k):
            index = tuple(
                slice(plane, plane + grid[j]) if j == k else slice(offs[j], offs[j] + grid[j]) for j in range(dims)
            )
            g0 = volume[0][index]
            gk = volume[1 + dims - 1 - k][index]
            b0 = g0.copy() if b0 is None else np.add(b0, g0)
            bk = gk.copy() if bk is None else np.add(bk, gk)
        signed = bk if sg > 0 else np.negative(bk)
        b = np.multiply(np.add(b0, signed), inv)
        np.subtract(one, np.minimum(np.maximum(b, zero), one), out=out[i])
    return out


def transmission_for(transmittance: np.ndarray, dtype) -> np.ndarray:
    """``Phi`` from a scene's transmittance (the objects written into it first)."""
    return face_transmission(geometry_volume(transmittance, dtype), dtype)


def check_occlusion(occlusion: str) -> str:
    if occlusion not in OCCLUSIONS:
        raise FlowlightError(f"occlusion: {occlusion!r} is not one of {', '.join(OCCLUSIONS)} for the lpv model")
    return occlusion
