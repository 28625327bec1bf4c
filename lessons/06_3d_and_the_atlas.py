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
# # 06 · 3D and the sliced 2D atlas
#
# *About 25 minutes.* Extending to 3D is "trivial": a 3D grid, a 3D blur kernel (6, 18
# or 26 neighbours), trilinear lookup. The hardware is the hard part: the talk's GPUs
# could not render into a 3D texture. So the volume is stored as **slices on a 2D
# texture**, and the shader converts between 3D and 2D coordinates. Slices 0..15 of a
# volume sit as a 4 x 4 grid of tiles:
#
#     0   1   2   3
#     4   5   6   7
#     8   9  10  11
#    12  13  14  15
#
# In numpy terms (DESIGN.md): `atlas[(z // cols) * ny + y, (z % cols) * nx + x] = V[z, y, x]`.

# %%
import numpy as np

import flowlight as fl
from flowlight.io.images import auto_exposure, preview
from flowlight.model.atlas import atlas_columns, from_atlas, to_atlas
from flowlight.model.config import neighbourhood
from flowlight.apps.teach import QUICK, panels

n = 12 if QUICK else 24
scene = fl.io.builtins.cornell(n)
sim = fl.Simulation(scene, kernel=6)
result = sim.run_to(1e-3)
print(result.summary("cornell"))
volume = sim.light
atlas = to_atlas(volume)
cols = atlas_columns(n)
print(f"{n} slices of {n} x {n} cells in {cols} columns: atlas {atlas.shape[1]} x {atlas.shape[0]} texels")
print("3D kernels:", {kernel: len(neighbourhood(3, kernel)) for kernel in (6, 18, 26)}, "neighbours")

# %% [markdown]
# Four of its slices, from just inside the front wall of the box to just inside the back
# one (slices 0 and n - 1 are those walls): the red wall on the left, the green on the
# right, the white light under the ceiling.

# %%
exposure = auto_exposure(volume)
e = scene.dense_emission()
panels("06_slices", {f"z = {z}": preview(volume[z], scene.transmittance[z], e[z], exposure=exposure, scale=1, annotate=False)
                     for z in np.linspace(1, n - 2, 4).astype(int)}, width=160)

# %% [markdown]
# And all of them as the atlas, each tile labelled with its slice. A simulation in a
# notebook shows itself this way: its light now (a 3D one as the atlas) and one line
# that says what it is. Drawing it reads the light; it runs no iteration.

# %%
sim

# %% [markdown]
# ## Finding z neighbours by hand
#
# A texel at atlas coordinates (u, v) belongs to tile (v // ny, u // nx), so to slice
# z = (v // ny) * cols + u // nx, at (x, y) = (u % nx, v % ny). Its neighbour at z + 1 is
# in the next tile along the row, or at the start of the next row of tiles.

# %%
def texel_to_xyz(u, v):
    z = (v // n) * cols + u // n
    return u % n, v % n, z


def xyz_to_texel(x, y, z):
    return (z % cols) * n + x, (z // cols) * n + y


rng = np.random.default_rng(0)
for _ in range(200):
    x, y, z = (int(c) for c in rng.integers(0, n, 3))
    u, v = xyz_to_texel(x, y, z)
    assert texel_to_xyz(u, v) == (x, y, z)
    assert np.array_equal(atlas[v, u], volume[z, y, x])
    if z + 1 < n:  # the z + 1 neighbour, found through the atlas
        u1, v1 = xyz_to_texel(x, y, z + 1)
        assert np.array_equal(atlas[v1, u1], volume[z + 1, y, x])
assert np.array_equal(from_atlas(atlas, volume.shape[:3]), volume)
print("200 random cells and their z + 1 neighbours found through the atlas")

# %% [markdown]
# ## The same volume from the GL backend
#
# flowlight's GL backend does exactly this on the GPU (here Mesa's llvmpipe stands in
# for one): fragment shaders on the atlas texture, the z neighbours found by the
# conversion above. Its atlas, read back, is the reference volume laid out as above,
# bit for bit.

# %%
gl = fl.Simulation(scene, backend="gl", kernel=6)
gl.step(sim.iterations)
print("GL renderer:", gl.backend.describe())
gl_atlas = gl.backend.read_atlas()
same = np.array_equal(gl_atlas, atlas)
print("GL atlas equals the reference atlas bit for bit:", same)
panels("06_gl_and_reference", {
    "the reference (numpy)": preview(atlas, exposure=exposure, scale=1, annotate=False),
    "read back from GL": preview(gl_atlas, exposure=exposure, scale=1, annotate=False),
    "the difference (black: none)": preview(np.abs(gl_atlas - atlas), exposure=exposure, scale=1, annotate=False),
}, width=200)

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert same
assert atlas.shape == (-(-n // cols) * n, cols * n, 3)
assert [len(neighbourhood(3, kernel)) for kernel in (6, 18, 26)] == [6, 18, 26]
print("lesson 06: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** A volume of 10 slices, laid out in 4 columns: in which row and column
# of tiles is slice 9, and how many tiles stay empty? Check your answer with `to_atlas`
# on a volume whose every cell holds its own z.
#
# **Exercise 2.** Take a texel on the right edge of a tile (x = nx - 1). What does the
# texel to its right in the atlas (u + 1) hold? What would a shader that read u + 1 for
# "x + 1" get wrong?

# %%
# your answers here
