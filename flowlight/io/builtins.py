"""The built-in scenes, each small enough to reach its steady state in about a second.

- ``room``: the talk's 2D demo, two rooms joined by a door, a warm light in one.
- ``maze``: a 2D maze with a light at its entrance: long light paths.
- ``cornell``: a closed 3D box with a red light and a green light set in opposite
  walls, a white one under the ceiling, and a divider.
- ``corridor``: a long 3D corridor with pillars and a light at one end.
- ``rooms-3d``: the talk's two rooms in 3D, joined by a door, a warm lamp under the
  ceiling of the left one.

Axis order is numpy's: 2D ``(y, x)``, 3D ``(z, y, x)``, with y = 0 at the top (the
ceiling in 3D).
"""

from __future__ import annotations

import numpy as np

from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


def room(ny: int = 48, nx: int = 96, channels: int = 3) -> Scene:
    """Two rooms joined by a door; a warm light in the left one. The layout scales with
    the grid (the default 48 x 96 is the built-in; the study uses square rooms)."""
    if ny < 8 or nx < 8:
        raise FlowlightError(f"room: {ny}x{nx} is below 8x8")
    t = np.ones((ny, nx), np.float32)
    t[0, :] = t[-1, :] = t[:, 0] = t[:, -1] = 0.0
    t[:, nx // 2] = 0.0
    door = slice(round(ny * 28 / 48), max(round(ny * 35 / 48), round(ny * 28 / 48) + 1))
    t[door, nx // 2] = 1.0
    e = np.zeros((ny, nx, channels), np.float32)
    size = max(1, round(ny / 24))
    y, x = round(ny * 10 / 48), round(nx * 18 / 96)
    warm = np.array([1.0, 0.85, 0.6], np.float32)[:channels] if channels == 3 else np.ones(1, np.float32)
    e[y : y + size, x : x + size] = warm * np.float32(100.0 * 4 / size**2)  # the same total power at any size
    return Scene(transmittance=t, emission=e, name="room").as_sparse()


def maze(rooms: int = 10, corridor: int = 3, seed: int = 7) -> Scene:
    """A perfect maze of ``rooms`` x ``rooms`` cells, corridors ``corridor`` wide, walls
    one cell thick, grown by a seeded depth-first search; a light at the entrance (grey)."""
    pitch = corridor + 1
    n = rooms * pitch + 1
    t = np.zeros((n, n), np.float32)
    rng = np.random.default_rng(seed)

    def open_room(i, j):
        t[1 + i * pitch : 1 + i * pitch + corridor, 1 + j * pitch : 1 + j * pitch + corridor] = 1.0

    seen = np.zeros((rooms, rooms), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    open_room(0, 0)
    while stack:
        i, j = stack[-1]
        options = [
            (i + di, j + dj)
            for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1))
            if 0 <= i + di < rooms and 0 <= j + dj < rooms and not seen[i + di, j + dj]
        ]
        if not options:
            stack.pop()
            continue
        ni, nj = options[int(rng.integers(len(options)))]
        seen[ni, nj] = True
        open_room(ni, nj)
        # knock down the wall between (i, j) and (ni, nj)
        y0 = 1 + min(i, ni) * pitch
        x0 = 1 + min(j, nj) * pitch
        if ni != i:
            t[y0 + corridor, x0 : x0 + corridor] = 1.0
        else:
            t[y0 : y0 + corridor, x0 + corridor] = 1.0
        stack.append((ni, nj))
    e = np.zeros((n, n, 1), np.float32)
    e[1 : 1 + corridor, 1 : 1 + corridor] = 100.0
    return Scene(transmittance=t, emission=e, name="maze").as_sparse()


CORNELL_RED = (0.75, 0.08, 0.06)
CORNELL_GREEN = (0.1, 0.65, 0.08)
CORNELL_WHITE = (0.73, 0.73, 0.73)


def cornell(n: int = 24, lamps: bool = True) -> Scene:
    """A closed box, walls one cell thick: the left wall (x = 0) red, the right wall
    green, the rest white (albedo, for bounce); a red lamp set in the left wall, a green
    one in the right wall and a white light under the ceiling (y = 1), unless ``lamps``
    is False (then light it with direct lights, :mod:`flowlight.light.direct`); a white
    divider standing on the floor (RGB)."""
    if n < 12:
        raise FlowlightError(f"cornell: size {n} is below 12")
    t = np.zeros((n, n, n), np.float32)
    t[1:-1, 1:-1, 1:-1] = 1.0
    e = np.zeros((n, n, n, 3), np.float32)
    q = n // 4
    mid = slice(n // 2 - q // 2, n // 2 + q // 2)
    if lamps:
        e[mid, mid, 0] = (60.0, 4.0, 4.0)  # red lamp in the left wall
        e[mid, mid, n - 1] = (4.0, 60.0, 4.0)  # green lamp in the right wall
        e[mid, 1, mid] = (40.0, 40.0, 40.0)  # white light under the ceiling
    # the divider: a slab across z, standing on the floor, half the height
    t[n // 3 : n - n // 3, n // 2 : n - 1, n // 2 + q] = 0.0
    albedo = np.zeros((n, n, n, 3), np.float32)
    albedo[t == 0] = CORNELL_WHITE
    albedo[:, :, 0] = CORNELL_RED
    albedo[:, :, n - 1] = CORNELL_GREEN
    return Scene(transmittance=t, emission=e, albedo=albedo, name="cornell").as_sparse()


def corridor(length: int = 64, width: int = 12, height: int = 10) -> Scene:
    """A corridor along x, closed at both ends, with pillars and a side window of
    half-transmitting glass; a light at the x = 1 end (grey)."""
    nz, ny, nx = width, height, length
    t = np.zeros((nz, ny, nx), np.float32)
    t[1:-1, 1:-1, 1:-1] = 1.0
    for x in range(12, nx - 4, 12):  # pillars
        t[nz // 2 - 1 : nz // 2 + 1, 1:-1, x : x + 2] = 0.0
    t[0, 2 : ny - 2, nx // 2 : nx // 2 + 8] = 0.5  # a glass window in one side wall
    e = np.zeros((nz, ny, nx, 1), np.float32)
    e[nz // 2 - 2 : nz // 2 + 2, ny // 2 - 2 : ny // 2 + 2, 1] = 100.0
    return Scene(transmittance=t, emission=e, name="corridor").as_sparse()


def rooms_3d(nz: int = 24, ny: int = 20, nx: int = 40) -> Scene:
    """The talk's two rooms in 3D: a box, walls one cell thick, split across x by a wall
    with a door standing on the floor; a warm lamp of 2 x 2 cells hangs under the
    ceiling of the left room; white walls (albedo, for bounce; RGB)."""
    if nz < 12 or ny < 10 or nx < 16:
        raise FlowlightError(f"rooms-3d: {nz}x{ny}x{nx} is below 12x10x16")
    t = np.zeros((nz, ny, nx), np.float32)
    t[1:-1, 1:-1, 1:-1] = 1.0
    wall = nx // 2
    t[:, :, wall] = 0.0
    door_z = slice(nz // 2 - max(1, nz // 8), nz // 2 + max(1, nz // 8))
    t[door_z, ny // 3 : ny - 1, wall] = 1.0  # the door, from the floor to a third below the ceiling
    e = np.zeros((nz, ny, nx, 3), np.float32)
    lamp_z, lamp_x = nz // 2 - 1, wall // 3
    e[lamp_z : lamp_z + 2, 1, lamp_x : lamp_x + 2] = (60.0, 51.0, 36.0)  # warm, as the 2D room's
    albedo = np.zeros((nz, ny, nx, 3), np.float32)
    albedo[t == 0] = CORNELL_WHITE
    return Scene(transmittance=t, emission=e, albedo=albedo, name="rooms-3d").as_sparse()


BUILTINS = {
    "room": (room, "2D: two rooms joined by a door, a warm light in one (the talk's demo)"),
    "maze": (maze, "2D: a maze with a light at its entrance (long light paths)"),
    "cornell": (cornell, "3D: a closed box, red and green lights in opposite walls, a white light, a divider"),
    "corridor": (corridor, "3D: a long corridor with pillars, a glass window and a light at one end"),
    "cornell-bounce": (lambda: cornell(lamps=False).replace(name="cornell-bounce"),
                       "3D: the Cornell box without lamps, red and green walls, for direct lights and bounce"),
    "rooms-3d": (rooms_3d, "3D: the talk's two rooms in 3D, joined by a door, a warm lamp in the left one"),
}


def builtin_scene(name: str) -> Scene:
    """The built-in scene called ``name``."""
    if name not in BUILTINS:
        raise FlowlightError(f"scene: no built-in scene {name!r} (choose from {', '.join(BUILTINS)})")
    return BUILTINS[name][0]()
