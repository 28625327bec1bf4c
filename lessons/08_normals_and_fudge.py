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
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.light.sampling import sample
from flowlight.render import render
from flowlight.apps.teach import QUICK, chart, slider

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
fl.LightVolume(light, scene, label="the steady state, kernel 4")  # an array with its scene shows itself

# %%
mid = (p0 + p1) / 2
faces = {  # point just outside the face (x, y) and its normal
    "left (facing the light)": ((p0 - 0.01, mid), (-1.0, 0.0)),
    "top": ((mid, p0 - 0.01), (0.0, -1.0)),
    "bottom": ((mid, p1 + 0.01), (0.0, 1.0)),
    "right (facing away)": ((p1 + 0.01, mid), (1.0, 0.0)),
}
values = {}
for fudge in (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
    for name, (point, normal) in faces.items():
        values[fudge, name] = float(sample(light, np.array([point]), np.array([normal]), fudge=fudge)[0, 0])
    print(f"F = {fudge}: " + ", ".join(f"{name} {values[fudge, name]:.3f}" for name in faces))
in_front = float(light[n // 2, p0 - 1, 0])  # the open cell in front of the left face

# %%
chart("08_faces", alt.Chart(alt.Data(values=[{"F": f, "face": name, "light": v} for (f, name), v in values.items()])).mark_line(point=True).encode(
    x=alt.X("F:Q", title="fudge factor F"), y=alt.Y("light:Q", scale=alt.Scale(type="log"), title="light on the face"), color=alt.Color("face:N", sort=list(faces))
).properties(title="The pillar's faces as F grows", width=380, height=240))

# %% [markdown]
# With F = 0 each face shows the light at its surface. With F > 0 the gradient adds
# direction: where the light outside grows away from the face (light flowing towards
# the face) the face brightens more, in proportion to F. F is a fudge: too large and the
# face towards the light glows, brighter than the light in front of it; and a surface
# where the light falls away along its normal (one facing away from a light right
# beside it) turns negative. The study and the renderer let you pick it.

# %%
beside = (np.array([[n // 6 + 1.5, n // 2 + 0.5]]), np.array([[1.0, 0.0]]))  # the cell right of the light, facing away
facing_away = {fudge: float(sample(light, *beside, fudge=fudge)[0, 0]) for fudge in (1.0, 6.0)}
print(f"the face towards the light at F = 2: {values[2.0, 'left (facing the light)']:.1f}; the light in front of it {in_front:.1f}")
print(f"a surface facing away beside the light: F = 1 {facing_away[1.0]:.1f}, F = 6 {facing_away[6.0]:.1f}")

# %% [markdown]
# The same rule in 3D, on the walls of the Cornell box (`flowlight render builtin:cornell
# --fudge F`). In JupyterLab, move the slider; in the HTML copy, F = 0, 1, 2 and 3.

# %%
box = fl.io.builtins.cornell(12 if QUICK else 24)
box_light = fl.steady_state(box)
size = (160, 160) if QUICK else (320, 320)


exposure = render(box, box_light, fudge=1.0, size=size).exposure  # one exposure for every F: brighter is brighter


def rendered(fudge=1.0):
    return render(box, box_light, fudge=fudge, size=size, exposure=exposure).display


slider("08_cornell_fudge", rendered, frames=4, fps=1, fudge=(0.0, 3.0, 0.5))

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
assert values[2.0, "left (facing the light)"] > 2 * in_front, "too large an F: the face glows"
assert facing_away[1.0] > 0 > facing_away[6.0], "too large an F: a surface facing away turns negative"
assert abs(towards_left - towards_right) < 1e-9 * max(towards_left, 1e-30), "a symmetric field gives no direction"
print("lesson 08: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Sample the left face for F = 0, 1, 2, 3 and 4. How does its light
# change with F? Explain it from the formula, and find F such that the face shows
# exactly the light one cell in front of it.
#
# **Exercise 2.** Move the surface between the two equal lights off the midpoint, to
# x = 10.5 (closer to the left light). Which way must it face to be brighter at F = 2?
# Predict from the sign of the gradient, then check.

# %%
# your answers here
