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
# # 13 · Directional light: what the direction buys, and what it costs
#
# *About 30 minutes.* The flow keeps one number per cell and channel: how much light is
# there, not where it is going. Light propagation volumes (Kaplanyan and Dachsbacher,
# 2010; the LPV of CryEngine 3 and Unreal Engine 4) keep the light's **direction** too:
# per cell and channel 2 spherical-harmonic bands, 4 coefficients in 3D (3 circular
# harmonics in 2D), passed face to face with solid-angle weights (DESIGN.md, "Light
# propagation volumes"; docs/lpv.md derives the weights). flowlight runs both on the same
# scenes: `Simulation(scene, model="lpv")`. This lesson puts them side by side.

# %%
import time

import altair as alt
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK, chart, show
from flowlight.io.builtins import room
from flowlight.io.images import auto_exposure, preview
from flowlight.light.physical import fluence
from flowlight.model.limits import simulation_bytes
from flowlight.model.lpv import LpvConfig, constants, lpv_bytes, lpv_steady_state
from flowlight.study.measures import convergence_error, model_error, model_mask
from flowlight.study.scenes import diagonal_gap_scene, open_field, shadow_scene


def lpv_light(scene):
    """The lpv's exact steady state, read as the flow's light is: mean intensity Y0 v0."""
    v = lpv_steady_state(scene, LpvConfig(scene.dims, scene.channels))
    return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)


n = 24 if QUICK else 64

# %% [markdown]
# ## The same scene, three ways
#
# A light beside a free-standing wall: the physical fluence (rays traced through the
# grid), the flow's steady state and the lpv's. Each picture is scaled to fit the
# physical light best (the models' units are arbitrary), then tone mapped alike.

# %%
scene = shadow_scene(n, 2)
physical = fluence(scene, source_samples=4)
mask = model_mask(scene)
fields = {"flow": fl.steady_state(scene, kernel=4), "lpv": lpv_light(scene)}
shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
errors, in_shadow = {}, {}
exposure = auto_exposure(physical[mask])  # one exposure for all three, from the physical light
pictures = [preview(physical, scene.transmittance, exposure=exposure, scale=4, annotate=False)]
for name, light in fields.items():
    err, s = model_error(light, physical, mask)
    errors[name] = err
    in_shadow[name] = float((s * light[shadow]).mean() / physical[mask].mean())
    pictures.append(preview(s * light, scene.transmittance, exposure=exposure, scale=4, annotate=False))
    print(f"{name}: model error {err}, light in the shadow {in_shadow[name]:.3f} of the mean")
gap = np.zeros((pictures[0].shape[0], 6, 3), np.uint8)
show("13_physical_flow_lpv", np.concatenate([pictures[0], gap, pictures[1], gap, pictures[2]], axis=1))

# %% [markdown]
# Physical light (left) leaves a hard shadow behind the wall; the flow (middle) and the
# lpv (right) both bend light into it. Two bands of direction are not enough to keep a
# shadow: the directional coefficients pass on only about a third (3D) to a half (2D) of
# themselves per step (docs/lpv.md, "What the weights imply"), so a few cells from the
# light the direction is mostly forgotten and the lpv spreads almost as the flow does.

# %% [markdown]
# ## What the direction buys: a surface reads its light without a fudge factor
#
# The flow's surfaces guess their light from the gradient, `Ss + F (Sn - Ss)`, with a
# fudge factor F to taste. The lpv knows the light's direction, so the irradiance on a
# surface with normal n comes straight from its coefficients (`E(n) / pi`, what a white
# diffuse surface shows: `flowlight.sample_simulation`). Here a surface some cells from
# a light in open space, facing the light and facing away:

# %%
field_n = 21 if QUICK else 41
open_scene = open_field(field_n, 2)
c = field_n // 2 + 0.5
contrast = {}
for model in ("flow", "lpv"):
    with fl.Simulation(open_scene, model=model) as sim:
        sim.run_to(1e-5)
        for d in (2, 4, 8):
            p = np.array([[c + d, c], [c + d, c]])
            facing, away = fl.sample_simulation(sim, p, np.array([[-1.0, 0.0], [1.0, 0.0]]))[:, 0]
            contrast[model, d] = facing / away
for d in (2, 4, 8):
    print(f"{d} cells from the light: facing / away  flow (F = 1) {contrast['flow', d]:.2f}   lpv {contrast['lpv', d]:.2f}")

