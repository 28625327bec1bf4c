# %% [markdown]
# # Answers to lesson 02's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
from collections import deque

import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK

scene = fl.builtin_scene("room") if not QUICK else fl.io.builtins.room(16, 32)
t = scene.transmittance
e = scene.dense_emission()
middle = t.shape[1] // 2  # the wall between the rooms; the door is its open cells

# %% Exercise 1
# The only way into the right room is the door: closed, the right room gets nothing,
# exactly (every cell there averages cells that are already zero).
closed = t.copy()
closed[:, middle] = 0.0
sim = fl.Simulation(scene.replace(transmittance=closed), kernel=4)
sim.step(2000 if not QUICK else 400)
right_room = sim.light[:, middle + 1 :]
print("door closed: brightest cell in the right room", float(right_room.max()))
assert right_room.max() == 0.0

# %% Exercise 2
# Breadth-first search through open cells from the emitters: the number of steps to
# each cell. A cell d steps away lights up at iteration d + 1 (the emitters themselves
# at iteration 1).
distance = np.full(t.shape, -1)
queue = deque()
for y, x in np.argwhere(e.any(axis=-1)):
    distance[y, x] = 0
    queue.append((y, x))
while queue:
    y, x = queue.popleft()
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        ny, nx = y + dy, x + dx
        if 0 <= ny < t.shape[0] and 0 <= nx < t.shape[1] and t[ny, nx] > 0 and distance[ny, nx] < 0:
            distance[ny, nx] = distance[y, x] + 1
            queue.append((ny, nx))
reachable = distance[:, middle + 1 :]
predicted = int(reachable[reachable >= 0].min()) + 1
sim = fl.Simulation(scene, kernel=4)
while not sim.light[:, middle + 1 :].any():
    sim.step(1)
print(f"predicted: iteration {predicted}; the right room lit up at iteration {sim.iterations}")
assert sim.iterations == predicted

print("answers 02: all hold")
