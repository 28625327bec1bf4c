# %% [markdown]
# # Answers to lesson 05's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np
import scipy.sparse.linalg as spla

import flowlight as fl
from flowlight.model.config import FlowConfig
from flowlight.model.steady import flow_matrix
from flowlight.apps.teach import QUICK

n = 24 if QUICK else 48

# %% Exercise 1
# Two cells thick, each wall row overlaps the next by one cell: every diagonal from an
# open cell on one side lands on a wall cell or on its own side. No leak.
t = np.ones((n, n), np.float32)
for y in range(n):
    t[y, n // 2 + (y % 2)] = 0.0
    t[y, n // 2 + (y % 2) + 1] = 0.0
e = np.zeros((n, n, 1), np.float32)
e[n // 2, n // 6] = 10.0
thick = fl.Scene(transmittance=t, emission=e)
behind = {kernel: float(fl.steady_state(thick, kernel=kernel)[:, n // 2 + 3 :].max()) for kernel in (4, 8)}
print("brightest cell behind the thick zigzag:", behind)
assert behind[4] == behind[8] == 0.0

# %% Exercise 2
# On the open cells every eigenvalue moves to sw + (1 - sw) lambda: the largest, near
# 1, barely moves (slower smoothing), the most negative, -lambda_max here (the spectrum
# is symmetric), reaches 0 at sw = lambda_max / (1 + lambda_max).
scene = fl.io.builtins.room(16 if QUICK else 32, 16 if QUICK else 32, channels=1)


def extremes(sw):
    matrix, _ = flow_matrix(scene, FlowConfig(dims=2, channels=1, kernel=4, self_weight=sw))
    return tuple(float(spla.eigs(matrix, k=1, which=which, return_eigenvectors=False, maxiter=20000)[0].real) for which in ("LR", "SR"))


top, low = extremes(0.0)
assert np.isclose(top, -low)
for sw in (0.25, 0.5):
    predicted = (sw + (1 - sw) * top, sw + (1 - sw) * low)
    assert np.allclose(extremes(sw), predicted, atol=1e-6), sw
zero_at = top / (1 + top)
print(f"the most negative eigenvalue is 0 at self_weight {zero_at:.4f}: measured {extremes(zero_at)[1]:+.2e}")
assert abs(extremes(zero_at)[1]) < 1e-6

print("answers 05: all hold")
