/* flowlight: one frame of a dynamic scene on the device (docs/bounce.md's rules, the
   host reference is flowlight.light.direct and flowlight.model.objects).

     objects        T = T0 * prod (1 - coverage * opacity), tau = -ln T (1e30 if solid),
                    over the cells the objects can touch (a global offset)
     emission       E = E_scene + the bounce of every exposed face around each open
                    cell (a gather: each open cell adds its own faces, no atomics)
                    [+ further bounce albedo * wn * L] ; the direct light of each face
                    by the exact grid traversal (traverse(), optical_depths' rule);
                    faces only inside the objects' box (a global offset: the cells
                    whose exposure objects can change)
     emission_exposed   the same at the listed cells in front of the static scene's
                    exposed faces, outside that box (one work-item a listed cell)
     scratch_add    E += the scratchpad's few cells (unique cells: no atomics)
     scratch_restore    E = E_scene at last frame's scratchpad cells (without FURTHER
                    the host writes the emission again only where something changed)
     direct_cells   the direct light at every open cell's centre (for the renderer)

   Defines: DIMS (2, 3), CHANNELS (1, 3), ALBEDO (the scene has an albedo: bounce),
   FURTHER (further bounces: reads the light),
   RECORD_FACES (tests: each face's received light into a buffer (2 DIMS, C, N)).
   Records: flowlight.model.frame lays them out and passes the layout as #defines
   (frame_defines: LIGHT_WIDTH floats a light, OBJECT_WIDTH an object, each field's
   offset LIGHT_KIND .. OBJECT_B, the kinds LIGHT_POINT .. OBJECT_BOX, COVERAGE_SAMPLES);
   no offset or kind is written here as a number.
   Everything is float32 (the host reference computes in float64: the tests' tolerance
   says why they still agree). Cells are (x, y, z), z = 0 in 2D; flat j = (z ny + y) nx + x. */

#pragma OPENCL FP_CONTRACT OFF

#include "padded.h"

#ifndef LIGHT_WIDTH
#error "the host passes the record layout (flowlight.model.frame.frame_defines)"
#endif
/* an object's coverage of a cell: COVERAGE_SAMPLES per axis */
#define CELL_SAMPLES (DIMS == 3 ? COVERAGE_SAMPLES * COVERAGE_SAMPLES * COVERAGE_SAMPLES \
                               : COVERAGE_SAMPLES * COVERAGE_SAMPLES)
#define BLOCKED 1e30f
#define PI_F 3.14159265358979323846f

#if CHANNELS == 1
#define FOR_CH(X) X(0)
#define FOR_CH_ARG(X, a) X(0, a)
#else
#define FOR_CH(X) X(0) X(1) X(2)
#define FOR_CH_ARG(X, a) X(0, a) X(1, a) X(2, a)
#endif

/* per-channel light sums r0 .. r2 */
#define RECEIVED(ch) float r##ch = 0.0f;
#define ADD(ch) r##ch = r##ch + g * L[LIGHT_COLOUR + ch];

inline int flat_of(const int3 c, const int nx, const int ny)
{
    return (c.z * ny + c.y) * nx + c.x;
}

/* The optical depth from p to q (cell units, x y z), optical_depths' exact traversal
   (Amanatides and Woo): each cell crossed adds tau * (length inside it); the cell
   `skip` adds nothing, nor does the start cell unless count_start. Ties between axes
   go to z, then y, then x (numpy's argmin over (z, y, x)).

   Two loops, the same sums in the same order: where both ends lie inside the grid
   (every point light and face; the path then never leaves the cells between them,
   the last step at most onto the face's own boundary) the flat index moves by a
   stride per step; else (a sun's ray starts on the grid's far boundary) each step's
   cell is clamped into the grid, as the host clips it. A path stops early once its
   depth passes DEPTH_OPAQUE: exp(-depth) is already 0 in float32 (below 2^-149 from
   a depth of 103.3), and more depth cannot change that. */
#define DEPTH_OPAQUE 110.0f

