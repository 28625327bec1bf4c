# %% [markdown]
# # Answers to lesson 01's exercises (for the teacher)
#
# Runs as a script (`python lessons/answers/01_irradiance_samples.py`) and opens as a
# notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.light.fixedfunction import sphere_normals

normals = sphere_normals(3, 400)
axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def irradiance(normal_list, arriving):
    return np.maximum(0, normal_list @ normals.T) @ arriving * (4 / len(normals))


# %% Exercise 1
# A window alone, turned in the horizontal plane; the two fits of lesson 01.
def worst_errors(window):
    arriving = np.maximum(0, normals @ window)[:, None] ** 8 * np.array([6.0, 4.5, 2.5])
    exact = irradiance(normals, arriving)
    brightest = normals[np.argmax(arriving.sum(axis=1))]
    basis = np.stack([np.ones(len(normals)), np.maximum(0, normals @ brightest)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, exact, rcond=None)
    cube = np.maximum(0, normals @ axes.T) ** 2 @ irradiance(axes, arriving)
    return (float(np.abs(basis @ coef - exact).max() / exact.max()), float(np.abs(cube - exact).max() / exact.max()))


angles = np.arange(0, 91, 5)
quake, cube = np.array([worst_errors(np.array([np.cos(a), np.sin(a), 0.0])) for a in np.radians(angles)]).T
for a, q, c in zip(angles, quake, cube):
    print(f"{a:3d} degrees: Quake 3 {q:6.1%}, ambient cube {c:6.1%}")
worst = angles[np.argmax(cube)]
print(f"the cube is worst at {worst} degrees, halfway between its axes; Quake 3 stays between {quake.min():.0%} and {quake.max():.0%}")
assert 40 <= worst <= 50 and cube.max() > 1.8 * cube.min(), "the cube is worst halfway between two axes"
assert quake.max() - quake.min() < 0.06, "Quake 3's direction follows the window: its error hardly changes"
assert (quake[angles >= 10] < cube[angles >= 10]).all()

# %% Exercise 2
def bilinear(volume, points):
    """volume (ny, nx, C); points (m, 2) as (x, y), cell centres at +0.5, clamped at the edges."""
    ny, nx = volume.shape[:2]
    x = np.clip(points[:, 0] - 0.5, 0, nx - 1)
    y = np.clip(points[:, 1] - 0.5, 0, ny - 1)
    x0 = np.minimum(np.floor(x).astype(int), nx - 2)
    y0 = np.minimum(np.floor(y).astype(int), ny - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = volume[y0, x0] * (1 - fx) + volume[y0, x0 + 1] * fx
    bottom = volume[y0 + 1, x0] * (1 - fx) + volume[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy


rng = np.random.default_rng(0)
volume = rng.random((8, 12, 3))
points = rng.random((100, 2)) * [12, 8]
mine, theirs = bilinear(volume, points), fl.sample(volume, points)
print("largest difference to fl.sample:", float(np.abs(mine - theirs).max()))
assert np.allclose(mine, theirs, rtol=1e-6, atol=1e-6)

print("answers 01: all hold")
