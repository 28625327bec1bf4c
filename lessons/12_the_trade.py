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
# # 12 · The trade: a frame budget, and faster convergence
#
# *About 30 minutes.* "Spread the work across many frames." A game gives the volume a
# few milliseconds a frame. Every knob trades time for accuracy: resolution (cells),
# iterations per frame, kernel, precision, backend. This lesson measures them on *your*
# machine and picks a set-up for a budget, then shows a method that converges in far
# fewer iterations than plain iteration and still lands on the same fixed point.
# (`flowlight study` does all of this at scale and writes a report.)

# %%
import time

import numpy as np

import altair as alt

import flowlight as fl
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.io.builtins import room
from flowlight.io.images import auto_exposure, preview
from flowlight.study.measures import convergence_error
from flowlight.apps.teach import QUICK, chart, panels

budget_ms = 4.0  # the volume's share of a 60 Hz frame
sizes = (16, 32) if QUICK else (32, 64, 128)
backends = ("numpy", "opencl")

# %% [markdown]
# ## What a frame buys
#
# For each resolution and backend: the time per iteration, the iterations that fit in
# the budget, and how many frames until the light is within 1% of its steady state.

# %%
rows = []
for n in sizes:
    scene = room(n, n, channels=1)
    exact = fl.steady_state(scene, kernel=4)
    iterations_needed = None
    sim = fl.Simulation(scene)
    while convergence_error(sim.light, exact).max > 1e-2:
        sim.step(max(4, n // 4))
    iterations_needed = sim.iterations
    for backend in backends:
        s = fl.Simulation(scene, backend=backend)
        s.step(5)
        s.light
        count = 200 if QUICK else 1000
        start = time.perf_counter()
        s.step(count)
        s.light
        per_iteration = (time.perf_counter() - start) / count
        per_frame = max(1, int(budget_ms / 1e3 / per_iteration))
        frames = -(-iterations_needed // per_frame)
        rows.append(dict(n=n, backend=backend, ms=per_iteration * 1e3, per_frame=per_frame, frames=frames, needed=iterations_needed))
        print(f"{n:4d}^2 {backend:7s} {per_iteration * 1e3:7.4f} ms/iteration, {per_frame:6d} iterations a frame, "
              f"{iterations_needed:6d} to 1% = {frames:5d} frames ({frames / 60:.1f} s at 60 Hz)")
        s.release()

# %%
chart("12_frames", alt.Chart(alt.Data(values=rows)).mark_bar().encode(
    x=alt.X("backend:N"), y=alt.Y("frames:Q", title=f"frames to 1% at {budget_ms:g} ms a frame"), column="n:O"
).properties(width=120, height=220))

# %% [markdown]
# Doubling the resolution gives 4x the cells, so 4x the work per iteration (whether the
# time follows depends on how busy a small grid keeps the machine: compare the ms per
# iteration above), *and* about 4x the iterations to settle. That is why the talk keeps
# volumes small and lets the world "change slowly".
#
# ## Faster convergence: multigrid around the same iteration
#
# Plain iteration removes smooth errors slowly. Multigrid removes them on coarser
# grids: a few steps of the backend's own iteration, then a correction computed from
# the residual on coarse grids, repeated. The fixed point is unchanged: it is still the
# contract's steady state.

# %%
n = sizes[-1] * 2
scene = room(n, n, channels=1)
exact = fl.steady_state(scene, kernel=4)
plain = fl.Simulation(scene, backend="opencl")
start = time.perf_counter()
plain_result = plain.run_to(1e-3)
plain_seconds = time.perf_counter() - start
plain_error = convergence_error(plain.light, exact).max
fast = fl.Simulation(scene, backend="opencl")
mg = multigrid_run_to(fast, 1e-3)
mg_error = convergence_error(fast.light, exact).max
print(f"plain:     {plain_result.iterations} iterations, {plain_seconds:.3f} s, true error {plain_error:.1e}")
print(f"multigrid: {mg.cycles} cycles ({mg.iterations} iterations), {mg.seconds:.3f} s, true error {mg_error:.1e}")

# %% [markdown]
# The true error on the way, against the iterations each method spent (a multigrid
# cycle is a handful of the backend's own iterations plus a coarse correction):

# %%
curve = []
along = fl.Simulation(scene, backend="opencl")
while along.iterations < plain_result.iterations:
    along.step(max(1, plain_result.iterations // 60))
    curve.append({"iterations": along.iterations, "true error": convergence_error(along.light, exact).max, "method": "plain iteration"})
cycled = fl.Simulation(scene, backend="opencl")
spent = 0
for _ in range(mg.cycles):
    spent += multigrid_run_to(cycled, 1e-12, max_cycles=1).iterations  # one cycle at a time
    curve.append({"iterations": spent, "true error": convergence_error(cycled.light, exact).max, "method": "multigrid"})
chart("12_error_per_iteration", alt.Chart(alt.Data(values=curve)).mark_line(point=True).encode(
    x=alt.X("iterations:Q", scale=alt.Scale(type="log")), y=alt.Y("true error:Q", scale=alt.Scale(type="log")), color=alt.Color("method:N", title=None)
).properties(title=f"{n} x {n} room: the same fixed point, far fewer iterations", width=400, height=240))

# %%
early = fl.Simulation(scene, backend="opencl")
early.step(mg.iterations)
exposure = auto_exposure(exact)
panels("12_same_work", {
    f"plain, {mg.iterations} iterations": preview(early.light, scene.transmittance, exposure=exposure, scale=1, annotate=False),
    f"multigrid, {mg.cycles} cycles ({mg.iterations} iterations)": preview(fast.light, scene.transmittance, exposure=exposure, scale=1, annotate=False),
    "the steady state": preview(exact, scene.transmittance, exposure=exposure, scale=1, annotate=False),
}, width=200)

# %% [markdown]
# ## What this lesson claimed, checked

# %%
by = {(r["n"], r["backend"]): r for r in rows}
# (times are this machine's and vary; the claims checked here are the counts)
for small, large in zip(sizes, sizes[1:]):
    assert 3 < by[large, "numpy"]["needed"] / by[small, "numpy"]["needed"] < 5.5, "twice the size, about four times the iterations"
assert plain_error <= 1e-3 and mg_error <= 1e-3, "both reach the same fixed point to the tolerance"
assert mg.iterations * 10 < plain_result.iterations, "multigrid needs far fewer iterations"
print("lesson 12: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Take the 32 x 32 room and the 64 x 64 room (64 and 128 on a fast
# machine). Predict how many more iterations plain iteration needs to reach 1e-3 in the
# larger, and how many more cycles multigrid needs. Then measure both.
#
# **Exercise 2.** Lesson 05's centre weight damps the checkerboard. What does
# `self_weight=0.5` do to the iterations plain iteration needs to reach 1e-3? Predict it
# from what the centre weight does to the largest eigenvalue, then measure.

# %%
# your answers here
