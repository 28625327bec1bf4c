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
# # 11 · Direct light, bounce and the scratchpad
#
# *About 30 minutes.* The talk's last steps turn the volume into global illumination
# on a budget:
#
# - light the scene with ordinary **direct lights** and shadows;
# - "instead of putting discrete lights into the irradiance volume, add every surface and
#   its light to the volume: every surface casts light based on what it received from
#   the direct lighting. Effectively allows light to **bounce**";
# - keep a **scratchpad**, a map rebuilt every frame, for light that lives one frame.
#
# The exact rules are in `docs/bounce.md`. All of it is computed on the host into the
# frame's emission, so every backend computes it identically.

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.builtins import cornell
from flowlight.io.images import auto_exposure, preview
from flowlight.light.direct import PointLight, bounce_emission, direct_light
from flowlight.light.frame import LitSimulation
from flowlight.light.traversal import exposed_faces
from flowlight.render import render
from flowlight.apps.teach import QUICK, chart, panels

n = 16 if QUICK else 24
frames = 10 if QUICK else 20

# %% [markdown]
# ## The Cornell box, lit directly
#
# No lamps in the walls this time (the built-in scene `cornell-bounce`): a white point
# light under the ceiling, red and green side walls (their **albedo**), white elsewhere,
# as `flowlight render builtin:cornell-bounce --point-light 12,3,12,3000` lights it.
# First the direct light alone.

# %%
scene = fl.builtin_scene("cornell-bounce") if not QUICK else cornell(n, lamps=False)
light = PointLight(position=(n / 2, 3.0, n / 2), intensity=3000.0 * (n / 24) ** 2)
faces = exposed_faces(scene.transmittance)
direct, received = direct_light(scene, [light], faces)
bounce = bounce_emission(scene, faces, received)
print(f"{len(faces.solid)} exposed faces; the bounce goes into {int(np.count_nonzero(bounce.any(axis=-1)))} open cells in front of them")

# %% [markdown]
# ## Bounce: every lit face casts light into the cell in front of it
#
# Never into the wall itself: that would leak to its far side. The volume then carries
# the bounced light around the box. Light in front of the red wall turns red.

# %%
lit = LitSimulation(fl.Simulation(scene), [light])
for _ in range(frames):
    lit.frame(50)
