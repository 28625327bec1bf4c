// Fixed-function mode, fragment stage: the interpolated vertex colour and nothing else
// (no volume texture, no per-pixel lighting); the tone map is the display's.
#include "render/tonemap.glsl"
#include "render/outputs.glsl"

in vec3 v_colour;
in vec3 v_position;
in vec3 v_normal;

void main() {
    write_outputs(v_colour, tone_map(v_colour), v_position, v_normal);
}
