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
# # 01 · Irradiance samples and volumes
#
# *About 20 minutes.* An **irradiance sample** stores the light arriving at one point
# in space, "the light that flows through this point", often as a function of
# direction: we can ask how much light comes from *that* direction. Games store such
# samples in different shapes, each a different trade:
#
# - **Quake 3**: an ambient colour, plus one directional colour and its direction;
# - **Half-Life 2**: the "ambient cube", six colours, one per axis direction;
# - **Little Big Planet**: a single diffuse colour per sample, in volumes aligned with the view.
#
# A set of samples on a grid is an **irradiance volume**: any point is looked up by
# interpolating the samples around it. Slow to compute, trivial to access: that is
# what the rest of the course speeds up.

# %%
import altair as alt
import numpy as np

import flowlight as fl
from flowlight.io.images import auto_exposure, preview
from flowlight.light.fixedfunction import sphere_normals
from flowlight.apps.teach import QUICK, chart, panels, show, slider

# %% [markdown]
# ## One sample, three representations
#
# Take the light arriving at a point from every direction: a bright warm window, a dim
# blue sky above (+z) and a faint floor bounce. We describe it as a function of the
# direction n the light comes from, and try three rooms: the window along the +x axis,
# the window between the axes, and two windows on different sides.

# %%
normals = sphere_normals(3, 400)


def room_light(window, second_window=None, sky=1.0):
    """The light arriving from direction n (unit vectors, shape (m, 3)), RGB, in a room
    with a warm window towards ``window``, an optional cool one, and the sky and floor."""
    window = np.asarray(window, float) / np.linalg.norm(window)

    def incoming(n):
        n = np.atleast_2d(n)
        light = np.maximum(0, n @ window)[:, None] ** 8 * np.array([6.0, 4.5, 2.5])
        light = light + sky * np.maximum(0, n[:, 2:3]) * np.array([0.2, 0.3, 0.6])
        light = light + sky * np.maximum(0, -n[:, 2:3]) * np.array([0.08, 0.06, 0.04])
        if second_window is not None:
            cool = np.asarray(second_window, float) / np.linalg.norm(second_window)
            light = light + np.maximum(0, n @ cool)[:, None] ** 8 * np.array([2.0, 3.0, 6.0])
        return light

    return incoming


rooms = {
    "window on an axis": room_light([1.0, 0.0, 0.2]),
    "window between the axes": room_light([1.0, 1.0, 1.0]),
    "two windows": room_light([1.0, 0.0, 0.2], second_window=[0.0, -1.0, 0.0], sky=0.0),
}

# %% [markdown]
# What a diffuse surface with normal n receives is the cosine-weighted sum of the
# incoming light over the hemisphere around n. We compute it by brute force, fit each
# representation to it, and compare.

# %%
def irradiance(normal_list, arriving):
    """Cosine-weighted light over the hemisphere of each normal; ``arriving`` is the
    incoming light sampled at ``normals`` (evenly spread directions)."""
    lambert = np.maximum(0, normal_list @ normals.T)  # (k, m)
    return lambert @ arriving * (4 * np.pi / len(normals)) / np.pi


# The ambient cube's six axes, and how a normal blends them (squared components)
axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def cube_weights(n):
    return np.maximum(0, n @ axes.T) ** 2


NAMES = ("one colour (LBP)", "ambient + directional (Q3)", "ambient cube (HL2)")


def representations(incoming_light):
    """The exact irradiance and each representation fitted to it, as functions of the normal."""
    arriving = incoming_light(normals)
    exact = irradiance(normals, arriving)
    brightest = normals[np.argmax(arriving.sum(axis=1))]

    def quake_basis(n):
        return np.stack([np.ones(len(n)), np.maximum(0, n @ brightest)], axis=1)

    coef, *_ = np.linalg.lstsq(quake_basis(normals), exact, rcond=None)  # Quake 3: ambient + one directional
    cube = irradiance(axes, arriving)  # Half-Life 2: the irradiance along the six axes
    single = exact.mean(axis=0)  # one colour
    return {
        "exact": lambda n: irradiance(n, arriving),
        NAMES[0]: lambda n: np.broadcast_to(single, (len(n), 3)),
        NAMES[1]: lambda n: quake_basis(n) @ coef,
        NAMES[2]: lambda n: cube_weights(n) @ cube,
    }


