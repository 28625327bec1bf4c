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
# # 10 · The fixed-function mode: eight lights and vertex colours
#
# *About 25 minutes.* The talk's target (a Wii) had no programmable shading. Static
# geometry can get one colour per vertex, sampled from the volume on the CPU and
# interpolated across each triangle. Dynamic objects are harder: "reconstruct the
# lighting environment around the object, and represent it somehow that the fixed
# function hardware likes: fixed function lights!" At most **eight directional lights**
# and one ambient colour, with the fixed-function equation per vertex:
#
#     colour = albedo * (ambient + sum_i max(0, n . d_i) * colour_i)
#
# How well can eight lights stand in for the volume's normal rule? We measure it.

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.images import auto_exposure, preview
from flowlight.light.fixedfunction import evaluate, reconstruct, reconstruction_error, sphere_normals
from flowlight.model.objects import Sphere
from flowlight.render import render
from flowlight.apps.teach import QUICK, chart, panels

n = 12 if QUICK else 20
scene = fl.io.builtins.cornell(n)
volume = fl.steady_state(scene)  # the converged volume (kernel 6)

# %% [markdown]
# ## Two ways to pick the lights
#
# - **corners**: the eight cube-corner directions, each light carrying what the volume
#   adds in its direction above the darkest one (the ambient);
# - **nnls**: a non-negative least-squares fit of the ambient and up to eight lights,
#   chosen greedily among the 26 directions to neighbouring cells, to the normal rule
#   over many normals.

# %%
probe = np.array([n * 0.3, n * 0.5, n * 0.5])  # an object near the red wall (x, y, z)
normals = sphere_normals(3, 200)
truth = fl.sample(volume, np.broadcast_to(probe, normals.shape), normals, fudge=1.0)
light_sets, at_probe = {}, {}
for strategy in ("corners", "nnls"):
    lights = light_sets[strategy] = reconstruct(volume, probe, strategy)
    approx = evaluate(lights, normals)
    at_probe[strategy] = float(np.abs(approx - truth).max() / truth.max())
    print(f"{strategy:8s}: {len(lights.directions)} lights, worst error {at_probe[strategy]:.1%}")

# %% [markdown]
# What the object at the probe looks like for every normal, unrolled like a map of the
# world (up: the normal pointing to the ceiling, -y; across: turning once round the
# vertical; the middle of the map faces -x, the red wall: the red patch). The nnls fit
# keeps the patch's shape; the corners blur it.

