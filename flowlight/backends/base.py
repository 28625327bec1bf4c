"""The narrow interface every backend implements, :class:`Backend`.

A backend owns the light of one scene on one device. It is created with a validated
scene and config (the upload), then stepped, read and released; the methods are listed
once, with what they promise, on :class:`Backend`: ``update_scene``, ``step``,
``read_light``, ``read_previous``, ``write_light``, ``finish``, ``release`` and
``describe`` (``residual`` is shared, from the two reads).

Host-to-device transfer happens in one function per backend (``_to_device`` in the
OpenCL and GL backends; the numpy reference keeps its arrays on the host and sets them
in ``_upload``), called by that backend's own methods only, never by a caller.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from flowlight.model.arrays import cell_text, checked_array, first_bad
from flowlight.model.config import FlowConfig, interior, padded_shape
from flowlight.model.errors import FlowlightError
from flowlight.model.scene import Scene


def changed_fields(old: Scene, new: Scene) -> set[str]:
    """Which of ``transmittance``, ``axis_transmittance`` and ``emission`` differ."""
    changed = set()
    if not np.array_equal(old.transmittance, new.transmittance):
        changed.add("transmittance")
    a, b = old.axis_transmittance, new.axis_transmittance
    if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
        changed.add("axis_transmittance")
    if old.is_sparse != new.is_sparse:
        changed.add("emission")
    elif old.is_sparse:
        if not (
            np.array_equal(old.emitter_cells, new.emitter_cells)
            and np.array_equal(old.emitter_colours, new.emitter_colours)
        ):
            changed.add("emission")
    elif not np.array_equal(old.emission, new.emission):
        changed.add("emission")
    return changed


def relative_residual(light: np.ndarray, previous: np.ndarray) -> float:
    """DESIGN.md's residual: max |L' - L| over cells and channels, divided by max |L'|."""
    top = float(np.max(np.abs(light), initial=0.0))
    if top == 0.0:
        return 0.0
    diff = np.abs(light.astype(np.float64) - previous.astype(np.float64))
    return float(np.max(diff, initial=0.0)) / top


class PingPongReads:
    """:meth:`Backend.read_light` and :meth:`Backend.read_previous` for a backend that keeps
    its ping-pong pair as ``self._buffers`` (the current one at index ``self._current``)
    and reads one buffer back with ``self._read(buffer)``."""

    def read_light(self) -> np.ndarray:
        return self._read(self._buffers[self._current])

    def read_previous(self) -> np.ndarray:
        return self._read(self._buffers[1 - self._current])


def host_pair(leading: tuple, grid: tuple, halo: int, dtype) -> tuple[list, tuple]:
    """A zeroed ping-pong pair on the host, ``leading + padded grid`` (the padding by
    ``halo`` cells a side), and the index of its interior (the grid's own cells)."""
    shape = tuple(leading) + padded_shape(grid, halo)
    return [np.zeros(shape, dtype), np.zeros(shape, dtype)], (slice(None),) * len(leading) + interior(grid, halo)


