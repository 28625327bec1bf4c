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
import numpy as np

import flowlight as fl
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight, bounce_emission, direct_light
from flowlight.light.frame import LitSimulation
from flowlight.light.traversal import exposed_faces
from flowlight.apps.teach import QUICK, show

n = 16 if QUICK else 24
frames = 10 if QUICK else 20

# %% [markdown]
# ## The Cornell box, lit directly
#
# No lamps in the walls this time: a white point light under the ceiling, red and green
# side walls (their **albedo**), white elsewhere. First the direct light alone.

# %%
scene = cornell(n, lamps=False)
light = PointLight(position=(n / 2, 3.0, n / 2), intensity=1000.0 * (n / 24) ** 2)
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
show("11_cornell_indirect", indirect, scene.transmittance)
show("11_cornell_total", total, scene.transmittance)
near_red = indirect[n // 3 : -n // 3, n // 3 : -n // 3, 1:3].reshape(-1, 3).mean(axis=0)
near_green = indirect[n // 3 : -n // 3, n // 3 : -n // 3, -3:-1].reshape(-1, 3).mean(axis=0)
print("mean RGB in front of the red wall:", near_red.round(4), " the green wall:", near_green.round(4))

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
flash.frame(20)
during = float(flash.sim.light.sum())
flash.frame(20)
after = float(flash.sim.light.sum())
flash.frame(200)
later = float(flash.sim.light.sum())
print(f"total light: during the flash frame {during:.1f}, one frame later {after:.1f}, ten frames later {later:.1f}")

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert near_red[0] > 1.5 * near_red[1] and near_green[1] > 1.5 * near_green[0], "colour bleeding"
assert far_side == 0.0, "a wall lit on one side injects only on that side"
assert flash.frame_emission().max() == 0 and later < during, "the scratchpad's light lasts one frame and then fades"
assert (total >= indirect - 1e-6).all()
print("lesson 11: all claims hold")
