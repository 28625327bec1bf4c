// flowlight: one iteration of DESIGN.md's light propagation volumes, V to V'.
//
// Per cell c and channel, over the face offsets o in the order of K (the source
// s = c + o sends light along e = -o, world axis a, sign sg):
//     p0  = c00 * u0 + (sg * c0a) * u_a
//     p_a = (sg * ca0) * u0 + caa * u_a
//     p_t = ctt * u_t                      (the other axes)
//     p   = A(c, k) * p                    (AXIS)
//     S   = p, then S = S + p
//     V'  = T * S + J
// GEOMETRY (DESIGN.md "Occlusion, the geometry volume", step 4): before the five weights,
//     j = J(s) (0 outside the grid),  u = j + Phi_o(c) * (u - j)   coefficient by coefficient
// with Phi_o(c) from the textures phi_0 (faces 0..3 of the order below) and, in 3D, phi_1
// (faces 4, 5 in .xy). Every arithmetic result is `precise`: rounded once, no fused
// multiply-add.
//
// One RGBA texture per channel holds (v0, vx, vy, vz) (2D: (v0, vx, vy, 0)); 3D volumes
// lie on the sliced atlas (DESIGN.md, plain layout, COLS tiles a row, texture row = atlas
// row). Cells are addressed exactly with texelFetch; the boundary is written out:
//   DIMS 2 or 3; CHANNELS 1 or 3; BOUNDARY_CLAMP (else dark, or sky through `sky`);
//   AXIS (the texture `axis`, A for numpy axes 0.. in r, g, b); GEOMETRY (phi_0, phi_1).

uniform sampler2D light_0;
#if CHANNELS == 3
uniform sampler2D light_1;
uniform sampler2D light_2;
#endif
uniform sampler2D injection_0;
#if CHANNELS == 3
uniform sampler2D injection_1;
uniform sampler2D injection_2;
#endif
uniform sampler2D transmittance;
#ifdef AXIS
uniform sampler2D axis;
#endif
#ifdef GEOMETRY
uniform sampler2D phi_0;
#if DIMS == 3
uniform sampler2D phi_1;
#endif
#endif
uniform ivec3 grid;     // (nx, ny, nz); nz = 1 in 2D
uniform vec3 sky_u0;    // K0 * sky per channel (0 for dark)
uniform float c00;
uniform float c0a;
uniform float ca0;
uniform float caa;
uniform float ctt;

layout(location = 0) out vec4 result_0;
#if CHANNELS == 3
layout(location = 1) out vec4 result_1;
layout(location = 2) out vec4 result_2;
#endif

ivec2 texel_of(ivec3 cell) {
    // the plain sliced atlas: slice z at tile column z % COLS, tile row z / COLS
    return ivec2((cell.z % COLS) * grid.x + cell.x, (cell.z / COLS) * grid.y + cell.y);
}

vec4 fetch(sampler2D field, ivec3 cell) {
    return texelFetch(field, texel_of(cell), 0);
}

// the neighbour's coefficients of channel ch, or the boundary value outside
vec4 neighbour(sampler2D field, ivec3 cell, ivec3 offset, float sky) {
    ivec3 q = cell + offset;
    bool inside = all(greaterThanEqual(q, ivec3(0))) && all(lessThan(q, grid));
#ifdef BOUNDARY_CLAMP
    return fetch(field, clamp(q, ivec3(0), grid - 1));
#else
    return inside ? fetch(field, q) : vec4(sky, 0.0, 0.0, 0.0);
#endif
}

// what travels from the source c + offset into c: V(s), or with GEOMETRY its travelled
// light V(s) - J(s) attenuated by the face's phi, the injection's first step left free
vec4 incoming(sampler2D light, sampler2D injection, ivec3 cell, ivec3 offset, float sky, float phi) {
    vec4 u = neighbour(light, cell, offset, sky);
#ifdef GEOMETRY
    ivec3 q = cell + offset;
    bool inside = all(greaterThanEqual(q, ivec3(0))) && all(lessThan(q, grid));
    vec4 j = inside ? fetch(injection, q) : vec4(0.0);
    precise vec4 d = u - j;
    precise vec4 m = phi * d;
    precise vec4 r = j + m;
    return r;
#else
    return u;
#endif
}

