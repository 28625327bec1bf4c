"""The options of the GL backend, :class:`GLOptions`, and their choices.

The measured defaults (``AUTO_PACK_MIN_NX``, ``AUTO_TEXELS``) are documented with
their measurements in docs/gl.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from flowlight.model.errors import FlowlightError

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None

PACK_CHOICES = ("auto", "on", "off")
EMISSION_CHOICES = ("auto", "texture", "points")
READ_CHOICES = ("auto", "texel_fetch", "image_load")
TEXELS_CHOICES = (None, 2, 4)
# ``pack="auto"`` packs a 1-channel scene at least this many cells wide (docs/gl.md:
# packing pays everywhere it was measured; very narrow rows gain nothing).
AUTO_PACK_MIN_NX = 8
# ``texels=None`` computes this many texels per fragment, by dimensions (docs/gl.md:
# four paid in 2D, 1.0-1.3x; in 3D they measured the same as two).
AUTO_TEXELS = {2: 4, 3: 2}


@dataclass(frozen=True)
class GLOptions:
    """Options of the GL backend, checked when made."""

    context: object | None = None
    """An existing moderngl context (GL >= 4.0) to compute in, such as the classroom
    demo's window; the backend leaves it open. None: the backend creates a headless
    EGL context of its own and releases it in :meth:`GLBackend.release`."""
    pack: str = "auto"
    """``auto``, ``on`` or ``off``: pack four cells along x into one RGBA texel
    (1-channel scenes only). ``auto`` packs a 1-channel scene at least
    ``AUTO_PACK_MIN_NX`` cells wide, where packing was measured to pay (docs/gl.md)."""

    emission: str = "auto"
    """``auto``, ``texture`` or ``points``: read E from a dense texture in the pass, or
    draw the emitters as points in a second, additive pass (same bits). ``auto``
    draws points where emitters are few (fewer than one texel in eight, as the numpy
    reference adds them sparsely), whichever way the scene holds them. With float16
    storage the points are drawn once into a float32 emission texture instead (adding
    after the half store would round twice)."""

    read: str = "auto"
    """``auto``, ``texel_fetch`` or ``image_load``: how the shader reads the light and
    the fields, both exact integer addressing from ``gl_FragCoord``. ``image_load``
    (the textures bound as read-only images) measured about twice as fast as
    ``texelFetch`` on llvmpipe (docs/gl.md); ``auto`` uses it where the context has
    GL >= 4.3, else ``texel_fetch``."""

    texels: int | None = None
    """Texels a fragment computes, 2 or 4 (each field split into as many column
    phases, one render target each); None: the measured choice (docs/gl.md),
    ``AUTO_TEXELS``: four in 2D, two in 3D."""

    def __post_init__(self):
        if self.texels not in TEXELS_CHOICES:
            raise FlowlightError(f"texels: {self.texels!r} is not one of None, 2, 4")
        if self.read not in READ_CHOICES:
            raise FlowlightError(f"read: {self.read!r} is not one of {', '.join(READ_CHOICES)}")
        if self.emission not in EMISSION_CHOICES:
            raise FlowlightError(f"emission: {self.emission!r} is not one of {', '.join(EMISSION_CHOICES)}")
        if self.pack not in PACK_CHOICES:
            raise FlowlightError(f"pack: {self.pack!r} is not one of {', '.join(PACK_CHOICES)}")
        if self.context is not None and not isinstance(self.context, moderngl.Context):
            raise FlowlightError(f"context: {type(self.context).__name__} is not a moderngl.Context")
