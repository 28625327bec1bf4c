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
# # 04 · High dynamic range and precision
#
# *About 20 minutes.* The talk: "needs high dynamic range to carry light any real
# distance". Light falls off quickly away from a source (here the far room's brightest
# cell has under 1% of the brightest light); a volume that clamps its values to [0, 1],
# or stores them in 8 bits, loses the far room. Then: what float16 storage costs (it stalls short of the steady state), and what
# flowlight does at the numerical extremes (it reports overflow instead of spreading Inf).

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.builtins import room
from flowlight.io.images import preview
from flowlight.model.errors import LightOverflowError
from flowlight.study.measures import convergence_error
from flowlight.apps.teach import QUICK, chart, panels

n = 24 if QUICK else 48
scene = room(n, 2 * n, channels=1)
exact = fl.steady_state(scene, kernel=4)
far = (slice(1, -1), slice(n + 1, -1))
print(f"brightest light {exact.max():.3g}, brightest in the far room {exact[far].max():.3g}")

# %% [markdown]
# ## Low dynamic range: clamp to 1 every iteration
#
# A classic 8-bit render target holds values in [0, 1]. We run the same iteration but
# clamp (and round to 1/255) after every step, as such a target would.

# %%
ldr = np.zeros_like(exact, dtype=np.float32)
sim = fl.Simulation(scene)
for _ in range(4 * n * n if not QUICK else 2 * n * n):
    sim.step(1)
    stored = np.round(np.clip(sim.light, 0, 1) * 255) / 255
    sim.set_light(stored.astype(np.float32))
ldr = sim.light
panels("04_ldr_and_hdr", {
    "8-bit, clamped to 1": preview(ldr, scene.transmittance, exposure=0, scale=1, annotate=False),
    "HDR (float32)": preview(exact, scene.transmittance, exposure=0, scale=1, annotate=False),
}, width=320)
print("far room, HDR:", float(exact[far].max()), " 8-bit:", float(ldr[far].max()))

# %% [markdown]
# Column by column across both rooms, the brightest cell, on a logarithmic scale: the
# HDR light falls steadily, through the door (in the middle) into the far room; the 8-bit
# light stops dead (a value of 0 has no place on a log scale: its line ends there).

# %%
profile = [{"x": x, "light": float(v), "storage": name}
           for name, field in (("HDR (float32)", exact), ("8-bit, clamped to 1", ldr))
           for x, v in enumerate(field[..., 0].max(axis=0)) if v > 0]
chart("04_profile", alt.Chart(alt.Data(values=profile)).mark_line(point=alt.OverlayMarkDef(size=12)).encode(
    x=alt.X("x:Q", title=f"x (cells); the door is at x = {n}"), y=alt.Y("light:Q", scale=alt.Scale(type="log"), title="brightest cell in the column"),
    color=alt.Color("storage:N", title=None, legend=alt.Legend(orient="bottom"))
).properties(title="The light across both rooms", width=420, height=240))

# %% [markdown]
# Rounding to 1/255 loses every update smaller than 1/510: far from the light the flow
# stops entirely. HDR storage (float32) carries light as far as the scene lets it.
#
# ## float16 storage stalls
#
# Half floats are HDR, but have only 11 significant bits: an update smaller than half a
# unit in the last place is lost. The iteration stops changing short of the steady
# state, and flowlight reports `stalled`, not `tolerance`.

# %%
results, curves = {}, []
for precision in ("float32", "float16"):
    sim = fl.Simulation(scene, precision=precision)
    result = sim.run_to(1e-5, max_iterations=50 * n * n)
    results[precision] = (result, convergence_error(sim.light, exact).max)
    print(f"{precision}: {result.summary()}\n   true error {results[precision][1]:.2e}")
longest = max(r.iterations for r, _ in results.values())
for precision in ("float32", "float16"):  # the true error along the way, for the chart
    sim = fl.Simulation(scene, precision=precision)
    while sim.iterations < longest:
        sim.step(max(8, longest // 100))
        curves.append({"iteration": sim.iterations, "true error": convergence_error(sim.light, exact).max, "storage": precision})
chart("04_float16_stalls", alt.Chart(alt.Data(values=curves)).mark_line().encode(
    x="iteration:Q", y=alt.Y("true error:Q", scale=alt.Scale(type="log")), color=alt.Color("storage:N", title=None)
).properties(title="float16 stops improving; float32 goes on", width=420, height=240))

# %% [markdown]
# Half floats carry 11 significant bits: the next number after 1 that float16 can hold
# is 1 + 2^-10, so adding anything below half that step, 2^-12 say, to 1 changes nothing.

# %%
assert np.finfo(np.float16).nmant + 1 == 11
assert np.nextafter(np.float16(1), np.float16(2)) == 1 + 2.0**-10
assert np.float16(1) + np.float16(2.0**-12) == np.float16(1)

# %% [markdown]
# ## The extremes: overflow is reported, never spread
#
# A light near float32's largest value overflows after a few iterations. flowlight finds
# the first iteration that made Inf, names the cells, and keeps the last finite light.

# %%
t = np.ones((5, 5), np.float32)
t[0] = 0
e = np.zeros((5, 5, 1), np.float32)
e[2, 2] = 3e38
sun = fl.Simulation(fl.Scene(transmittance=t, emission=e))
try:
    sun.run(10)
    overflow = None
except LightOverflowError as err:
    overflow = err
    print(err)

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert exact[far].max() < 0.01 * exact.max(), "light falls off quickly away from the source"
assert exact[far].max() > 0 and ldr[far].max() == 0, "8-bit storage loses the far room; HDR keeps it"
assert results["float16"][0].stopped_by == "stalled", "float16 storage stalls and says so"
assert results["float32"][0].stopped_by == "tolerance"
assert results["float16"][1] > 10 * results["float32"][1], "and stops far from the steady state"
assert overflow is not None and overflow.iteration == 3 and np.isfinite(sun.light).all()
print("lesson 04: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** The 8-bit target does two things to the light: it clamps it to [0, 1]
# and rounds it to steps of 1/255. Which one loses the far room? Repeat the LDR run with
# 10, 12 and 16 bits (steps of 1/(2^bits - 1)), still clamped. From how many bits does
# any light reach the far room, and how does it compare with the HDR light there?
#
# **Exercise 2.** Scale the room's emission by 1/100 and by 1/1000 and run float16 to its
# stall again. Is the true error (relative to the brightest light) better, worse, or
# the same? Why?

# %%
# your answers here
