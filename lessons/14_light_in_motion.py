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
# # 14 · Light in motion: the lag, and what a frame buys
#
# *About 30 minutes.* The talk's volumes never reach their steady state: a game gives
# them a few iterations a frame while the lights and objects move. Lessons 03 and 12
# measured the light *at* its steady state. This one measures what a frame shows on the
# way: how far the volume **lags** behind the steady state for the frame's own lights and
# objects, what one more iteration a frame buys, why the volume is carried from frame to
# frame instead of started from dark, and how the two models (lesson 13) behave at the
# operating points their authors chose. `flowlight view` shows the same lag live: press
# D (docs/view.md, "The lag overlay").

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK, chart, panels
from flowlight.apps.view.colours import false_colour
from flowlight.io.images import auto_exposure, preview
from flowlight.light.dynamic import DynamicSimulation
from flowlight.study.motion import SteadyStates, lag_error, moving_light_cornell

n = 12 if QUICK else 16
moving, still = (8, 6) if QUICK else (12, 10)  # frames the light moves, then frames it stands still
motion = moving_light_cornell(n, moving, 1.0)  # a point light under the ceiling, one cell a frame along x
scene = motion.scene
frames = [lights for lights, _ in motion.frames] + [motion.frames[-1][0]] * still
steady = SteadyStates()  # each frame's exact steady state, solved once per emission (study/motion.py)


def run(iterations, *, warm=True, model="flow", scheme="carry", keep=None, frames=frames):
    """Drive the light through ``frames``, ``iterations`` a frame; the lag of each frame:
    the largest |light shown - steady state for this frame| over the cells, relative to
    the brightest cell of that steady state. (The direct light is drawn exactly every
    frame, the same in both: the lag is in the indirect light, the volume's, and is
    measured against the brightest indirect light.) A carried
    volume starts settled at the first frame's light (as a game lets it settle while a
    level loads); ``warm=False`` starts every frame from dark instead. ``keep``: a frame
    whose pictures (direct plus indirect) to keep."""
    sim = fl.Simulation(scene, model=model)
    lags, kept = [], None
    with DynamicSimulation(sim, lights=frames[0], scheme=scheme) as dyn:
        if warm and scheme == "carry":
            dyn.frame(1, lights=frames[0])
            sim.run_to(1e-6)
        for index, lights in enumerate(frames):
            if not warm:
                sim.reset()  # start every frame from dark
            dyn.frame(iterations, lights=lights)
            worst, _, top, *_ = lag_error(dyn, steady, total=sim.light.astype(np.float64))  # the volume against its steady state
            lags.append(worst / top)
            if index == keep:
                kept = lag_error(dyn, steady)[4:6]  # the light shown and the steady state, direct light included
    sim.release()
    return lags, kept


# %% [markdown]
# ## The lag
#
# The light moves a cell a frame and the volume gets 4 iterations a frame, carried over
# from the frame before (it starts settled, at the light's first place). Its frame
# (left) against the steady state for the same light (middle), in the slice through the
# light, and their difference (right; blue none, red a tenth of the brightest light or
# more): around the lamp's new place the volume has not yet built the light up, and
# where the lamp was it still holds light that should have gone.

# %%
snapshot = moving - 1
lags4, (shown, exact) = run(4, keep=snapshot)
z = int(frames[snapshot][0].position[2])
exposure = auto_exposure(exact[z])
difference = np.abs(shown[z] - exact[z]).max(axis=-1)
wall = scene.transmittance[z] == 0
false = np.round(false_colour(difference, 0.1 * exact[z].max()) * 255).astype(np.uint8)
false[wall] = preview(exact[z], scene.transmittance[z], exposure=exposure, scale=1, annotate=False)[wall]
panels("14_frame_and_steady_state", {
    "the frame (4 iterations a frame)": preview(shown[z], scene.transmittance[z], exposure=exposure, scale=1, annotate=False),
    "the steady state for its light": preview(exact[z], scene.transmittance[z], exposure=exposure, scale=1, annotate=False),
    "the difference (the lag)": false,
}, width=200)
print(f"slice z = {z}, frame {snapshot}: the lag is {lags4[snapshot]:.3f} of the brightest indirect light")

# %% [markdown]
# ## Iterations a frame, and what one more buys
#
# The same motion with 1 to 16 iterations a frame. While the light moves, the lag
# settles at a level; when it stops (the dashed line), the lag falls frame by frame.

# %%
counts = (1, 2, 4, 8, 16)
warm = {k: (lags4 if k == 4 else run(k)[0]) for k in counts}
# (frame 0, the settled start, left out of the charts)
rows = [{"frame": i, "lag": v, "iterations a frame": str(k)} for k in counts for i, v in enumerate(warm[k]) if i > 0]
stop = alt.Chart(alt.Data(values=[{"frame": moving - 0.5}])).mark_rule(strokeDash=[4, 4]).encode(x="frame:Q")
chart("14_lag_per_frame", (alt.Chart(alt.Data(values=rows)).mark_line(point=True).encode(
    x="frame:Q", y=alt.Y("lag:Q", scale=alt.Scale(type="log"), title="lag (of the brightest indirect light)"),
    color=alt.Color("iterations a frame:N", sort=[str(k) for k in counts])) + stop
).properties(title=f"Cornell box {n}^3, the light moving a cell a frame, then still", width=420, height=260))

# %% [markdown]
# A still light's lag is lesson 03's convergence error: every iteration multiplies its
# slowest part by rho, the contraction (the largest eigenvalue of the flow), and its
# other parts by less. So once the quicker parts have died, k iterations a frame
# multiply the lag by rho^k a frame: one more iteration a frame buys a factor rho more
# each frame. rho measured from the 16-iteration run, checked on the others (with few
# iterations a frame, a few still frames have not yet left only the slowest part: the
# factor is smaller still):

