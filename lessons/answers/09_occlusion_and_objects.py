# %% [markdown]
# # Answers to lesson 09's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK

n = 24 if QUICK else 48


def corridor(walls=(), fog=None):
    """The lesson's corridor with walls [(column, T), ...] and optional fog T over the right half."""
    t = np.ones((n // 2, n), np.float32)
    if fog is not None:
        t[:, n // 2 :] = fog
    for column, transmittance in walls:
        t[:, column] = transmittance
    e = np.zeros((n // 2, n, 1), np.float32)
    e[n // 4, 3] = 10.0
    return fl.Scene(transmittance=t, emission=e)


# %% Exercise 1
# One T = 0.25 wall lets more through. Light is not a beam that crosses each wall once:
# between two walls it is averaged with the dark cells behind and the bright ones in
# front, and every pass (both ways) loses half.
one = float(fl.steady_state(corridor([(n // 2, 0.25)]), kernel=4)[:, n // 2 + 3 :].mean())
two = float(fl.steady_state(corridor([(n // 2, 0.5), (n // 2 + 1, 0.5)]), kernel=4)[:, n // 2 + 3 :].mean())
print(f"mean light behind: one wall of T = 0.25 {one:.2e}, two walls of T = 0.5 {two:.2e}")
assert one > 1.3 * two

# %% Exercise 2
# Every fog cell keeps 0.9 of what it receives, and each cell's light is spread over
# its neighbours, so the ratio falls by the same factor per cell (well below 0.9):
# exponentially, as in Beer-Lambert's law, at least until the far wall.
row = n // 4
clear = fl.steady_state(corridor(), kernel=4)[row, n // 2 :, 0]
foggy = fl.steady_state(corridor(fog=0.9), kernel=4)[row, n // 2 :, 0]
ratio = foggy / clear
per_cell = np.exp(np.diff(np.log(ratio[:6])))
print("fog / clear along the row:", ratio[:6].round(3), "; per cell:", per_cell.round(3))
assert (np.diff(ratio) < 0).all() and per_cell.max() - per_cell.min() < 0.05 * per_cell.mean(), "a constant factor per cell"

print("answers 09: all hold")
