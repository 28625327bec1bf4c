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
# # 07 · Backends and cross-checking
#
# *About 20 minutes.* One algorithm, several engines, one oracle. flowlight computes
# the same iteration three ways:
#
# - `numpy`: the reference, each operation of DESIGN.md's rule one numpy call;
# - `opencl`: kernels in OpenCL C (PoCL runs them on a CPU);
# - `gl`: fragment shaders ping-ponging between two textures (Mesa's llvmpipe without a GPU).
#
# Every operation rounds once, in the contract's order, with no fused multiply-add; done
# so, float32 results agree **bit for bit**. That is what makes the engines testable:
# any difference at all is a bug.

# %%
import time

import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.images import auto_exposure, preview
from flowlight.model.compare import compare
from flowlight.apps.teach import QUICK, chart, panels

backends = ["numpy", "opencl", "gl"]
scenes = {"room": fl.builtin_scene("room"), "cornell": fl.io.builtins.cornell(12 if QUICK else 24)}
iterations = 50 if QUICK else 300

# %% [markdown]
# ## The same volume, bit for bit

# %%
lights = {}
for name, scene in scenes.items():
    for backend in backends:
        sim = fl.Simulation(scene, backend=backend, kernel=8 if scene.dims == 2 else 26, boundary="clamp", self_weight=0.1)
        sim.step(iterations)
        lights[name, backend] = sim.light
        sim.release()
    for backend in backends[1:]:
        result = compare(lights[name, backend], lights[name, "numpy"])
        print(f"{name:8s} {backend:7s} against numpy: {result}")

# %%
for name, scene in scenes.items():
    exposure = auto_exposure(lights[name, "numpy"])
    pictures = {backend: preview(lights[name, backend], scene.transmittance, exposure=exposure, scale=1, annotate=False) for backend in backends}
    pictures["|gl - numpy| (black: none)"] = preview(np.abs(lights[name, "gl"] - lights[name, "numpy"]), exposure=exposure, scale=1, annotate=False)
    panels(f"07_{name}_per_backend", pictures, columns=4, width=190, title=f"{name}, {iterations} iterations")

# %% [markdown]
# ## A live speed chart on your machine
#
# Cells per second of each backend on square rooms of growing size (1 channel, kernel
# 4), measured now. Which is fastest depends on the machine and on the grid size: look
# for where the lines cross on yours (OpenCL and GL pay for every call to the device,
# a kernel launch or a draw; numpy does not).

# %%
sizes = (32, 64) if QUICK else (64, 128, 256, 512)
speeds = []
for size in sizes:
    room = fl.io.builtins.room(size, size, channels=1)
    for backend in backends:
        sim = fl.Simulation(room, backend=backend)
        sim.step(5)
        sim.light
        n = 50 if QUICK else max(50, 400 * 256 * 256 // room.cells)
        start = time.perf_counter()
        sim.step(n)
        sim.light  # waits until the device is done
        speeds.append({"size": size, "backend": backend, "M cells/s": room.cells * n / (time.perf_counter() - start) / 1e6})
        print(f"{size:4d}^2 {backend:7s} {speeds[-1]['M cells/s']:8.1f} M cells/s   ({sim.backend.describe()})")
        sim.release()

# %%
chart("07_speeds", alt.Chart(alt.Data(values=speeds)).mark_line(point=True).encode(
    x=alt.X("size:Q", scale=alt.Scale(type="log", base=2), axis=alt.Axis(values=list(sizes)), title="room size N (N x N cells)"),
    y=alt.Y("M cells/s:Q", scale=alt.Scale(type="log")), color="backend:N"
).properties(title="Speed on this machine, measured now", width=380, height=240))

# %% [markdown]
# ## What this lesson claimed, checked

# %%
for name in scenes:
    for backend in backends[1:]:
        assert np.array_equal(lights[name, backend], lights[name, "numpy"]), (name, backend)
assert all(row["M cells/s"] > 0 for row in speeds)
print("lesson 07: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Run the room and the Cornell box on all three backends with
# `precision="float16"` (half floats in storage). Still bit for bit?
#
# **Exercise 2.** The contract fixes the order of the sum: ((up + left) + right) + down.
# Write the iteration by hand as in lesson 02, but sum (up + down) + (left + right), run
# 300 iterations of the room, and `compare` it with the reference. How many cells differ,
# and by how much at worst? Why does the contract fix the order?

# %%
# your answers here
