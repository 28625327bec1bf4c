"""The orbit camera of the 3D view: ``Camera(yaw, pitch, distance, target)``, written
``--camera yaw,pitch,distance[,tx,ty,tz]`` (degrees, degrees, cells; the target defaults
to the grid's centre). yaw 0 looks along +z; positive yaw swings the camera towards +x;
positive pitch raises it (towards y = 0, the ceiling) to look down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flowlight.model.errors import FlowlightError


@dataclass(frozen=True)
class Camera:
    """An orbit camera around ``target`` (x, y, z cell units; None: the grid's centre)."""

    yaw: float = 0.0
    """Degrees about the vertical axis; 0 looks along +z, positive swings towards +x."""
    pitch: float = 12.0
    """Degrees above the target's horizontal plane (y points down in the grid)."""
    distance: float | None = None
    """Cells from the target; None: 1.75 times the grid's largest side."""
    target: tuple | None = None
    fov: float = 45.0
    """Vertical field of view, degrees."""

    def __post_init__(self):
        for name in ("yaw", "pitch", "fov"):
            if not math.isfinite(getattr(self, name)):
                raise FlowlightError(f"camera: {name} must be finite")
        if not -89.0 <= self.pitch <= 89.0:
            raise FlowlightError(f"camera: pitch {self.pitch} is outside [-89, 89] degrees")
        if self.distance is not None and not (math.isfinite(self.distance) and self.distance > 0):
            raise FlowlightError(f"camera: distance {self.distance} must be a positive number of cells")
        if not 1.0 <= self.fov <= 170.0:
            raise FlowlightError(f"camera: fov {self.fov} is outside [1, 170] degrees")
        if self.target is not None and (len(self.target) != 3 or not all(math.isfinite(v) for v in self.target)):
            raise FlowlightError(f"camera: target {self.target} is not three finite numbers")

    def as_data(self) -> dict:
        """Plain data (JSON): yaw, pitch, distance, target (a list or None), fov."""
        return {"yaw": self.yaw, "pitch": self.pitch, "distance": self.distance,
                "target": list(self.target) if self.target is not None else None, "fov": self.fov}

    @classmethod
    def from_data(cls, data) -> "Camera":
        """The camera :meth:`as_data` wrote (fov optional); anything else is a
        :class:`FlowlightError` in one line."""
        if not isinstance(data, dict):
            raise FlowlightError("camera: not a JSON object")

        def number(name, default=None):
            value = data.get(name, default)
            if value is None and name == "distance":
                return None
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise FlowlightError(f"camera: {name} {value!r} is not a number")
            return float(value)

        target = data.get("target")
        if target is not None and not (isinstance(target, list) and len(target) == 3
                                       and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in target)):
            raise FlowlightError(f"camera: target {target!r} is not [x, y, z]")
        return cls(number("yaw"), number("pitch"), number("distance"), None if target is None else tuple(float(v) for v in target),
                   number("fov", 45.0))

    @classmethod
    def parse(cls, text: str) -> "Camera":
        """``yaw,pitch,distance`` or ``yaw,pitch,distance,tx,ty,tz``."""
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) not in (3, 6):
            raise FlowlightError(f"camera: {text!r} is not yaw,pitch,distance or yaw,pitch,distance,tx,ty,tz")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise FlowlightError(f"camera: {text!r} has a part that is not a number") from None
        return cls(values[0], values[1], values[2], tuple(values[3:]) if len(values) == 6 else None)

    def eye_and_target(self, grid) -> tuple[np.ndarray, np.ndarray]:
        nz, ny, nx = grid
        target = np.array(self.target if self.target is not None else (nx / 2, ny / 2, nz / 2), np.float64)
        distance = self.distance if self.distance is not None else 1.75 * max(grid)
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        offset = np.array([math.sin(yaw) * math.cos(pitch), -math.sin(pitch), -math.cos(yaw) * math.cos(pitch)])
        return target + distance * offset, target

    def view_projection(self, grid, aspect: float) -> np.ndarray:
        """The 4x4 matrix (row-major numpy) from (x, y, z) cells to clip space."""
        eye, target = self.eye_and_target(grid)
        forward = target - eye
        forward /= np.linalg.norm(forward)
        up = np.array([0.0, -1.0, 0.0])  # y = 0 is the ceiling
        side = np.cross(forward, up)
        side /= np.linalg.norm(side)
        true_up = np.cross(side, forward)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
        view[:3, 3] = -view[:3, :3] @ eye
        distance = np.linalg.norm(target - eye)
        near = max(0.05, distance - 2.0 * max(grid))
        far = distance + 2.0 * max(grid)
        f = 1.0 / math.tan(math.radians(self.fov) / 2)
        proj = np.zeros((4, 4))
        proj[0, 0], proj[1, 1] = f / aspect, f
        proj[2, 2], proj[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        proj[3, 2] = -1.0
        return proj @ view

    def ray(self, grid, aspect: float, ndc) -> tuple[np.ndarray, np.ndarray]:
        """The ray through the point ``ndc`` (x, y in [-1, 1], y up) of the picture:
        its origin (the eye) and unit direction, (x, y, z) cells, float64."""
        inverse = np.linalg.inv(self.view_projection(grid, aspect))
        ends = []
        for depth in (-1.0, 1.0):
            point = inverse @ np.array([float(ndc[0]), float(ndc[1]), depth, 1.0])
            ends.append(point[:3] / point[3])
        direction = ends[1] - ends[0]
        eye, _ = self.eye_and_target(grid)
        return eye, direction / np.linalg.norm(direction)

    def screen_axes(self, grid, height_pixels: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The picture's right and up directions in cells (unit, float64) and the cells
        one pixel spans at the target's depth, for a picture ``height_pixels`` high: what
        turns a mouse drag into a move in the plane facing the camera."""
        eye, target = self.eye_and_target(grid)
        forward = (target - eye) / np.linalg.norm(target - eye)
        side = np.cross(forward, (0.0, -1.0, 0.0))
        side /= np.linalg.norm(side)
        up = np.cross(side, forward)
        per_pixel = 2 * np.linalg.norm(target - eye) * math.tan(math.radians(self.fov) / 2) / float(height_pixels)
        return side, up, per_pixel
