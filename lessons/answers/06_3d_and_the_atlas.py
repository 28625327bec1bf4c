# %% [markdown]
# # Answers to lesson 06's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

from flowlight.model.atlas import atlas_columns, to_atlas

# %% Exercise 1
# Slice z goes to tile row z // cols, column z % cols: slice 9 in row 2, column 1.
# 10 slices in 4 columns need 3 rows, 12 tiles: 2 stay empty (zeros).
nz, ny, nx, cols = 10, 5, 6, 4
assert atlas_columns(nz) == cols  # also the default for 10 slices
volume = np.broadcast_to(np.arange(nz, dtype=np.float32)[:, None, None, None], (nz, ny, nx, 1)).copy() + 1  # cell = z + 1
atlas = to_atlas(volume, cols)
tile = atlas[2 * ny : 3 * ny, 1 * nx : 2 * nx]
print("atlas", atlas.shape[:2], "; the tile in row 2, column 1 holds slice", int(tile[0, 0, 0]) - 1)
assert (tile == 9 + 1).all()
empty = [(r, c) for r in range(atlas.shape[0] // ny) for c in range(cols) if not atlas[r * ny : (r + 1) * ny, c * nx : (c + 1) * nx].any()]
print("empty tiles:", empty)
assert empty == [(2, 2), (2, 3)]

# %% Exercise 2
# The texel right of a tile's last column is the first column of the *next slice*: a
# shader reading u + 1 for x + 1 would take light from another slice (or past the
# atlas edge) instead of applying the boundary rule. So it converts (u, v) to (x, y, z),
# moves in 3D, checks the bounds, and converts back.
rng = np.random.default_rng(0)
volume = rng.random((nz, ny, nx, 1)).astype(np.float32)
atlas = to_atlas(volume, cols)
z, y = 5, 3
u, v = (z % cols) * nx + nx - 1, (z // cols) * ny + y  # (x = nx - 1, y, z)
assert atlas[v, u + 1, 0] == volume[z + 1, y, 0, 0], "the neighbouring texel belongs to slice z + 1"
print(f"texel (u + 1, v) next to (x = {nx - 1}, y = {y}, z = {z}) holds cell (x = 0, y = {y}, z = {z + 1})")

print("answers 06: all hold")
