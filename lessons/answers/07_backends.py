# %% [markdown]
# # Answers to lesson 07's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.model.compare import compare
from flowlight.apps.teach import QUICK

backends = ["numpy", "opencl", "gl"]
iterations = 50 if QUICK else 300

# %% Exercise 1
# Yes: every backend rounds each operation's result to half precision at the same
# place (DESIGN.md's contract), so float16 is as reproducible as float32.
for name, scene in {"room": fl.builtin_scene("room"), "cornell": fl.io.builtins.cornell(12 if QUICK else 24)}.items():
    lights = {}
    for backend in backends:
        with fl.Simulation(scene, backend=backend, precision="float16", kernel=8 if scene.dims == 2 else 26) as sim:
            sim.step(iterations)
            lights[backend] = sim.light
    for backend in backends[1:]:
        result = compare(lights[backend], lights["numpy"])
        print(f"float16 {name:8s} {backend:7s}: {result}")
        assert np.array_equal(lights[backend], lights["numpy"]) and lights[backend].dtype == np.float16

# %% Exercise 2
# Floating-point addition is not associative: another order rounds differently, by a
# unit in the last place or a few. Nothing is wrong with either order, but a test
# between engines could no longer tell a bug from a different rounding; a fixed order
# makes any difference at all a bug.
scene = fl.builtin_scene("room")
t = scene.transmittance[..., None]
e = scene.dense_emission()
light = np.zeros(e.shape, np.float32)
for _ in range(300):
    padded = np.pad(light, ((1, 1), (1, 1), (0, 0)))
    up, down, left, right = padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]
    light = t * (((up + down) + (left + right)) * np.float32(0.25)) + e
reference = fl.Simulation(scene, kernel=4)
reference.step(300)
result = compare(light, reference.light)
print("(up + down) + (left + right) against the reference:", result)
assert 0 < result.differing and result.worst_ulps <= 16, "a different order: many cells differ, each by a few ULP"

print("answers 07: all hold")