def worst_errors(incoming_light):
    """Worst error of each representation against the exact irradiance, over all normals."""
    fitted = representations(incoming_light)
    exact = fitted["exact"](normals)
    return {name: float(np.abs(fitted[name](normals) - exact).max() / exact.max()) for name in NAMES}


errors = {room: worst_errors(light) for room, light in rooms.items()}
for name in NAMES:
    print(f"{name:28s} worst error: " + "   ".join(f"{room} {errors[room][name]:6.1%}" for room in rooms))

# %%
chart("01_errors", alt.Chart(alt.Data(values=[{"room": room, "representation": name, "worst error": errors[room][name]}
                                             for room in rooms for name in NAMES]))
      .mark_bar().encode(x=alt.X("representation:N", title=None, sort=list(NAMES), axis=alt.Axis(labels=False, ticks=False)),
                         y=alt.Y("worst error:Q", axis=alt.Axis(format="%")), color=alt.Color("representation:N", sort=list(NAMES)),
                         column=alt.Column("room:N", sort=list(rooms), title=None))
      .properties(width=150, height=200, title="Worst error over all normals"))

# %% [markdown]
# ## What each one sees
#
# The same comparison as pictures: the irradiance for every normal, unrolled like a
# map of the world (up is the normal pointing up, +z; across, the normal turns once
# round the vertical). A representation that fits looks like the exact map.

# %%
def world_map(height):
    """Unit normals on a latitude-longitude grid, (height, 2 * height, 3)."""
    theta = (np.arange(height) + 0.5) * np.pi / height  # from +z down to -z
    phi = (np.arange(2 * height) + 0.5) * 2 * np.pi / (2 * height)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


grid_normals = world_map(24 if QUICK else 48)
maps = {}
for room in ("window between the axes", "two windows"):
    fitted = representations(rooms[room])
    exact = fitted["exact"](grid_normals.reshape(-1, 3))
    exposure = auto_exposure(exact)
    for name in ("exact",) + NAMES:
        values = fitted[name](grid_normals.reshape(-1, 3)).reshape(grid_normals.shape)
        maps[f"{room.removeprefix('window ')}: {name.split(' (')[0]}"] = preview(values, exposure=exposure, scale=1, annotate=False)
panels("01_maps", maps, columns=4, width=180)

# %% [markdown]
# With the window between the axes, Quake 3's directional light points at it and the
# ambient cube smears it over three axes. With two windows, one direction cannot hold
# both; six can.
#
# ## Turn the window
#
# Turn the window from +x (0 degrees) towards +y (90 degrees). Left to right: the exact
# map, Quake 3's and the ambient cube's.

# %%
def turned(angle=45):
    a = np.radians(angle)
    fitted = representations(room_light([np.cos(a), np.sin(a), 0.2]))
    flat = grid_normals.reshape(-1, 3)
    exposure = auto_exposure(fitted["exact"](flat))
    strip = [preview(fitted[name](flat).reshape(grid_normals.shape), exposure=exposure, scale=3, annotate=False) for name in ("exact",) + NAMES[1:]]
    gap = np.full((strip[0].shape[0], 6, 3), 255, np.uint8)
    return np.concatenate([strip[0], gap, strip[1], gap, strip[2]], axis=1)


slider("01_turn_the_window", turned, frames=7, angle=(0, 90, 15))

# %% [markdown]
# The ambient cube is exact along its six axes by construction (its colours *are* the
# irradiance there) and blends in between:

# %%
fitted = representations(rooms["window on an axis"])
assert np.allclose(fitted[NAMES[2]](axes), fitted["exact"](axes))

