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
from flowlight.model.atlas import atlas_columns, from_atlas, to_atlas
from flowlight.apps.teach import QUICK, show

n = 12 if QUICK else 24
scene = fl.io.builtins.cornell(n)
sim = fl.Simulation(scene, kernel=6)
result = sim.run_to(1e-3)
print(result.summary("cornell"))
volume = sim.light
atlas = to_atlas(volume)
cols = atlas_columns(n)
print(f"{n} slices of {n} x {n} cells in {cols} columns: atlas {atlas.shape[1]} x {atlas.shape[0]} texels")
show("06_atlas", volume, scene.transmittance, scene.dense_emission())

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

# %% [markdown]
# ## What this lesson claimed, checked

# %%
assert same
assert atlas.shape == (-(-n // cols) * n, cols * n, 3)
print("lesson 06: all claims hold")
