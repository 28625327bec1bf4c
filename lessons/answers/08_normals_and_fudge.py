# %% [markdown]
# # Answers to lesson 08's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.light.sampling import sample
from flowlight.apps.teach import QUICK

n = 24 if QUICK else 48
t = np.ones((n, n), np.float32)
t[0, :] = t[-1, :] = t[:, 0] = t[:, -1] = 0
p0, p1 = n // 2 - 3, n // 2 + 3
t[p0:p1, p0:p1] = 0
e = np.zeros((n, n, 1), np.float32)
e[n // 2, n // 6] = 100.0
light = fl.steady_state(fl.Scene(transmittance=t, emission=e), kernel=4)
mid = (p0 + p1) / 2
point, normal = np.array([[p0 - 0.01, mid]]), np.array([[-1.0, 0.0]])

# %% Exercise 1
# Light = Ss + F (Sn - Ss) is a straight line in F: equal steps of F add equal light.
# At F = 1 it is Sn itself, the light one cell in front of the face.
fudges = np.arange(5.0)
face = np.array([sample(light, point, normal, fudge=f)[0, 0] for f in fudges])
print("left face for F = 0..4:", face.round(3))
assert np.allclose(np.diff(face, 2), 0, atol=1e-9 * face.max()), "linear in F"
one_in_front = sample(light, point + normal, normal, fudge=0.0)[0, 0]
print(f"F = 1: {face[1]:.4f}; the light one cell in front: {one_in_front:.4f}")
assert np.isclose(face[1], one_in_front)

# %% Exercise 2
# Closer to the left light, the light grows towards the left: Sn - Ss > 0 for a
# surface facing left, so it is the brighter one.
t2 = np.ones((9, 31), np.float32)
e2 = np.zeros((9, 31, 1), np.float32)
e2[4, 5] = e2[4, 25] = 10.0
between = fl.steady_state(fl.Scene(transmittance=t2, emission=e2), kernel=4)
at = np.array([[10.5, 4.5]])
facing_left = sample(between, at, np.array([[-1.0, 0.0]]), fudge=2.0)[0, 0]
facing_right = sample(between, at, np.array([[1.0, 0.0]]), fudge=2.0)[0, 0]
print(f"at x = 10.5: facing left {facing_left:.4f}, facing right {facing_right:.4f}")
assert facing_left > facing_right

print("answers 08: all hold")
