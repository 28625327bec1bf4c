// The classroom paint demo's cell colour, shared by every display program: one cell of the
// grid = one texel, so cells stay large squares. Light is tone-mapped as
// flowlight.io.tone.tone_map does (x = L * 2^exposure, then the curve `tone` names:
// render/tone_curve.glsl, 1 the log curve, 0 the linear sRGB(1 - exp(-x))), walls and
// grey occluders blended in by their occlusion, lamps shown in at least their colour.
#include "render/tone_curve.glsl"
uniform sampler2D painting;   // RGB8, the painted legend image (as stored)
uniform float exposure_scale; // 2^exposure
uniform int tone;             // TONE_LOG or TONE_LINEAR (flowlight.io.tone.TONE_CODES)
uniform float tone_stops;     // the log curve's range, stops
uniform vec3 wall_colour;     // display space
uniform bool grid_lines;

// the cell under uv (0..1 over the canvas, row 0 at the top) of a grid of `size` cells
ivec2 cell_under(vec2 uv, ivec2 size) {
    return clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
}

// the colour of a cell: its light L tone-mapped, its wall or lamp blended in
vec3 cell_colour(ivec2 cell, vec3 L) {
    vec3 p = texelFetch(painting, cell, 0).rgb;
    vec3 shown = tone_curve(L * exposure_scale, tone, tone_stops);
    bool grey = max(p.r, max(p.g, p.b)) - min(p.r, min(p.g, p.b)) <= 2.0 / 255.0 + 1e-4;
    if (grey) {
        shown = mix(wall_colour, shown, p.r);
    } else {
        shown = max(shown, p);
    }
    return shown;
}

// a pixel at uv of a cell of colour `shown`: darkened on the grid lines
vec4 grid_pixel(vec2 uv, ivec2 size, vec3 shown) {
    if (grid_lines) {
        vec2 f = fract(uv * vec2(size));
        vec2 w = fwidth(uv * vec2(size));
        if (f.x < w.x || f.y < w.y) shown *= 0.85;
    }
    return vec4(shown, 1.0);
}

vec4 shade(vec2 uv, ivec2 size, ivec2 cell, vec3 L) {
    return grid_pixel(uv, size, cell_colour(cell, L));
}
