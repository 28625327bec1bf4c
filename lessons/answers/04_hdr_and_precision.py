# %% [markdown]
# # Answers to lesson 04's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.io.builtins import room
from flowlight.study.measures import convergence_error
from flowlight.apps.teach import QUICK

n = 24 if QUICK else 48
scene = room(n, 2 * n, channels=1)
exact = fl.steady_state(scene, kernel=4)
far = (slice(1, -1), slice(n + 1, -1))

# %% Exercise 1
# Rounding stops the flow where updates fall below half a step; the clamp caps the
# light at 1 next to the lamp, so everything downstream starts about 1000 times too
# dark. More bits let a little light through the door (12 bits and up), but never the
# HDR far room: the clamp loses it.
far_light = {}
for bits in (8, 10, 12, 16):
    steps = 2**bits - 1
    sim = fl.Simulation(scene)
    for _ in range(4 * n * n if not QUICK else 2 * n * n):
        sim.step(1)
        sim.set_light((np.round(np.clip(sim.light, 0, 1) * steps) / steps).astype(np.float32))
    far_light[bits] = float(sim.light[far].max())
    print(f"{bits:2d} bits: brightest far-room cell {far_light[bits]:.2e} (HDR: {exact[far].max():.2f})")
assert far_light[8] == far_light[10] == 0.0 < far_light[12] <= far_light[16], "from 12 bits on some light gets through"
assert far_light[16] < 0.01 * exact[far].max(), "but clamped to 1, the far room stays dark"

# %% Exercise 2
# float16 keeps 11 significant bits at any scale (until values become subnormal, below
# 6e-5): the stall comes at about the same *relative* error.
stalled = {}
for scale in (1.0, 1e-2, 1e-3):
    dimmer = scene.replace(emission=scene.dense_emission() * np.float32(scale))
    sim = fl.Simulation(dimmer, precision="float16")
    result = sim.run_to(1e-5, max_iterations=50 * n * n)
    stalled[scale] = convergence_error(sim.light, exact * scale).max
    print(f"emission x {scale:g}: {result.stopped_by} after {result.iterations} iterations, true error {stalled[scale]:.2e}")
assert max(stalled.values()) < 1.5 * min(stalled.values()), "the same relative error at every scale"

print("answers 04: all hold")