indirect = lit.sim.light
total = lit.total_light()
exposure = auto_exposure(indirect)
panels("11_cornell_atlases", {
    "the bounce (the volume's light)": preview(indirect, scene.transmittance, exposure=exposure, scale=1, annotate=False),
    "direct + bounce": preview(total, scene.transmittance, exposure=exposure, scale=1, annotate=False),
}, width=300)
near_red = indirect[n // 3 : -n // 3, n // 3 : -n // 3, 1:3].reshape(-1, 3).mean(axis=0)
near_green = indirect[n // 3 : -n // 3, n // 3 : -n // 3, -3:-1].reshape(-1, 3).mean(axis=0)
print("mean RGB in front of the red wall:", near_red.round(4), " the green wall:", near_green.round(4))

# %% [markdown]
# The renderer looks the volume up at every pixel (`flowlight.render.render`). Lit by the
# point light, direct plus bounce; then the bounce alone: the white floor, ceiling and
# back wall pick up red near the red wall and green near the green one, the colour
# bleeding. We measure it on the floor's pixels.

# %%
size = (240, 240) if QUICK else (480, 480)
renders = {"direct + bounce": render(scene, total, size=size), "the bounce alone": render(scene, indirect, size=size)}
panels("11_cornell_rendered", {name: r.display for name, r in renders.items()}, width=300)


def floor_colour(rendering, side):
    """Mean displayed RGB of the white floor's pixels in the third of the box nearest a
    side wall ("red": x < n / 3, "green": x > 2n / 3), found through the position and
    normal the renderer returns with the picture."""
    x, y = rendering.position[..., 0], rendering.position[..., 1]
    floor = (rendering.position[..., 3] == 1) & np.isclose(rendering.normal[..., 1], -1.0, atol=1e-3) & (y > n - 2)
    near = floor & ((x < n / 3) if side == "red" else (x > 2 * n / 3))
    return rendering.display[near].astype(float).mean(axis=0)


bleeding = {(name, side): floor_colour(r, side) for name, r in renders.items() for side in ("red", "green")}
for (name, side), rgb in bleeding.items():
    print(f"{name:16s} the floor near the {side:5s} wall: mean RGB {rgb.round(1)}")

# %% [markdown]
# The bounce is computed on the host into each frame's emission, so every backend
# computes it identically: three frames on OpenCL equal numpy's bit for bit.

# %%
same_on = {}
for backend in ("numpy", "opencl"):
    on_backend = LitSimulation(fl.Simulation(scene, backend=backend), [light])
    for _ in range(3):
        on_backend.frame(50)
    same_on[backend] = on_backend.sim.light
    on_backend.sim.release()
print("OpenCL equals numpy bit for bit:", np.array_equal(same_on["opencl"], same_on["numpy"]))

# %% [markdown]
# ## A wall lit on one side injects only on that side

# %%
t = np.ones((7, 7, 13), np.float32)
t[:, :, 6] = 0.0
albedo = np.zeros((7, 7, 13, 3), np.float32)
albedo[t == 0] = 0.8
slab = fl.Scene(transmittance=t, emission=np.zeros((7, 7, 13, 3), np.float32), albedo=albedo)
one_side = LitSimulation(fl.Simulation(slab), [PointLight(position=(2.5, 3.5, 3.5), intensity=100.0)])
for _ in range(5):
    one_side.frame(30)
far_side = float(one_side.sim.light[:, :, 7:].max())
print("brightest cell on the dark side of the slab:", far_side)

# %% [markdown]
# ## The scratchpad: light for one frame
#
# A flash written into the scratchpad lights the volume; one frame later it is gone from
# the emission, and what had flowed into the volume fades.

# %%
flash = LitSimulation(fl.Simulation(scene.replace(emission=np.zeros(scene.shape + (3,), np.float32))))
flash.scratchpad.add((n // 2, n // 2, n // 2), (500.0, 400.0, 300.0))
per_frame = []
for frame in range(12):
    flash.frame(20)
    per_frame.append({"frame": frame, "total light": float(flash.sim.light.sum()), "emission": float(flash.frame_emission().sum())})
during, after, later = (per_frame[k]["total light"] for k in (0, 1, 11))
print(f"total light: during the flash frame {during:.1f}, one frame later {after:.1f}, eleven frames later {later:.1f}")
chart("11_flash", alt.Chart(alt.Data(values=per_frame)).mark_bar().encode(
    x=alt.X("frame:O", title="frame (20 iterations each); the flash is in frame 0's scratchpad"), y=alt.Y("total light:Q", title="total light in the volume")
).properties(title="A flash lasts one frame, then fades", width=380, height=220))

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert near_red[0] > 1.5 * near_red[1] and near_green[1] > 1.5 * near_green[0], "colour bleeding"
assert far_side == 0.0, "a wall lit on one side injects only on that side"
assert flash.frame_emission().max() == 0 and later < during, "the scratchpad's light lasts one frame and then fades"
assert all(a["total light"] > b["total light"] for a, b in zip(per_frame, per_frame[1:])), "it fades every frame after"
assert np.array_equal(same_on["opencl"], same_on["numpy"]), "the bounce is the same on every backend"
for name in renders:
    red, green = bleeding[name, "red"], bleeding[name, "green"]
    assert red[0] > 1.02 * red[1] and green[1] > 1.02 * green[0], f"{name}: the white floor is redder near the red wall, greener near the green one"
assert (total >= indirect - 1e-6).all()
print("lesson 11: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Paint the red wall white (set its albedo to the white walls' colour)
# and light the box again. What happens to the light in front of that wall, and to the
# light in front of the green one?
#
# **Exercise 2.** Double the point light's intensity and light the box again for the same
# frames. Predict the bounce and the total light before you look. Exactly?

# %%
# your answers here
