"""An independent, cell-by-cell implementation of DESIGN.md's LPV rule for tiny grids.

Written from the contract's text with Python loops and numpy scalars (each operation
rounds once in the working precision), sharing no code with flowlight: the LPV
conformance vectors (tests/vectors/lpv/) are its output. In float32 the constants are
DESIGN.md's hex values; in float64 its closed forms, evaluated here. ``faces="exact"``
takes c0a, caa and ctt from DESIGN.md's "Exact face integrals" instead;
``occlusion="geometry"`` adds "Occlusion, the geometry volume" (face differences, the
potential at the corners, what each face passes, and the step's ``u = j + Phi (u - j)``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

f = np.float32

HEX = {
    3: dict(c00="0x1.555556p-3", c0a="0x1.0e5daap-2", ca0="0x1.2d9a6ap-5", caa="0x1.05322ep-4",
            ctt="0x1.edc904p-5", Y0="0x1.20dd76p-2", K0="0x1.c5bf8ap+1", K1="0x1.05f8bep+2",
            g0="0x1p-4", g1="-0x1p-3"),
    2: dict(c00="0x1p-2", c0a="0x1.5379aap-2", ca0="0x1.d1f1d0p-4", caa="0x1.4978fap-3",
            ctt="0x1.a8a6dcp-4", Y0="0x1.988454p-2", K0="0x1.40d932p+1", K1="0x1.645f7cp+1",
            g0="0x1.45f306p-3", g1="-0x1p-2"),
}
# DESIGN.md "Exact face integrals": the three weights that change, float32 hex
HEX_EXACT = {
    3: dict(c0a="0x1.eb67a6p-3", caa="0x1.f91bdep-5", ctt="0x1.1e04a2p-4"),
    2: dict(c0a="0x1.45f306p-2", caa="0x1.43d136p-3", ctt="0x1.eebfacp-4"),
}


def closed_forms(dims, faces="centre"):
    """DESIGN.md's tables in float64: the centre weights, the exact faces' three, the
    basis' constants and the geometry volume's g0 = kappa0 / N, g1 = -kappa1 / N."""
    pi, atan, sqrt = math.pi, math.atan, math.sqrt
    if dims == 3:
        wf = 4 * atan(1 / (3 * sqrt(11)))
        ws = pi / 6 - atan(1 / (3 * sqrt(11)))
        out = dict(c00=1 / 6, c0a=sqrt(3) / (4 * pi) * (wf + 8 * ws / sqrt(5)), ca0=wf / (2 * pi * sqrt(3)),
                   caa=wf / (2 * pi), ctt=ws / (pi * sqrt(5)), Y0=1 / (2 * sqrt(pi)), K0=2 * sqrt(pi),
                   K1=4 * sqrt(pi / 3), g0=0.25 / 4, g1=-0.5 / 4)
        if faces == "exact":
            gf = 4 * atan(1 / sqrt(10)) / sqrt(10)
            gst = 3 * atan(1 / sqrt(10)) / sqrt(10) + atan(3 / sqrt(2)) / sqrt(2) - sqrt(2) * atan(1 / sqrt(2))
            out.update(c0a=sqrt(6) * atan(1 / sqrt(2)) / (2 * pi), caa=gf / (2 * pi), ctt=gst / pi)
        return out
    wf = 2 * atan(1 / 3)
    ws = atan(1 / 2)
    out = dict(c00=1 / 4, c0a=(wf + 4 * ws / sqrt(5)) / (pi * sqrt(2)), ca0=wf / (4 * sqrt(2)), caa=wf / 4,
               ctt=ws / (2 * sqrt(5)), Y0=1 / sqrt(2 * pi), K0=sqrt(2 * pi), K1=pi ** 1.5 / 2,
               g0=(1 / pi) / 2, g1=-0.5 / 2)
    if faces == "exact":
        gf = 2 / sqrt(10)
        gst = 3 / sqrt(10) - 1 / sqrt(2)
        out.update(c0a=1 / pi, caa=gf / 4, ctt=gst / 2)
    return out


def const(dims, name, faces="centre", dtype=f):
    if faces not in ("centre", "exact"):
        raise ValueError(faces)
    if dtype is np.float64:
        return np.float64(closed_forms(dims, faces)[name])
    if faces == "exact" and name in HEX_EXACT[dims]:
        return f(float.fromhex(HEX_EXACT[dims][name]))
    return f(float.fromhex(HEX[dims][name]))


def face_offsets(dims):
    return [o for o in itertools.product((-1, 0, 1), repeat=dims) if sum(map(abs, o)) == 1]


def cells(shape):
    return itertools.product(*(range(n) for n in shape))


def injection(e, d=None, dtype=f):
    """J per cell, shape grid + (C, dims + 1): J0 = K0 * E, J[1 + a] = K1 * D_k."""
    shape = e.shape[:-1]
    dims = len(shape)
    channels = e.shape[-1]
    j = np.zeros(shape + (channels, dims + 1), dtype)
    for c in cells(shape):
        for ch in range(channels):
            j[c + (ch, 0)] = const(dims, "K0", dtype=dtype) * dtype(e[c + (ch,)])
            if d is not None:
                for k in range(dims):
                    j[c + (ch, 1 + (dims - 1 - k))] = const(dims, "K1", dtype=dtype) * dtype(d[c + (ch, k)])
    return j


# ------------------------------------------------------------- the geometry volume
def face_difference(t, k, plane, cell, dtype=f):
    """Delta across the face of numpy axis k at face plane ``plane`` (cells ``plane - 1``
    and ``plane`` along k), ``cell`` the indices along the other axes (a dict); 0 on the
    grid's border and outside it."""
    shape = t.shape
    if not 0 < plane < shape[k]:
        return dtype(0)
    if any(not 0 <= i < shape[j] for j, i in cell.items()):
        return dtype(0)
    high = tuple(plane if j == k else cell[j] for j in range(len(shape)))
    low = tuple(plane - 1 if j == k else cell[j] for j in range(len(shape)))
    return dtype(dtype(t[high]) - dtype(t[low]))


