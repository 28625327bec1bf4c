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
# # 09 · Fractional and per-axis occlusion, dynamic objects
#
# *About 25 minutes.* "Occlusion doesn't have to be binary": a cell can let any share
# of the light through (transmittance T between 0 and 1): semi-transparent scenery,
# fog, and **dynamic objects as semi-occluded space**. And instead of one value a cell
# can hold one per axis (the talk's "directional component on occlusion"): a thin wall
# across x blocks the flow along x and lets the flow along y pass.

# %%
import numpy as np

import flowlight as fl
from flowlight.io.images import auto_exposure, preview
from flowlight.model.objects import Sphere, with_objects
from flowlight.apps.teach import QUICK, animate, panels, show

n = 24 if QUICK else 48

# %% [markdown]
# ## A glass wall
#
# A wall of cells with T = 0.5 between the light and the right half. A glass cell holds
# half the average of its neighbours: each pass through it halves the light that
# crosses, and the light behind is dimmer, not gone.

# %%
def corridor(t_wall):
    t = np.ones((n // 2, n), np.float32)
    t[:, n // 2] = t_wall
    e = np.zeros((n // 2, n, 1), np.float32)
    e[n // 4, 3] = 10.0
    return fl.Scene(transmittance=t, emission=e)


behind, pictures = {}, {}
for t_wall in (1.0, 0.5, 0.0):
    light = fl.steady_state(corridor(t_wall), kernel=4)
    behind[t_wall] = float(light[:, n // 2 + 2 :].mean())
    pictures[f"T = {t_wall} in the middle column"] = preview(light, corridor(t_wall).transmittance, exposure=0, scale=1, annotate=False)
    if t_wall == 0.5:
        padded = np.pad(light, ((1, 1), (1, 1), (0, 0)))
        average = (padded[:-2, 1:-1] + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:]) / 4
        glass_rule = float(np.abs(light[:, n // 2] - 0.5 * average[:, n // 2]).max() / light.max())
panels("09_glass", pictures, width=240)
print("mean light behind the wall, by its transmittance:", behind)
print(f"glass cells against half their neighbours' average: largest difference {glass_rule:.1e} (relative)")

# %% [markdown]
# ## Per-axis occlusion
#
# Axis transmittance A[..., k] scales the light that reaches a cell along numpy axis k
# (0 is y, 1 is x in 2D). A thin "louvre" across the upper part of the middle column: its
# cells take no light along x, but still along y, from the open cells below. A solid wall
# in the same cells is simply dark.

# %%
rows = slice(0, 3 * n // 8)
t = np.ones((n // 2, n), np.float32)
a = np.ones((n // 2, n, 2), np.float32)
a[rows, n // 2, 1] = 0.0  # no flow into these cells along x
e = np.zeros((n // 2, n, 1), np.float32)
e[n // 8, 3] = 10.0
louvre = fl.Scene(transmittance=t, emission=e, axis_transmittance=a)
light_louvre = fl.steady_state(louvre, kernel=4)
t_wall = t.copy()
t_wall[rows, n // 2] = 0.0
light_wall = fl.steady_state(fl.Scene(transmittance=t_wall, emission=e), kernel=4)
louvre_cells = float(light_louvre[rows, n // 2].mean())
wall_cells = float(light_wall[rows, n // 2].mean())
print(f"the louvre's own cells (lit along y only): {louvre_cells:.4f}; the same cells as a solid wall: {wall_cells:.4f}")
show("09_louvre", light_louvre, t, e, exposure=0)

# %% [markdown]
# ## A dynamic object moving through the light
#
# A sphere's coverage of each cell is written into the transmittance between steps:
# the light keeps flowing (no reset) and the shadow follows the sphere.

# %%
room = fl.io.builtins.cornell(12 if QUICK else 20, lamps=True)
nz, ny, nx = room.shape
floor_y = ny - 2  # the open cells just above the floor
positions = [int(x) for x in np.linspace(4, nx // 2 - 1, 3 if QUICK else 6)]  # left of the divider
sim = fl.Simulation(room)
sim.run_to(1e-2)
free = fl.Simulation(room)
free.run_to(1e-3)
shadows, unshadowed, frames = [], [], []
exposure = auto_exposure(free.light[nz // 2])
for x in positions:
    ball = Sphere(centre=(x + 0.5, ny * 0.65, nz / 2), radius=2.5)
    moved = with_objects(room, [ball])
    sim.set_scene(moved)  # the light keeps flowing: no reset
    sim.step(200 if QUICK else 400)
    shadows.append(float(sim.light[nz // 2, floor_y, x].sum()))
    unshadowed.append(float(free.light[nz // 2, floor_y, x].sum()))
    frames.append(preview(sim.light[nz // 2], moved.transmittance[nz // 2], exposure=exposure, scale=12, annotate=False))
print("floor light under the moving ball:", [f"{s:.3g}" for s in shadows])
print("the same floor cells without it:  ", [f"{s:.3g}" for s in unshadowed])
animate("09_moving_ball", frames, fps=2, caption=f"the middle slice (z = {nz // 2}) as the ball moves to x = " + ", ".join(map(str, positions)))

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert behind[1.0] > behind[0.5] > behind[0.0] == 0.0, "fractional occlusion dims, a wall blocks"
assert glass_rule < 1e-9, "a glass cell holds half its neighbours' average"
assert louvre_cells > 0 == wall_cells, "per-axis occlusion lets the other axis through"
assert all(s < 0.9 * u for s, u in zip(shadows, unshadowed)), "the ball casts its shadow where it is"
print("lesson 09: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Two glass walls of T = 0.5, one behind the other, or one wall of
# T = 0.25: which lets more light into the right half? Guess first (0.5 x 0.5 = 0.25...),
# then measure.
#
# **Exercise 2.** Fog: give the whole right half of the corridor T = 0.9. Compare the
# light along the middle row with the clear corridor: how does the ratio fog / clear
# fall with the distance into the fog?

# %%
# your answers here