/* How many cells from c on, in the octant a path moves in, are clear (tau 0): k > 0
   means every cell c' with 0 <= (c' - c) * step < k along each axis adds nothing.
   `clear` is the static scene's for that octant (T0 == 1 cells, capped at CLEAR_MAX;
   made once at set-up by the host, backends/clear.py `clear_distance`); the objects can
   change T only inside the box [lo, hi) (x y z; empty when hi <= lo), so k is at most
   the Chebyshev distance to that box. */
inline int clear_at(global const uchar* restrict clear, const int j, const int3 c, const int4 lo, const int4 hi)
{
    int k = clear[j];
    if (all(hi.xyz > lo.xyz)) {
        const int3 gap = max(max(lo.xyz - c, c - (hi.xyz - 1)), (int3)(0));
        k = min(k, max(max(gap.x, gap.y), gap.z));
    }
    return k;
}

float traverse(global const float* restrict tau, global const uchar* restrict clear, const int4 lo, const int4 hi,
               const int nx, const int ny, const int nz,
               const float3 p, const float3 q, const int skip, const bool count_start)
{
    const float3 d = q - p;
    const float length = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (!(length > 0.0f))
        return 0.0f;
    int3 cell = convert_int3(floor(p));
    const int3 last = convert_int3(floor(q));
    const int3 hi_cell = (int3)(nx - 1, ny - 1, nz - 1);
    const int start = flat_of(clamp(cell, (int3)(0), hi_cell), nx, ny);
    const int3 step = (int3)(d.x > 0 ? 1 : d.x < 0 ? -1 : 0, d.y > 0 ? 1 : d.y < 0 ? -1 : 0,
                             d.z > 0 ? 1 : d.z < 0 ? -1 : 0);
    const float3 inv = (float3)(d.x != 0 ? 1.0f / fabs(d.x) : INFINITY, d.y != 0 ? 1.0f / fabs(d.y) : INFINITY,
                                d.z != 0 ? 1.0f / fabs(d.z) : INFINITY);
    const float3 cf = convert_float3(cell);
    const float3 boundary = (float3)(step.x > 0 ? cf.x + 1.0f : cf.x, step.y > 0 ? cf.y + 1.0f : cf.y,
                                     step.z > 0 ? cf.z + 1.0f : cf.z);
    float3 t_max = (float3)(d.x != 0 ? (boundary.x - p.x) / d.x : INFINITY,
                            d.y != 0 ? (boundary.y - p.y) / d.y : INFINITY,
                            d.z != 0 ? (boundary.z - p.z) / d.z : INFINITY);
    float depth = 0.0f, t_now = 0.0f;
    const int limit = nx + ny + nz + 8;
    if (all(cell >= (int3)(0)) && all(cell <= hi_cell) && all(last >= (int3)(0)) && all(last <= hi_cell)) {
        /* Both ends in the grid: optical_depths' incremental traversal, the flat index
           moving by a stride per step, with one shortcut that changes no value: where
           the k cells ahead of the path (clear_at, the octant it moves in) are clear,
           the crossings inside them add tau * seg = 0, so it goes straight to the first
           crossing that leaves them, each axis's t_max summed up as the steps would
           (the same float32 additions, no cell read). Ties go to z, then y, then x. */
        const int sx = step.x, sy = step.y * nx, sz = step.z * nx * ny;
        global const uchar* restrict ahead = clear + ((step.x > 0) | (step.y > 0) << 1 | (step.z > 0) << 2) * (nx * ny * nz);
        int f = start;
        for (int n = 0; n < limit; ++n) {
            const int k = clear_at(ahead, f, cell, lo, hi);
            if (k > 0) {
                /* the crossing that leaves the clear cells: the k-th from here on some axis */
                float3 out = t_max;
                for (int m = 1; m < k; ++m)
                    out = out + inv;
                const bool out_z = out.z <= out.y && out.z <= out.x;
                const bool out_y = !out_z && out.y <= out.x;
                const float t_out = out_z ? out.z : out_y ? out.y : out.x;
                if (t_out >= 1.0f)
                    break;  /* the path ends among clear cells */
                /* every other axis crosses as often as it does before that crossing
                   (ties: z, then y, then x; one that the exit wins stays below k) */
                if (out_z) {
                    cell.z += step.z * k; t_max.z = out.z + inv.z;
                } else {
                    while (t_max.z <= t_out) { cell.z += step.z; t_max.z = t_max.z + inv.z; }
                }
                if (out_y) {
                    cell.y += step.y * k; t_max.y = out.y + inv.y;
                } else {
                    while (out_z ? t_max.y < t_out : t_max.y <= t_out) { cell.y += step.y; t_max.y = t_max.y + inv.y; }
                }
                if (!out_z && !out_y) {
                    cell.x += step.x * k; t_max.x = out.x + inv.x;
                } else {
                    while (t_max.x < t_out) { cell.x += step.x; t_max.x = t_max.x + inv.x; }
                }
                t_now = t_out;
                f = flat_of(cell, nx, ny);
                continue;
            }
            /* the axis the next step crosses, ties to z, then y; its t_max is the
               smallest of the three (the same value as their fmin) */
            const bool along_z = t_max.z <= t_max.y && t_max.z <= t_max.x;
            const bool along_y = !along_z && t_max.y <= t_max.x;
            const float t_next = fmin(along_z ? t_max.z : along_y ? t_max.y : t_max.x, 1.0f);
            const float seg = (t_next - t_now) * length;
            if (f != skip && (count_start || f != start))
                depth = depth + tau[f] * seg;
            t_now = t_next;
            if (t_next >= 1.0f || depth > DEPTH_OPAQUE)
                break;
            if (along_z) {
                f += sz; cell.z += step.z; t_max.z = t_max.z + inv.z;
            } else if (along_y) {
                f += sy; cell.y += step.y; t_max.y = t_max.y + inv.y;
            } else {
                f += sx; cell.x += step.x; t_max.x = t_max.x + inv.x;
            }
        }
        return depth;
    }
    /* a sun's ray from the grid's far boundary: each step's cell clamped into the grid,
       as the host clips it */
    for (int n = 0; n < limit; ++n) {
        const float t_next = fmin(fmin(fmin(t_max.x, t_max.y), t_max.z), 1.0f);
        const int f = flat_of(clamp(cell, (int3)(0), hi_cell), nx, ny);
        const float seg = (t_next - t_now) * length;
        if (f != skip && (count_start || f != start))
            depth = depth + tau[f] * seg;
        t_now = t_next;
        if (t_next >= 1.0f || depth > DEPTH_OPAQUE)
            break;
        if (t_max.z <= t_max.y && t_max.z <= t_max.x) {
            cell.z += step.z; t_max.z = t_max.z + inv.z;
        } else if (t_max.y <= t_max.x) {
            cell.y += step.y; t_max.y = t_max.y + inv.y;
        } else {
            cell.x += step.x; t_max.x = t_max.x + inv.x;
        }
    }
    return depth;
}

