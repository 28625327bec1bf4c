/* flowlight: the exact grid traversal of the resident frame's direct light, included by
   kernels/frame.cl (after its flat_of): traverse(), the optical depth of a path by
   optical_depths' rule (flowlight.light.traversal), jumping across the static scene's
   clear cells (flowlight.backends.clear) with the very values stepping would give.
   Everything is float32. */

/* The optical depth from p to q (cell units, x y z), optical_depths' exact traversal
   (Amanatides and Woo): each cell crossed adds tau * (length inside it); the cells
   `skip` and `uncounted` add nothing (-1: none). Ties between axes go to z, then y,
   then x (numpy's argmin over (z, y, x)). The optical depth of a path is the same
   either way along it; a point or spot light's is traced from the lit point towards
   the light (reaching), which sits in the open, where the jumps below are long.

   Two loops: where both ends lie inside the grid (every point light and face; the
   path ends at the crossing out of its end's own cell at the latest, so that it never
   leaves the cells between them even where float32 rounds the crossing onto an end on
   a cell boundary a hair short of it) the flat index moves by a stride per step and each axis's
   crossings are counted (crossing_t), so that a jump across clear cells lands on the
   very values the steps would have; else (a sun's ray starts on the grid's far
   boundary) each step's cell is clamped into the grid, as the host clips it, each
   axis's t summed step by step. A path stops early once its depth passes
   DEPTH_OPAQUE: exp(-depth) is already 0 in float32 (below 2^-149 from a depth of
   103.3), and more depth cannot change that. */
#define DEPTH_OPAQUE 110.0f

/* The t (0 at p, 1 at q) of each axis's crossing number j of a path from p (0: the
   first): t0 + j * dt, t0 the first crossing's, dt the t between two (0 on an axis the
   path does not move along, whose t0 is INFINITY). Every t of the traversal between
   two ends in the grid is one of these, stepping or jumping alike. */
inline float3 crossing_t(const float3 t0, const float3 dt, const int3 j)
{
    return t0 + convert_float3(j) * dt;
}

/* How many of one axis's crossings come before t, from crossing j on (j if none):
   those at t or before (`at_too`, an axis that wins ties against the crossing at t)
   or strictly before. An estimate (rate: 1 / dt, the path's extent along the axis),
   then put right by crossing_t's own values (they rise with j), so the count is the
   one stepping would make. */
inline int crossings_before(const float t0, const float dt, const float rate, const int j, const float t,
                            const bool at_too)
{
    if (!(dt > 0.0f) || !(at_too ? t0 + (float)j * dt <= t : t0 + (float)j * dt < t))
        return j;
    int m = max(j + 1, (int)((t - t0) * rate) + 1);
    while (m > j + 1 && !(at_too ? t0 + (float)(m - 1) * dt <= t : t0 + (float)(m - 1) * dt < t))
        --m;
    while (at_too ? t0 + (float)m * dt <= t : t0 + (float)m * dt < t)
        ++m;
    return m;
}

/* The part of the path from p by d (t from 0 to 1) inside the box [lo, hi) (x y z),
   (enter, leave), the box grown by 1e-3 cells so that float32's rounding of the
   traversal's crossings cannot reach a cell of it unseen; enter > leave when the path
   misses it (or the box is empty). */
inline float2 box_span(const float3 p, const float3 d, const int4 lo, const int4 hi)
{
    const float2 missed = (float2)(INFINITY, -1.0f);
    if (!all(hi.xyz > lo.xyz))
        return missed;
    const float3 a = convert_float3(lo.xyz) - 1e-3f, b = convert_float3(hi.xyz) + 1e-3f;
    float enter = 0.0f, leave = 1.0f;
#define SLAB(x) \
    if (d.x != 0.0f) { \
        const float u = (a.x - p.x) / d.x, v = (b.x - p.x) / d.x; \
        enter = fmax(enter, fmin(u, v)); leave = fmin(leave, fmax(u, v)); \
    } else if (p.x < a.x || p.x > b.x) { \
        return missed; \
    }
    SLAB(x) SLAB(y) SLAB(z)
#undef SLAB
    return enter <= leave ? (float2)(enter, leave) : missed;
}