def corner_potential(t, q, dtype=f):
    """(G0, Gx, Gy[, Gz]) at corner q (a tuple of corner indices, numpy axis order)."""
    dims = t.ndim
    g0, g1 = const(dims, "g0", dtype=dtype), const(dims, "g1", dtype=dtype)
    out = [dtype(0)] * (dims + 1)
    absolute = []
    for k in range(dims):
        others = [j for j in range(dims) if j != k]
        s = a = None
        for choice in itertools.product((-1, 0), repeat=dims - 1):  # cells q_j - 1, then q_j
            delta = face_difference(t, k, q[k], {j: q[j] + c for j, c in zip(others, choice)}, dtype)
            s = delta if s is None else dtype(s + delta)
            a = abs(delta) if a is None else dtype(a + abs(delta))
        out[1 + dims - 1 - k] = dtype(g1 * s)
        absolute.append(a)
    total = absolute[0]
    for a in absolute[1:]:
        total = dtype(total + a)
    out[0] = dtype(g0 * total)
    return out


def corner_potentials(t, dtype=f):
    """The potential at every corner: a dict from corner (numpy axis order) to (G0, Gx, ...)."""
    return {q: corner_potential(t, q, dtype) for q in cells(tuple(n + 1 for n in t.shape))}


def potential_volume(t, dtype=f):
    """The corner potentials as one array, (d + 1,) + (n + 1 per axis): (G0, Gx, ...) first."""
    shape = tuple(n + 1 for n in t.shape)
    corners = corner_potentials(t, dtype)
    out = np.zeros((t.ndim + 1,) + shape, dtype)
    for q in cells(shape):
        out[(slice(None),) + q] = corners[q]
    return out


def face_pass(t, c, o, dtype=f, corners=None):
    """Phi_o(c): what the face between the source c + o and c passes of light crossing it
    (``corners``: :func:`corner_potentials`, computed here if not given)."""
    dims = t.ndim
    k = [i for i in range(dims) if o[i]][0]
    sg = dtype(-o[k])
    plane = c[k] + 1 if o[k] > 0 else c[k]
    others = [j for j in range(dims) if j != k]
    b0 = bk = None
    for choice in itertools.product((0, 1), repeat=dims - 1):  # corners c_j, then c_j + 1
        q = [0] * dims
        q[k] = plane
        for j, step in zip(others, choice):
            q[j] = c[j] + step
        g = corner_potential(t, tuple(q), dtype) if corners is None else corners[tuple(q)]
        b0 = g[0] if b0 is None else dtype(b0 + g[0])
        gk = g[1 + dims - 1 - k]
        bk = gk if bk is None else dtype(bk + gk)
    b = dtype(dtype(b0 + dtype(sg * bk)) * dtype(1.0 / 2 ** (dims - 1)))
    return dtype(dtype(1) - min(max(b, dtype(0)), dtype(1)))


