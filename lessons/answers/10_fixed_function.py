# %% [markdown]
# # Answers to lesson 10's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.light.fixedfunction import corner_directions, evaluate, reconstruct, sphere_normals
from flowlight.apps.teach import QUICK

n = 12 if QUICK else 20
scene = fl.io.builtins.cornell(n)
volume = fl.steady_state(scene)
probe = np.array([n * 0.3, n * 0.5, n * 0.5])

# %% Exercise 1
lights = reconstruct(volume, probe, "nnls")
normals = sphere_normals(3, 200)
by_hand = np.empty((len(normals), 3))
for k, normal in enumerate(normals):
    colour = lights.ambient.astype(np.float64).copy()
    for direction, light_colour in zip(lights.directions, lights.colours):
        colour += max(0.0, float(normal @ direction)) * light_colour
    by_hand[k] = colour
print(f"{len(lights.directions)} lights; largest difference to evaluate(): {np.abs(by_hand - evaluate(lights, normals)).max():.1e}")
assert np.allclose(by_hand, evaluate(lights, normals), rtol=1e-12, atol=1e-12)

# %% Exercise 2
# The corners come in opposite pairs, d and -d: for any normal exactly one of each pair
# faces it (unless n . d = 0). So exactly 4 of the 8 shine on every normal, and each
# normal is lit by only half the lights: the corners strategy cannot put more than four
# lights' worth of detail on any side of an object.
corners = corner_directions(3)
rng = np.random.default_rng(0)
random_normals = rng.normal(size=(1000, 3))
random_normals /= np.linalg.norm(random_normals, axis=1, keepdims=True)
shining = (random_normals @ corners.T > 0).sum(axis=1)
print("corner lights shining on each of 1000 random normals:", np.unique(shining))
assert np.allclose(np.linalg.norm(corners, axis=1), 1) and (shining == 4).all()

print("answers 10: all hold")
