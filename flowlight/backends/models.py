"""The models a :class:`~flowlight.solve.Simulation` computes, each one object: the flow
(:data:`FLOW`) and light propagation volumes (:data:`LPV`, DESIGN.md "Light propagation
volumes"), in one table, :data:`MODELS`, keyed by the model's name.

A :class:`Model` holds what differs between them below the light layer: its checks
(the config it builds from a simulation's settings, the memory and convergence checks),
its engines (the one registry, :func:`flowlight.backends.get_backend`, keyed by model
and engine; :meth:`Model.available`), its state (what a checkpoint keeps: the flow's
light, the lpv's coefficients), its injection (the lpv's directional part of lit faces;
the flow has none), whether it has coefficients to read out, and its exact steady state.
Callers ask the object, never test the model's name.

May import: as :mod:`flowlight.backends`.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from flowlight.backends import available, backend_names, get_backend
from flowlight.backends.base import Backend
from flowlight.model.config import FlowConfig
from flowlight.model.display import rule_text
from flowlight.model.errors import FlowlightError
from flowlight.model.limits import check_fits, simulation_bytes
from flowlight.model.lpv import LpvConfig, constants, lpv_bytes, lpv_steady_state
from flowlight.model.scene import Scene
from flowlight.model.steady import check_convergent, steady_state


class Model:
    """The interface of a model (see the module); :data:`FLOW` and :data:`LPV` implement it."""

    name: ClassVar[str] = ""
    coefficients: ClassVar[bool] = False
    """Whether its state is per-cell coefficients (grid + (C, d + 1)) besides the light."""
    directional: ClassVar[bool] = False
    """Whether lit faces inject a directional part D besides their emission."""
    frame_schemes: ClassVar[tuple[str, ...]] = ("carry",)
    """How a dynamic scene's frames may use the volume (``DynamicSimulation(scheme=)``):
    ``carry`` (the volume carried across frames, a few iterations on from the last) and,
    for the lpv, ``accumulate`` (each frame from its own injection, DESIGN.md
    "The accumulated frame")."""

    def __repr__(self) -> str:
        return f"<model {self.name}>"

    # checks ---------------------------------------------------------------------------
    def config(self, scene: Scene, *, kernel, precision, boundary, self_weight):
        """The validated config of a simulation of ``scene`` with these settings."""
        raise NotImplementedError

    def check(self, scene: Scene, config) -> None:
        """Refuse a grid over the memory limit and a scene that cannot converge."""
        raise NotImplementedError

    def flow_config(self, config) -> FlowConfig:
        """The flow config whose convergence check (:func:`check_convergent`) is this model's."""
        return config

    def rule_text(self, config) -> str:
        """Its config in a few words (a simulation's summary): ``kernel 4, boundary dark, float32``."""
        return rule_text(config)

    # engines --------------------------------------------------------------------------
    def engine(self, backend) -> type[Backend]:
        """The engine class: ``backend`` a registry name or a class of this model."""
        if isinstance(backend, str):
            return get_backend(backend, self.name)
        if isinstance(backend, type) and issubclass(backend, Backend) and backend.model == self.name:
            return backend
        raise FlowlightError(
            f"backend: {backend!r} is not a backend name ({', '.join(self.engines())}) or a Backend class"
        )

    def engines(self) -> list[str]:
        """Every engine name of this model, available here or not."""
        return backend_names(self.name)

    def available(self) -> list[str]:
        """The engine names of this model whose Python packages import here."""
        return [name for _, name in available(self.name)]

    # state ----------------------------------------------------------------------------
    def read_state(self, backend: Backend, light: np.ndarray) -> np.ndarray:
        """What a checkpoint keeps of the state whose light is ``light``."""
        return light

    def write_state(self, backend: Backend, state: np.ndarray) -> None:
        backend.write_light(state)

    def bad_cells(self, state: np.ndarray) -> np.ndarray:
        """Where ``state`` is not finite, grid + (C,)."""
        return ~np.isfinite(state)

    def read_coefficients(self, backend: Backend) -> np.ndarray:
        raise FlowlightError(f"coefficients: only the lpv model has them (this simulation is the {self.name})")

    def write_coefficients(self, backend: Backend, coefficients) -> None:
        self.read_coefficients(backend)  # refuses

    # injection ------------------------------------------------------------------------
    def directional_now(self, backend: Backend):
        """The directional injection on the backend now (None: none)."""
        return None

    def set_directional(self, backend: Backend, directional) -> None:
        raise FlowlightError("directional: only the lpv model takes a directional injection")

    def replay_directional(self, backend: Backend, directional) -> None:
        """Put a kept edit's directional injection back on the backend (an overflow's replay)."""

    def no_resident_frame(self, backend: Backend) -> str | None:
        """Why a simulation of this model on ``backend`` computes its lit frame on the
        host (one clause), or None where the backend keeps it resident."""
        why = backend.no_resident_frame()
        return None if why is None else f"the {backend.name} backend has no resident frame for {why}"

    # steady state ---------------------------------------------------------------------
    def steady_light(self, scene: Scene, *, kernel: int | None = None, directional=None) -> np.ndarray:
        """The exact steady-state light (float64, grid + (C,))."""
        raise NotImplementedError


