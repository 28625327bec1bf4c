# %% [markdown]
# # Answers to lesson 03's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np
import scipy.sparse.linalg as spla

import flowlight as fl
from flowlight.io.builtins import room
from flowlight.model.config import FlowConfig
from flowlight.model.steady import flow_matrix
from flowlight.study.measures import convergence_error
from flowlight.apps.teach import QUICK

sizes = (12, 16, 24, 32) if QUICK else (16, 32, 48, 64, 96)

# %% Exercise 1
# The residual is the change of one step, about (1 - rho) times the distance still to
# go; rho creeps towards 1 as N grows (the light has ~N^2 iterations of way to go), so
# the same residual hides a larger and larger error.
at_stop = []
for n in sizes:
    scene = room(n, n, channels=1)
    exact = fl.steady_state(scene, kernel=4)
    sim = fl.Simulation(scene)
    sim.step(1)
    while sim.residual >= 1e-3:
        sim.step(1)
    at_stop.append(convergence_error(sim.light, exact).max)
    print(f"{n:3d} x {n:<3d}: residual < 1e-3 after {sim.iterations:5d} iterations, true error {at_stop[-1]:.1%}")
assert all(a < b for a, b in zip(at_stop, at_stop[1:])), "the larger the room, the more the residual hides"
assert at_stop[-1] > 3 * at_stop[0]

# %% Exercise 2
n = sizes[-1]
scene = room(n, n, channels=1)
matrix, _ = flow_matrix(scene, FlowConfig(dims=2, channels=1, kernel=4))
largest = float(spla.eigs(matrix, k=1, which="LR", return_eigenvectors=False, maxiter=20000)[0].real)
sim = fl.Simulation(scene)
sim.run_to(1e-3)  # late in the run: the slowest error pattern is all that is left
before = sim.residual
sim.step(100)
measured = (sim.residual / before) ** (1 / 100)
print(f"largest eigenvalue {largest:.6f}; the residual shrinks by {measured:.6f} per iteration")
assert abs((1 - measured) - (1 - largest)) < 0.3 * (1 - largest), "late in a run the residual shrinks by rho per step"

print("answers 03: all hold")
