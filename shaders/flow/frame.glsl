// flowlight: the resident frame's shared part (flow/frame_*.frag): reading a field at
// any cell of the unpacked atlas, and direct light by the exact grid traversal. The
// same rules as kernels/frame.cl and the host reference (flowlight.light.traversal,
// flowlight.light.direct); records as flowlight.model.frame lays them out, read through
// its #defines (frame_defines: LIGHT_WIDTH, the field offsets LIGHT_KIND .. OBJECT_B,
// the kinds LIGHT_POINT .. OBJECT_BOX, COVERAGE_SAMPLES), never as literal numbers.
//
// Defines (besides flow/common.glsl's, from the GL backend): MAX_LIGHTS, MAX_OBJECTS,
// and model.frame's layout.
// A fragment computes the PHASES texels (PHASES * i + k, y) of its row, as the flow does.
#include "flow/common.glsl"

#define BLOCKED 1e30
#define PI_F 3.14159265358979323846

#ifndef LIGHT_WIDTH
#error "the host passes the record layout (flowlight.model.frame.frame_defines)"
#endif

// A record is WIDTH / 4 vec4s (std140); field f of row k, and three fields from f on.
#define FIELD_OF(rows, width, k, f) rows[((width) / 4) * (k) + (f) / 4][(f) % 4]
#define LIGHT_AT(k, f) FIELD_OF(light_rows, LIGHT_WIDTH, k, f)
#define LIGHT_VEC3(k, f) vec3(LIGHT_AT(k, f), LIGHT_AT(k, (f) + 1), LIGHT_AT(k, (f) + 2))

layout(std140) uniform Lights { vec4 light_rows[(LIGHT_WIDTH / 4) * MAX_LIGHTS]; };
uniform int nlights;

#if PHASES == 2
#define FIELD_SAMPLERS(name) uniform sampler2D name##_0; uniform sampler2D name##_1;
#define FETCH_PHASE(name, k, p) ((k) == 0 ? texelFetch(name##_0, p, 0) : texelFetch(name##_1, p, 0))
#else
#define FIELD_SAMPLERS(name) uniform sampler2D name##_0; uniform sampler2D name##_1; \
                             uniform sampler2D name##_2; uniform sampler2D name##_3;
