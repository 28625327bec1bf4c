"""The light of the GL backend, twice: :class:`PingPong`, the ping-pong pair in one
small class, and :func:`texture_set`, the textures that hold one field.

A field is not one texture but a set of ``phases`` textures, texture k holding the
texel columns x with x % phases == k (:func:`flowlight.backends.gl.layout.split_columns`),
so that one fragment writes that many neighbouring texels into as many render targets.
The textures are made empty here; the backend fills them (its one host-to-device
function).
"""

from __future__ import annotations

try:
    import moderngl
except ModuleNotFoundError as exc:  # the registry turns this into a FlowlightError
    raise ModuleNotFoundError(exc.msg, name="moderngl") from None


def texture_set(ctx, size: tuple[int, int], components: int, dtype: str, phases: int = 2) -> tuple:
    """``phases`` empty textures of ``size`` (width, height), nearest filtering (every
    read is an exact integer address anyway)."""
    textures = []
    for _ in range(phases):
        texture = ctx.texture(size, components, None, dtype=dtype)
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        textures.append(texture)
    return tuple(textures)


class PingPong:
    """The light, twice: each pass reads ``source`` and renders ``target``, then
    :meth:`swap`. Each of the two is a :func:`texture_set` that a pass renders as
    ``phases`` targets."""

    def __init__(self, ctx, size: tuple[int, int], components: int, dtype: str, phases: int = 2):
        self.phases = phases
        self.textures = [texture_set(ctx, size, components, dtype, phases) for _ in range(2)]
        self.framebuffers = [ctx.framebuffer(color_attachments=list(pair)) for pair in self.textures]
        # one framebuffer per texture, for the point pass
        self.parts = [tuple(ctx.framebuffer(color_attachments=[t]) for t in pair) for pair in self.textures]
        self.current = 0

    @property
    def source(self):
        """The textures that hold the light now."""
        return self.textures[self.current]

    @property
    def previous(self):
        """The textures that hold the light one iteration before."""
        return self.textures[1 - self.current]

    @property
    def target(self):
        """The framebuffer the next pass renders into (the previous light's textures)."""
        return self.framebuffers[1 - self.current]

    @property
    def target_parts(self):
        """The target's textures one framebuffer each (phase 0, 1, ...)."""
        return self.parts[1 - self.current]

    def swap(self) -> None:
        self.current = 1 - self.current

    def owns(self, framebuffer) -> bool:
        """Whether ``framebuffer`` is one of the pair's."""
        return any(framebuffer is f for f in self.framebuffers) or any(framebuffer is f for p in self.parts for f in p)

    def release(self) -> None:
        for obj in self.framebuffers + [f for p in self.parts for f in p] + [t for p in self.textures for t in p]:
            obj.release()
        self.framebuffers, self.parts, self.textures = [], [], []
