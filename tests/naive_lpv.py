"""An independent, cell-by-cell implementation of DESIGN.md's LPV rule for tiny grids.

Written from the contract's text with Python loops and numpy scalars (each operation
rounds once in float32), with the constants taken from DESIGN.md's hex values, sharing
no code with flowlight: the LPV conformance vectors (tests/vectors/lpv/) are its output.
``faces="exact"`` takes c0a, caa and ctt from DESIGN.md's "Exact face integrals" instead.
"""

from __future__ import annotations

import itertools

import numpy as np

f = np.float32

HEX = {
    3: dict(c00="0x1.555556p-3", c0a="0x1.0e5daap-2", ca0="0x1.2d9a6ap-5", caa="0x1.05322ep-4",
            ctt="0x1.edc904p-5", Y0="0x1.20dd76p-2", K0="0x1.c5bf8ap+1", K1="0x1.05f8bep+2"),
    2: dict(c00="0x1p-2", c0a="0x1.5379aap-2", ca0="0x1.d1f1d0p-4", caa="0x1.4978fap-3",
            ctt="0x1.a8a6dcp-4", Y0="0x1.988454p-2", K0="0x1.40d932p+1", K1="0x1.645f7cp+1"),
}
# DESIGN.md "Exact face integrals": the three weights that change, float32 hex
HEX_EXACT = {
    3: dict(c0a="0x1.eb67a6p-3", caa="0x1.f91bdep-5", ctt="0x1.1e04a2p-4"),
    2: dict(c0a="0x1.45f306p-2", caa="0x1.43d136p-3", ctt="0x1.eebfacp-4"),
}


def const(dims, name, faces="centre"):
    if faces == "exact" and name in HEX_EXACT[dims]:
        return f(float.fromhex(HEX_EXACT[dims][name]))
    if faces not in ("centre", "exact"):
        raise ValueError(faces)
    return f(float.fromhex(HEX[dims][name]))


def face_offsets(dims):
    return [o for o in itertools.product((-1, 0, 1), repeat=dims) if sum(map(abs, o)) == 1]


def injection(e, d=None):
    """J per cell, shape grid + (C, dims + 1): J0 = K0 * E, J[1 + a] = K1 * D_k."""
    shape = e.shape[:-1]
    dims = len(shape)
    channels = e.shape[-1]
    j = np.zeros(shape + (channels, dims + 1), f)
    for c in itertools.product(*(range(n) for n in shape)):
        for ch in range(channels):
            j[c + (ch, 0)] = const(dims, "K0") * f(e[c + (ch,)])
            if d is not None:
                for k in range(dims):
                    j[c + (ch, 1 + (dims - 1 - k))] = const(dims, "K1") * f(d[c + (ch, k)])
    return j


def iterate(t, j, v, boundary, a=None, faces="centre"):
    """One iteration of the coefficients v (grid + (C, d + 1)); returns the new ones."""
    shape = t.shape
    dims = len(shape)
    channels = v.shape[-2]
    m = dims + 1
    c00, c0a, ca0, caa, ctt = (const(dims, n, faces) for n in ("c00", "c0a", "ca0", "caa", "ctt"))
    out = np.zeros_like(v)
    for c in itertools.product(*(range(n) for n in shape)):
        for ch in range(channels):
            s = None
            for o in face_offsets(dims):
                k = [i for i in range(dims) if o[i]][0]
                sg = f(-o[k])
                ax = 1 + (dims - 1 - k)
                q = tuple(ci + oi for ci, oi in zip(c, o))
                if all(0 <= qi < n for qi, n in zip(q, shape)):
                    u = [f(x) for x in v[q + (ch,)]]
                elif boundary == "dark":
                    u = [f(0)] * m
                elif boundary == "clamp":
                    u = [f(x) for x in v[tuple(min(max(qi, 0), n - 1) for qi, n in zip(q, shape)) + (ch,)]]
                else:
                    u = [const(dims, "K0") * f(boundary[ch])] + [f(0)] * (m - 1)
                p = [f(0)] * m
                p[0] = f(f(c00 * u[0]) + f(f(sg * c0a) * u[ax]))
                p[ax] = f(f(f(sg * ca0) * u[0]) + f(caa * u[ax]))
                for tt in range(1, m):
                    if tt != ax:
                        p[tt] = f(ctt * u[tt])
                if a is not None:
                    p = [f(f(a[c + (k,)]) * x) for x in p]
                s = p if s is None else [f(x + y) for x, y in zip(s, p)]
            for i in range(m):
                out[c + (ch, i)] = f(f(f(t[c]) * s[i]) + j[c + (ch, i)])
    return out


def run(t, e, iterations, boundary, a=None, d=None, faces="centre"):
    """Coefficients after ``iterations`` from zero, grid + (C, d + 1), float32."""
    dims = t.ndim
    j = injection(e, d)
    v = np.zeros(t.shape + (e.shape[-1], dims + 1), f)
    for _ in range(iterations):
        v = iterate(t, j, v, boundary, a, faces)
    return v


def light(v):
    """L = Y0 * v0 per channel."""
    dims = v.ndim - 2
    return (const(dims, "Y0") * v[..., 0].astype(f)).astype(f)
