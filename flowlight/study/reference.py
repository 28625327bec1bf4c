"""The physical-reference section: how converged the physical fluence is in the number
of samples per emitter cell (the change when the samples per axis double from 4 to 8),
on the shadow scene and the smallest room.
"""

from __future__ import annotations

from flowlight.io.builtins import room
from flowlight.light.physical import convergence_check
from flowlight.study.formatting import md_table, num
from flowlight.study.scenes import Profile, shadow_scene


def _scenes(profile: Profile):
    """The scenes checked (cheap to build: the Markdown takes their grids from here)."""
    return [shadow_scene(profile.shadow2d, 2), room(profile.sizes[0], profile.sizes[0], channels=1)]


def measure_reference(profile: Profile) -> dict:
    """Scene name -> the relative max change of the fluence when the samples double."""
    return {scene.name: convergence_check(scene, source_samples=4) for scene in _scenes(profile)}


def markdown_reference(data: dict, profile: Profile) -> str:
    """The section's Markdown from :func:`measure_reference`'s figures."""
    rows = [[scene.name, "x".join(map(str, scene.shape)), num(data[scene.name])] for scene in _scenes(profile)]
    return "\n".join(
        [
            "## The physical reference: how converged it is",
            "",
            "The fluence is exact along each ray (a grid traversal); only the sampling of "
            "each emitter cell by s^d points approximates. The change when s doubles from 4 "
            "to 8, relative max over open non-emitter cells (the largest changes sit in "
            "penumbrae at wall corners):",
            "",
            md_table(["scene", "grid", "change s 4 -> 8"], rows),
            "",
        ]
    )
