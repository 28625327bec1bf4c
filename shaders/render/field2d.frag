// The 2D view: the light field sampled bilinearly at each pixel's centre (y = 0 at the
// top of the image, as in the grid), walls (solid cells without emission) in the wall
// colour.
#include "render/sample_volume.glsl"
#include "render/tonemap.glsl"
#include "render/outputs.glsl"

uniform vec2 u_viewport;
uniform vec3 u_wall_colour;  // display space

void main() {
    vec2 p = vec2(gl_FragCoord.x, u_viewport.y - gl_FragCoord.y) / u_viewport * vec2(u_grid.xy);
    ivec2 cell = clamp(ivec2(floor(p)), ivec2(0), u_grid.xy - 1);
    vec3 linear = sample_volume(p);
    vec3 display = tone_map(linear);
    if (volume_cell(cell.x, cell.y, 0).a > 0.5) {
        display = u_wall_colour;
    }
    write_outputs(linear, display, vec3(p, 0.0), vec3(0.0));
}
