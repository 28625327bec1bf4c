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
from flowlight.io.images import auto_exposure, preview
from flowlight.study.measures import convergence_error, fit_power
from flowlight.apps.teach import QUICK, chart, panels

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
history = []
while sim.residual >= 1e-3:
    history.append({"iteration": sim.iterations, "value": sim.residual, "what": "residual"})
    history.append({"iteration": sim.iterations, "value": convergence_error(sim.light, exact).max, "what": "true error"})
    sim.step(1)
residual_stop = sim.iterations
residual_error = convergence_error(sim.light, exact).max
stopped_light = sim.light
print(f"residual < 1e-3 after {residual_stop} iterations, but the true error is {residual_error:.1%}")

# %%
left, right = (slice(None), slice(0, n // 2)), (slice(None), slice(n // 2 + 1, None))
share = {side: float(stopped_light[cells].sum() / exact[cells].sum()) for side, cells in (("left", left), ("right", right))}
print(f"when the residual says stop, the left room has {share['left']:.0%} of its final light, the right room {share['right']:.0%}")
exposure = auto_exposure(exact[right])  # exposed for the far room: the near one saturates
panels("03_residual_stop", {
    f"after {residual_stop} iterations (residual < 1e-3)": preview(stopped_light, scene.transmittance, exposure=exposure, scale=1, annotate=False),
    "the steady state": preview(exact, scene.transmittance, exposure=exposure, scale=1, annotate=False),
    "still missing": preview(exact - stopped_light, scene.transmittance, exposure=exposure, scale=1, annotate=False),
}, width=200, title="Exposed for the right room")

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

# %%
follow = fl.Simulation(scene)
follow.step(residual_stop)
while follow.iterations < result.iterations:  # on from where the residual stopped, to where run_to stops
    follow.step(max(1, result.iterations // 200))
    history.append({"iteration": follow.iterations, "value": follow.residual, "what": "residual"})
    history.append({"iteration": follow.iterations, "value": convergence_error(follow.light, exact).max, "what": "true error"})
marks = [{"iteration": residual_stop, "label": "residual < 1e-3"}, {"iteration": result.iterations, "label": "run_to(1e-3)"}]
lines = alt.Chart(alt.Data(values=history)).mark_line().encode(
    x="iteration:Q", y=alt.Y("value:Q", scale=alt.Scale(type="log"), title="residual, true error"), color=alt.Color("what:N", title=None, legend=alt.Legend(orient="bottom")))
rules = alt.Chart(alt.Data(values=marks)).mark_rule(strokeDash=[4, 3], color="grey").encode(x="iteration:Q")
labels = rules.mark_text(align="left", dx=4, dy=-110, color="grey").encode(text="label:N")
chart("03_residual_and_error", (lines + rules + labels).properties(title=f"{n} x {n} room: the residual against the true error", width=420, height=250))

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert 1.6 < power < 2.4, "iterations grow about as N^2"
assert residual_error > 1e-2, "the raw residual stops with far more error than it suggests"
assert share["right"] < 0.2 and share["right"] < 0.5 * share["left"], "when it stops, the far room is still dark"
assert result.stopped_by == "tolerance" and true_error <= 1e-3 < residual_error
assert true_error > 0.2 * result.estimated_error, "the estimate is close to the truth, not wildly pessimistic"
print("lesson 03: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** For each room size of this lesson, stop when the residual falls below
# 1e-3 and measure the true error then. How does it change with N, and why (think of
# how far the light still has to go, and of rho)?
#
# **Exercise 2.** rho is the largest eigenvalue of the iteration matrix M in L' = M L + E.
# Build M for the largest room (`flowlight.model.steady.flow_matrix`) and find its
# largest eigenvalue with `scipy.sparse.linalg.eigs`. Compare it with the rate at which
# the residual shrinks late in a run: (r after k + 100 iterations / r after k) ** (1 / 100).

# %%
# your answers here
