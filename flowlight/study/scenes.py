"""What the study measures on: the problem sizes of one run (:class:`Profile`, the full
report's and ``--quick``'s) and the synthetic scenes the sections share (an open field
with one light, a free-standing wall that casts a shadow, a wall with diagonal gaps).

The rooms come from :func:`flowlight.io.builtins.room`, the Cornell box from
:func:`flowlight.io.builtins.cornell`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowlight.model.scene import Scene


@dataclass(frozen=True)
class Profile:
    """Problem sizes of one study run (grid edges in cells)."""

    sizes: tuple[int, ...]  # square rooms for iterations-against-size and resolution
    curve: int  # the room of the convergence curves, precision and Pareto sections
    methods: tuple[int, ...]  # rooms for plain against multigrid against direct
    open2d: int  # open field for fall-off and anisotropy (odd)
    open3d: int
    shadow2d: int
    shadow3d: int
    timing: int  # grid for the per-iteration timings
    targets: tuple[float, ...] = (1e-2, 1e-3, 1e-4)  # true errors the iterations section aims at
    cornell: int = 16  # the Cornell box of the colour-bleeding section
    bounce_face_samples: int = 3  # per face edge, the two-models section's one-bounce reference
    motion_frames: int = 24  # frames of each scripted motion (the motion section)
    motion_physical: int = 2  # frames of each 3D motion measured against the physical reference (seconds each)
    motion_large: int = 64  # the Cornell box of the motion section's frame timings at a large grid (the 60 fps answer)
    batch: int = 2_000_000  # cell updates in one timed batch of the per-iteration timings
    repeats: int = 3  # timed batches (the best is kept)
    cascade_rooms: int = 64  # the cascades section's 2D two rooms (edge; measured against the physical reference too)
    cascade_large: int = 128  # its larger two rooms (edge; 0: none)
    cascade_corridor: int = 64  # its 3D corridor's length (0: none)
    lpv_geometry_full: bool = True  # the geometry volume's section at its documented sizes (False: small grids, 2D only)
    cascade_cells: int = 32  # cells per axis of each level in 2D
    cascade_cells_3d: int = 16  # and in 3D
    cascade_iterations: int = 8  # iterations a frame of each level and of the one grid
    cascade_frames: int = 16  # frames from dark before the early error; frames timed
    cascade_physical: bool = True  # the 2D rooms against the physical reference (13 CPU-s at 64^2)
    cascade_engines: tuple[str, ...] = ("numpy", "opencl", "gl")  # engines the frame is timed on
    cascade_check: int = 64  # the coarsening check's 2D box (edge; 3D: half; 0: none)
    cascade_large_3d: int = 128  # the 3D two rooms whose frame alone is timed on the device engines (edge; 0: none)

    @property
    def timed(self) -> dict:
        """The per-iteration timings' batch settings, as keywords of
        :func:`flowlight.study.timing.time_per_iteration`."""
        return dict(batch=self.batch, repeats=self.repeats)

    @classmethod
    def from_json(cls, fields: dict) -> Profile:
        """The profile as ``results.json`` records it (``meta.profile``: lists for tuples)."""
        return cls(**{name: tuple(value) if isinstance(value, list) else value for name, value in fields.items()})


FULL = Profile(sizes=(32, 64, 128, 256), curve=128, methods=(64, 128, 256), open2d=129, open3d=33, shadow2d=64, shadow3d=24, timing=256)
QUICK = Profile(sizes=(12, 16, 24), curve=16, methods=(16, 24), open2d=21, open3d=11, shadow2d=16, shadow3d=10, timing=32, targets=(1e-2, 1e-3), cornell=12, bounce_face_samples=1,
                motion_frames=4, motion_physical=0, motion_large=12, batch=200_000, repeats=1,
                cascade_rooms=32, cascade_large=0, cascade_corridor=0, cascade_cells=16, cascade_frames=3, cascade_physical=False, cascade_engines=("numpy",),
                cascade_check=0, cascade_large_3d=0, lpv_geometry_full=False)  # one short batch: the same code path, not a figure


def open_field(n: int, dims: int, channels: int = 1) -> Scene:
    """An open grid (dark boundary: light leaves the world) with one light at its centre."""
    shape = (n,) * dims
    e = np.zeros(shape + (channels,), np.float32)
    e[(n // 2,) * dims] = 1.0
    return Scene(transmittance=np.ones(shape, np.float32), emission=e, name=f"open{dims}d")


def shadow_scene(n: int, dims: int) -> Scene:
    """Open space with a light and a free-standing wall that casts a shadow."""
    shape = (n,) * dims
    t = np.ones(shape, np.float32)
    wall = [slice(n // 3, n - n // 3)] * dims
    wall[-1] = slice(n // 2, n // 2 + max(1, n // 16))
    t[tuple(wall)] = 0.0
    e = np.zeros(shape + (1,), np.float32)
    e[(n // 2,) * (dims - 1) + (n // 6,)] = 1.0
    return Scene(transmittance=t, emission=e, name=f"shadow{dims}d")


def thin_wall_scene(n: int) -> Scene:
    """Two rooms split by a straight wall one cell thick, wall to wall, the light in the
    left one (the wall of the diagonal-gap scene, straightened)."""
    t = np.ones((n, n), np.float32)
    t[:, n // 2] = 0.0
    e = np.zeros((n, n, 1), np.float32)
    e[n // 2, n // 6] = 1.0
    return Scene(transmittance=t, emission=e, name="thin-wall")


def diagonal_gap_scene(n: int) -> Scene:
    """Two rooms split by a staircase wall whose cells touch only at corners."""
    t = np.ones((n, n), np.float32)
    for y in range(n):
        t[y, min(n - 1, n // 2 + (y % 2))] = 0.0  # a zigzag: cells meet corner to corner
    e = np.zeros((n, n, 1), np.float32)
    e[n // 2, n // 6] = 1.0
    return Scene(transmittance=t, emission=e, name="diagonal-gap")