#define FETCH_PHASE(name, k, p) ((k) == 0 ? texelFetch(name##_0, p, 0) : (k) == 1 ? texelFetch(name##_1, p, 0) \
                                 : (k) == 2 ? texelFetch(name##_2, p, 0) : texelFetch(name##_3, p, 0))
#endif
// a field's texel (atlas coordinates) and a cell's value
#define FETCH_TEXEL(name, texel) FETCH_PHASE(name, (texel).x % PHASES, ivec2((texel).x / PHASES, (texel).y))
#define FETCH_CELL(name, cell) FETCH_TEXEL(name, texel_of(cell))

FIELD_SAMPLERS(transmittance)

float tau_at(ivec3 cell) {
    float t = FETCH_CELL(transmittance, cell).r;
    return t > 0.0 ? -log(t) : BLOCKED;
}

int flat_of(ivec3 c) { return (c.z * NY + c.y) * TILE_W + c.x; }

// optical_depths' traversal from p to q; ties to z, then y, then x. It stops once the
// depth passes DEPTH_OPAQUE, where exp(-depth) is already 0 in float32 (kernels/frame.cl).
// With CLEAR (the flow's own frame passes), it jumps across clear cells as
// kernels/frame.cl does, the same float32 values: `clear` holds, per octant (bit 0: +x,
// 1: +y, 2: +z, stacked along z) and cell, how many cells ahead of it are clear of the
// static scene's absorbing ones (backends/clear.py clear_distance); the objects
// change T only in the box [box_lo, box_hi) (empty when box_hi <= box_lo).
#define DEPTH_OPAQUE 110.0
#ifdef CLEAR
uniform highp usampler3D clear;
uniform ivec3 box_lo;
uniform ivec3 box_hi;
int clear_at(ivec3 c, int octant) {
    int k = int(texelFetch(clear, ivec3(c.x, c.y, c.z + octant * NZ), 0).r);
    if (all(greaterThan(box_hi, box_lo))) {
        ivec3 gap = max(max(box_lo - c, c - (box_hi - 1)), ivec3(0));
        k = min(k, max(max(gap.x, gap.y), gap.z));
    }
    return k;
}
#endif
float traverse(vec3 p, vec3 q, int skip, bool count_start) {
    vec3 d = q - p;
    float len = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (!(len > 0.0)) return 0.0;
    const float INF = 1.0 / 0.0;
    ivec3 cell = ivec3(floor(p));
    ivec3 hi = GRID - 1;
    int start = flat_of(clamp(cell, ivec3(0), hi));
    ivec3 st = ivec3(sign(d));
    vec3 inv = vec3(d.x != 0.0 ? 1.0 / abs(d.x) : INF, d.y != 0.0 ? 1.0 / abs(d.y) : INF, d.z != 0.0 ? 1.0 / abs(d.z) : INF);
    vec3 cf = vec3(cell);
    vec3 boundary = vec3(st.x > 0 ? cf.x + 1.0 : cf.x, st.y > 0 ? cf.y + 1.0 : cf.y, st.z > 0 ? cf.z + 1.0 : cf.z);
    vec3 t_max = vec3(d.x != 0.0 ? (boundary.x - p.x) / d.x : INF, d.y != 0.0 ? (boundary.y - p.y) / d.y : INF,
                      d.z != 0.0 ? (boundary.z - p.z) / d.z : INF);
    float depth = 0.0, t_now = 0.0;
#ifdef CLEAR
    int octant = (st.x > 0 ? 1 : 0) + (st.y > 0 ? 2 : 0) + (st.z > 0 ? 4 : 0);
#endif
    for (int n = 0; n < TILE_W + NY + NZ + 8; ++n) {
#ifdef CLEAR
        int k = all(greaterThanEqual(cell, ivec3(0))) && all(lessThanEqual(cell, hi)) ? clear_at(cell, octant) : 0;
        if (k > 0) {  // the crossing that leaves the clear cells: the k-th from here on some axis
            vec3 o = t_max;
            for (int m = 1; m < k; ++m) o += inv;
            bool out_z = o.z <= o.y && o.z <= o.x;
            bool out_y = !out_z && o.y <= o.x;
            float t_out = out_z ? o.z : out_y ? o.y : o.x;
            if (t_out >= 1.0) break;  // the path ends among clear cells
            // every other axis crosses as often as it does before it (ties: z, y, x)
            if (out_z) { cell.z += st.z * k; t_max.z = o.z + inv.z; }
            else while (t_max.z <= t_out) { cell.z += st.z; t_max.z += inv.z; }
            if (out_y) { cell.y += st.y * k; t_max.y = o.y + inv.y; }
            else while (out_z ? t_max.y < t_out : t_max.y <= t_out) { cell.y += st.y; t_max.y += inv.y; }
            if (!out_z && !out_y) { cell.x += st.x * k; t_max.x = o.x + inv.x; }
            else while (t_max.x < t_out) { cell.x += st.x; t_max.x += inv.x; }
            t_now = t_out;
            continue;
        }
#endif
        float t_next = min(min(min(t_max.x, t_max.y), t_max.z), 1.0);
        ivec3 c = clamp(cell, ivec3(0), hi);
        int f = flat_of(c);
        float seg = (t_next - t_now) * len;
        if (f != skip && (count_start || f != start)) depth += tau_at(c) * seg;
        t_now = t_next;
        if (t_next >= 1.0 || depth > DEPTH_OPAQUE) break;
        if (t_max.z <= t_max.y && t_max.z <= t_max.x) { cell.z += st.z; t_max.z += inv.z; }
        else if (t_max.y <= t_max.x) { cell.y += st.y; t_max.y += inv.y; }
        else { cell.x += st.x; t_max.x += inv.x; }
    }
    return depth;
}

// acos to about 2e-8 rad (Abramowitz and Stegun 4.4.46): GLSL's own acos has no
// precision requirement worth the name (llvmpipe's measured 1e-4 rad off, 5e-4 of a
// spot's cone factor at its soft edge)
float exact_acos(float x) {
    float a = abs(x);
    float p = -0.0012624911;
    p = p * a + 0.0066700901;
    p = p * a - 0.0170881256;
    p = p * a + 0.0308918810;
    p = p * a - 0.0501743046;
    p = p * a + 0.0889789874;
    p = p * a - 0.2145988016;
    p = p * a + 1.5707963050;
    float r = sqrt(1.0 - a) * p;
    return x < 0.0 ? PI_F - r : r;
}

// light k arriving at q, as a factor of its colour; towards: the unit vector to it
// How far from q (inside the grid) along the unit vector t the grid box [0, GRID] is left.
float box_exit(vec3 q, vec3 t) {
    const float INF = 1.0 / 0.0;
    vec3 extent = vec3(GRID);
    float ex = t.x > 0.0 ? (extent.x - q.x) / t.x : t.x < 0.0 ? -q.x / t.x : INF;
    float ey = t.y > 0.0 ? (extent.y - q.y) / t.y : t.y < 0.0 ? -q.y / t.y : INF;
#if DIMS == 3
    float ez = t.z > 0.0 ? (extent.z - q.z) / t.z : t.z < 0.0 ? -q.z / t.z : INF;
#else
    float ez = INF;
#endif
    return min(min(ex, ey), ez);
}

// Whether p lies in the grid box [0, GRID] (its faces included), as the host's traversal asks.
bool in_grid_box(vec3 p) {
    vec3 extent = vec3(GRID);
    bool xy = p.x >= 0.0 && p.y >= 0.0 && p.x <= extent.x && p.y <= extent.y;
#if DIMS == 3
    return xy && p.z >= 0.0 && p.z <= extent.z;
#else
    return xy;
#endif
}

float reaching(int k, vec3 q, int skip, out vec3 towards) {
    int kind = int(LIGHT_AT(k, LIGHT_KIND));
    if (kind == LIGHT_SUN) {
        vec3 t = LIGHT_VEC3(k, LIGHT_DIRECTION);
        vec3 source = q + t * box_exit(q, t);
        towards = t;
        return exp(-traverse(source, q, skip, true));
    }
    vec3 p = LIGHT_VEC3(k, LIGHT_POSITION);
    vec3 delta = q - p;
    float r = sqrt(delta.x * delta.x + delta.y * delta.y + delta.z * delta.z);
    towards = vec3(0.0);
    if (!(r > 0.0)) return 0.0;
#if DIMS == 3
    float spread = 1.0 / (4.0 * PI_F * r * r);
#else
    float spread = 1.0 / (2.0 * PI_F * r);
#endif
    towards = -delta / r;
    if (kind == LIGHT_SPOT) {
        vec3 axis = LIGHT_VEC3(k, LIGHT_DIRECTION);
        vec3 o = delta / r;
        float c = clamp(o.x * axis.x + o.y * axis.y + o.z * axis.z, -1.0, 1.0);
        float angle = degrees(exact_acos(c));
        // the cone's edge (DESIGN.md "The lit frame"): the cone field reaches
        // CONE_MARGIN (1e-3 degrees) past it, so a direction exactly on it is inside
        spread *= clamp((LIGHT_AT(k, LIGHT_CONE) - angle) / LIGHT_AT(k, LIGHT_CONE + 1), 0.0, 1.0);
    }
    if (spread == 0.0) return 0.0;
    // nothing outside the grid absorbs: the path from where it enters the grid, first
    // cell counted (the host's clip_to_grid)
    if (!in_grid_box(p)) return spread * exp(-traverse(q + towards * box_exit(q, towards), q, skip, true));
    return spread * exp(-traverse(p, q, skip, false));
}

vec3 light_colour(int k) {
    return LIGHT_VEC3(k, LIGHT_COLOUR);
}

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

bool is_cell(ivec3 c) { return all(greaterThanEqual(c, ivec3(0))) && all(lessThan(c, GRID)); }

// the cell of texel (PHASES * column + k, row) of this fragment
ivec3 fragment_cell(int k) {
    ivec2 texel = ivec2(PHASES * int(gl_FragCoord.x) + k, int(gl_FragCoord.y));
    return cell_of(texel);
}
ivec2 fragment_texel(int k) { return ivec2(PHASES * int(gl_FragCoord.x) + k, int(gl_FragCoord.y)); }

layout(location = 0) out vec4 result_0;
layout(location = 1) out vec4 result_1;
#if PHASES == 4
layout(location = 2) out vec4 result_2;
layout(location = 3) out vec4 result_3;
#endif
#if PHASES == 2
#define FOR_PHASES(F) result_0 = F(0); result_1 = F(1);
#else
#define FOR_PHASES(F) result_0 = F(0); result_1 = F(1); result_2 = F(2); result_3 = F(3);
#endif
