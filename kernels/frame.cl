/* flowlight: one frame of a dynamic scene on the device (docs/bounce.md's rules, the
   host reference is flowlight.light.direct and flowlight.model.objects).

     objects        T = T0 * prod (1 - coverage * opacity), tau = -ln T (1e30 if solid),
                    over the cells the objects can touch (a global offset)
     emission       E = E_scene + the bounce of every exposed face around each open
                    cell (a gather: each open cell adds its own faces, no atomics)
                    [+ further bounce albedo * wn * L] ; the direct light of each face
                    by the exact grid traversal (traverse(), optical_depths' rule,
                    kernels/frame_traverse.cl);
                    faces only inside the objects' box (a global offset: the cells
                    whose exposure objects can change)
     emission_exposed   the same at the listed cells in front of the static scene's
                    exposed faces, outside that box (one work-item a listed cell, its
                    faces and static values packed at set-up)
     scratch_add    E += the scratchpad's few cells (unique cells: no atomics)
     scratch_restore    E = E_scene at last frame's scratchpad cells (without FURTHER
                    the host writes the emission again only where something changed)
     direct_cells   the direct light at every open cell's centre (for the renderer),
                    kept until the lights or objects move (objects alone: traced
                    again only where a path can cross them); with the light added,
                    channel-last (what the view draws, read back once), traced
                    only at the cells the view samples when it says which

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

#include "frame_traverse.cl"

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
        return exp(-traverse(tau, clear, lo, hi, nx, ny, nz, source, q, skip, -1));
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
        return spread * exp(-traverse(tau, clear, lo, hi, nx, ny, nz, q + *towards * box_exit(q, *towards, nx, ny, nz), q, skip, -1));
    /* the light's own cell not counted; traced from q towards the light, which sits in
       the open, where the jumps are long (they shrink as a path nears a wall) */
    const int own = flat_of(clamp(convert_int3(floor(p)), (int3)(0), (int3)(nx - 1, ny - 1, nz - 1)), nx, ny);
    return spread * exp(-traverse(tau, clear, lo, hi, nx, ny, nz, q, p, skip, own));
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

/* The frame's emission at cell c: E_scene, then at an open cell the bounce of each
   exposed face in front of it (axes z, y, x; from below, then from above: the solid
   cell s = o - side e_k, the face's normal side e_k), then further bounces.
   `listed`: the cell's exposed faces as slot bits (a cell of emission_exposed's list,
   made once at set-up), -1: found here from T (the objects' box), 0: none. E_scene is
   own[e_at + ch * e_step] and face i's albedo (i counted over this cell's exposed
   faces in slot order) face_albedo[a_at + i * CHANNELS + ch], or with a_at < 0 the
   dense albedo of its solid cell: the list's are packed, a listed cell's values side
   by side. */