float traverse(global const float* restrict tau, global const uchar* restrict clear, const int4 lo, const int4 hi,
               const int nx, const int ny, const int nz,
               const float3 p, const float3 q, const int skip, const int uncounted)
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
        /* Both ends in the grid: the flat index moving by a stride per step, each
           axis's crossings counted (crossing_t: its j-th at t0 + j * dt, one product and
           one sum, not a running sum), with one shortcut that changes no value: where
           the k cells ahead of the path are clear (`clear`, the static scene's for the
           octant it moves in: T0 == 1, capped at the host's cap, backends/clear.py
           `clear_distance`), the crossings inside them add tau * seg = 0, so it goes
           straight to the first crossing that leaves them, every axis's count found
           from the same formula (crossings_before), no cell read, a jump costing the
           same however long. The objects change T only inside their box [lo, hi): the
           path steps cell by cell while inside it, and a jump that would reach it stops
           at the crossings before it. Ties go to z, then y, then x. */
        const int sx = step.x, sy = step.y * nx, sz = step.z * nx * ny;
        global const uchar* restrict ahead = clear + ((step.x > 0) | (step.y > 0) << 1 | (step.z > 0) << 2) * (nx * ny * nz);
        const int3 first = cell;
        const float3 t0 = t_max;  /* INFINITY on an axis the path does not move along */
        const float3 dt = (float3)(d.x != 0 ? inv.x : 0.0f, d.y != 0 ? inv.y : 0.0f, d.z != 0 ? inv.z : 0.0f);
        const float3 rate = fabs(d);
        /* the part of the path inside the objects' box, (enter, leave) in t: there T
           may differ from the static scene's, so the path steps cell by cell */
        const float2 box = box_span(p, d, lo, hi);
        /* The path's last cells are clear too where the static scene is clear around
           q: the K cells back from its cell, in the octant the path comes from (K = 0
           where q's own cell absorbs). Each axis crosses J = |last - first| times; once
           every axis has made all but K - 1 of its crossings the rest of the path lies
           in those cells, so the depth is complete at t_end (out of the objects' box
           too, and at most 1). */
        const int3 crossings = (last - first) * step;
        const int K = clear[((step.x < 0) | (step.y < 0) << 1 | (step.z < 0) << 2) * (nx * ny * nz) + flat_of(last, nx, ny)];
        const int3 m = crossings - K;
        const float3 at = crossing_t(t0, dt, max(m, (int3)(0)));
        const float t_clear = fmax(fmax(m.x >= 0 ? at.x : 0.0f, m.y >= 0 ? at.y : 0.0f), m.z >= 0 ? at.z : 0.0f);
        /* and never past the crossing out of q's own cell: where q lies on a cell
           boundary (a lamp at a whole coordinate) the crossing into its cell is at t = 1
           exactly, which float32 may round a hair below, and the step after it would
           enter the cell beyond q */
        const float3 leave = crossing_t(t0, dt, crossings);
        const float t_end = fmin(fmin(1.0f, fmax(t_clear, box.y)), fmin(fmin(leave.x, leave.y), leave.z));
        int3 j = (int3)(0);
        int f = start;
        for (int n = 0; n < limit; ++n) {
            const int k = t_now >= box.x && t_now <= box.y ? 0 : ahead[f];
            if (k > 0) {
                /* the crossing that leaves the clear cells: the k-th from here on some axis */
                const float3 out = crossing_t(t0, dt, j + (k - 1));
                const bool out_z = out.z <= out.y && out.z <= out.x;
                const bool out_y = !out_z && out.y <= out.x;
                const float t_out = out_z ? out.z : out_y ? out.y : out.x;
                int3 to;
                if (t_now < box.x && t_out > box.x && box.x < t_end) {
                    /* the box comes first: every crossing before it (they are inside
                       the clear cells and outside the box); none: a step */
                    to = (int3)(crossings_before(t0.x, dt.x, rate.x, j.x, box.x, false),
                                crossings_before(t0.y, dt.y, rate.y, j.y, box.x, false),
                                crossings_before(t0.z, dt.z, rate.z, j.z, box.x, false));
                    if (all(to == j))
                        goto one_step;
                    /* t_now: the last of those crossings */
                    const float3 at = crossing_t(t0, dt, to - 1);
                    t_now = fmax(fmax(to.x > j.x ? at.x : t_now, to.y > j.y ? at.y : t_now), to.z > j.z ? at.z : t_now);
                } else {
                    if (t_out >= t_end)
                        break;  /* the path ends among clear cells */
                    /* every other axis crosses as often as it does before that crossing
                       (ties: z, then y, then x) */
                    to = (int3)(!out_z && !out_y ? j.x + k : crossings_before(t0.x, dt.x, rate.x, j.x, t_out, false),
                                out_y ? j.y + k : crossings_before(t0.y, dt.y, rate.y, j.y, t_out, !out_z),
                                out_z ? j.z + k : crossings_before(t0.z, dt.z, rate.z, j.z, t_out, true));
                    t_now = t_out;
                }
                j = to;
                cell = first + step * j;
                t_max = crossing_t(t0, dt, j);
                f = flat_of(cell, nx, ny);
                continue;
            }
        one_step:;
            /* the axis the next step crosses, ties to z, then y; its t_max is the
               smallest of the three (the same value as their fmin) */
            const bool along_z = t_max.z <= t_max.y && t_max.z <= t_max.x;
            const bool along_y = !along_z && t_max.y <= t_max.x;
            const float t_next = fmin(along_z ? t_max.z : along_y ? t_max.y : t_max.x, 1.0f);
            const float seg = (t_next - t_now) * length;
            if (f != skip && f != uncounted)
                depth = depth + tau[f] * seg;
            t_now = t_next;
            if (t_next >= t_end || depth > DEPTH_OPAQUE)
                break;
            if (along_z) {
                f += sz; cell.z += step.z; j.z += 1;
            } else if (along_y) {
                f += sy; cell.y += step.y; j.y += 1;
            } else {
                f += sx; cell.x += step.x; j.x += 1;
            }
            t_max = crossing_t(t0, dt, j);
        }
        return depth;
    }
    /* a sun's ray from the grid's far boundary: each step's cell clamped into the grid,
       as the host clips it */
    for (int n = 0; n < limit; ++n) {
        const float t_next = fmin(fmin(fmin(t_max.x, t_max.y), t_max.z), 1.0f);
        const int f = flat_of(clamp(cell, (int3)(0), hi_cell), nx, ny);
        const float seg = (t_next - t_now) * length;
        if (f != skip && f != uncounted)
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
