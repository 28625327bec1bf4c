// flowlight: one iteration of DESIGN.md's rule, V (textures light_0 .. light_<PHASES-1>,
// the texel columns of each phase) to V' (the PHASES render targets).
//
//     s  = a_0 * L(c + o_0);  s = s + a_k * L(c + o_k)   in the order of K
//     G  = s * wn  (+ L(c) * wc when the scene has a centre weight)
//     L' = T * G + E
//
// Specialised by flowlight.backends.gl with #defines, so that what a scene does not use is compiled
// out rather than tested per cell:
//   NEIGHBOURHOOD(X)  X(k, ivec3(dx, dy, dz)) for each offset, in config.offsets order
//   AXIS              the scene has axis transmittance (textures axis_z, axis_y, axis_x)
//   CENTRE_WEIGHT     self_weight > 0
//   DENSE_EMISSION    E is read from a texture; otherwise the sparse emitters are
//                     added afterwards by the point pass (flow/emitters.vert and .frag)
//   HALF_STORAGE      the target is a half-float texture: round to nearest even here
//   IMAGE_LOAD        read the textures with imageLoad (bound as read-only images of
//                     formats LIGHT_FORMAT, FIELD_FORMAT), not texelFetch: the same
//                     exact integer addressing, about twice as fast on llvmpipe
// Every arithmetic result is `precise`: rounded once, no fused multiply-add.
#include "flow/common.glsl"

#ifdef IMAGE_LOAD
#define TEXTURE(format, unit) layout(format, binding = unit) readonly uniform image2D
#define READ(field, texel) imageLoad(field, texel)
#else
#define TEXTURE(format, unit) uniform sampler2D
#define READ(field, texel) texelFetch(field, texel, 0)
#endif

