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
# # 01 · Irradiance samples and volumes
#
# *About 20 minutes.* An **irradiance sample** stores the light arriving at one point
# in space, "the light that flows through this point", often as a function of
# direction: we can ask how much light comes from *that* direction. Games store such
# samples in different shapes, each a different trade:
#
# - **Quake 3**: an ambient colour, plus one directional colour and its direction;
# - **Half-Life 2**: the "ambient cube", six colours, one per axis direction;
# - **Little Big Planet**: a single diffuse colour per sample, in volumes aligned with the view.
#
# A set of samples on a grid is an **irradiance volume**: any point is looked up by
# interpolating the samples around it. Slow to compute, trivial to access: that is
# what the rest of the course speeds up.

# %%
import numpy as np

import flowlight as fl
from flowlight.light.fixedfunction import sphere_normals
from flowlight.apps.teach import QUICK, chart, show

# %% [markdown]
# ## One sample, three representations
#
# Take the light arriving at a point from every direction: a bright warm window
# towards +x, a dim blue sky above (+z) and a faint floor bounce. We describe it as a
# function of the direction n the light comes from.

# %%
window = np.array([1.0, 0.0, 0.2]) / np.linalg.norm([1.0, 0.0, 0.2])


def incoming(n):
    """Light arriving from direction n (unit vectors, shape (m, 3)): RGB."""
    n = np.atleast_2d(n)
    warm = np.maximum(0, n @ window)[:, None] ** 8 * np.array([6.0, 4.5, 2.5])
    sky = np.maximum(0, n[:, 2:3]) * np.array([0.2, 0.3, 0.6])
    floor = np.maximum(0, -n[:, 2:3]) * np.array([0.08, 0.06, 0.04])
    return warm + sky + floor


normals = sphere_normals(3, 400)
truth = incoming(normals)

# %% [markdown]
# What a diffuse surface with normal n receives is the cosine-weighted sum of the
# incoming light over the hemisphere around n. We compute it by brute force and compare
# each representation with it.

# %%
def irradiance(normal_list, arriving):
    """Cosine-weighted light over the hemisphere of each normal; ``arriving`` is the
    incoming light sampled at ``normals`` (evenly spread directions)."""
    lambert = np.maximum(0, normal_list @ normals.T)  # (k, m)
    return lambert @ arriving * (4 * np.pi / len(normals)) / np.pi


# The ambient cube's six axes, and how a normal blends them (squared components)
axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
weights = np.maximum(0, normals @ axes.T) ** 2


def representation_errors(incoming_light):
    """Worst error of each representation against the exact irradiance, over all normals."""
    truth = incoming_light(normals)
    exact = irradiance(normals, truth)
    brightest = normals[np.argmax(truth.sum(axis=1))]
    basis = np.stack([np.ones(len(normals)), np.maximum(0, normals @ brightest)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, exact, rcond=None)  # Quake 3: ambient + one directional
    quake = basis @ coef
    cube = weights @ irradiance(axes, truth)  # Half-Life 2: the ambient cube
    single = np.repeat(exact.mean(axis=0, keepdims=True), len(normals), axis=0)  # one colour
    return {name: float(np.abs(approx - exact).max() / exact.max()) for name, approx in
            [("one colour (LBP)", single), ("ambient + directional (Q3)", quake), ("ambient cube (HL2)", cube)]}


def two_windows(n):
    """A second room: a warm window towards +x and a cool one towards -y."""
    n = np.atleast_2d(n)
    warm = np.maximum(0, n @ window)[:, None] ** 8 * np.array([6.0, 4.5, 2.5])
    cool = np.maximum(0, -n[:, 1:2]) ** 8 * np.array([2.0, 3.0, 6.0])
    return warm + cool


errors = representation_errors(incoming)
errors_two = representation_errors(two_windows)
for name in errors:
    print(f"{name:28s} worst error: one window {errors[name]:6.1%}   two windows {errors_two[name]:6.1%}")

# %% [markdown]
# The ambient cube is exact along its six axes by construction (its colours *are* the
# irradiance there) and blends in between:

# %%
cube_colours = irradiance(axes, truth)
assert np.allclose((np.maximum(0, axes @ axes.T) ** 2) @ cube_colours, irradiance(axes, truth))

# %% [markdown]
# ## From samples to a volume
#
# Now a 2D grid of samples holding one colour each (flowlight's representation: "how
# light is this cell", no direction). A cell's value stands at its centre; between
# centres we interpolate bilinearly (`flowlight.sample`), beyond the outermost centres
# the sample clamps to the edge.

# %%
n = 8 if QUICK else 16
ys, xs = np.indices((n, n)) + 0.5
volume = (np.exp(-((xs - n * 0.3) ** 2 + (ys - n * 0.6) ** 2) / (0.1 * n * n)) * 10)[..., None]
fine = 8
px = (np.indices((n * fine, n * fine))[::-1].transpose(1, 2, 0) + 0.5) / fine  # (x, y) points
nearest = volume[np.minimum((px[..., 1]).astype(int), n - 1), np.minimum(px[..., 0].astype(int), n - 1)]
smooth = fl.sample(volume, px.reshape(-1, 2)).reshape(n * fine, n * fine, 1)
show("01_nearest", nearest, exposure=-2)
show("01_bilinear", smooth, exposure=-2)

# %% [markdown]
# Nearest lookup shows the cells; bilinear interpolation hides them. At a cell centre
# both give the stored sample exactly:

# %%
centre = np.array([[3.5, 2.5]])  # the centre of cell [2, 3]: x is the last axis
assert np.isclose(fl.sample(volume, centre)[0, 0], volume[2, 3, 0])
between = fl.sample(volume, np.array([[4.0, 2.5]]))[0, 0]
assert np.isclose(between, (volume[2, 3, 0] + volume[2, 4, 0]) / 2)

# %% [markdown]
# ## What this lesson claimed, checked
#
# - one colour is far worse than either directional representation;
# - "different goals, different solutions": one dominant window suits Quake 3's single
#   directional light, light from two sides suits the ambient cube;
# - the ambient cube is exact along its axes;
# - interpolation returns the sample at a centre and blends between centres.

# %%
assert errors["one colour (LBP)"] > 2 * max(errors["ambient + directional (Q3)"], errors["ambient cube (HL2)"])
assert errors_two["ambient cube (HL2)"] < errors_two["ambient + directional (Q3)"]
print("lesson 01: all claims hold")
