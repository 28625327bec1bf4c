// flowlight: one iteration of DESIGN.md's rule, V (texture `light`) to V' (the target).
//
//     s  = a_0 * L(c + o_0);  s = s + a_k * L(c + o_k)   in the order of K
//     G  = s * wn  (+ L(c) * wc when the scene has a centre weight)
//     L' = T * G + E
//
// Specialised by gl.py with #defines, so that what a scene does not use is compiled
// out rather than tested per cell:
//   NEIGHBOURHOOD(X)  X(k, ivec3(dx, dy, dz)) for each offset, in config.offsets order
//   AXIS              the scene has axis transmittance (textures axis_z, axis_y, axis_x)
//   CENTRE_WEIGHT     self_weight > 0
//   DENSE_EMISSION    E is read from a texture; otherwise the sparse emitters are
//                     added afterwards by the point pass (emitters_*.glsl)
//   HALF_STORAGE      the target is a half-float texture: round to nearest even here
//   IMAGE_LOAD        read the textures with imageLoad (bound as read-only images of
//                     formats LIGHT_FORMAT, FIELD_FORMAT), not texelFetch: the same
//                     exact integer addressing, about twice as fast on llvmpipe
// Every arithmetic result is `precise`: rounded once, no fused multiply-add.

#ifdef IMAGE_LOAD
#define TEXTURE(format, unit) layout(format, binding = unit) readonly uniform image2D
#define READ(field, texel) imageLoad(field, texel)
#else
#define TEXTURE(format, unit) uniform sampler2D
#define READ(field, texel) texelFetch(field, texel, 0)
#endif

TEXTURE(LIGHT_FORMAT, 0) light;
TEXTURE(FIELD_FORMAT, 1) transmittance;
#ifdef AXIS
#if DIMS == 3
TEXTURE(FIELD_FORMAT, 2) axis_z;
#endif
TEXTURE(FIELD_FORMAT, 3) axis_y;
TEXTURE(FIELD_FORMAT, 4) axis_x;
#endif
#ifdef DENSE_EMISSION
TEXTURE(EMISSION_FORMAT, 5) emission;
#endif
uniform float wn;               // (1 - sw) / |K|, rounded once to float32
uniform float wc;               // sw
uniform LIGHT sky;              // the boundary value (0 for dark; unused for clamp)

out vec4 result;

// the texel of cell c + o
#define TEXEL_AT(c, o) texel_of((c) + (o))

// The light of cell c + o, and a cell's value of a per-cell field (FETCH_SCALAR) or of
// the emission (FETCH_EMISSION).
#ifdef PACKED
#define FETCH(c, o) READ(light, TEXEL_AT(c, o))
#define FETCH_SCALAR(field, c) READ(field, TEXEL_AT(c, ivec3(0)))
#define FETCH_EMISSION(c) READ(emission, TEXEL_AT(c, ivec3(0)))
#elif CHANNELS == 1
#define FETCH(c, o) READ(light, TEXEL_AT(c, o)).r
#define FETCH_SCALAR(field, c) READ(field, TEXEL_AT(c, ivec3(0))).r
#define FETCH_EMISSION(c) READ(emission, TEXEL_AT(c, ivec3(0))).r
#else
#define FETCH(c, o) READ(light, TEXEL_AT(c, o))
#define FETCH_SCALAR(field, c) READ(field, TEXEL_AT(c, ivec3(0))).r
#define FETCH_EMISSION(c) READ(emission, TEXEL_AT(c, ivec3(0)))
#endif

// The boundary rule: outside the grid, L is 0 (dark), the nearest edge cell (clamp)
// or the sky colour. A neighbour outside the grid is a gutter texel (flow_common.glsl),
// which holds 0 or the edge cell; with a sky the shader selects the sky colour there
// (a half texture could not hold it unrounded). No address is clamped per neighbour.
#ifndef PACKED
LIGHT neighbour(ivec3 c, ivec3 o) {
    LIGHT value = FETCH(c, o);
#ifdef BOUNDARY_SKY
    ivec3 q = c + o;
    bool inside = all(greaterThanEqual(q, ivec3(0))) && all(lessThan(q, GRID));
    value = inside ? value : sky;
#endif
    return value;
}
#else
// Four cells along x per texel: the x neighbours of lanes 0..3 are the lanes shifted
// by one, the end lanes taken from the texels west and east (a gutter texel at the
// ends of a row; past LAST_LANE in a row's last texel, padding lanes that hold the
// boundary value as the gutters do).
LIGHT neighbour(ivec3 c, ivec3 o) {
    ivec3 row = c + ivec3(0, o.y, o.z);
    LIGHT centre = FETCH(c, ivec3(0, o.y, o.z));
    LIGHT value = centre;
    if (o.x < 0) {
        LIGHT west = FETCH(c, ivec3(-1, o.y, o.z));
        value = vec4(west.w, centre.xyz);
#ifdef BOUNDARY_SKY
        value.x = row.x == 0 ? sky.x : value.x;
#endif
    } else if (o.x > 0) {
        LIGHT east = FETCH(c, ivec3(1, o.y, o.z));
        value = vec4(centre.yzw, east.x);
#ifdef BOUNDARY_SKY
        value[LAST_LANE] = row.x == TILE_W - 1 ? sky.x : value[LAST_LANE];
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

void main() {
    // p: the cell this texel holds, outside the grid for a gutter texel, which
    // computes its nearest cell c (the clamp boundary keeps that, dark a 0)
    ivec3 p = cell_of(ivec2(gl_FragCoord.xy));
    ivec3 c = clamp(p, ivec3(0), GRID - 1);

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
#define TERM(o) (FACTOR(o) * neighbour(c, o))
#else
#define TERM(o) neighbour(c, o)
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
    next = all(equal(p, c)) ? next : LIGHT(0.0);
#elif defined(PACKED)
    // the lanes a neighbour reads past a row's end repeat the row's last cell: every
    // lane of the east gutter texel and the padding lanes, and the west gutter's cell 0
    const bvec4 padding = bvec4(0 > LAST_LANE, 1 > LAST_LANE, 2 > LAST_LANE, 3 > LAST_LANE);
    LIGHT last = LIGHT(next[LAST_LANE]);
    next = p.x < 0 ? LIGHT(next.x) : p.x >= TILE_W ? last : c.x == TILE_W - 1 ? mix(next, last, padding) : next;
#endif

#if defined(PACKED) || CHANNELS == 3
    result = next;
#else
    result = vec4(next, 0.0, 0.0, 0.0);
#endif
}
