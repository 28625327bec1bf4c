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

// The neighbour s = c - n of this fragment's texel (phase k) across one face, and the
// phase of its texel, known where the shader is compiled: tile widths are multiples of
// PHASES, so a texel's phase is (1 + x) % PHASES whatever its slice and row; the y and
// z neighbours share k, the x neighbours are k -+ 1. (FETCH_CELL picks the phase at
// run time, a select between PHASES texture fetches for every read.)
#define PHASE_OF(k, dx) (((k) - (dx) + PHASES) % PHASES)
ivec2 neighbour_texel(ivec2 texel, ivec3 c, ivec3 n) {
#if DIMS == 3
    if (n.z != 0) return texel_of(c - n);
#endif
    return texel - n.xy;
}
#define FETCH_AT(name, texel, phase) FETCH_PHASE(name, phase, ivec2((texel).x / PHASES, (texel).y))

// Two steps, so that the traversal is written once in the compiled shader (one copy
// per face and phase made llvmpipe's shader ten times slower, even where no face was
// lit): first each of the fragment's PHASES cells notes the exposed faces around it,
// in slot order (numpy axis order z, y, x; side -1 then +1), then one loop traces them.
vec4 emitted[PHASES];
#define MAX_FACES (PHASES * 2 * DIMS)
int faces[MAX_FACES];  // phase * 8 + slot
int nfaces = 0;

#define NOTE_FACE(k, slot, nx_, ny_, nz_) { \
    ivec3 n = ivec3(nx_, ny_, nz_); \
    if (is_cell(c - n) && FETCH_AT(transmittance, neighbour_texel(texel, c, n), PHASE_OF(k, nx_)).r == 0.0) { \
        faces[nfaces] = (k) * 8 + (slot); \
        nfaces += 1; \
    } \
}

void note_faces(int k) {
    ivec2 texel = fragment_texel(k);
    ivec3 c = cell_of(texel);
    emitted[k] = is_cell(c) ? FETCH_AT(scene_emission, texel, k) : vec4(0.0);
#ifdef ALBEDO
    if (!is_cell(c) || !(FETCH_AT(transmittance, texel, k).r > 0.0)) return;
#if DIMS == 3
    NOTE_FACE(k, 0, 0, 0, -1)
    NOTE_FACE(k, 1, 0, 0, 1)
    NOTE_FACE(k, 2, 0, -1, 0)
    NOTE_FACE(k, 3, 0, 1, 0)
    NOTE_FACE(k, 4, -1, 0, 0)
    NOTE_FACE(k, 5, 1, 0, 0)
#else
    NOTE_FACE(k, 0, 0, -1, 0)
    NOTE_FACE(k, 1, 0, 1, 0)
    NOTE_FACE(k, 2, -1, 0, 0)
    NOTE_FACE(k, 3, 1, 0, 0)
#endif
#endif
}

#ifdef FURTHER
#define ADD_FURTHER(k) emitted[k] += further[k] * FETCH_AT(light, fragment_texel(k), k);
#else
#define ADD_FURTHER(k)
#endif
#define EMITTED(k) emitted[k]

void main() {
    note_faces(0);
    note_faces(1);
#if PHASES == 4
    note_faces(2);
    note_faces(3);
#endif
#ifdef ALBEDO
#ifdef FURTHER
    vec4 further[PHASES];
    for (int k = 0; k < PHASES; ++k) further[k] = vec4(0.0);
#endif
    for (int i = 0; i < nfaces; ++i) {
        int k = faces[i] >> 3;
        int slot = faces[i] & 7;
        ivec3 n = ivec3(0);
        n[(DIMS - 1) - slot / 2] = (slot & 1) == 1 ? 1 : -1;
        ivec3 s = cell_of(fragment_texel(k)) - n;
        vec4 a = FETCH_CELL(albedo, s);
        vec3 r = face_light(s, vec3(n), flat_of(s));
#if CHANNELS == 1
        emitted[k].r += a.r * r.x;
#else
        emitted[k].rgb += a.rgb * r;
#endif
#ifdef FURTHER
        further[k] += a * wn;
#endif
    }
    ADD_FURTHER(0)
    ADD_FURTHER(1)
#if PHASES == 4
    ADD_FURTHER(2)
    ADD_FURTHER(3)
#endif
#endif
    FOR_PHASES(EMITTED)
}
