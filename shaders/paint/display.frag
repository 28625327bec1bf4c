// The classroom paint demo's display from a light texture the window uploaded (the numpy
// backend's light, read back each frame, and the steady state shown beside).
#include "paint/shade.glsl"
in vec2 uv;
out vec4 colour;
uniform sampler2D light;      // RGB32F, the light per cell (linear, HDR)

void main() {
    ivec2 size = textureSize(painting, 0);
    ivec2 cell = cell_under(uv, size);
    colour = shade(uv, size, cell, texelFetch(light, cell, 0).rgb);
}