/* How far from q (inside the grid) along the unit vector t the grid box [0, n] is left. */
float box_exit(const float3 q, const float3 t, const int nx, const int ny, const int nz)
{
    const float3 extent = (float3)(nx, ny, nz);
    const float ex = t.x > 0 ? (extent.x - q.x) / t.x : t.x < 0 ? -q.x / t.x : INFINITY;
    const float ey = t.y > 0 ? (extent.y - q.y) / t.y : t.y < 0 ? -q.y / t.y : INFINITY;
#if DIMS == 3
    const float ez = t.z > 0 ? (extent.z - q.z) / t.z : t.z < 0 ? -q.z / t.z : INFINITY;
#else
    const float ez = INFINITY;
#endif
    return fmin(fmin(ex, ey), ez);
}

/* Whether p lies in the grid box [0, n] (its faces included), as the host's traversal asks. */
bool in_grid_box(const float3 p, const int nx, const int ny, const int nz)
{
    const bool xy = p.x >= 0.0f && p.y >= 0.0f && p.x <= (float)nx && p.y <= (float)ny;
#if DIMS == 3
    return xy && p.z >= 0.0f && p.z <= (float)nz;
#else
    return xy;
#endif
}

/* The light of light record L arriving at q, as a factor of its colour: transmittance
   of the path, spread and cone; *towards gets the unit vector to the light. With
   `facing` (a face), a light behind the face (normal . towards <= 0) returns 0 before
   any traversal: the face's cosine would make it 0 anyway (f * 0, f finite). */