// each field as its texel columns of phase 0 .. PHASES - 1 (_0 .. _3), field f's
// phase k at unit f * PHASES + k (flowlight.backends.gl's unit table)
#if PHASES == 2
#define FIELD(format, name, f) TEXTURE(format, f##0) name##_0; TEXTURE(format, f##1) name##_1;
#else
#define FIELD(format, name, f) TEXTURE(format, f##0) name##_0; TEXTURE(format, f##1) name##_1; \
                               TEXTURE(format, f##2) name##_2; TEXTURE(format, f##3) name##_3;
#endif
// the unit of phase k of field f is U<f>k (a literal, as binding needs), #defined by
// flowlight.backends.gl from the table that binds the textures (texture_units)
FIELD(LIGHT_FORMAT, light, U0)
FIELD(FIELD_FORMAT, transmittance, U1)
#ifdef AXIS
#if DIMS == 3
FIELD(FIELD_FORMAT, axis_z, U2)
#endif
FIELD(FIELD_FORMAT, axis_y, U3)
FIELD(FIELD_FORMAT, axis_x, U4)
#endif
#ifdef DENSE_EMISSION
FIELD(EMISSION_FORMAT, emission, U5)
#endif
uniform float wn;               // (1 - sw) / |K|, rounded once to float32
uniform float wc;               // sw
uniform LIGHT sky;              // the boundary value (0 for dark; unused for clamp)

layout(location = 0) out vec4 result_0;  // the fragment's texel of phase 0
layout(location = 1) out vec4 result_1;  // phase 1
#if PHASES == 4
layout(location = 2) out vec4 result_2;
layout(location = 3) out vec4 result_3;
#define PHASE_SHIFT 2
#else
#define PHASE_SHIFT 1
#endif

// Reading a texel: `phase` (x % PHASES) is a constant once the fragment's calls of
// next_light() are inlined, so only one of the reads is compiled in.
#define READ_PART(name, texel, k) READ(name##_##k, ivec2((texel).x >> PHASE_SHIFT, (texel).y))
#if PHASES == 2
#define READ_AT(name, texel, phase) \
    (((phase) & 1) == 0 ? READ_PART(name, texel, 0) : READ_PART(name, texel, 1))
#else
#define READ_AT(name, texel, phase) \
    (((phase) & 3) == 0 ? READ_PART(name, texel, 0) : ((phase) & 3) == 1 ? READ_PART(name, texel, 1) \
     : ((phase) & 3) == 2 ? READ_PART(name, texel, 2) : READ_PART(name, texel, 3))
#endif

// The light of cell c + o, and a cell's value of a per-cell field (FETCH_SCALAR) or of
// the emission (FETCH_EMISSION); S is the phase of c's own texel.
#ifdef PACKED
#define FETCH(c, o) READ_AT(light, texel_of((c) + (o)), S + (o).x)
#define FETCH_SCALAR(field, c) READ_AT(field, texel_of(c), S)
#define FETCH_EMISSION(c) READ_AT(emission, texel_of(c), S)
#elif CHANNELS == 1
#define FETCH(c, o) READ_AT(light, texel_of((c) + (o)), S + (o).x).r
#define FETCH_SCALAR(field, c) READ_AT(field, texel_of(c), S).r
#define FETCH_EMISSION(c) READ_AT(emission, texel_of(c), S).r
#else
#define FETCH(c, o) READ_AT(light, texel_of((c) + (o)), S + (o).x)
#define FETCH_SCALAR(field, c) READ_AT(field, texel_of(c), S).r
#define FETCH_EMISSION(c) READ_AT(emission, texel_of(c), S)
#endif

// The boundary rule: outside the grid, L is 0 (dark), the nearest edge cell (clamp)
// or the sky colour. A neighbour outside the grid is a gutter texel (flow/common.glsl)
// that holds 0 (dark) or, across y and z, the edge cell (clamp). Across x a clamp
// neighbour is read from the edge cell itself: a gutter texel west or east of a row
// has another phase than its edge cell, so it cannot compute the edge cell's L'
// with reads whose texture is fixed where the shader is compiled. With a sky the
// shader selects the sky colour (a half texture could not hold it unrounded). No
// address is clamped per neighbour.
#if defined(BOUNDARY_SKY)
#define EDGE(value, centre) (value)
#else
#define EDGE(value, centre) (centre)
#endif

#ifndef PACKED
LIGHT neighbour(ivec3 c, ivec3 o, int S) {
    LIGHT value = FETCH(c, o);
#ifdef BOUNDARY_SKY
    ivec3 q = c + o;
    bool inside = all(greaterThanEqual(q, ivec3(0))) && all(lessThan(q, GRID));
    value = inside ? value : sky;
#elif defined(BOUNDARY_CLAMP)
    if (o.x != 0) {
        int x = c.x + o.x;
        value = x < 0 || x >= TILE_W ? FETCH(c, ivec3(0, o.y, o.z)) : value;
    }
#endif
    return value;
}
#else
// Four cells along x per texel: the x neighbours of lanes 0..3 are the lanes shifted
// by one, the end lanes taken from the texels west and east (a gutter texel at the
// ends of a row; past LAST_LANE in a row's last texel, padding lanes that hold 0 as
// the gutters do for dark; clamp and sky select the edge or sky value there).
LIGHT neighbour(ivec3 c, ivec3 o, int S) {
    ivec3 row = c + ivec3(0, o.y, o.z);
    LIGHT centre = FETCH(c, ivec3(0, o.y, o.z));
    LIGHT value = centre;
    if (o.x < 0) {
        LIGHT west = FETCH(c, ivec3(-1, o.y, o.z));
        value = vec4(west.w, centre.xyz);
#ifndef BOUNDARY_DARK
        value.x = row.x == 0 ? EDGE(sky.x, centre.x) : value.x;
#endif
    } else if (o.x > 0) {
        LIGHT east = FETCH(c, ivec3(1, o.y, o.z));
        value = vec4(centre.yzw, east.x);
#ifndef BOUNDARY_DARK
        value[LAST_LANE] = row.x == TILE_W - 1 ? EDGE(sky.x, centre[LAST_LANE]) : value[LAST_LANE];
#endif
    }
#ifdef BOUNDARY_SKY
    bool inside = all(greaterThanEqual(row.yz, ivec2(0))) && all(lessThan(row.yz, GRID.yz));
    value = inside ? value : sky;
#endif
    return value;
}
#endif

#ifdef HALF_STORAGE
// Round to the nearest half-float value, ties to even (numpy's float32 -> float16),
// so that the store into the half texture is exact: llvmpipe truncates there.
LIGHT to_half(LIGHT x) {
    // below 2^-14: half subnormals, multiples of 2^-24 (scaling by 2^24 is exact)
    precise LIGHT small = roundEven(x * 16777216.0) * (1.0 / 16777216.0);
#if defined(PACKED) || CHANNELS == 3
    uvec4 bits = floatBitsToUint(x);
    bits = (bits + 0x0fffu + ((bits >> 13) & 1u)) & 0xffffe000u;
    LIGHT normal = uintBitsToFloat(bits);
    normal = mix(normal, sign(x) * uintBitsToFloat(0x7f800000u), greaterThan(abs(normal), vec4(65504.0)));
    return mix(normal, small, lessThan(abs(x), vec4(1.0 / 16384.0)));
#else
    uint bits = floatBitsToUint(x);
    bits = (bits + 0x0fffu + ((bits >> 13) & 1u)) & 0xffffe000u;
    LIGHT normal = uintBitsToFloat(bits);
    normal = abs(normal) > 65504.0 ? sign(x) * uintBitsToFloat(0x7f800000u) : normal;
    return abs(x) < 1.0 / 16384.0 ? small : normal;
#endif
}
#endif

// L' of the texel of phase S that holds cell p and computes cell c (see main()).
vec4 next_light(ivec3 p, ivec3 c, int S) {

#ifdef AXIS
    // a_o: the product of A[c, k] over the axes o moves along, in increasing numpy
    // axis k (z, y, x), each multiplication rounded once.
    precise SCALAR a_y = FETCH_SCALAR(axis_y, c);
    precise SCALAR a_x = FETCH_SCALAR(axis_x, c);
    precise SCALAR a_yx = a_y * a_x;
#if DIMS == 3
    precise SCALAR a_z = FETCH_SCALAR(axis_z, c);
    precise SCALAR a_zy = a_z * a_y;
    precise SCALAR a_zx = a_z * a_x;
    precise SCALAR a_zyx = a_zy * a_x;
#define FACTOR(o) ((o).z != 0 ? ((o).y != 0 ? ((o).x != 0 ? a_zyx : a_zy) : ((o).x != 0 ? a_zx : a_z)) \
                              : ((o).y != 0 ? ((o).x != 0 ? a_yx : a_y) : a_x))
#else
#define FACTOR(o) ((o).y != 0 ? ((o).x != 0 ? a_yx : a_y) : a_x)
#endif
#define TERM(o) (FACTOR(o) * neighbour(c, o, S))
#else
#define TERM(o) neighbour(c, o, S)
#endif

    precise LIGHT s = LIGHT(0.0);
    precise LIGHT term;
#define ACCUMULATE(k, o) term = TERM(o); s = (k) == 0 ? term : s + term;
    NEIGHBOURHOOD(ACCUMULATE)

    precise LIGHT g = s * wn;
#ifdef CENTRE_WEIGHT
    g = g + FETCH(c, ivec3(0)) * wc;
#endif
    precise LIGHT next = FETCH_SCALAR(transmittance, c) * g;
#ifdef DENSE_EMISSION
    next = next + FETCH_EMISSION(c);
#endif
#ifdef HALF_STORAGE
    next = to_half(next);
#endif

#ifndef BOUNDARY_CLAMP
    bool cell = all(greaterThanEqual(p, ivec3(0))) && all(lessThan(p, GRID));
    next = cell ? next : LIGHT(0.0);
#endif

#if defined(PACKED) || CHANNELS == 3
    return next;
#else
    return vec4(next, 0.0, 0.0, 0.0);
#endif
}

void main() {
    // p: the cell of the fragment's phase-0 texel, outside the grid for a gutter texel, which
    // computes cell c: with clamp the nearest cell across y and z (the values of the
    // west and east gutters are not read, see neighbour()), else p itself, its result
    // replaced by 0 (its reads may fall outside the texture; they are discarded). The
    // texel of phase k is k cells east in the same tile (widths are multiples of
    // PHASES), so the texels share most of their reads.
    ivec3 p = cell_of(ivec2(gl_FragCoord.xy) * ivec2(PHASES, 1));
#ifdef BOUNDARY_CLAMP
    ivec3 c = ivec3(p.x, clamp(p.yz, ivec2(0), GRID.yz - 1));
#else
    ivec3 c = p;
#endif
    ivec3 east = ivec3(1, 0, 0);
    result_0 = next_light(p, c, 0);
    result_1 = next_light(p + east, c + east, 1);
#if PHASES == 4
    result_2 = next_light(p + 2 * east, c + 2 * east, 2);
    result_3 = next_light(p + 3 * east, c + 3 * east, 3);
#endif
}
