"""An independent, cell-by-cell implementation of DESIGN.md's iteration for tiny grids.

Written from the contract's text with Python loops and numpy scalars (each operation
rounds once in the working precision), sharing no code with flowlight's solvers: the
tests hold the reference (and through it every backend) to it.
"""

from __future__ import annotations

import itertools

import numpy as np


def offsets(dims: int, kernel: int):
    moves = {4: 1, 8: 2, 6: 1, 18: 2, 26: 3}[kernel]
    assert kernel in ((4, 8) if dims == 2 else (6, 18, 26))
    return [o for o in itertools.product((-1, 0, 1), repeat=dims) if 0 < sum(map(abs, o)) <= moves]


def iterate(t, e, light, kernel, boundary, self_weight=0.0, a=None, dtype=np.float32, store=None):
    """One iteration; returns the new light. ``store`` is the storage dtype (float16)."""
    f = np.dtype(dtype).type
    shape = t.shape
    dims = len(shape)
    ks = offsets(dims, kernel)
    wn = f((1.0 - self_weight) / len(ks))
    wc = f(self_weight)
    out = np.zeros_like(light)
    channels = light.shape[-1]
    for c in itertools.product(*(range(n) for n in shape)):
        for ch in range(channels):
            s = None
            for o in ks:
                q = tuple(ci + oi for ci, oi in zip(c, o))
                if all(0 <= qi < n for qi, n in zip(q, shape)):
                    v = f(light[q + (ch,)])
                elif boundary == "dark":
                    v = f(0.0)
                elif boundary == "clamp":
                    v = f(light[tuple(min(max(qi, 0), n - 1) for qi, n in zip(q, shape)) + (ch,)])
                else:
                    v = f(boundary[ch])
                if a is not None:
                    factor = None
                    for k in range(dims):
                        if o[k]:
                            factor = f(a[c + (k,)]) if factor is None else f(factor * f(a[c + (k,)]))
                    v = f(factor * v)
                s = v if s is None else f(s + v)
            g = f(s * wn)
            if self_weight > 0:
                g = f(g + f(f(light[c + (ch,)]) * wc))
            out[c + (ch,)] = f(f(f(t[c]) * g) + f(e[c + (ch,)]))
    if store is not None:
        out = out.astype(store).astype(out.dtype)
    return out


def run(t, e, iterations, kernel, boundary, self_weight=0.0, a=None, dtype=np.float32, store=None):
    light = np.zeros(e.shape, dtype)
    for _ in range(iterations):
        light = iterate(t, e, light, kernel, boundary, self_weight, a, dtype, store)
    return light if store is None else light.astype(store)
