// flowlight: T = T0 * prod (1 - coverage * opacity) for the dynamic objects (as
// flowlight.model.objects.with_objects: 4 samples per axis), gutters copied from T0.
#include "flow/frame.glsl"

FIELD_SAMPLERS(base)
layout(std140) uniform Objects { vec4 object_rows[2 * MAX_OBJECTS]; };
uniform int nobjects;

vec4 transmittance_of(int k) {
    ivec2 texel = fragment_texel(k);
    float t = FETCH_TEXEL(base, texel).r;
    ivec3 c = cell_of(texel);
    if (!is_cell(c)) return vec4(t);
    vec3 corner = vec3(c);
    for (int o = 0; o < nobjects; ++o) {
        vec4 r0 = object_rows[2 * o], r1 = object_rows[2 * o + 1];
        vec3 a = vec3(r0.z, r0.w, r1.x), b = vec3(r1.y, r1.z, r1.w);  // fields 2..4, 5..7
        int inside = 0;
        for (int sz = 0; sz < (DIMS == 3 ? 4 : 1); ++sz)
            for (int sy = 0; sy < 4; ++sy)
                for (int sx = 0; sx < 4; ++sx) {
                    vec3 q = corner + vec3((float(sx) + 0.5) / 4.0, (float(sy) + 0.5) / 4.0,
                                           DIMS == 3 ? (float(sz) + 0.5) / 4.0 : 0.0);
                    if (r0.x == 0.0) {
                        vec3 e = q - a;
#if DIMS == 3
                        precise float d2 = e.x * e.x + e.y * e.y + e.z * e.z;
#else
                        precise float d2 = e.x * e.x + e.y * e.y;
#endif
                        inside += d2 <= b.y ? 1 : 0;
                    } else {
#if DIMS == 3
                        inside += all(greaterThanEqual(q, a)) && all(lessThanEqual(q, b)) ? 1 : 0;
#else
                        inside += q.x >= a.x && q.y >= a.y && q.x <= b.x && q.y <= b.y ? 1 : 0;
#endif
                    }
                }
        float cover = float(inside) / (DIMS == 3 ? 64.0 : 16.0);
        t = t * (1.0 - cover * r0.y);
    }
    return vec4(t);
}

void main() { FOR_PHASES(transmittance_of) }
