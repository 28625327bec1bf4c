// flowlight: the frame's emission E = E_scene + the bounce of each exposed face around
// an open cell (a gather, docs/bounce.md) [+ further bounces albedo * wn * L]; the
// direct light of each face by the exact traversal (flow/frame.glsl). The scratchpad
// is added afterwards as points (flow/emitters.vert). Defines: ALBEDO, FURTHER.
#include "flow/frame.glsl"

FIELD_SAMPLERS(scene_emission)
#ifdef ALBEDO
FIELD_SAMPLERS(albedo)
#endif
#ifdef FURTHER
FIELD_SAMPLERS(light)
uniform float wn;
#endif

// the light that the face of solid cell s with this normal receives, cosine included
vec3 face_light(ivec3 s, vec3 normal, int js) {
    vec3 centre = vec3(s) + 0.5 + 0.5 * normal;
#if DIMS == 2
    centre.z = 0.0;
#endif
    vec3 r = vec3(0.0);
    for (int k = 0; k < nlights; ++k) {
        vec3 towards;
        float f = reaching(k, centre, js, towards);
        float g = f * max(0.0, dot(normal, towards));
        r += g * light_colour(k);
    }
    return r;
}

vec4 emission_of(int k) {
    ivec2 texel = fragment_texel(k);
    ivec3 c = cell_of(texel);
    if (!is_cell(c)) return vec4(0.0);
    vec4 e = FETCH_TEXEL(scene_emission, texel);
#ifdef ALBEDO
    if (FETCH_TEXEL(transmittance, texel).r > 0.0) {
        vec4 fb = vec4(0.0);
        // the faces of s = c - normal, in numpy axis order (z, y, x), side -1 then +1
        for (int face = 0; face < 2 * DIMS; ++face) {
            int axis = (DIMS - 1) - face / 2;
            int side = (face & 1) == 1 ? 1 : -1;
            ivec3 n = ivec3(0);
            n[axis] = side;
            ivec3 s = c - n;
            if (!is_cell(s) || FETCH_CELL(transmittance, s).r != 0.0) continue;
            vec4 a = FETCH_CELL(albedo, s);
            vec3 r = face_light(s, vec3(n), flat_of(s));
#if CHANNELS == 1
            e.r += a.r * r.x;
#else
            e.rgb += a.rgb * r;
#endif
#ifdef FURTHER
            fb += a * wn;
#endif
        }
#ifdef FURTHER
        e += fb * FETCH_TEXEL(light, texel);
#endif
    }
#endif
    return e;
}

void main() { FOR_PHASES(emission_of) }
