// flowlight: the direct light at every open cell's centre (0 in solid cells and the
// gutters), for the renderer: no skipped cell, no cosine.
#include "flow/frame.glsl"

vec4 direct_of(int k) {
    ivec2 texel = fragment_texel(k);
    ivec3 c = cell_of(texel);
    if (!is_cell(c) || !(FETCH_TEXEL(transmittance, texel).r > 0.0)) return vec4(0.0);
    vec3 q = vec3(c) + 0.5;
#if DIMS == 2
    q.z = 0.0;
#endif
    vec3 r = vec3(0.0);
    for (int l = 0; l < nlights; ++l) {
        vec3 towards;
        r += reaching(l, q, -1, towards) * light_colour(l);
    }
    return vec4(r, 0.0);
}

void main() { FOR_PHASES(direct_of) }
