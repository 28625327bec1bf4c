// The per-pixel mode's colour (render/pixel.frag) at given surface points, captured by
// transform feedback instead of drawn: albedo * (Ss + F (Sn - Ss)) + emission, the same
// operations in the same order, so a wall vertex gets what a fragment exactly there
// gets and what flowlight.render.surfaces.static_vertex_colours computes on the host.
// For a volume that is already on the device (flowlight.render.probes).
#include "render/sample_volume.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec3 in_albedo;
in vec3 in_emission;
uniform float u_fudge;
out vec3 out_colour;

void main() {
    vec3 n = normalize(in_normal);
    precise vec3 linear = in_albedo * sample_normal_rule(in_position, n, u_fudge) + in_emission;
    out_colour = linear;
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
