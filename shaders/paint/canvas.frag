// The classroom paint demo's canvas: each pixel its cell's colour (paint/cells*.frag,
// RGBA32F, one texel per cell) with the grid lines, as paint/display.frag draws it in
// one pass: the tone curve and the painting's fetch once per cell, not per pixel.
#include "paint/shade.glsl"
in vec2 uv;
out vec4 colour;
uniform sampler2D cells;      // RGBA32F, a cell's colour (cell_colour)

void main() {
    ivec2 size = textureSize(cells, 0);
    colour = grid_pixel(uv, size, texelFetch(cells, cell_under(uv, size), 0).rgb);
}
