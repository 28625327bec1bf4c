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
# - `opencl`: kernels in OpenCL C (PoCL runs them on any CPU);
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
from flowlight.model.compare import compare
from flowlight.apps.teach import QUICK, chart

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

# %% [markdown]
# ## A live speed table on your machine
#
# Cells per second of each backend on a 256 x 256 room (1 channel, kernel 4), measured
# now. On a laptop CPU, OpenCL (PoCL) is usually the fastest; on a real GPU, GL would be.

# %%
size = 64 if QUICK else 256
room = fl.io.builtins.room(size, size, channels=1)
speeds = {}
for backend in backends:
    sim = fl.Simulation(room, backend=backend)
    sim.step(5)
    sim.light
    n = 50 if QUICK else 400
    start = time.perf_counter()
    sim.step(n)
    sim.light  # waits until the device is done
    speeds[backend] = room.cells * n / (time.perf_counter() - start)
    print(f"{backend:7s} {speeds[backend] / 1e6:8.1f} M cells/s   ({sim.backend.describe()})")
    sim.release()

# %%
chart("07_speeds", alt.Chart(alt.Data(values=[{"backend": b, "M cells/s": v / 1e6} for b, v in speeds.items()]))
      .mark_bar().encode(x="backend:N", y="M cells/s:Q").properties(title=f"{size}^2 room, measured now", width=300, height=220))

# %% [markdown]
# ## What this lesson claimed, checked

# %%
for name in scenes:
    for backend in backends[1:]:
        assert np.array_equal(lights[name, backend], lights[name, "numpy"]), (name, backend)
assert all(v > 0 for v in speeds.values())
print("lesson 07: all claims hold")