float reaching(global const float* restrict tau, global const uchar* restrict clear, const int4 lo, const int4 hi,
               const int nx, const int ny, const int nz,
               global const float* restrict L, const float3 q, const int skip, float3* towards,
               const bool facing, const float3 normal)
{
    const int kind = (int)L[LIGHT_KIND];
    if (kind == LIGHT_SUN) { /* from where the ray towards it leaves the grid, first cell counted */
        const float3 t = (float3)(L[LIGHT_DIRECTION], L[LIGHT_DIRECTION + 1], L[LIGHT_DIRECTION + 2]);
        const float3 source = q + t * box_exit(q, t, nx, ny, nz);
        *towards = t;
        if (facing && !(normal.x * t.x + normal.y * t.y + normal.z * t.z > 0.0f))
            return 0.0f;
        return exp(-traverse(tau, clear, lo, hi, nx, ny, nz, source, q, skip, true));
    }
    const float3 p = (float3)(L[LIGHT_POSITION], L[LIGHT_POSITION + 1], L[LIGHT_POSITION + 2]);
    const float3 delta = q - p;
    const float r = sqrt(delta.x * delta.x + delta.y * delta.y + delta.z * delta.z);
    if (!(r > 0.0f)) {
        *towards = (float3)(0.0f);
        return 0.0f;
    }
#if DIMS == 3
    float spread = 1.0f / (4.0f * PI_F * r * r);
#else
    float spread = 1.0f / (2.0f * PI_F * r);
#endif
    *towards = -delta / r;
    if (facing && !(normal.x * towards->x + normal.y * towards->y + normal.z * towards->z > 0.0f))
        return 0.0f;
    if (kind == LIGHT_SPOT) {
        const float3 axis = (float3)(L[LIGHT_DIRECTION], L[LIGHT_DIRECTION + 1], L[LIGHT_DIRECTION + 2]);
        const float3 out = delta / r;
        const float c = clamp(out.x * axis.x + out.y * axis.y + out.z * axis.z, -1.0f, 1.0f);
        const float angle = degrees(acos(c));
        /* the cone's edge (DESIGN.md "The lit frame"): the cone field reaches
           CONE_MARGIN (1e-3 degrees) past it, so a direction exactly on it is inside */
        spread = spread * clamp((L[LIGHT_CONE] - angle) / L[LIGHT_CONE + 1], 0.0f, 1.0f);
    }
    if (spread == 0.0f)
        return 0.0f;
    if (!in_grid_box(p, nx, ny, nz)) /* nothing outside the grid absorbs: the path from where it
                                   enters the grid, first cell counted (the host's clip_to_grid) */
        return spread * exp(-traverse(tau, clear, lo, hi, nx, ny, nz, q + *towards * box_exit(q, *towards, nx, ny, nz), q, skip, true));
    return spread * exp(-traverse(tau, clear, lo, hi, nx, ny, nz, p, q, skip, false));
}

