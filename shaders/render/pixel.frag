// Per-pixel mode: every fragment samples the volume with the normal rule at its own
// surface point: colour = albedo * (Ss + F (Sn - Ss)) + emission.
#include "render/sample_volume.glsl"
#include "render/tonemap.glsl"
#include "render/outputs.glsl"

uniform float u_fudge;
in vec3 v_position;
in vec3 v_normal;
flat in vec3 v_albedo;
flat in vec3 v_emission;

void main() {
    vec3 n = normalize(v_normal);
    // precise: rounded as flowlight.render.surfaces.static_vertex_colours rounds it
    precise vec3 linear = v_albedo * sample_normal_rule(v_position, n, u_fudge) + v_emission;
    write_outputs(linear, tone_map(linear), v_position, n);
}
