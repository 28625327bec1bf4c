#include "render/outputs.glsl"

uniform vec3 u_colour;  // display space, also written as the linear colour
in vec2 v_point;

void main() {
    write_outputs(u_colour, u_colour, vec3(v_point, 0.0), vec3(0.0));
}
