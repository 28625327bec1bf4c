// flowlight: T = T0 * prod (1 - coverage * opacity) for the dynamic objects (as
// flowlight.model.objects.with_objects: COVERAGE_SAMPLES per axis), gutters copied from T0.
#include "flow/frame.glsl"

FIELD_SAMPLERS(base)
#define OBJECT_AT(k, f) FIELD_OF(object_rows, OBJECT_WIDTH, k, f)
#define OBJECT_VEC3(k, f) vec3(OBJECT_AT(k, f), OBJECT_AT(k, (f) + 1), OBJECT_AT(k, (f) + 2))
#define CELL_SAMPLES (DIMS == 3 ? COVERAGE_SAMPLES * COVERAGE_SAMPLES * COVERAGE_SAMPLES \
                            : COVERAGE_SAMPLES * COVERAGE_SAMPLES)

layout(std140) uniform Objects { vec4 object_rows[(OBJECT_WIDTH / 4) * MAX_OBJECTS]; };
uniform int nobjects;

vec4 transmittance_of(int k) {
    ivec2 texel = fragment_texel(k);
    float t = FETCH_TEXEL(base, texel).r;
    ivec3 c = cell_of(texel);
    if (!is_cell(c)) return vec4(t);
    vec3 corner = vec3(c);
    for (int o = 0; o < nobjects; ++o) {
        vec3 a = OBJECT_VEC3(o, OBJECT_A), b = OBJECT_VEC3(o, OBJECT_B);
        bool sphere = OBJECT_AT(o, OBJECT_KIND) == float(OBJECT_SPHERE);
        int inside = 0;
        for (int sz = 0; sz < (DIMS == 3 ? COVERAGE_SAMPLES : 1); ++sz)
            for (int sy = 0; sy < COVERAGE_SAMPLES; ++sy)
                for (int sx = 0; sx < COVERAGE_SAMPLES; ++sx) {
                    vec3 q = corner + vec3((float(sx) + 0.5) / float(COVERAGE_SAMPLES), (float(sy) + 0.5) / float(COVERAGE_SAMPLES),
                                           DIMS == 3 ? (float(sz) + 0.5) / float(COVERAGE_SAMPLES) : 0.0);
                    if (sphere) {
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
        float cover = float(inside) / float(CELL_SAMPLES);
        t = t * (1.0 - cover * OBJECT_AT(o, OBJECT_OPACITY));
    }
    return vec4(t);
}

void main() { FOR_PHASES(transmittance_of) }
