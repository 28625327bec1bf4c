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
# # Answers to lesson 13's exercises (for the teacher)
#
# Runs as a script and opens as a notebook; each answer ends by checking itself.

# %%
import numpy as np

import flowlight as fl
from flowlight.apps.teach import QUICK
from flowlight.light.physical import fluence
from flowlight.model.lpv import LpvConfig, constants, lpv_steady_state
from flowlight.study.measures import model_error, model_mask
from flowlight.study.scenes import open_field, shadow_scene

n = 24 if QUICK else 48


def lpv_light(scene):
    v = lpv_steady_state(scene, LpvConfig(scene.dims, scene.channels))
    return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)


# %% Exercise 1
# Both models put light into the shadow wherever the lamp is; physical light puts none.
# Closer to the wall, the shadow is larger (it subtends more) and each model's share of
# the light there is measured against the mean of the light it should match.
in_shadow = {}
for where in ("n // 6", "n // 3"):
    scene = shadow_scene(n, 2)
    e = np.zeros_like(scene.dense_emission())
    e[n // 2, n // 6 if where == "n // 6" else n // 3] = 1.0
    scene = scene.replace(emission=e)
    physical = fluence(scene, source_samples=4)
    mask = model_mask(scene)
    shadow = mask & (physical[..., 0] <= 1e-12 * physical.max())
    for name, light in (("flow", fl.steady_state(scene, kernel=4)), ("lpv", lpv_light(scene))):
        _, s = model_error(light, physical, mask)
        in_shadow[name, where] = float((s * light[shadow]).mean() / physical[mask].mean())
        print(f"lamp at {where}: {name} puts {in_shadow[name, where]:.3f} of the mean light into the shadow")
assert all(v > 0 for v in in_shadow.values()), "both models bend light into the shadow at both distances"

# %% Exercise 2
# The flow's facing/away contrast grows with F (the facing side adds F times the rise of
# the light along the normal, the away side subtracts it). Bisecting for the F that
# matches the lpv at 4 cells gives about 0.55 on the 41-cell field; that F then matches
# at 2 and 8 cells to within about 1% there, but not on the small quick-setting field,
# where the boundary is near: whether one F serves every distance depends on the room.
field_n = 21 if QUICK else 41
scene = open_field(field_n, 2)
c = field_n // 2 + 0.5
normals = np.array([[-1.0, 0.0], [1.0, 0.0]])


def contrast(sim, d, **fudge):
    p = np.array([[c + d, c], [c + d, c]])
    facing, away = fl.sample_simulation(sim, p, normals, **fudge)[:, 0]
    return facing / away


with fl.Simulation(scene) as flow, fl.Simulation(scene, model="lpv") as lpv:
    flow.run_to(1e-5)
    lpv.run_to(1e-5)
    target = {d: contrast(lpv, d) for d in (2, 4, 8)}
    by_f = {f: contrast(flow, 4, fudge=f) for f in (0.5, 1.0, 2.0)}
    print("flow at 4 cells, by F:", {f: round(v, 3) for f, v in by_f.items()}, " lpv:", round(target[4], 3))
    assert by_f[0.5] < by_f[1.0] < by_f[2.0], "the flow's contrast grows with F"
    low, high = 0.0, 4.0  # bisect for the F that matches the lpv at 4 cells
    for _ in range(40):
        mid = (low + high) / 2
        low, high = (mid, high) if contrast(flow, 4, fudge=mid) < target[4] else (low, mid)
    matched = (low + high) / 2
    others = {d: contrast(flow, d, fudge=matched) / target[d] for d in (2, 8)}
    print(f"F = {matched:.3f} matches at 4 cells; at 2 and 8 cells the flow / lpv contrast is then {others}")
    assert abs(contrast(flow, 4, fudge=matched) / target[4] - 1) < 1e-3
print("answers 13: all hold")
