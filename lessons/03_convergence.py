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
# # 03 · Convergence: how many iterations, and when to stop
#
# *About 25 minutes.* Each iteration should bring the volume closer to a stable state
# "that looks good". That state is the fixed point L* = M L* + E of the iteration, and
# flowlight computes it exactly with a sparse direct solve (`flowlight.steady_state`):
# the reference for "converged". Two questions for this lesson:
#
# 1. how many iterations does a room of N x N cells need? (light moves one cell per
#    iteration, but settling takes far longer: on the order of N^2);
# 2. how do we know when to stop, without the exact answer?

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.builtins import room
from flowlight.study.measures import convergence_error, fit_power
from flowlight.apps.teach import QUICK, chart

sizes = (12, 16, 24, 32) if QUICK else (16, 32, 48, 64, 96)

# %% [markdown]
# ## Iterations against size
#
# For each room size we run until the true error (against the exact steady state) is
# below 1%, and fit iterations = a N^p.

# %%
needed = []
for n in sizes:
    scene = room(n, n, channels=1)
    exact = fl.steady_state(scene, kernel=4)
    sim = fl.Simulation(scene)
    while convergence_error(sim.light, exact).max > 1e-2:
        sim.step(4)
    needed.append(sim.iterations)
    print(f"{n:3d} x {n:<3d}: {sim.iterations:6d} iterations to 1%")
power, prefactor = fit_power(sizes, needed)
print(f"fit: iterations ~ {prefactor:.2f} N^{power:.2f}")

# %%
chart("03_iterations", alt.Chart(alt.Data(values=[{"N": n, "iterations": i} for n, i in zip(sizes, needed)]))
      .mark_line(point=True).encode(x=alt.X("N:Q", scale=alt.Scale(type="log")), y=alt.Y("iterations:Q", scale=alt.Scale(type="log")))
      .properties(title="Iterations to 1% error grow as N^2", width=400, height=260))

# %% [markdown]
# ## The residual lies
#
# The obvious stopping rule watches how much the light still changes per step, the
# residual r = max |L' - L| / max |L'|. Near the lights it becomes small early, while
# far cells are still dark. Stop when r < 1e-3 and look at the true error:

# %%
n = sizes[-1]
scene = room(n, n, channels=1)
exact = fl.steady_state(scene, kernel=4)
sim = fl.Simulation(scene)
sim.step(1)
while sim.residual >= 1e-3:
    sim.step(1)
residual_stop = sim.iterations
residual_error = convergence_error(sim.light, exact).max
print(f"residual < 1e-3 after {residual_stop} iterations, but the true error is {residual_error:.1%}")

# %% [markdown]
# ## A stop rule that tells the truth
#
# The error shrinks by a factor rho per iteration (rho close to 1). If the residual is
# r, the remaining distance to the fixed point is about r * rho / (1 - rho): a geometric
# series of all the steps still to come. flowlight estimates rho from how the residual
# shrinks between checks, and `run_to` stops on this estimate.

# %%
sim = fl.Simulation(scene)
result = sim.run_to(tolerance=1e-3)
true_error = convergence_error(sim.light, exact).max
print(result.summary("room"))
print(f"estimated {result.estimated_error:.2e}, true {true_error:.2e}")

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert 1.6 < power < 2.4, "iterations grow about as N^2"
assert residual_error > 1e-2, "the raw residual stops with far more error than it suggests"
assert result.stopped_by == "tolerance" and true_error <= 1e-3 < residual_error
assert true_error > 0.2 * result.estimated_error, "the estimate is close to the truth, not wildly pessimistic"
print("lesson 03: all claims hold")
