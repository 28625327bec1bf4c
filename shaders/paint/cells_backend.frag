// The classroom paint demo's cell colours straight from the GL backend's own light
// textures (GLBackend.light_view, flow/display.glsl), one fragment per cell as
// paint/cells.frag: nothing is read back.
#include "flow/display.glsl"
#include "paint/shade.glsl"
out vec4 colour;

void main() {
    ivec2 cell = ivec2(gl_FragCoord.xy);
    vec4 L = light_at(ivec3(cell, 0));
#if CHANNELS == 1
    L = L.rrrr;
#endif
    colour = vec4(cell_colour(cell, L.rgb), 1.0);
}
