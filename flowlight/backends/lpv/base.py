"""What every LPV backend shares: the flow's :class:`~flowlight.backends.base.Backend`
interface, with the light read out of the coefficients on the host (DESIGN.md:
L = Y0 * v0), plus the coefficients themselves and the directional injection of lit faces.

A subclass keeps two coefficient buffers and implements ``_upload(fields)`` (the
transmittance, axis transmittance and injection J of ``self.scene`` and
``self.directional``), ``_step(n)``, ``_read_planar(previous)`` and ``_write_planar``
(planar ``(C, d + 1) + grid`` arrays in the compute dtype).
"""

from __future__ import annotations

import numpy as np

from flowlight.backends.base import Backend
from flowlight.model.arrays import checked_array
from flowlight.model.errors import FlowlightError
from flowlight.model.lpv import LpvConfig, injection, isotropic, readout
from flowlight.model.scene import Scene


class LpvBackend(Backend):
    """Base class of the LPV backends; ``config`` is an :class:`LpvConfig`."""

    model = "lpv"
    occlusions = ("cell",)
    """The occlusion rules (``LpvConfig.occlusion``) this engine computes; others are refused."""

    def __init__(self, scene: Scene, config: LpvConfig, options=None):
        if not isinstance(config, LpvConfig):
            raise FlowlightError(f"config: an lpv backend takes an LpvConfig, not {type(config).__name__}")
        if config.occlusion not in self.occlusions:
            raise FlowlightError(
                f"occlusion: the {self.name} lpv engine does not compute {config.occlusion!r} occlusion "
                f"(it computes {', '.join(self.occlusions)})"
            )
        super().__init__(scene, config, options)
        self.directional = None

    def _require_geometry(self, what: str, has: str) -> None:
        """Refuse ``what`` in one line where this engine computes the cell rule (it holds no ``has``)."""
        if self.config.occlusion != "geometry":
            raise FlowlightError(f"{what}: this lpv computes the cell rule (occlusion='cell'): it has no {has}")

    # Host parts, shared --------------------------------------------------------------
    def injection(self) -> np.ndarray:
        """J for the current scene and directional injection (planar, compute dtype)."""
        return injection(self.scene, self.config, self.directional)

    def set_directional(self, directional: np.ndarray | None) -> None:
        """Set D (grid + (C, d), numpy axis order; None: none), the lit faces'
        directional injection (:func:`flowlight.model.lpv.directional_from_faces`);
        refused while a resident frame computes it on the device."""
        self._refuse_while_resident("directional")
        if directional is not None:
            expected = self.scene.shape + (self.scene.channels, self.scene.dims)
            directional = np.array(checked_array("directional", directional, shape=expected, dims=self.scene.dims,
                                                 expected="the scene's grid + (channels, dims)"), dtype=np.float64)
        self.directional = directional
        self._upload({"emission"})

    def read_coefficients(self) -> np.ndarray:
        """The current coefficients, grid + (C, d + 1), in the storage dtype."""
        planar = self._read_planar(previous=False)
        return np.moveaxis(planar, (0, 1), (-2, -1)).astype(self.config.storage_dtype)

    def write_coefficients(self, coefficients: np.ndarray) -> None:
        """Replace the coefficients (grid + (C, d + 1), finite) in both buffers."""
        expected = self.scene.shape + (self.scene.channels, self.config.coefficients)
        coefficients = checked_array("coefficients", coefficients, shape=expected, dims=self.scene.dims,
                                     expected="the scene's grid + (channels, dims + 1)")
        self._write_planar(np.moveaxis(coefficients, (-2, -1), (0, 1)).astype(self.config.compute_dtype))

    def read_light(self) -> np.ndarray:
        return readout(self._read_planar(previous=False), self.config)

    def read_previous(self) -> np.ndarray:
        return readout(self._read_planar(previous=True), self.config)

    def write_light(self, light: np.ndarray) -> None:
        """Isotropic light of mean intensity ``light`` (v0 = K0 * L) in both buffers."""
        self._write_planar(isotropic(self._check_light(light), self.config))

    def clear(self) -> None:
        """The coefficients dark in both buffers (the accumulated frame's start): on the
        device where the engine has a resident frame, here through the host."""
        self._write_planar(np.zeros((self.scene.channels, self.config.coefficients) + self.scene.shape,
                                    self.config.compute_dtype))

    def update_scene(self, scene: Scene) -> None:
        changed = self._check_edit(scene)
        self.scene = scene
        self._upload(changed)

    def step(self, n: int = 1) -> None:
        n = int(n)
        with np.errstate(over="ignore", invalid="ignore"):
            self._step(n)
        self.iterations += n

    # To implement ------------------------------------------------------------------------
    def _upload(self, fields: set[str]) -> None:
        raise NotImplementedError

    def _step(self, n: int) -> None:
        raise NotImplementedError

    def _read_planar(self, previous: bool) -> np.ndarray:
        raise NotImplementedError

    def _write_planar(self, planar: np.ndarray) -> None:
        raise NotImplementedError
