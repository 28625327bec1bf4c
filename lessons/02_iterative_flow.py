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
# # 02 · Iterative flow in 2D
#
# *About 25 minutes.* The talk's fundamental idea: spread the work across many frames,
# and simulate light moving through the scene iteratively rather than instantaneously.
# The simplest representation is a regular grid of cells, solid or open, each holding
# "how light is this cell". **One iteration** turns the volume V into V':
#
# - all reads from V, all writes to V' (double buffering);
# - if a cell is solid, its light is 0; otherwise it is the average of its neighbours
#   (up + down + left + right) / 4;
# - emitters add their light.
#
# "It's a blur": then solid space is forced to zero and light is added where the
# emitters are. Each iteration moves light one cell.

# %%
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK, animate, show
from flowlight.io.images import preview

# %% [markdown]
# ## The rule by hand
#
# We write the rule in a few lines of numpy, for a grid with walls (T = 0) and one light,
# and compare it with flowlight's reference backend. Outside the grid is dark.

# %%
scene = fl.builtin_scene("room") if not QUICK else fl.io.builtins.room(16, 32)
scene  # a scene shows itself: its emitters, its walls and a line that says what it is

# %%
t = scene.transmittance
e = scene.dense_emission()


def one_iteration(light):
    padded = np.pad(light, ((1, 1), (1, 1), (0, 0)))  # dark outside the grid
    up, down = padded[:-2, 1:-1], padded[2:, 1:-1]
    left, right = padded[1:-1, :-2], padded[1:-1, 2:]
    average = (((up + left) + right) + down) * np.float32(0.25)  # DESIGN.md's order: (-1,0), (0,-1), (0,1), (1,0)
    return t[..., None] * average + e  # walls forced to 0 (T = 0), emitters added


light = np.zeros(e.shape, np.float32)
for _ in range(10):
    light = one_iteration(light)

sim = fl.Simulation(scene, kernel=4)
sim.step(10)
print("largest difference to the reference:", float(np.abs(light - sim.light).max()))
assert np.array_equal(light, sim.light)  # bit for bit: the same rule, the same order

# %% [markdown]
# ## One cell per iteration
#
# From a dark start the emitters shine from the first iteration on, and after k
# iterations no cell more than k - 1 steps (up, down, left, right) from a light is lit:
# nothing travels faster than one cell per iteration.

# %%
lights = np.argwhere(e.any(axis=-1))
yy, xx = np.indices(t.shape)
steps = np.min([np.abs(yy - y) + np.abs(xx - x) for y, x in lights], axis=0)  # distance ignoring walls
sim = fl.Simulation(scene, kernel=4)
frames = []
for k in range(1, 31):
    sim.step(1)
    lit = sim.light.any(axis=-1)
    assert not lit[steps >= k].any(), f"light beyond {k} cells after {k} iterations"
    frames.append(preview(sim.light, t, exposure=-3, scale=4, annotate=False))
animate("02_spreading", frames, fps=8)

# %% [markdown]
# ## Walls are forced to zero, and light goes round them
#
# The light in a solid cell without an emitter is always 0. Light still reaches the
# right room, through the door: the blur never samples the wrong side of a wall,
# because its kernel is only one cell wide.

# %%
sim.step(2000 if not QUICK else 400)
solid = t == 0
assert (sim.light[solid & ~e.any(axis=-1)] == 0).all()
right_room = sim.light[1:-1, t.shape[1] // 2 + 1 : -1]
print("brightest cell in the right room:", float(right_room.max()))
assert right_room.max() > 0
show("02_room_after_2000", sim.light, t, e)

# %% [markdown]
# ## Emitters: more light, more light
#
# The rule is linear: twice the emission gives exactly twice the light (multiplying by
# 2 is exact in floating point).

# %%
double = fl.Simulation(scene.replace(emission=e * np.float32(2)), kernel=4)
double.step(50)
single = fl.Simulation(scene, kernel=4)
single.step(50)
assert np.array_equal(double.light, 2 * single.light)

# %% [markdown]
# ## Try it
#
# In JupyterLab, move the slider to see the light after n iterations (in the HTML copy,
# the same pictures for eight values, one after another).

# %%
from flowlight.apps.teach import slider  # noqa: E402


def after(iterations=50):
    s = fl.Simulation(scene, kernel=4)
    s.step(iterations)
    return preview(s.light, t, e, exposure=-3, annotate=False)


slider("02_slider", after, iterations=(1, 2000, 10))

# %% [markdown]
# ## What this lesson claimed, checked
#
# The assertions above: our hand-written rule equals flowlight's reference bit for bit;
# light travels at most one cell per iteration; walls stay dark; light reaches the far
# room through the door; the light is linear in the emission.

# %%
print("lesson 02: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Close the door: set the door's cells to T = 0 and run the room for
# as many iterations as above. Before you run it, predict the brightest cell in the
# right room. Then check.
#
# **Exercise 2.** Light travels at most one cell per iteration, and in open space exactly
# one. Find the shortest path of open cells from the light to the right room (a
# breadth-first search from the emitter cells, through cells with T > 0). Predict the
# iteration at which the right room's first cell lights up, and measure it.

# %%
# your answers here