/* The cells [offset, offset + size) that objects can touch: T and tau again. */
kernel void objects(global const float* restrict base, global float* restrict transmittance,
                    global float* restrict tau, global const float* restrict records, const int count,
                    const int nx, const int ny, const int nz)
{
    const int3 c = (int3)(get_global_id(0), get_global_id(1), DIMS == 3 ? get_global_id(2) : 0);
    const int j = flat_of(c, nx, ny);
    float t = base[j];
    const float3 corner = convert_float3(c);
    for (int k = 0; k < count; ++k) {
        global const float* o = records + k * OBJECT_WIDTH;
        const float3 a = (float3)(o[OBJECT_A], o[OBJECT_A + 1], o[OBJECT_A + 2]);
        const float3 b = (float3)(o[OBJECT_B], o[OBJECT_B + 1], o[OBJECT_B + 2]);
        const bool sphere = o[OBJECT_KIND] == (float)OBJECT_SPHERE;
        /* the cell's samples span [corner + 1/2S, corner + 1 - 1/2S] per axis (S =
           COVERAGE_SAMPLES; 1/8 and 7/8 for 4): where that
           box lies wholly outside or inside the object, every sample's test has the
           same answer and the count is known without them (for a sphere with a
           relative margin of 1e-4, far above float32's rounding of the distances) */
        const float3 slo = corner + 0.5f / COVERAGE_SAMPLES, shi = corner + (1.0f - 0.5f / COVERAGE_SAMPLES);
        int inside = -1;
        if (sphere) {
            const float3 near = clamp(a, slo, shi) - a;
            const float3 far = fmax(fabs(slo - a), fabs(shi - a));
#if DIMS == 3
            const float dn = near.x * near.x + near.y * near.y + near.z * near.z;
            const float df = far.x * far.x + far.y * far.y + far.z * far.z;
#else
            const float dn = near.x * near.x + near.y * near.y;
            const float df = far.x * far.x + far.y * far.y;
#endif
            if (dn > b.y * 1.0001f + 1e-6f)
                inside = 0;
            else if (df < b.y * 0.9999f - 1e-6f)
                inside = CELL_SAMPLES;
        } else {
#if DIMS == 3
            if (any(shi < a) || any(slo > b))
                inside = 0;
            else if (all(slo >= a) && all(shi <= b))
                inside = CELL_SAMPLES;
#else
            if (shi.x < a.x || shi.y < a.y || slo.x > b.x || slo.y > b.y)
                inside = 0;
            else if (slo.x >= a.x && slo.y >= a.y && shi.x <= b.x && shi.y <= b.y)
                inside = CELL_SAMPLES;
#endif
        }
        if (inside < 0) {
        inside = 0;
        for (int sz = 0; sz < (DIMS == 3 ? COVERAGE_SAMPLES : 1); ++sz)
            for (int sy = 0; sy < COVERAGE_SAMPLES; ++sy)
                for (int sx = 0; sx < COVERAGE_SAMPLES; ++sx) {
                    const float3 q = corner + (float3)((sx + 0.5f) / COVERAGE_SAMPLES, (sy + 0.5f) / COVERAGE_SAMPLES,
                                                       DIMS == 3 ? (sz + 0.5f) / COVERAGE_SAMPLES : 0.0f);
                    if (sphere) {
                        const float3 e = q - a;
#if DIMS == 3
                        inside += e.x * e.x + e.y * e.y + e.z * e.z <= b.y;
#else
                        inside += e.x * e.x + e.y * e.y <= b.y;
#endif
                    } else {
#if DIMS == 3
                        inside += all(q >= a) && all(q <= b);
#else
                        inside += q.x >= a.x && q.y >= a.y && q.x <= b.x && q.y <= b.y;
#endif
                    }
                }
        }
        const float cover = (float)inside / (float)CELL_SAMPLES;
        t = t * (1.0f - cover * o[OBJECT_OPACITY]);
    }
    transmittance[j] = t;
    tau[j] = t > 0.0f ? -log(t) : BLOCKED;
}

/* The light that face (its solid cell s, its normal into the open cell) receives from
   every light, cosine included: (r0, r1, r2, unused). */
float4 face_light(global const float* restrict tau, global const uchar* restrict clear, const int4 lo,
                  const int4 hi, const int nx, const int ny, const int nz,
                  global const float* restrict lights, const int nlights, const int3 s, const float3 normal,
                  const int js)
{
    const float3 centre = convert_float3(s) + 0.5f + 0.5f * normal;
#if DIMS == 2
    const float3 q = (float3)(centre.x, centre.y, 0.0f);
#else
    const float3 q = centre;
#endif
    FOR_CH(RECEIVED)
    for (int k = 0; k < nlights; ++k) {
        global const float* L = lights + k * LIGHT_WIDTH;
        float3 towards;
        const float f = reaching(tau, clear, lo, hi, nx, ny, nz, L, q, js, &towards, true, normal);
        const float cosine = fmax(0.0f, normal.x * towards.x + normal.y * towards.y + normal.z * towards.z);
        const float g = f * cosine;
        FOR_CH(ADD)
    }
#if CHANNELS == 1
    return (float4)(r0, 0.0f, 0.0f, 0.0f);
#else
    return (float4)(r0, r1, r2, 0.0f);
#endif
}

