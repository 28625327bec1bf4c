"""The GL backend: DESIGN.md's iteration as fragment-shader ping-pong on moderngl, 3D on
the sliced 2D atlas, headless through EGL (Mesa's llvmpipe stands in for a GPU).

The light lives twice, source and target; each iteration is one pass that draws the
cells of the target while reading the source, then the two swap. Each of the two, like
every field, is a set of 2 (or 4, :attr:`GLOptions.texels`) float textures holding the
texel columns of each phase x % 2 (or x % 4), and a fragment computes that many
neighbouring texels into as many render targets (llvmpipe's cost per fragment is paid
once for them all). The shader (``shaders/flow/iterate.frag``) is the rule once,
specialised per scene with ``#define``s; it addresses cells exactly with integer
coordinates from ``gl_FragCoord`` (``imageLoad`` or ``texelFetch``,
:attr:`GLOptions.read`), writes the boundary rule out, and all its arithmetic is
``precise``, so that in float32 it agrees with the numpy reference bit for bit.

- Every tile is framed by a one-texel gutter that each pass redraws with the boundary
  value (0 for dark, the nearest edge cell for clamp; with a sky the shader selects
  the sky colour), so that no neighbour address is clamped.
- 3D volumes lie on DESIGN.md's sliced 2D atlas, with a gutter tile before the first
  slice and after the last: the shader turns a texel into (x, y, z) and back to find
  the z neighbours in other tiles. :meth:`GLBackend.read_atlas` gives the plain atlas.
- A 1-channel scene may pack four cells along x into one RGBA texel
  (:attr:`GLOptions.pack`), so that a pass draws a quarter of the fragments.
- Dense emission is read from a texture in the pass; a sparse emitter list is drawn
  as point primitives in a second, additive pass (blend ONE, ONE).
- float16 storage: half-float textures, the shader rounding to nearest even before
  the store (llvmpipe truncates). float64 is not offered.

The default context is a headless EGL context (GL >= 4.0, for ``precise``); pass
``GLOptions(context=...)`` to compute in an existing one, such as a demo's window.

Modules: ``context`` (:func:`create_context`, :func:`glsl_prelude`, the per-context
program cache, the null framebuffer), ``layout`` (:class:`Layout`, where a cell lives
on the textures; no GL), ``pingpong`` (:class:`PingPong`, the light's two texture
sets), ``options`` (:class:`GLOptions` and its choices), ``backend``
(:class:`GLBackend`: upload, step, read back, release).

May import: :mod:`flowlight.model`, :mod:`flowlight.backends` (base, registry),
:mod:`flowlight.resources`.
"""

from flowlight.backends.gl.backend import GLBackend
from flowlight.backends.gl.context import create_context, glsl_prelude
from flowlight.backends.gl.layout import Layout, join_columns, split_columns
from flowlight.backends.gl.options import GLOptions
from flowlight.backends.gl.pingpong import PingPong

__all__ = ["GLBackend", "GLOptions", "Layout", "PingPong", "create_context", "glsl_prelude", "join_columns", "split_columns"]
