# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 05 · Kernels: 4 against 8 neighbours, leaks, isotropy, the centre weight
#
# *About 25 minutes.* The talk averages "up + down + left + right, or diagonals too".
# The choice matters three ways:
#
# 1. **leaks**: the blur kernel must never sample the wrong side of a wall; with
#    diagonals, a wall whose cells touch only at their corners lets light through;
# 2. **isotropy**: light from a point should spread the same way in every direction;
# 3. **odd/even decoupling**: the pure 4-neighbour average never mixes a cell with
#    itself, so the grid splits into two interleaved checkerboards that converge apart;
#    a centre weight (`self_weight`) couples them.

# %%
import numpy as np
import scipy.sparse.linalg as spla

import flowlight as fl
from flowlight.model.config import FlowConfig
from flowlight.model.steady import flow_matrix
from flowlight.apps.teach import QUICK, show

n = 24 if QUICK else 48

# %% [markdown]
# ## Leaks through diagonal gaps
#
# A zigzag wall: each wall cell touches the next only at a corner. The 4-cell kernel
# never reads across it; the 8-cell kernel reads the diagonal neighbour, which is on
# the other side.

# %%
t = np.ones((n, n), np.float32)
for y in range(n):
    t[y, n // 2 + (y % 2)] = 0.0
e = np.zeros((n, n, 1), np.float32)
e[n // 2, n // 6] = 10.0
zigzag = fl.Scene(transmittance=t, emission=e)
behind = {}
for kernel in (4, 8):
    light = fl.steady_state(zigzag, kernel=kernel)
    behind[kernel] = float(light[:, n // 2 + 2 :].max())
    show(f"05_zigzag_k{kernel}", light, t, e, exposure=-1)
print("brightest cell behind the zigzag wall:", behind)

# %% [markdown]
# ## Isotropy
#
# One light in open space. Compare the light at the same distance along an axis and
# along a diagonal: an isotropic spread gives the same value.

# %%
m = 41 if QUICK else 81
open_t = np.ones((m, m), np.float32)
open_e = np.zeros((m, m, 1), np.float32)
c = m // 2
open_e[c, c] = 1.0
field = fl.Scene(transmittance=open_t, emission=open_e)
ratios = {}
r = m // 4
d = int(round(r / np.sqrt(2)))
for kernel in (4, 8):
    light = fl.steady_state(field, kernel=kernel)[..., 0]
    axis_value = light[c, c + r]
    diagonal_value = light[c + d, c + d]  # distance d * sqrt(2), close to r
    ratios[kernel] = float(diagonal_value / axis_value)
    print(f"k{kernel}: diagonal / axis at distance {r} vs {d * np.sqrt(2):.2f}: {ratios[kernel]:.4f}")

# %% [markdown]
# Both are close to isotropic far from the light; near the light the 8-cell kernel's
# square footprint shows. The talk's advice stands: pick the kernel the scene's walls
# allow.
#
# ## Odd/even decoupling and the centre weight
#
# The iteration matrix's eigenvalues tell how each error pattern decays per step. With
# the 4-cell average and no centre weight the spectrum is symmetric: the checkerboard
# pattern (eigenvalue near -1) decays as slowly as the smoothest error (near +1), and it
# flips sign every step. A centre weight sw moves the negative end towards 0.

# %%
scene = fl.io.builtins.room(16 if QUICK else 32, 16 if QUICK else 32, channels=1)
spectrum = {}
for sw in (0.0, 0.25, 0.5):
    m_matrix, _ = flow_matrix(scene, FlowConfig(dims=2, channels=1, kernel=4, self_weight=sw))
    top = spla.eigs(m_matrix, k=1, which="LR", return_eigenvectors=False, maxiter=20000)[0].real
    low = spla.eigs(m_matrix, k=1, which="SR", return_eigenvectors=False, maxiter=20000)[0].real
    spectrum[sw] = (float(top), float(low))
    print(f"self_weight {sw}: largest {top:+.5f}, most negative {low:+.5f}")

# %% [markdown]
# You can see the checkerboard: start from a light that alternates between neighbours
# and watch it flip every step.

# %%
checker = ((np.indices(scene.shape).sum(axis=0) % 2) * 2.0).astype(np.float32)[..., None]
checker[scene.transmittance == 0] = 0
dark = scene.replace(emission=np.zeros(scene.shape + (1,), np.float32))
flips = {}
for sw in (0.0, 0.5):
    sim = fl.Simulation(dark, self_weight=sw)
    sim.set_light(checker)
    sim.step(1)
    flips[sw] = float(np.corrcoef(sim.light.ravel(), checker.ravel())[0, 1])
    print(f"self_weight {sw}: correlation with the starting checkerboard after one step {flips[sw]:+.3f}")

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert behind[4] == 0.0 < behind[8], "8 neighbours leak through a diagonal gap, 4 do not"
assert abs(ratios[4] - 1) < 0.15 and abs(ratios[8] - 1) < 0.15, "both spread nearly isotropically far from the light"
assert abs(spectrum[0.0][0] + spectrum[0.0][1]) < 1e-6, "without a centre weight the spectrum is symmetric"
assert spectrum[0.5][1] > spectrum[0.25][1] > spectrum[0.0][1], "a centre weight damps the checkerboard"
assert flips[0.0] < -0.5 and flips[0.5] > 0, "the plain average flips the checkerboard every step; a centre weight does not"
print("lesson 05: all claims hold")