class FlowModel(Model):
    """DESIGN.md's flow: light flows to the kernel's neighbours, optionally a centre weight."""

    name = "flow"

    def config(self, scene, *, kernel, precision, boundary, self_weight):
        return FlowConfig(dims=scene.dims, channels=scene.channels, kernel=kernel, boundary=boundary,
                          self_weight=self_weight, precision=precision)

    def check(self, scene, config):
        # the size first: nothing grid-sized (not even the convergence check) before it
        check_fits(
            simulation_bytes(scene.shape, scene.channels, config.kernel, config.compute_dtype.itemsize,
                             scene.axis_transmittance is not None),
            f"a {'x'.join(map(str, scene.shape))} grid with {scene.channels} channel(s)",
        )
        check_convergent(scene, config)

    def steady_light(self, scene, *, kernel=None, directional=None):
        if directional is not None:
            raise FlowlightError("directional: the flow takes no directional injection")
        return steady_state(scene, kernel=kernel)


class LpvModel(Model):
    """Light propagation volumes: face neighbours, coefficients (d + 1 a channel), no centre weight."""

    name = "lpv"
    coefficients = True
    directional = True
    frame_schemes = ("carry", "accumulate")

    def __init__(self, faces: str = "centre", occlusion: str = "cell"):
        LpvConfig(2, 1, faces=faces, occlusion=occlusion)  # the face and occlusion rules checked once, in one line
        self.faces = faces
        """The face rule, ``centre`` (the paper's) or ``exact`` (DESIGN.md "Exact face
        integrals"): ``Simulation(scene, model=LpvModel(faces="exact"))``."""
        self.occlusion = occlusion
        """The occlusion, ``cell`` (the transmittance of the cell entered) or ``geometry``
        (that and the directional geometry volume, DESIGN.md "Occlusion, the geometry
        volume"): ``Simulation(scene, model=LpvModel(occlusion="geometry"))``."""

    def __repr__(self) -> str:
        named = [f"faces={self.faces!r}"] if self.faces != "centre" else []
        named += [f"occlusion={self.occlusion!r}"] if self.occlusion != "cell" else []
        return f"LpvModel({', '.join(named)})"

    def config(self, scene, *, kernel, precision, boundary, self_weight):
        config = LpvConfig(dims=scene.dims, channels=scene.channels, boundary=boundary, precision=precision, faces=self.faces,
                           occlusion=self.occlusion)
        if kernel is not None and kernel != config.kernel:
            raise FlowlightError(f"kernel: the lpv model reads the {config.kernel} face neighbours only, not {kernel}")
        if self_weight:
            raise FlowlightError("self_weight: the lpv model has no centre weight (leave it 0)")
        return config

    def check(self, scene, config):
        check_convergent(scene, config.flow_config())
        check_fits(
            lpv_bytes(scene.shape, scene.channels, config.compute_dtype.itemsize, scene.axis_transmittance is not None,
                      config.occlusion == "geometry"),
            f"an lpv volume of {'x'.join(map(str, scene.shape))} cells with {scene.channels} channel(s)",
        )

    def flow_config(self, config):
        return config.flow_config()

    def rule_text(self, config):
        return rule_text(config) + ("" if config.occlusion == "cell" else f", {config.occlusion} occlusion")

    def read_state(self, backend, light):
        return backend.read_coefficients()  # its light is only their mean

    def write_state(self, backend, state):
        backend.write_coefficients(state)

    def bad_cells(self, state):
        return (~np.isfinite(state)).any(axis=-1)  # any of a cell's coefficients

    def read_coefficients(self, backend):
        return backend.read_coefficients()

    def write_coefficients(self, backend, coefficients):
        backend.write_coefficients(coefficients)

    def directional_now(self, backend):
        return backend.directional

    def set_directional(self, backend, directional):
        backend.set_directional(directional)

    def replay_directional(self, backend, directional):
        if directional is not backend.directional:
            backend.set_directional(directional)

    def steady_light(self, scene, *, kernel=None, directional=None):
        config = LpvConfig(scene.dims, scene.channels, faces=self.faces, occlusion=self.occlusion)
        v = lpv_steady_state(scene, config, directional)
        return np.moveaxis(constants(scene.dims)["Y0"] * v[:, 0], 0, -1)


FLOW, LPV = FlowModel(), LpvModel()
MODELS: dict[str, Model] = {model.name: model for model in (FLOW, LPV)}
DEFAULT_MODEL = FLOW
"""What a simulation computes unless told (``Simulation(scene)``, ``--model`` left out)."""


def get_model(name) -> Model:
    """The model called ``name`` (or ``name`` itself, a :class:`Model`)."""
    if isinstance(name, Model):
        return name
    if name not in MODELS:
        raise FlowlightError(f"model: {name!r} is not one of {', '.join(MODELS)}")
    return MODELS[name]