# %%
height = 24 if QUICK else 48
theta = (np.arange(height) + 0.5) * np.pi / height
phi = (np.arange(2 * height) + 0.5) * np.pi / height
t, p = np.meshgrid(theta, phi, indexing="ij")
world = np.stack([np.sin(t) * np.cos(p), -np.cos(t), np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)  # (x, y, z), y down
exact_map = fl.sample(volume, np.broadcast_to(probe, world.shape), world, fudge=1.0)
exposure = auto_exposure(exact_map) - 1.5  # darker than auto: the differences are in the mid-tones
maps = {"the normal rule (the volume)": exact_map}
maps.update({f"{strategy}: 8 lights": evaluate(light_sets[strategy], world) for strategy in ("corners", "nnls")})
panels("10_maps", {name: preview(values.reshape(height, 2 * height, 3), exposure=exposure, scale=1, annotate=False) for name, values in maps.items()}, width=220)

# %% [markdown]
# ## The error, cell by cell, and the number of lights
#
# For a sample of open cells we place a probe object there and compare its eight-light
# reconstruction with the normal rule over many normals.

# %%
rng = np.random.default_rng(1)
open_cells = np.argwhere(scene.transmittance > 0)
pick = open_cells[rng.choice(len(open_cells), 12 if QUICK else 40, replace=False)]
positions = pick[:, ::-1] + 0.5  # numpy (z, y, x) -> (x, y, z) centres
table = []
for strategy in ("corners", "nnls"):
    for count in (1, 2, 4, 8):
        worst, mean = reconstruction_error(volume, positions, strategy, count)
        table.append({"strategy": strategy, "lights": count, "mean error": float(mean.mean()), "worst error": float(worst.max())})
        print(f"{strategy:8s} {count} lights: mean {mean.mean():.3f}, worst {worst.max():.3f}")
chart("10_lights", alt.Chart(alt.Data(values=table)).mark_line(point=True).encode(
    x="lights:Q", y=alt.Y("mean error:Q", title="mean error (relative)"), color="strategy:N"
).properties(title="Fixed-function lights against the normal rule", width=400, height=260))

# %% [markdown]
# ## In a picture
#
# A sphere in the box, rendered per pixel (every pixel looks the volume up with the
# normal rule) and in the fixed-function mode (its vertices lit by its eight nnls
# lights), as `flowlight render builtin:cornell --sphere ... --mode fixed-function` does.

# %%
ball = Sphere(centre=tuple(probe), radius=n * 0.12)
size = (200, 200) if QUICK else (400, 400)
renders = {mode: render(scene, volume, mode=mode, objects=[ball], size=size) for mode in ("pixel", "fixed-function")}
panels("10_renders", {f"{mode} mode": r.display for mode, r in renders.items()}, width=260)

# %% [markdown]
# ## In the live view
#
# `flowlight view` shows all of this live, with the light flowing while the light and
# the sphere move. Start it on a desktop with
#
#     flowlight view builtin:cornell --mode fixed-function
#
# and press **M** to switch the sphere between per pixel and its eight lights (the walls
# stay as they are: **V** switches them between per pixel and vertex colours), **8** to
# draw the eight lights as arrows at the sphere (coloured and as long as they are
# bright), **E** to paint the sphere with the error of its eight lights against the
# per-pixel lighting at each vertex (blue none, red half the sphere's brightest light),
# **L** for the volume's slices. docs/view.md lists every key.
#
# A notebook cannot open a window everywhere (not in CI), so the picture below is made
# in one of two ways. With a display, the view's own scripted mode draws it in its
# real window and saves a screenshot: arrows and error overlay included. Without one
# (and in the quick setting), the same drawing code runs on a headless GL context: the
# window's scene drawing and its error overlay, but not the arrows, which the window
# draws with its GUI; the lights are printed instead.

# %%
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from flowlight.apps.view import Settings, ViewSession
from flowlight.apps.view.offscreen import offscreen_view
from flowlight.apps.view.overlays import object_errors
from flowlight.io.builtins import builtin_scene
from flowlight.io.images import read_image
from flowlight.render.surfaces import object_surfaces

live = ViewSession(builtin_scene("cornell"), "numpy", settings=Settings(mode="fixed-function", walls="vertex", errors=True, iterations_per_frame=32))
for _ in range(4 if QUICK else 20):
    live.advance()  # the light flows 32 iterations a frame, as in the window
lit = live.volume()
eight = live.light_sets(lit)[live.selected]  # the selected object's: the view starts with one sphere, selected
per_vertex, view_worst, view_mean = object_errors(lit, eight, object_surfaces(live.selected_object), live.settings.fudge)
for d, c in zip(eight.directions, eight.colours):
    print(f"light from ({d[0]:+.2f}, {d[1]:+.2f}, {d[2]:+.2f}): colour ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f})")
print(f"eight-light error on the sphere: max {view_worst:.3f}, mean {view_mean:.3f} of its brightest light")

if os.environ.get("DISPLAY") and not QUICK:
    with tempfile.TemporaryDirectory() as folder:
        script, shot = Path(folder) / "lesson.json", Path(folder) / "view.png"
        script.write_text(json.dumps([{"set": {"iterations_per_frame": 32}}, {"wait": 20}, {"set": {"paused": True}},
                                      {"key": "8"}, {"key": "e"}, {"wait": 2}]))
        # --fresh and a state folder of its own: the class's saved view of the scene is neither used nor replaced
        subprocess.run([sys.executable, "-m", "flowlight.apps.view", "builtin:cornell", "--mode", "fixed-function", "--fresh",
                        "--script", str(script), "--screenshot", str(shot)], check=True, timeout=600,
                       env=dict(os.environ, FLOWLIGHT_STATE_DIR=folder))
        view_picture = np.round(read_image(shot)[..., :3] * 255).astype(np.uint8)
        how = "the view's scripted mode (its window)"
else:
    view_picture, how = offscreen_view(live, size=(480, 300) if QUICK else (800, 500)), "the view's drawing, offscreen"
live.release()
panels("10_view", {f"flowlight view, fixed-function, error overlay: {how}": view_picture}, width=480)

# %% [markdown]
# ## No ninth light
#
# The hardware has eight; so does the emulation.

# %%
try:
    reconstruct(volume, probe, "nnls", count=9)
    refused = False
except fl.FlowlightError as err:
    refused = True
    print(err)

# %% [markdown]
# ## What this lesson claimed, checked

# %%
errors = {(row["strategy"], row["lights"]): row["mean error"] for row in table}
assert errors["nnls", 8] <= errors["nnls", 1], "more lights, less error"
assert errors["nnls", 8] <= errors["corners", 8] + 1e-9, "the fit beats the fixed corners"
assert at_probe["nnls"] < at_probe["corners"], "at the probe too: the fit keeps the red patch, the corners blur it"
assert refused
assert 0.0 < view_mean < view_worst, "in the live view too, eight lights are close on average and off in places"
assert view_picture.shape[0] > 100, "the view drew a picture"
print("lesson 10: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Check the fixed-function equation by hand: take the nnls lights at the
# probe, compute ambient + sum_i max(0, n . d_i) colour_i yourself for the 200 normals,
# and compare with `evaluate`.
#
# **Exercise 2.** The eight corner lights point to the corners of a cube. For a random
# normal, how many of them shine on it (n . d > 0)? Check with 1000 random normals, and
# say what that means for the corners strategy.

# %%
# your answers here
