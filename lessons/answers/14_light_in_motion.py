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
# # Answers to lesson 14's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK
from flowlight.light.dynamic import DynamicSimulation
from flowlight.study.motion import SteadyStates, lag_error, moving_light_cornell

n = 12 if QUICK else 16
frames = 8 if QUICK else 16
steady = SteadyStates()


def lag_in_motion(v, iterations):
    """The mean lag over the second half of the frames, the light moving v cells a frame."""
    motion = moving_light_cornell(n, frames, v)
    sim = fl.Simulation(motion.scene)
    lags = []
    with DynamicSimulation(sim, lights=motion.frames[0][0]) as dyn:
        dyn.frame(1)
        sim.run_to(1e-6)  # settled at the first frame's light, as in the lesson
        for lights, _ in motion.frames:
            dyn.frame(iterations, lights=lights)
            worst, _, top, _, *_ = lag_error(dyn, steady)
            lags.append(worst / top)
    sim.release()
    return float(np.mean(lags[frames // 2 :]))


# %% Exercise 1
# Half the speed moves the steady state half as far each frame, and the volume closes
# the same share 1 - rho^k of the gap a frame: about half the lag. And since doubling
# the iterations a frame about halves the lag in motion, the light at one cell a frame
# needs twice the iterations a frame (8) to lag no more than the half-speed one at 4.
half, one = lag_in_motion(0.5, 4), lag_in_motion(1.0, 4)
print(f"4 iterations a frame: lag {half:.4f} at half a cell a frame, {one:.4f} at one ({half / one:.2f}x)")
assert 0.35 < half / one < 0.7, "half the speed, about half the lag"
needed = next(k for k in (4, 8, 16, 32) if lag_in_motion(1.0, k) <= half)
print(f"at one cell a frame, {needed} iterations a frame lag no more than half a cell a frame at 4")
assert needed == 8, "twice the speed, twice the iterations a frame"

# %% Exercise 2
# Each frame of the summed lpv is J + PJ + ... + P^N J; what it leaves out is the tail
# P^(N+1) J + ..., which falls with N as the volume's slowest contraction does per step
# (not the 0.4 to 0.75 of one step in open space: the box's walls send light back, so
# its slowest mode lasts longer). Still light, each N measured on its own frame:
motion = moving_light_cornell(n, 1, 1.0)
light = motion.frames[0][0]
truncation = {}
for steps in (8, 16, 32):
    sim = fl.Simulation(motion.scene, model="lpv")
    with DynamicSimulation(sim, lights=light, scheme="accumulate") as dyn:
        dyn.frame(steps, lights=light)
        worst, _, top, _, *_ = lag_error(dyn, steady)
        truncation[steps] = worst / top
    sim.release()
print("summed lpv, still light: what N steps leave out:", {k: round(v, 4) for k, v in truncation.items()})
assert truncation[8] > truncation[16] > truncation[32], "more steps, less left out"
assert truncation[32] < 0.5 * truncation[8], "four times the steps leave out less than half"
print("answers 14: all hold")
