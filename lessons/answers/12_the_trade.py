# %% [markdown]
# # Answers to lesson 12's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import flowlight as fl
from flowlight.io.builtins import room
from flowlight.solve.multigrid import multigrid_run_to
from flowlight.apps.teach import QUICK

small, large = (32, 64) if QUICK else (64, 128)

# %% Exercise 1
# Plain iteration: about 4x the iterations (they grow as N^2, lesson 03). Multigrid:
# about the same number of cycles, whatever the size: the coarse grids carry the
# smooth error across the room at once.
plain, cycles = {}, {}
for n in (small, large):
    scene = room(n, n, channels=1)
    with fl.Simulation(scene, backend="opencl") as sim:
        plain[n] = sim.run_to(1e-3).iterations
    with fl.Simulation(scene, backend="opencl") as sim:
        cycles[n] = multigrid_run_to(sim, 1e-3).cycles
    print(f"{n:4d}^2: plain {plain[n]:6d} iterations, multigrid {cycles[n]} cycles")
assert 3 < plain[large] / plain[small] < 5, "about four times the iterations"
assert cycles[large] <= cycles[small] + 1, "about the same number of cycles"

# %% Exercise 2
# The centre weight moves the largest eigenvalue from lambda to 0.5 + 0.5 lambda: the
# distance to 1, which sets the speed (the error shrinks by rho per iteration), halves,
# so about twice the iterations.
scene = room(small, small, channels=1)
needed = {}
for sw in (0.0, 0.5):
    with fl.Simulation(scene, backend="opencl", self_weight=sw) as sim:
        needed[sw] = sim.run_to(1e-3).iterations
print(f"iterations to 1e-3: self_weight 0 {needed[0.0]}, self_weight 0.5 {needed[0.5]} ({needed[0.5] / needed[0.0]:.2f}x)")
assert 1.5 < needed[0.5] / needed[0.0] < 2.5

print("answers 12: all hold")