#define R(ch) (ch == 0 ? r.x : ch == 1 ? r.y : r.z)

/* The frame's emission at cell c: E_scene, then at an open cell (if `faces_here`) the
   bounce of each exposed face in front of it (axes z, y, x; from below, then from
   above: the solid cell s = o - side e_k, the face's normal side e_k), then further
   bounces. */
inline void emission_at(const int3 c, const bool faces_here,
                        global const float* restrict transmittance, global const float* restrict tau,
                        global const float* restrict scene_emission, global const float* restrict albedo,
                        global const float* restrict lights, const int nlights,
                        global const float* restrict light, const float wn,
                        global float* restrict out, global float* restrict faces,
                        const int nx, const int ny, const int nz,
                        global const uchar* restrict clear, const int4 lo, const int4 hi)
{
    const int N = nx * ny * nz;
    const int j = flat_of(c, nx, ny);
#define DECLARE(ch) float e##ch = scene_emission[ch * N + j]; float fb##ch = 0.0f;
    FOR_CH(DECLARE)
#ifdef RECORD_FACES
    for (int face = 0; face < 2 * DIMS; ++face)
        for (int ch = 0; ch < CHANNELS; ++ch)
            faces[(face * CHANNELS + ch) * N + j] = 0.0f;
#endif
#ifdef ALBEDO
    if (faces_here && transmittance[j] > 0.0f) {
        /* the exposed faces first, then one loop traces them (the traversal
           compiled once, as GL's frame does), in slot order:
           numpy axis order, side -1 then +1 (tests read them in that order); slot's
           face belongs to the solid cell s = c - normal */
        const int SZ = nx * ny;
        int exposed = 0;
#if DIMS == 3
        const int3 normals[6] = {(int3)(0, 0, -1), (int3)(0, 0, 1), (int3)(0, -1, 0), (int3)(0, 1, 0),
                                 (int3)(-1, 0, 0), (int3)(1, 0, 0)};
        const bool inside[6] = {c.z + 1 < nz, c.z >= 1, c.y + 1 < ny, c.y >= 1, c.x + 1 < nx, c.x >= 1};
#else
        const int3 normals[4] = {(int3)(0, -1, 0), (int3)(0, 1, 0), (int3)(-1, 0, 0), (int3)(1, 0, 0)};
        const bool inside[4] = {c.y + 1 < ny, c.y >= 1, c.x + 1 < nx, c.x >= 1};
#endif
        for (int slot = 0; slot < 2 * DIMS; ++slot) {
            const int3 n = normals[slot];
            if (inside[slot] && transmittance[j - n.x - n.y * nx - n.z * SZ] == 0.0f)
                exposed |= 1 << slot;
        }
        for (int slot = 0; slot < 2 * DIMS; ++slot) {
            if (!(exposed & (1 << slot)))
                continue;
            const int3 n = normals[slot];
            const int js = j - n.x - n.y * nx - n.z * SZ;
            const float4 r = face_light(tau, clear, lo, hi, nx, ny, nz, lights, nlights, c - n, convert_float3(n), js);
#ifdef RECORD_FACES
            for (int ch = 0; ch < CHANNELS; ++ch)
                faces[(slot * CHANNELS + ch) * N + j] = ch == 0 ? r.x : ch == 1 ? r.y : r.z;
#endif
#ifdef FURTHER
#define BOUNCE(ch) e##ch = e##ch + albedo[ch * N + js] * R(ch); fb##ch = fb##ch + albedo[ch * N + js] * wn;
#else
#define BOUNCE(ch) e##ch = e##ch + albedo[ch * N + js] * R(ch);
#endif
            FOR_CH(BOUNCE)
        }
    }
#endif
#ifdef FURTHER
    {
        /* the light at the start of the frame, from the padded planar light buffer */
        const int P = PADDED_PLANE(nx, ny, nz);
        const int ip = PADDED_INDEX(c.x, c.y, c.z, nx, ny);
#define FEEDBACK(ch) e##ch = e##ch + fb##ch * light[ch * P + ip];
        FOR_CH(FEEDBACK)
    }
#endif
#define STORE(ch) out[ch * N + j] = e##ch;
    FOR_CH(STORE)
}