def face_passes(t, dtype=f):
    """Phi for every face offset (DESIGN.md's order) and cell: shape (2d,) + grid."""
    corners = corner_potentials(t, dtype)
    offsets = face_offsets(t.ndim)
    out = np.zeros((len(offsets),) + t.shape, dtype)
    for i, o in enumerate(offsets):
        for c in cells(t.shape):
            out[(i,) + c] = face_pass(t, c, o, dtype, corners)
    return out


# ------------------------------------------------------------------------ the step
def iterate(t, j, v, boundary, a=None, faces="centre", phi=None):
    """One iteration of the coefficients v (grid + (C, d + 1)); returns the new ones.
    ``phi`` (:func:`face_passes`): the geometry volume's occlusion; the dtype is v's."""
    dtype = v.dtype.type
    shape = t.shape
    dims = len(shape)
    channels = v.shape[-2]
    m = dims + 1
    c00, c0a, ca0, caa, ctt = (const(dims, n, faces, dtype) for n in ("c00", "c0a", "ca0", "caa", "ctt"))
    out = np.zeros_like(v)
    for c in cells(shape):
        for ch in range(channels):
            s = None
            for index, o in enumerate(face_offsets(dims)):
                k = [i for i in range(dims) if o[i]][0]
                sg = dtype(-o[k])
                ax = 1 + (dims - 1 - k)
                q = tuple(ci + oi for ci, oi in zip(c, o))
                inside = all(0 <= qi < n for qi, n in zip(q, shape))
                if inside:
                    u = [dtype(x) for x in v[q + (ch,)]]
                elif boundary == "dark":
                    u = [dtype(0)] * m
                elif boundary == "clamp":
                    u = [dtype(x) for x in v[tuple(min(max(qi, 0), n - 1) for qi, n in zip(q, shape)) + (ch,)]]
                else:
                    u = [const(dims, "K0", dtype=dtype) * dtype(boundary[ch])] + [dtype(0)] * (m - 1)
                if phi is not None:
                    js = [dtype(x) for x in j[q + (ch,)]] if inside else [dtype(0)] * m
                    p_o = phi[(index,) + c]
                    u = [dtype(jj + dtype(p_o * dtype(uu - jj))) for uu, jj in zip(u, js)]
                p = [dtype(0)] * m
                p[0] = dtype(dtype(c00 * u[0]) + dtype(dtype(sg * c0a) * u[ax]))
                p[ax] = dtype(dtype(dtype(sg * ca0) * u[0]) + dtype(caa * u[ax]))
                for tt in range(1, m):
                    if tt != ax:
                        p[tt] = dtype(ctt * u[tt])
                if a is not None:
                    p = [dtype(dtype(a[c + (k,)]) * x) for x in p]
                s = p if s is None else [dtype(x + y) for x, y in zip(s, p)]
            for i in range(m):
                out[c + (ch, i)] = dtype(dtype(dtype(t[c]) * s[i]) + j[c + (ch, i)])
    return out


def run(t, e, iterations, boundary, a=None, d=None, faces="centre", occlusion="cell", dtype=f, start="zero"):
    """Coefficients after ``iterations`` from zero (``start="injection"``: from V = J, the
    accumulated frame's start under the geometry volume), grid + (C, d + 1)."""
    if occlusion not in ("cell", "geometry"):
        raise ValueError(occlusion)
    dims = t.ndim
    j = injection(e, d, dtype)
    phi = face_passes(t, dtype) if occlusion == "geometry" else None
    v = j.copy() if start == "injection" else np.zeros(t.shape + (e.shape[-1], dims + 1), dtype)
    for _ in range(iterations):
        v = iterate(t, j, v, boundary, a, faces, phi)
    return v


def light(v):
    """L = Y0 * v0 per channel."""
    dims = v.ndim - 2
    dtype = v.dtype.type
    return (const(dims, "Y0", dtype=dtype) * v[..., 0].astype(dtype)).astype(dtype)