# %% [markdown]
# Physical light would give "infinitely" more to the side facing the light (the other
# side sees no light at all in open space). Both models are far from that: the flow's
# contrast is whatever F makes it, the lpv's is what its two bands remember. The lpv's
# answer is principled, not better by this measure.
#
# Both models drawn by the renderer (`flowlight render builtin:cornell --model lpv`),
# flow left, lpv right, the same camera and exposure:

# %%
from flowlight.render import Camera, render  # noqa: E402

size = (96, 96) if QUICK else (320, 320)
drawn = {model: render("builtin:cornell", model=model, camera=Camera(0, 8, 40), exposure=-2.5, size=size, iterations=60 if QUICK else None) for model in ("flow", "lpv")}
show("13_cornell_flow_lpv", np.concatenate([drawn["flow"].display, np.zeros((size[1], 4, 3), np.uint8), drawn["lpv"].display], axis=1))

# %% [markdown]
# ## What the direction costs, and what it saves
#
# Four coefficients where the flow keeps one, per channel: more memory and more work per
# iteration. But light that keeps moving the way it was going crosses a room in fewer
# steps. The error against each model's own steady state, iteration by iteration:

# %%
room_n = 16 if QUICK else 48
room_scene = room(room_n, room_n, channels=1)
curves = []
per_iteration = {}
reached = {}
for model in ("flow", "lpv"):
    exact = fl.steady_state(room_scene, kernel=4) if model == "flow" else lpv_light(room_scene)
    with fl.Simulation(room_scene, model=model) as sim:
        start = time.perf_counter()
        while sim.iterations < 6 * room_n * room_n:
            sim.step(max(4, room_n // 4))
            err = convergence_error(sim.light, exact).max
            curves.append({"iterations": sim.iterations, "error": err, "model": model})
            if err <= 1e-3:
                break
        per_iteration[model] = (time.perf_counter() - start) / sim.iterations
        reached[model] = sim.iterations
    print(f"{model}: {reached[model]} iterations to 1e-3, {per_iteration[model] * 1e3:.3f} ms per iteration here (including the checks)")
chart(
    "13_convergence",
    alt.Chart(alt.Data(values=curves), title=f"Room {room_n}^2: error against each model's own steady state")
    .mark_line()
    .encode(x="iterations:Q", y=alt.Y("error:Q", scale=alt.Scale(type="log"), title="relative max error"), color="model:N")
    .properties(width=420, height=260),
)
# what each simulation holds, as its own memory check estimates it (float32, 3 channels)
grid = (256, 256)
flow_bytes = simulation_bytes(grid, 3, 4, 4, False) / (256 * 256)
lpv_cell_bytes = lpv_bytes(grid, 3, 4, False) / (256 * 256)
print(f"bytes per cell: flow {flow_bytes:.1f}, lpv {lpv_cell_bytes:.1f}")

# %% [markdown]
# ## One more place they differ: corners
#
# A zigzag wall whose cells meet only at their corners. The lpv, like the flow's
# 4-cell kernel, passes light only through faces, so nothing gets through.

# %%
gap_scene = diagonal_gap_scene(n)
gap_light = lpv_light(gap_scene)[..., 0]
leak = float(gap_light[:, n // 2 + 2 :].mean() / gap_light[:, : n // 2].mean())
print(f"lpv behind / in front of the zigzag wall: {leak}")

# %% [markdown]
# ## What this lesson claimed, checked

# %%
for name in ("flow", "lpv"):
    assert 0 < errors[name].l2 < 1, "both models approximate physical light, neither reproduces it"
    assert in_shadow[name] > 0, "both bend light into the wall's shadow; physical light does not"
for d in (2, 4, 8):
    assert contrast["lpv", d] > 1 and contrast["flow", d] > 1, "both give more light to the side facing the light"
assert reached["lpv"] < reached["flow"], "the lpv converges in fewer iterations"
assert lpv_cell_bytes > flow_bytes, "the direction costs memory: d + 1 coefficients where the flow keeps one value"
assert leak == 0.0, "face neighbours only: no light through diagonal gaps"
print("lesson 13: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Move the light in `shadow_scene` closer to the wall (edit the
# emission: put the lamp at n // 3 instead of n // 6) and measure the light in the
# shadow for both models again. Which bends more light around the edge, and does that
# change with the distance?
#
# **Exercise 2.** Run the facing/away comparison with the flow's fudge factor F = 2 and
# F = 0.5 (`fl.sample_simulation(sim, p, normals, fudge=F)`). Which F makes the flow agree
# with the lpv at 4 cells? Is there one F that agrees at every distance?
#
# `flowlight study` measures all of this at scale (the sections "Two models").

# %%
# your answers here