inline void emission_at(const int3 c, const int listed,
                        global const float* restrict own, const int e_at, const int e_step,
                        global const float* restrict face_albedo, const int a_at,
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
#define DECLARE(ch) float e##ch = own[e_at + ch * e_step]; float fb##ch = 0.0f;
    FOR_CH(DECLARE)
#ifdef RECORD_FACES
    for (int face = 0; face < 2 * DIMS; ++face)
        for (int ch = 0; ch < CHANNELS; ++ch)
            faces[(face * CHANNELS + ch) * N + j] = 0.0f;
#endif
#ifdef ALBEDO
    if (listed > 0 || (listed < 0 && transmittance[j] > 0.0f)) {
        /* the exposed faces first, then one loop traces them (the traversal
           compiled once, as GL's frame does), in slot order:
           numpy axis order, side -1 then +1 (tests read them in that order); slot's
           face belongs to the solid cell s = c - normal */
        const int SZ = nx * ny;
        int exposed = listed;
#if DIMS == 3
        const int3 normals[6] = {(int3)(0, 0, -1), (int3)(0, 0, 1), (int3)(0, -1, 0), (int3)(0, 1, 0),
                                 (int3)(-1, 0, 0), (int3)(1, 0, 0)};
        const bool inside[6] = {c.z + 1 < nz, c.z >= 1, c.y + 1 < ny, c.y >= 1, c.x + 1 < nx, c.x >= 1};
#else
        const int3 normals[4] = {(int3)(0, -1, 0), (int3)(0, 1, 0), (int3)(-1, 0, 0), (int3)(1, 0, 0)};
        const bool inside[4] = {c.y + 1 < ny, c.y >= 1, c.x + 1 < nx, c.x >= 1};
#endif
        if (listed < 0) {
            exposed = 0;
            for (int slot = 0; slot < 2 * DIMS; ++slot) {
                const int3 n = normals[slot];
                if (inside[slot] && transmittance[j - n.x - n.y * nx - n.z * SZ] == 0.0f)
                    exposed |= 1 << slot;
            }
        }
        int ai = a_at;
        for (int slot = 0; slot < 2 * DIMS; ++slot) {
            if (!(exposed & (1 << slot)))
                continue;
            const int3 n = normals[slot];
            const int js = j - n.x - n.y * nx - n.z * SZ;
            global const float* restrict a = a_at < 0 ? albedo + js : face_albedo + ai;
            const int a_step = a_at < 0 ? N : 1;
            ai += CHANNELS;
            const float4 r = face_light(tau, clear, lo, hi, nx, ny, nz, lights, nlights, c - n, convert_float3(n), js);
#ifdef RECORD_FACES
            for (int ch = 0; ch < CHANNELS; ++ch)
                faces[(slot * CHANNELS + ch) * N + j] = ch == 0 ? r.x : ch == 1 ? r.y : r.z;
#endif
#ifdef FURTHER
#define BOUNCE(ch) e##ch = e##ch + a[ch * a_step] * R(ch); fb##ch = fb##ch + a[ch * a_step] * wn;
#else
#define BOUNCE(ch) e##ch = e##ch + a[ch * a_step] * R(ch);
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
    emission_at(c, in_box(c, lo, hi) ? -1 : 0, scene_emission, flat_of(c, nx, ny), nx * ny * nz, albedo, -1,
                EMISSION_PASS);
}

/* The cells of `exposed` (flat indices) outside the objects' box: their emission,
   faces included, written over emission's. Made once at set-up for each listed cell
   k: slots[k] its exposed faces (emission_at's bits), own[k * CHANNELS ..] its
   E_scene, face_albedo[first[k] * CHANNELS ..] its faces' albedo, in slot order (read
   side by side, not from planes a grid apart). */
kernel void emission_exposed(EMISSION_ARGS, const int4 lo, const int4 hi,
                             global const int* restrict exposed, global const uchar* restrict slots,
                             global const float* restrict own, global const int* restrict first,
                             global const float* restrict face_albedo, const int count)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    const int j = exposed[k];
    const int3 c = (int3)(j % nx, (j / nx) % ny, j / (nx * ny));
    if (!in_box(c, lo, hi))
        emission_at(c, slots[k], own, k * CHANNELS, 1, face_albedo, first[k] * CHANNELS, EMISSION_PASS);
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

/* Whether the path of light k (L) to the point q can cross the box [lo, hi) (x y z):
   the segment from q to a point or spot light, or towards a sun as far as the grid's
   boundary, against box_span's box (grown by 1e-3 cells): a superset of the path that
   reaching() traces (a light outside the grid: its part inside), never less. */
bool path_meets(global const float* L, const float3 q, const int4 lo, const int4 hi, const int nx, const int ny, const int nz)
{
    float3 end;
    if ((int)L[LIGHT_KIND] == LIGHT_SUN) {
        const float3 t = (float3)(L[LIGHT_DIRECTION], L[LIGHT_DIRECTION + 1], L[LIGHT_DIRECTION + 2]);
        end = q + t * box_exit(q, t, nx, ny, nz);
    } else {
        end = (float3)(L[LIGHT_POSITION], L[LIGHT_POSITION + 1], L[LIGHT_POSITION + 2]);
    }
    const float2 span = box_span(q, end - q, lo, hi);
    return span.x <= span.y;
}

/* The direct light at every open cell's centre (0 in solid cells): no skip, no cosine.
   trace: TRACE_ALL, the traversal writes it into cells (planar, C x N); TRACE_NONE,
   cells holds it from an earlier call (nothing moved since); TRACE_MOVED, only the
   objects moved, the T they rewrote within [mlo, mhi) (x y z): a cell none of whose
   paths can cross that box keeps its value (the traversal's depth is the stepping
   one's wherever the objects' box lies: the same number), the others trace again.
   show: out (channel-last, N x C) = light (the flow's padded planar float32 light) +
   that direct light, one float32 addition (what the host's float64 sum rounds to).
   masked: only the cells the view samples (wanted[j], uchar, flowlight.apps.view.sampled):
   0, not sampled: no trace, cells[j] left as it is, out = light alone; 1, sampled and
   cells[j] current up to trace; 2, sampled and cells[j] stale (not sampled before):
   traced whatever trace says. Unmasked, every cell is a 1. */
#ifndef TRACE_MOVED
#error "the host passes direct_cells' trace values (flowlight.backends.opencl.frame TRACE)"
#endif
kernel void direct_cells(global const float* restrict transmittance, global const float* restrict tau,
                         global const float* restrict lights, const int nlights, global float* restrict cells,
                         const int nx, const int ny, const int nz,
                         global const uchar* restrict clear, const int4 lo, const int4 hi,
                         const int trace, const int4 mlo, const int4 mhi,
                         const int show, global const float* restrict light, global float* restrict out,
                         const int masked, global const uchar* restrict wanted)
{
    const int3 c = (int3)(get_global_id(0), get_global_id(1), DIMS == 3 ? get_global_id(2) : 0);
    const int N = nx * ny * nz;
    const int j = flat_of(c, nx, ny);
#if DIMS == 3
    const float3 q = convert_float3(c) + 0.5f;
#else
    const float3 q = (float3)(c.x + 0.5f, c.y + 0.5f, 0.0f);
#endif
    const uchar want = masked ? wanted[j] : 1;
    bool again = want == 2 || (want == 1 && trace == TRACE_ALL);
    if (want == 1 && trace == TRACE_MOVED)
        for (int k = 0; k < nlights && !again; ++k)
            again = path_meets(lights + k * LIGHT_WIDTH, q, mlo, mhi, nx, ny, nz);
    FOR_CH(RECEIVED)
    if (again) {
        if (transmittance[j] > 0.0f) {
            for (int k = 0; k < nlights; ++k) {
                global const float* L = lights + k * LIGHT_WIDTH;
                float3 towards;
                const float g = reaching(tau, clear, lo, hi, nx, ny, nz, L, q, -1, &towards, false, (float3)(0.0f));
                FOR_CH(ADD)
            }
        }
#define STORE_R(ch) cells[ch * N + j] = r##ch;
        FOR_CH(STORE_R)
    } else if (show && want) {
#define LOAD_R(ch) r##ch = cells[ch * N + j];
        FOR_CH(LOAD_R)
    }
    if (show) {
        const int P = PADDED_PLANE(nx, ny, nz);
        const int ip = PADDED_INDEX(c.x, c.y, c.z, nx, ny);
#define SHOW_R(ch) out[j * CHANNELS + ch] = light[ch * P + ip] + r##ch;
        FOR_CH(SHOW_R)
    }
}
