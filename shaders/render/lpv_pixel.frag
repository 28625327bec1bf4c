// Per-pixel mode for the lpv model: every fragment reads the coefficients at its own
// surface point and shades with the irradiance straight from them, no fudge factor:
// colour = albedo * E(n) / pi + emission (render/sample_lpv.glsl).
#include "render/sample_lpv.glsl"
#include "render/tonemap.glsl"
#include "render/outputs.glsl"

in vec3 v_position;
in vec3 v_normal;
flat in vec3 v_albedo;
flat in vec3 v_emission;

void main() {
    vec3 n = normalize(v_normal);
    // precise: rounded as flowlight.light.lpv_sampling.lpv_vertex_colours rounds it
    precise vec3 linear = v_albedo * lpv_shading(v_position, n) + v_emission;
    write_outputs(linear, tone_map(linear), v_position, n);
}