#define EMISSION_ARGS global const float* restrict transmittance, global const float* restrict tau, \
    global const float* restrict scene_emission, global const float* restrict albedo, \
    global const float* restrict lights, const int nlights, global const float* restrict light, const float wn, \
    global float* restrict out, global float* restrict faces, const int nx, const int ny, const int nz, \
    global const uchar* restrict clear
#define EMISSION_PASS transmittance, tau, scene_emission, albedo, lights, nlights, light, wn, out, faces, nx, ny, nz, \
    clear, lo, hi

/* A cell can have an exposed face only where the static scene gave it one (the list
   `exposed`, made once at set-up) or where the objects can have changed T: the box
   [lo, hi) (x y z), the cells the objects touch now grown by one cell. */
inline bool in_box(const int3 c, const int4 lo, const int4 hi)
{
    return all(c >= lo.xyz) && all(c < hi.xyz);
}

/* Every cell: its emission, with its faces' bounce only inside the objects' box (the
   cells of `exposed` outside it get theirs from emission_exposed). */
kernel void emission(EMISSION_ARGS, const int4 lo, const int4 hi)
{
    const int3 c = (int3)(get_global_id(0), get_global_id(1), DIMS == 3 ? get_global_id(2) : 0);
    emission_at(c, in_box(c, lo, hi), EMISSION_PASS);
}

/* The cells of `exposed` (flat indices) outside the objects' box: their emission,
   faces included, written over emission's. */
kernel void emission_exposed(EMISSION_ARGS, const int4 lo, const int4 hi,
                             global const int* restrict exposed, const int count)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    const int j = exposed[k];
    const int3 c = (int3)(j % nx, (j / nx) % ny, j / (nx * ny));
    if (!in_box(c, lo, hi))
        emission_at(c, true, EMISSION_PASS);
}

/* E += the scratchpad (each cell listed once). */
kernel void scratch_add(global float* restrict out, global const int* restrict cells,
                        global const float* restrict colours, const int count, const int N)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    for (int ch = 0; ch < CHANNELS; ++ch)
        out[ch * N + cells[k]] += colours[k * CHANNELS + ch];
}

/* E = E_scene again at last frame's scratchpad cells (without further bounces, the
   emission of a cell with no exposed face is written only when something changed). */
kernel void scratch_restore(global float* restrict out, global const float* restrict scene_emission,
                            global const int* restrict cells, const int count, const int N)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    for (int ch = 0; ch < CHANNELS; ++ch)
        out[ch * N + cells[k]] = scene_emission[ch * N + cells[k]];
}

/* The direct light at every open cell's centre (0 in solid cells): no skip, no cosine. */
kernel void direct_cells(global const float* restrict transmittance, global const float* restrict tau,
                         global const float* restrict lights, const int nlights, global float* restrict out,
                         const int nx, const int ny, const int nz,
                         global const uchar* restrict clear, const int4 lo, const int4 hi)
{
    const int3 c = (int3)(get_global_id(0), get_global_id(1), DIMS == 3 ? get_global_id(2) : 0);
    const int N = nx * ny * nz;
    const int j = flat_of(c, nx, ny);
    FOR_CH(RECEIVED)
    if (transmittance[j] > 0.0f) {
#if DIMS == 3
        const float3 q = convert_float3(c) + 0.5f;
#else
        const float3 q = (float3)(c.x + 0.5f, c.y + 0.5f, 0.0f);
#endif
        for (int k = 0; k < nlights; ++k) {
            global const float* L = lights + k * LIGHT_WIDTH;
            float3 towards;
            const float g = reaching(tau, clear, lo, hi, nx, ny, nz, L, q, -1, &towards, false, (float3)(0.0f));
            FOR_CH(ADD)
        }
    }
#define STORE_R(ch) out[ch * N + j] = r##ch;
    FOR_CH(STORE_R)
}
