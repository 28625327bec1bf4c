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
from flowlight.io.images import preview
from flowlight.model.steady import flow_matrix
from flowlight.apps.teach import QUICK, panels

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
behind, pictures = {}, {}
for kernel in (4, 8):
    light = fl.steady_state(zigzag, kernel=kernel)
    behind[kernel] = float(light[:, n // 2 + 2 :].max())
    pictures[f"{kernel} neighbours"] = preview(light, t, e, exposure=-1, scale=1, annotate=False)
panels("05_zigzag", pictures, width=260)
print("brightest cell behind the zigzag wall:", behind)

# %% [markdown]
# ## Isotropy
#
# One light in open space. Compare the light along a diagonal with the light along an
# axis at the same distance (interpolated between the axis cells): an isotropic spread
# gives the same value, a ratio of 1.

# %%
m = 41 if QUICK else 81
open_t = np.ones((m, m), np.float32)
open_e = np.zeros((m, m, 1), np.float32)
c = m // 2
open_e[c, c] = 1.0
field = fl.Scene(transmittance=open_t, emission=open_e)
spread, ratios = {}, {}
for kernel in (4, 8):
    light = fl.steady_state(field, kernel=kernel)[..., 0]
    spread[kernel] = light
    for d in (1, 2, m // 6):  # cells along the diagonal
        along_axis = np.interp(d * np.sqrt(2), np.arange(m - c), light[c, c:])
        ratios[kernel, d] = float(light[c + d, c + d] / along_axis)
    print(f"k{kernel}: diagonal / axis at " + ", ".join(f"{d * np.sqrt(2):.1f} cells {ratios[kernel, d]:.3f}" for d in (1, 2, m // 6)))

# %% [markdown]
# Lines of equal light show the shape of the spread: each band is a factor of 1.5 in
# light.

# %%
def bands(light, half=10):
    """The light around the centre in alternating bands, each a factor of 1.5."""
    window = light[c - half : c + half + 1, c - half : c + half + 1]
    level = np.floor(np.log(window) / np.log(1.5))
    shade = 0.35 + 0.65 * (level % 2)
    brightness = np.clip(np.log(window / window.min()) / np.log(window.max() / window.min()), 0.15, 1)
    return np.repeat((255 * shade * brightness).astype(np.uint8)[..., None], 3, axis=-1)


panels("05_isotropy", {f"{kernel} neighbours": bands(spread[kernel]) for kernel in (4, 8)}, width=260)

# %% [markdown]
# Near the light each kernel shows its footprint: the 4-cell kernel's diamond (the
# diagonal darker), the 8-cell kernel's square (the diagonal brighter). A few cells away
# both are round to within 2%. The talk's advice stands: pick the kernel
# the scene's walls allow.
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
steps = {"the start": preview(checker, scene.transmittance, exposure=-1, scale=1, annotate=False)}
for sw in (0.0, 0.5):
    sim = fl.Simulation(dark, self_weight=sw)
    sim.set_light(checker)
    sim.step(1)
    flips[sw] = float(np.corrcoef(sim.light.ravel(), checker.ravel())[0, 1])
    steps[f"one step, self_weight {sw}: " + ("flipped" if sw == 0 else "smoothed")] = preview(sim.light, scene.transmittance, exposure=-1, scale=1, annotate=False)
    print(f"self_weight {sw}: correlation with the starting checkerboard after one step {flips[sw]:+.3f}")
panels("05_checkerboard", steps, width=200)

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert behind[4] == 0.0 < behind[8], "8 neighbours leak through a diagonal gap, 4 do not"
far = m // 6
assert abs(ratios[4, far] - 1) < 0.02 and abs(ratios[8, far] - 1) < 0.02, "both spread nearly isotropically far from the light"
assert ratios[4, 1] < 0.97 and ratios[8, 1] > 1.02, "near the light: the 4-cell diamond, the 8-cell square"
assert abs(spectrum[0.0][0] + spectrum[0.0][1]) < 1e-6, "without a centre weight the spectrum is symmetric"
assert spectrum[0.5][1] > spectrum[0.25][1] > spectrum[0.0][1], "a centre weight damps the checkerboard"
assert flips[0.0] < -0.5 and flips[0.5] > 0, "the plain average flips the checkerboard every step; a centre weight does not"
print("lesson 05: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Make the zigzag wall two cells thick (each row's wall cell and the one
# to its right). Predict, then measure: does the 8-cell kernel still leak?
#
# **Exercise 2.** The centre weight mixes each cell with itself: M_sw = sw I + (1 - sw) M_0
# on the open cells. What does that do to each eigenvalue? Use it to find the centre
# weight at which the most negative eigenvalue of this room becomes exactly 0, and
# check it with `eigs`.

# %%
# your answers here
