// flowlight: reading the GL backend's light straight from its textures, for a display
// that shares its context (GLBackend.light_view(): bind textures[k] to light_k and build
// with LightView.defines). light_at(cell) is the cell's light, exactly as read_light
// would give it: (r, g, b) or the grey value in .r, 0 elsewhere.
#include "flow/common.glsl"

#if PHASES == 2
uniform sampler2D light_0; uniform sampler2D light_1;
#define LIGHT_PHASE(k, p) ((k) == 0 ? texelFetch(light_0, p, 0) : texelFetch(light_1, p, 0))
#else
uniform sampler2D light_0; uniform sampler2D light_1; uniform sampler2D light_2; uniform sampler2D light_3;
#define LIGHT_PHASE(k, p) ((k) == 0 ? texelFetch(light_0, p, 0) : (k) == 1 ? texelFetch(light_1, p, 0) \
                           : (k) == 2 ? texelFetch(light_2, p, 0) : texelFetch(light_3, p, 0))
#endif

vec4 light_at(ivec3 cell) {
#ifdef PACKED
    ivec2 texel = texel_of(ivec3(cell.x / 4, cell.y, cell.z));
    vec4 four = LIGHT_PHASE(texel.x % PHASES, ivec2(texel.x / PHASES, texel.y));
    return vec4(four[cell.x % 4], 0.0, 0.0, 0.0);
#else
    ivec2 texel = texel_of(cell);
    vec4 v = LIGHT_PHASE(texel.x % PHASES, ivec2(texel.x / PHASES, texel.y));
#if CHANNELS == 1
    return vec4(v.r, 0.0, 0.0, 0.0);
#else
    return vec4(v.rgb, 0.0);
#endif
#endif
}