class Backend:
    """Base class: the registry's entries derive from it.

    ``Backend(scene, config, options)`` uploads ``scene`` for ``config`` (whose
    dimensions and channels must match it) with the backend's own options dataclass
    (None: its defaults), the light dark. ``iterations`` counts the steps taken.
    """

    name: ClassVar[str] = ""
    """The registry name: ``get_backend(name)`` returns the class."""
    model: ClassVar[str] = "flow"
    """The model it computes (:mod:`flowlight.backends.models`): the registry's key is ``(model, name)``."""
    options_type: ClassVar[type | None] = None
    """Its options dataclass: ``options=None`` makes its defaults, anything else of
    another type is refused (``type(None)``: it takes none). None: the subclass checks."""

    def __init__(self, scene: Scene, config: FlowConfig, options=None):
        if self.options_type is not None:
            options = self._checked_options(options)
        if config.dims != scene.dims or config.channels != scene.channels:
            raise FlowlightError(
                f"config: made for a {config.dims}D {config.channels}-channel scene, "
                f"the scene is {scene.dims}D with {scene.channels} channels"
            )
        self.scene = scene
        self.config = config
        self.options = options
        self.iterations = 0
        self.resident: ResidentFrame | None = None
        """The resident frame that owns this backend's transmittance and emission now
        (:meth:`resident_frame`), or None: while one does, the scene is not edited here."""
        self.frame_writes = 0
        """How many times a resident frame wrote the transmittance or emission on the
        device (made, objects, scratchpad, emission, released): what a replay cannot redo."""
        self.frame_written_at = -1
        """The iteration of the last of :attr:`frame_writes`."""

    # The interface -----------------------------------------------------------------
    def update_scene(self, scene: Scene) -> None:
        """Swap in an edited ``scene`` of the same shape and channels, keeping the light;
        only the fields that changed (:func:`changed_fields`) are uploaded again."""
        raise NotImplementedError

    def step(self, n: int = 1) -> None:
        """Queue ``n`` iterations of DESIGN.md's rule and add them to ``iterations``,
        reading nothing back (a device may still be working when this returns)."""
        raise NotImplementedError

    def read_light(self) -> np.ndarray:
        """The current light, shape ``grid + (C,)``, in the storage dtype (float16 for
        float16 storage); waits for the queued iterations."""
        raise NotImplementedError

    def read_previous(self) -> np.ndarray:
        """The light one iteration before (the other buffer of the ping-pong pair),
        as :meth:`read_light` gives it: the residual without extra work per step."""
        raise NotImplementedError

    def write_light(self, light: np.ndarray) -> None:
        """Replace the light (a reset to dark, a restored state) in both buffers of the
        pair, so that the residual right after is 0; ``light`` is ``grid + (C,)``,
        finite and >= 0, rounded to the storage dtype."""
        raise NotImplementedError

    def finish(self) -> None:
        """Wait until every queued iteration has run (for timing); a no-op on the host."""

    def release(self) -> None:
        """Free the device memory (and a context the backend made); safe to call twice."""

    def describe(self) -> str:
        """Which device or renderer computes the light, in one line."""
        return self.name

    def resident_frame(self, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        """A :class:`ResidentFrame` that computes docs/bounce.md's frame of ``scene``
        (the static scene: walls, albedo, its own emission; no objects) in this
        backend's memory, or None where the backend has none (the numpy reference:
        there the host computes the frame, :mod:`flowlight.light.dynamic`; and where
        :meth:`no_resident_frame` gives a reason)."""
        return None

    def no_resident_frame(self) -> str | None:
        """Why this backend, in its configuration, has no resident frame: one line that
        names the configuration and the reason; None where it has one."""
        return "any configuration: it computes the frame on the host"

    def note_frame_write(self) -> None:
        """A resident frame wrote the transmittance or emission now (:attr:`frame_writes`)."""
        self.frame_writes += 1
        self.frame_written_at = self.iterations

    # Shared helpers ---------------------------------------------------------------
    @classmethod
    def _checked_options(cls, options):
        """``options``, or the defaults of :attr:`options_type` for None; another type refused."""
        label = f"{cls.model} {cls.name}"
        if cls.options_type is type(None):
            if options is not None:
                raise FlowlightError(f"options: the {label} backend takes none")
            return None
        if options is None:
            return cls.options_type()
        if not isinstance(options, cls.options_type):
            raise FlowlightError(f"options: the {label} backend takes {cls.options_type.__name__}, not {type(options).__name__}")
        return options

    def _refuse_while_resident(self, what: str = "scene") -> None:
        """A FlowlightError while a resident frame owns the transmittance and emission."""
        if self.resident is not None:
            if what == "resident_frame":
                raise FlowlightError("resident_frame: this backend has one already; release it first")
            raise FlowlightError(
                f"{what}: a resident frame owns this backend's transmittance and emission; "
                "move lights and objects through it, or release it first"
            )

    def residual(self) -> float:
        """The residual of the last step (0 before the first)."""
        return relative_residual(self.read_light(), self.read_previous())

    def _check_edit(self, scene: Scene) -> set[str]:
        if scene.shape != self.scene.shape or scene.channels != self.scene.channels:
            raise FlowlightError(
                f"scene: an edit keeps the grid {self.scene.shape} and {self.scene.channels} channel(s); "
                f"got {scene.shape} with {scene.channels}"
            )
        return changed_fields(self.scene, scene)

    def _check_light(self, light: np.ndarray) -> np.ndarray:
        light = checked_array("light", light, shape=self.scene.shape + (self.scene.channels,), dims=self.scene.dims,
                              expected="the scene's grid + (channels,)")
        negative = light < 0
        if negative.any():
            raise FlowlightError(f"light: a negative value at {cell_text(first_bad(negative), self.scene.dims)} (light is >= 0)")
        return light

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


class ResidentFrame:
    """docs/bounce.md's frame kept in a backend's memory: the static scene uploaded once,
    then per frame only :mod:`flowlight.model.frame`'s records (lights, objects, the
    scratchpad's cells) go to the device, through the backend's one transfer function.

    Made by :meth:`Backend.resident_frame`; while it lives, the backend's flow reads the
    transmittance and the dense emission that this object writes. A frame is
    :meth:`set_objects`, :meth:`set_lights`, :meth:`set_scratch` (each only when it
    changed), :meth:`assemble`, then the backend's ``step``. :meth:`release` gives the
    backend back its own scene.
    """

    def __init__(self, backend: Backend, scene: Scene, *, further_bounces: bool = False, record_faces: bool = False):
        self.backend = backend
        self.scene = scene
        self.further_bounces = further_bounces
        self.record_faces = record_faces

    def set_lights(self, records: np.ndarray) -> None:
        """The lights, ``(n, LIGHT_WIDTH)`` float32 rows."""
        raise NotImplementedError

    def set_objects(self, records: np.ndarray, objects) -> None:
        """The dynamic objects, ``(n, OBJECT_WIDTH)`` float32 rows (``objects`` the
        same as :mod:`flowlight.model.objects` values, for their bounds): the device
        writes them into the transmittance (T0 where they left)."""
        raise NotImplementedError

    def set_scratch(self, cells: np.ndarray, colours: np.ndarray) -> None:
        """This frame's scratchpad: unique flat cells (int32) and colours ``(n, C)``."""
        raise NotImplementedError

    def assemble(self) -> None:
        """Queue this frame's emission (direct light, bounce, further bounces with the
        light now, scratchpad) into the buffer the flow reads."""
        raise NotImplementedError

    def finish(self) -> None:
        """Wait for the queued work (for timing)."""

    def read_emission(self) -> np.ndarray:
        """The emission the next iterations use, ``grid + (C,)`` float32 (tests)."""
        raise NotImplementedError

    def read_transmittance(self) -> np.ndarray:
        """The transmittance with the objects written in, ``grid`` float32 (tests)."""
        raise NotImplementedError

    def read_faces(self) -> np.ndarray:
        """With ``record_faces``: the light received at each open cell's faces,
        ``(2 d, C) + grid``; face f of cell o is the face of the solid cell
        ``o - side e_k`` with numpy axis ``k = f // 2`` and ``side = -1, +1`` for f even, odd."""
        raise NotImplementedError

    def direct_cells(self) -> np.ndarray:
        """The direct light at every open cell's centre, ``grid + (C,)`` float32 (what
        the renderer adds to the volume's light): one pass, read back (a backend may keep
        it until the lights or objects change)."""
        raise NotImplementedError

    def display_light(self, wanted=None):
        """:meth:`direct_cells` plus the backend's light, ``grid + (C,)`` float32, summed
        on the device in float32 (the float64 sum of the two float32 values rounded to
        float32: the same numbers) and read back once; None where the backend does not
        (then the caller sums :meth:`direct_cells` and the light itself). ``wanted``
        (bool, grid; None: all): the only cells the caller reads, which a backend may
        trace alone, the others then holding the backend's light alone."""
        return None

    def total_atlas(self):
        """:meth:`direct_cells` plus the backend's light, kept on the device for a
        renderer that shares its GL context: ``(texture, grid (nx, ny, nz), columns)``,
        the texture ``flowlight.render.Renderer.upload_volume`` would make of the sum.
        None where the backend has no such texture (OpenCL: the sum is read back)."""
        return None

    def release(self) -> None:
        """Free the device memory; the backend gets its own scene back."""

