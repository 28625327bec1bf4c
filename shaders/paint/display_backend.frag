// The classroom paint demo's display straight from the GL backend's own light textures,
// in the window's context (GLBackend.light_view, flow/display.glsl): nothing is read back.
#include "flow/display.glsl"
#include "paint/shade.glsl"
in vec2 uv;
out vec4 colour;

void main() {
    ivec2 size = textureSize(painting, 0);
    ivec2 cell = cell_under(uv, size);
    vec4 L = light_at(ivec3(cell, 0));
#if CHANNELS == 1
    L = L.rrrr;
#endif
    colour = shade(uv, size, cell, L.rgb);
}
