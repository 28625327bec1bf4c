// flowlight: the lpv's geometry volume built on the device from the transmittance T, in
// DESIGN.md's three steps ("Occlusion, the geometry volume"; the host's
// flowlight.model.geometry), one pass each, chosen by PASS:
//
//   PASS 1, face differences: on the corner atlas, per corner q and world axis a, the face
//     of axis a at plane q_a between the cells q - e_a and q (the cells q along the other
//     axes): Delta_a = T(q) - T(q - e_a), 0 on the grid's border planes and past the grid
//     along the other axes; (Delta_x, Delta_y[, Delta_z]) in r, g[, b].
//   PASS 2, corners: on the corner atlas, per corner q and numpy axis k (world a = DIMS-1-k),
//     over its N = 2^(DIMS-1) faces of axis a (plane q_a, cells q_j - 1 and q_j along each
//     other axis j, lexicographic in numpy axis order, a face outside the grid 0): s_k their
//     sum, a_k the sum of their |Delta|, left to right; G0 = g0 * (a_0 + a_1 [+ a_2]) and
//     G_a = g1 * s_k, stored (G0, Gx, Gy[, Gz]).
//   PASS 3, Phi: on the lpv's cell atlas, per cell c and face offset o in the rule's order
//     (world axis a, step +-1; sg = -step): over the face's N corners (plane c_a, or c_a + 1
//     for a step of +1; c_j and c_j + 1 along the others, lexicographic) b0 the sum of G0
//     and ba of G_a; B = (b0 + sg * ba) * inv (inv = 1/N), Phi = 1 - min(max(B, 0), 1);
//     faces 0..3 into result_0, in 3D faces 4, 5 into result_1's r, g.
//
// Sums and products left to right, each `precise`: rounded once, no fused multiply-add.
// The cell atlas: grid (nx, ny, nz; nz = 1 in 2D), COLS tile columns; the corner atlas:
// cgrid = grid + 1 along each of the DIMS axes, CCOLS tile columns (DESIGN.md's plain
// sliced atlas, no gutters). Cells are addressed with texelFetch.

uniform ivec3 grid;
uniform ivec3 cgrid;
#if PASS == 1
uniform sampler2D transmittance;  // .x, on the cell atlas
#elif PASS == 2
uniform sampler2D faces;          // PASS 1's output
uniform float g0;
uniform float g1;
#else
uniform sampler2D corners;        // PASS 2's output
uniform float inv;
#endif

layout(location = 0) out vec4 result_0;
#if PASS == 3 && DIMS == 3
layout(location = 1) out vec4 result_1;
#endif

ivec2 cell_texel(ivec3 cell) {
    return ivec2((cell.z % COLS) * grid.x + cell.x, (cell.z / COLS) * grid.y + cell.y);
}

ivec2 corner_texel(ivec3 q) {
    return ivec2((q.z % CCOLS) * cgrid.x + q.x, (q.z / CCOLS) * cgrid.y + q.y);
}

// the other world axes of world axis a in numpy axis order (the higher world axis first)
#if DIMS == 3
#define OTHER_HI(a) ((a) == 2 ? 1 : 2)
#define OTHER_LO(a) ((a) == 0 ? 1 : 0)
#else
#define OTHER_HI(a) (1 - (a))
#endif

#if PASS == 1
float transmittance_at(ivec3 cell) {
    return texelFetch(transmittance, cell_texel(cell), 0).x;
}

// Delta_a of the face at plane q_a between q - e_a and q, T(q) given
float delta(ivec3 q, int a, float tq) {
    ivec3 low = q;
    low[a] -= 1;
    if (q[a] == 0) {
        return 0.0;
    }
    precise float d = tq - transmittance_at(low);
    return d;
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec3 q = ivec3(texel.x % cgrid.x, texel.y % cgrid.y, (texel.y / cgrid.y) * CCOLS + texel.x / cgrid.x);
    result_0 = vec4(0.0);
    if (q.z >= cgrid.z || !all(lessThan(q, grid))) {  // an unused tile, or past the grid along an axis
        return;
    }
    float tq = transmittance_at(q);
    result_0.x = delta(q, 0, tq);
    result_0.y = delta(q, 1, tq);
#if DIMS == 3
    result_0.z = delta(q, 2, tq);
#endif
}

