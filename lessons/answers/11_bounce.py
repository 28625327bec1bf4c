# %% [markdown]
# # Answers to lesson 11's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.io.builtins import cornell
from flowlight.light.direct import PointLight
from flowlight.light.frame import LitSimulation
from flowlight.apps.teach import QUICK

n = 16 if QUICK else 24
frames = 10 if QUICK else 20
scene = cornell(n, lamps=False)


def bleeding(scene, position):
    """Mean RGB of the bounce in front of the red wall and of the green one (as in the lesson)."""
    lit = LitSimulation(fl.Simulation(scene), [PointLight(position=position, intensity=3000.0 * (n / 24) ** 2)])
    for _ in range(frames):
        lit.frame(50)
    light = lit.sim.light
    middle = slice(n // 3, -n // 3)
    return light[middle, middle, 1:3].reshape(-1, 3).mean(axis=0), light[middle, middle, -3:-1].reshape(-1, 3).mean(axis=0)


under_ceiling = (n / 2, 3.0, n / 2)
near_red, near_green = bleeding(scene, under_ceiling)

# %% Exercise 1
# A white wall reflects all colours alike: the light in front of it turns as white as
# the rest of the box; the green wall's bleeding is untouched.
albedo = scene.albedo.copy()
red_wall = albedo[..., 0] > 1.5 * albedo[..., 1]
white = albedo[n - 1, n // 2, n // 2]  # a cell of the white floor
albedo[red_wall] = white
painted = scene.replace(albedo=albedo)
painted_red, painted_green = bleeding(painted, under_ceiling)
print("red wall painted white: in front of it", painted_red.round(3), "(before", near_red.round(3), ")")
print("                        in front of the green wall", painted_green.round(3), "(before", near_green.round(3), ")")
assert red_wall.any() and painted_red[0] < 1.1 * painted_red[1], "no more red"
assert painted_green[1] > 1.5 * painted_green[0], "the green wall still bleeds green"

# %% Exercise 2
# Everything between the light and the volume is linear: the direct light on each face,
# the bounce (albedo times what a face receives), and the flow. Twice the intensity is
# twice the light, and exactly so: doubling is exact in floating point, at every step.
lights = {}
for factor in (1.0, 2.0):
    lit = LitSimulation(fl.Simulation(scene), [PointLight(position=under_ceiling, intensity=factor * 3000.0 * (n / 24) ** 2)])
    for _ in range(5):
        lit.frame(50)
    lights[factor] = (lit.sim.light, lit.total_light())
print("twice the intensity: the bounce exactly twice?", np.array_equal(lights[2.0][0], 2 * lights[1.0][0]),
      "; direct + bounce exactly twice?", np.array_equal(lights[2.0][1], 2 * lights[1.0][1]))
assert np.array_equal(lights[2.0][0], 2 * lights[1.0][0]) and np.array_equal(lights[2.0][1], 2 * lights[1.0][1])

print("answers 11: all hold")
