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
# # 08 · Normals and the fudge factor
#
# *About 20 minutes.* A cell stores only "how light is this cell": no direction. Yet a
# wall facing the light should be brighter than one facing away. The talk's intuition:
# compare two cells next to each other; if A is brighter than B, light is flowing from A
# to B. So take two samples, at the surface (Ss) and one cell along the normal (Sn):
#
#     Grad  = Sn - Ss
#     Light = Ss + F * Grad        (F: the fudge factor)

# %%
import numpy as np

import flowlight as fl
from flowlight.light.sampling import sample
from flowlight.apps.teach import QUICK, show

# %% [markdown]
# ## A light beside a pillar
#
# A 2D room with a light on the left of a square pillar. We sample the light at the
# middle of each of the pillar's four faces, with the face's normal.

# %%
n = 24 if QUICK else 48
t = np.ones((n, n), np.float32)
t[0, :] = t[-1, :] = t[:, 0] = t[:, -1] = 0
p0, p1 = n // 2 - 3, n // 2 + 3
t[p0:p1, p0:p1] = 0  # the pillar
e = np.zeros((n, n, 1), np.float32)
e[n // 2, n // 6] = 100.0
scene = fl.Scene(transmittance=t, emission=e)
light = fl.steady_state(scene, kernel=4)
show("08_pillar", light, t, e)

mid = (p0 + p1) / 2
faces = {  # point just outside the face (x, y) and its normal
    "left (facing the light)": ((p0 - 0.01, mid), (-1.0, 0.0)),
    "top": ((mid, p0 - 0.01), (0.0, -1.0)),
    "bottom": ((mid, p1 + 0.01), (0.0, 1.0)),
    "right (facing away)": ((p1 + 0.01, mid), (1.0, 0.0)),
}
values = {}
for fudge in (0.0, 1.0, 2.0):
    for name, (point, normal) in faces.items():
        values[fudge, name] = float(sample(light, np.array([point]), np.array([normal]), fudge=fudge)[0, 0])
    print(f"F = {fudge}: " + ", ".join(f"{name} {values[fudge, name]:.3f}" for name in faces))

# %% [markdown]
# With F = 0 each face shows the light at its surface. With F > 0 the gradient adds
# direction: where the light outside grows away from the face (light flowing towards
# the face) the face brightens more. F is a fudge: too large and faces turn negative or
# glow; the study and the renderer let you pick it.
#
# ## The limit: a cell knows no direction
#
# In open space between two equal lights, the gradient is zero at the midpoint: a
# surface there facing either light gets the same light. The normal rule can only see
# what the scalar field's slope says.

# %%
t2 = np.ones((9, 31), np.float32)
e2 = np.zeros((9, 31, 1), np.float32)
e2[4, 5] = e2[4, 25] = 10.0
between = fl.steady_state(fl.Scene(transmittance=t2, emission=e2), kernel=4)
towards_left = sample(between, np.array([[15.5, 4.5]]), np.array([[-1.0, 0.0]]), fudge=2.0)[0, 0]
towards_right = sample(between, np.array([[15.5, 4.5]]), np.array([[1.0, 0.0]]), fudge=2.0)[0, 0]
print(f"midpoint facing left {towards_left:.4f}, facing right {towards_right:.4f}")

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert values[2.0, "left (facing the light)"] > values[2.0, "right (facing away)"]
assert values[0.0, "left (facing the light)"] > values[0.0, "right (facing away)"]
gain = {name: values[2.0, name] - values[0.0, name] for name in faces}
assert gain["left (facing the light)"] > gain["right (facing away)"], "the gradient favours the face the light flows towards"
assert abs(towards_left - towards_right) < 1e-9 * max(towards_left, 1e-30), "a symmetric field gives no direction"
print("lesson 08: all claims hold")