#elif PASS == 2
float face(ivec3 f, int a) {  // Delta_a of the face at f, 0 outside the grid
    return all(greaterThanEqual(f, ivec3(0))) ? texelFetch(faces, corner_texel(f), 0)[a] : 0.0;
}

// s and a of corner q's faces of world axis a
void sums(ivec3 q, int a, out float s_out, out float a_out) {
    precise float s = 0.0;
    precise float m = 0.0;
    for (int n = 0; n < (1 << (DIMS - 1)); ++n) {
        ivec3 f = q;
#if DIMS == 3
        f[OTHER_HI(a)] += (n >> 1) - 1;
        f[OTHER_LO(a)] += (n & 1) - 1;
#else
        f[OTHER_HI(a)] += n - 1;
#endif
        float d = face(f, a);
        precise float ns = s + d;
        precise float nm = m + abs(d);
        s = n == 0 ? d : ns;
        m = n == 0 ? abs(d) : nm;
    }
    s_out = s;
    a_out = m;
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec3 q = ivec3(texel.x % cgrid.x, texel.y % cgrid.y, (texel.y / cgrid.y) * CCOLS + texel.x / cgrid.x);
    result_0 = vec4(0.0);
    if (q.z >= cgrid.z) {
        return;
    }
    float s0, a0, s1, a1;
    sums(q, DIMS - 1, s0, a0);  // numpy axis 0
    sums(q, DIMS - 2, s1, a1);  // numpy axis 1
    precise float total = a0 + a1;
#if DIMS == 3
    float s2, a2;
    sums(q, 0, s2, a2);         // numpy axis 2
    precise float total3 = total + a2;
    total = total3;
    precise float gx = g1 * s2;
    precise float gy = g1 * s1;
    precise float gz = g1 * s0;
    result_0.w = gz;
#else
    precise float gx = g1 * s1;
    precise float gy = g1 * s0;
#endif
    precise float gg = g0 * total;
    result_0.x = gg;
    result_0.y = gx;
    result_0.z = gy;
}

#else
// Phi of the face of cell c towards the source c + step e_a, from the cell's corners g
// (corner c + (dx, dy, dz) at index dx + 2 dy + 4 dz)
float phi(vec4 g[1 << DIMS], int a, int step) {
    precise float b0 = 0.0;
    precise float ba = 0.0;
    for (int n = 0; n < (1 << (DIMS - 1)); ++n) {
        int plane = step > 0 ? 1 : 0;
#if DIMS == 3
        int i = (plane << a) | ((n >> 1) << OTHER_HI(a)) | ((n & 1) << OTHER_LO(a));
#else
        int i = (plane << a) | (n << OTHER_HI(a));
#endif
        precise float n0 = b0 + g[i].x;
        precise float na = ba + g[i][1 + a];
        b0 = n == 0 ? g[i].x : n0;
        ba = n == 0 ? g[i][1 + a] : na;
    }
    float directed = step > 0 ? -ba : ba;  // sg * ba, sg = -step: exact
    precise float sum = b0 + directed;
    precise float b = sum * inv;
    precise float p = 1.0 - min(max(b, 0.0), 1.0);
    return p;
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec3 c = ivec3(texel.x % grid.x, texel.y % grid.y, (texel.y / grid.y) * COLS + texel.x / grid.x);
    result_0 = vec4(0.0);
#if DIMS == 3
    result_1 = vec4(0.0);
    if (c.z >= grid.z) {
        return;
    }
#endif
    vec4 g[1 << DIMS];
    for (int i = 0; i < (1 << DIMS); ++i) {
        g[i] = texelFetch(corners, corner_texel(c + ivec3(i & 1, (i >> 1) & 1, i >> 2)), 0);
    }
#if DIMS == 3
    result_0 = vec4(phi(g, 2, -1), phi(g, 1, -1), phi(g, 0, -1), phi(g, 0, 1));
    result_1.xy = vec2(phi(g, 1, 1), phi(g, 2, 1));
#else
    result_0 = vec4(phi(g, 1, -1), phi(g, 0, -1), phi(g, 0, 1), phi(g, 1, 1));
#endif
}
#endif
