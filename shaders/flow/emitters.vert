// flowlight: sparse emitters as point primitives, one point per texel that holds an
// emitter (the talk's "added in another pass as point primitives"). With the clamp
// boundary the gutter texels that repeat an emitting edge cell get a point too.
#include "flow/common.glsl"
in ivec2 in_texel;      // the texel (flow/common.glsl's layout, from Layout.to_texels)
in vec4 in_colour;      // the emission of the texel's cells or channels, 0 elsewhere
flat out vec4 colour;

uniform vec2 texture_size;

void main() {
    vec2 centre = vec2(in_texel) + 0.5;
    gl_Position = vec4(centre / texture_size * 2.0 - 1.0, 0.0, 1.0);
    colour = in_colour;
}