// one face term: a the coefficient of the axis it moves along (1 x, 2 y, 3 z), sg its sign
void face_term(inout vec4 S, vec4 u, int a, float sg, float af, bool first) {
    precise vec4 p;
    precise float sc0a = sg * c0a;
    precise float sca0 = sg * ca0;
    float ua = u[a];
    precise float q0 = c00 * u.x;
    precise float q1 = sc0a * ua;
    p.x = q0 + q1;
    precise float r0 = sca0 * u.x;
    precise float r1 = caa * ua;
    precise float pa = r0 + r1;
    precise float py = ctt * u.y;
    precise float pz = ctt * u.z;
    precise float pw = ctt * u.w;
    p.y = a == 1 ? pa : py;
    p.z = a == 2 ? pa : pz;
    p.w = a == 3 ? pa : pw;
#ifdef AXIS
    precise vec4 scaled = af * p;
    p = scaled;
#endif
    precise vec4 sum = S + p;
    S = first ? p : sum;
}

// the face offsets in DESIGN.md's order (flowlight.model.config.neighbourhood), each with
// its coefficient, sign, axis transmittance and phi (the same order: phi[i] is face i's)
#if DIMS == 3
#define FACES(X) X(ivec3(0, 0, -1), 3, 1.0, af.x, true, phi[0]) X(ivec3(0, -1, 0), 2, 1.0, af.y, false, phi[1]) \
    X(ivec3(-1, 0, 0), 1, 1.0, af.z, false, phi[2]) X(ivec3(1, 0, 0), 1, -1.0, af.z, false, phi[3]) \
    X(ivec3(0, 1, 0), 2, -1.0, af.y, false, phi[4]) X(ivec3(0, 0, 1), 3, -1.0, af.x, false, phi[5])
#else
#define FACES(X) X(ivec3(0, -1, 0), 2, 1.0, af.x, true, phi[0]) X(ivec3(-1, 0, 0), 1, 1.0, af.y, false, phi[1]) \
    X(ivec3(1, 0, 0), 1, -1.0, af.y, false, phi[2]) X(ivec3(0, 1, 0), 2, -1.0, af.x, false, phi[3])
#endif

vec4 cell_rule(sampler2D light, sampler2D injection, ivec3 cell, float t, vec3 af, float phi[2 * DIMS], float sky) {
    vec4 S = vec4(0.0);
#define TERM(offset, a, sg, factor, first, face) \
    face_term(S, incoming(light, injection, cell, offset, sky, face), a, sg, factor, first);
    FACES(TERM)
#undef TERM
    precise vec4 ts = t * S;
    precise vec4 v = ts + fetch(injection, cell);
    return v;
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec3 cell = ivec3(texel.x % grid.x, texel.y % grid.y, (texel.y / grid.y) * COLS + texel.x / grid.x);
    if (cell.z >= grid.z) {  // an unused tile of the atlas
        result_0 = vec4(0.0);
#if CHANNELS == 3
        result_1 = vec4(0.0);
        result_2 = vec4(0.0);
#endif
        return;
    }
    float t = fetch(transmittance, cell).x;
#ifdef AXIS
    vec3 af = fetch(axis, cell).xyz;   // A for numpy axes 0, 1[, 2]
#else
    vec3 af = vec3(1.0);
#endif
    float phi[2 * DIMS];
#ifdef GEOMETRY
    vec4 phi_a = fetch(phi_0, cell);
    phi[0] = phi_a.x; phi[1] = phi_a.y; phi[2] = phi_a.z; phi[3] = phi_a.w;
#if DIMS == 3
    vec4 phi_b = fetch(phi_1, cell);
    phi[4] = phi_b.x; phi[5] = phi_b.y;
#endif
#else
    for (int i = 0; i < 2 * DIMS; ++i) {
        phi[i] = 1.0;  // unused: the cell rule passes V(s) as it is
    }
#endif
    result_0 = cell_rule(light_0, injection_0, cell, t, af, phi, sky_u0.x);
#if CHANNELS == 3
    result_1 = cell_rule(light_1, injection_1, cell, t, af, phi, sky_u0.y);
    result_2 = cell_rule(light_2, injection_2, cell, t, af, phi, sky_u0.z);
#endif
}
