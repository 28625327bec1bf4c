// The classroom paint demo's cell colours from a light texture the window uploaded, one
// fragment per cell (the viewport the grid's size, cell (x, y) at texel (x, y)): the
// colour shade.glsl gives a cell, before the grid lines; paint/canvas.frag draws them.
#include "paint/shade.glsl"
out vec4 colour;
uniform sampler2D light;      // RGB32F, the light per cell (linear, HDR)

void main() {
    ivec2 cell = ivec2(gl_FragCoord.xy);
    colour = vec4(cell_colour(cell, texelFetch(light, cell, 0).rgb), 1.0);
}