# %% [markdown]
# ## From samples to a volume
#
# Now a 2D grid of samples holding one colour each (flowlight's representation: "how
# light is this cell", no direction). A cell's value stands at its centre; between
# centres we interpolate bilinearly (`flowlight.sample`), beyond the outermost centres
# the sample clamps to the edge.

# %%
n = 8 if QUICK else 16
ys, xs = np.indices((n, n)) + 0.5
volume = (np.exp(-((xs - n * 0.3) ** 2 + (ys - n * 0.6) ** 2) / (0.1 * n * n)) * 10)[..., None]
fine = 8
px = (np.indices((n * fine, n * fine))[::-1].transpose(1, 2, 0) + 0.5) / fine  # (x, y) points
nearest = volume[np.minimum((px[..., 1]).astype(int), n - 1), np.minimum(px[..., 0].astype(int), n - 1)]
smooth = fl.sample(volume, px.reshape(-1, 2)).reshape(n * fine, n * fine, 1)
show("01_nearest", nearest, exposure=-2)
show("01_bilinear", smooth, exposure=-2)


def largest_step(image):
    """The largest change between neighbouring pixels."""
    return float(max(np.abs(np.diff(image, axis=0)).max(), np.abs(np.diff(image, axis=1)).max()))


print(f"largest step between neighbouring pixels: nearest {largest_step(nearest):.2f}, bilinear {largest_step(smooth):.2f}")

# %% [markdown]
# Nearest lookup shows the cells (the value jumps at every cell edge); bilinear
# interpolation hides them. At a cell centre both give the stored sample exactly:

# %%
centre = np.array([[3.5, 2.5]])  # the centre of cell [2, 3]: x is the last axis
assert np.isclose(fl.sample(volume, centre)[0, 0], volume[2, 3, 0])
between = fl.sample(volume, np.array([[4.0, 2.5]]))[0, 0]
assert np.isclose(between, (volume[2, 3, 0] + volume[2, 4, 0]) / 2)
outside = fl.sample(volume, np.array([[0.1, 0.2], [-3.0, 2.5]]))[:, 0]  # beyond the outermost centres
assert np.allclose(outside, [volume[0, 0, 0], volume[2, 0, 0]])

# %% [markdown]
# ## What this lesson claimed, checked
#
# - in every room, one colour has more than twice the error of the better directional
#   representation;
# - "different goals, different solutions": with the window along an axis, Quake 3 and
#   the ambient cube tie; with the window between the axes, Quake 3's single directional
#   light wins; with light from two sides, the ambient cube wins;
# - the ambient cube is exact along its axes;
# - nearest lookup jumps at the cell edges, bilinear interpolation does not; it returns
#   the sample at a centre, blends between centres and clamps beyond the outermost ones.

# %%
for room in rooms:
    assert errors[room]["one colour (LBP)"] > 2 * min(errors[room]["ambient + directional (Q3)"], errors[room]["ambient cube (HL2)"]), room
axis, diagonal, two = (errors[room] for room in rooms)
assert abs(axis["ambient + directional (Q3)"] - axis["ambient cube (HL2)"]) < 0.02, "a window on an axis: a tie"
assert diagonal["ambient + directional (Q3)"] < 0.75 * diagonal["ambient cube (HL2)"], "a window between the axes suits Quake 3"
assert two["ambient cube (HL2)"] < 0.75 * two["ambient + directional (Q3)"], "two windows suit the ambient cube"
assert largest_step(smooth) < 0.25 * largest_step(nearest)
print("lesson 01: all claims hold")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** The ambient cube's error depends on where the light comes from. Take a
# room with only the window (`sky=0`) and turn the window from +x towards +y in steps of
# 5 degrees, in the horizontal plane. At which angle is the cube's worst error largest?
# Does Quake 3's error change much on the way?
#
# **Exercise 2.** Write bilinear interpolation yourself: for a point (x, y), find the
# four cell centres around it and weight them by the fractional position. Check your
# function against `fl.sample` at 100 random points inside the grid.

# %%
# your answers here