# %%
late = {k: warm[k][-1] / warm[k][-2] for k in counts}  # the last still frames' factor
rho = late[16] ** (1 / 16)
for k in counts:
    print(f"{k:2d} iterations a frame: the still light's lag x {late[k]:.3f} a frame (rho^k = {rho ** k:.3f})")
in_motion = {k: float(np.mean(warm[k][moving // 2 : moving])) for k in counts}
print("mean lag in motion:", {k: round(v, 4) for k, v in in_motion.items()})

# %% [markdown]
# While the light moves, doubling the iterations a frame roughly halves the lag: each
# frame moves the steady state by about the same amount, and the volume closes a share
# 1 - rho^k of the gap each frame, about k (1 - rho) for small k.
#
# ## Carried, or from dark
#
# Why carry the volume from frame to frame at all? Starting each frame from dark, the
# volume holds only the light k iterations can carry: the same lag every frame, moving
# or not, and it never settles.

# %%
dark = {k: run(k, warm=False)[0] for k in (1, 4, 16)}
rows = [{"iterations a frame": k, "lag in motion": in_motion[k], "start": "carried"} for k in counts]
rows += [{"iterations a frame": k, "lag in motion": float(np.mean(v[moving // 2 : moving])), "start": "from dark"} for k, v in dark.items()]
chart("14_iterations_a_frame", alt.Chart(alt.Data(values=rows)).mark_line(point=True).encode(
    x=alt.X("iterations a frame:Q", scale=alt.Scale(type="log", base=2)),
    y=alt.Y("lag in motion:Q", scale=alt.Scale(type="log"), title="mean lag while the light moves"), color="start:N"
).properties(title="What a frame buys", width=380, height=240))

# %% [markdown]
# ## The two models at their operating points
#
# Light propagation volumes (lesson 13) were designed for another scheme. Kaplanyan and
# Dachsbacher run a fixed number of propagation steps a frame (8 for their 32^3
# cascades) from **that frame's** injection and add the steps up: the frame's volume is
# J + PJ + ... + P^8 J, nothing carried (`DynamicSimulation(..., scheme="accumulate")`;
# DESIGN.md, "The accumulated frame"). The lpv can also be carried as the flow is.
# Each against its own steady state:

# %%
first = moving - 4  # the lpv's exact steady state is the costly part: its last moving frames
lpv_carried, _ = run(8, model="lpv", frames=frames[first:])
lpv_summed, _ = run(8, model="lpv", scheme="accumulate", frames=frames[first:])
rows = [{"frame": i + start, "lag": v, "scheme": name} for name, lags, start in
        (("flow, carried, 8 a frame", warm[8], 0), ("lpv, carried, 8 a frame", lpv_carried, first),
         ("lpv, 8 steps summed (the paper's)", lpv_summed, first))
        for i, v in enumerate(lags) if i > 0]
chart("14_two_models", (alt.Chart(alt.Data(values=rows)).mark_line(point=True).encode(
    x="frame:Q", y=alt.Y("lag:Q", scale=alt.Scale(type="log"), title="difference from its own steady state"), color="scheme:N") + stop
).properties(title="Carried volumes settle; the summed one keeps its truncation", width=420, height=260))
print(f"lpv summed: {lpv_summed[2]:.3f} in motion, {lpv_summed[-1]:.3f} still; carried: {lpv_carried[-1]:.5f} still")

# %% [markdown]
# The summed scheme has no lag in time: each frame is a function of that frame's
# injection alone, so a moving light costs it nothing. What it gives up is the rest of
# the series: the light beyond N steps (here N = 8 cells from each lit face, and every
# bounce after that) is never there, moving or still. A carried volume pays a lag while
# things move and converges when they stop.
#
# ## What this lesson claimed, checked

# %%
assert in_motion[1] > 0.05, "a few iterations a frame: the moving light's volume lags visibly"
for k in counts[:-1]:
    assert in_motion[2 * k] < 0.75 * in_motion[k], "each doubling of the iterations a frame cuts the lag in motion"
for k in counts:
    assert late[k] < 1.02 * rho**k, "a still light's lag falls by rho^k a frame, or faster while the quicker parts die"
assert abs(late[8] / rho**8 - 1) < 0.05, "at 8 iterations a frame the slowest part is all that is left: rho^k"
for k, lags in dark.items():
    assert in_motion[k] < float(np.mean(lags[moving // 2 : moving])), "carried beats starting from dark"
    assert abs(lags[-1] - lags[-2]) < 1e-9 and warm[k][-1] < lags[-1], "from dark, a still light's lag never settles"
assert abs(lpv_summed[-1] - lpv_summed[-2]) < 1e-9 and lpv_summed[-1] > 0.01, "the summed lpv keeps a fixed truncation"
assert lpv_carried[-1] < 0.5 * lpv_summed[-1], "the carried lpv settles below it once the light stops"
print("lesson 14: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** The light above moves a cell a frame. Predict the lag in motion at 4
# iterations a frame when it moves half a cell a frame (`moving_light_cornell(n, frames,
# 0.5)`), then measure it. How many iterations a frame does the light at one cell a
# frame need to lag no more than that?
#
# **Exercise 2.** The summed lpv's error is what its N steps leave out. Predict how it
# changes from N = 8 to N = 16 and N = 32 (each step passes on about 0.4 to 0.75 of the
# light in 3D: docs/lpv.md), then measure it with the light still.
#
# In `flowlight view`, press D and move the light (the arrow keys): the overlay is this
# lesson's difference, per cell, live; `,` and `.` halve and double the iterations a frame.

# %%
# your answers here
