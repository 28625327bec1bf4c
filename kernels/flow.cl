/* flowlight: one iteration of DESIGN.md's light flow, L -> L'.

       s  = a_0 * L(c + o_0);  s = s + a_k * L(c + o_k)   in the order of K
       G  = s * wn            (+ L(c) * wc  with CENTRE_WEIGHT)
       L' = T * G             (+ E          with DENSE_EMISSION, or the emit kernel)

   The rule is written once, in flow_cell(); the host specialises it with #defines
   (flowlight/backends/opencl/backend.py, _defines) and everything a scene does not use is
   compiled out, never tested per cell:

     DIMS            2 or 3
     KERNEL          the kernel's size (config.KERNELS), for the record
     NEIGHBOURHOOD(FIRST, NEXT)  its offsets, the neighbour sum unrolled from them
     HALO            the padded buffers' halo, the kernel's reach (padded.h)
     CHANNELS        1 or 3, one plane per channel
     BOUNDARY_HALO   dark or sky: the padded light buffers' halo (HALO cells) holds the value
     BOUNDARY_CLAMP  clamp: neighbour coordinates clamped to the grid
     BOUNDARY_SKY    sky with half storage: the halo cannot hold a float32 sky exactly,
                     so neighbours outside the grid are replaced by the sky constant
     AXIS            axis transmittance a_o(c), products rounded once per multiply
     CENTRE_WEIGHT   self_weight > 0
     DENSE_EMISSION  E read from a dense array; otherwise a second small kernel
                     (emit_add, or emit for half storage) adds the listed emitters
     STORAGE_HALF    light stored as binary16 bits, converted exactly as vload_half and
                     vstore_half_rte would; computed in float
     USE_DOUBLE      compute and store in double

   Layout: light buffers are planar and padded (padded.h: shape (C, nz+2H, ny+2H, nx+2H),
   2D (C, ny+2H, nx+2H), the interior at +H, H = HALO: the kernel's reach, 1 for
   k4 .. k26); transmittance, axis transmittance (d planes) and dense emission
   (C planes) are planar and unpadded, shape (nz, ny, nx). */

#pragma OPENCL FP_CONTRACT OFF

#include "padded.h"

#ifdef USE_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif

#ifdef STORAGE_HALF
/* Half storage as raw 16-bit patterns, converted with integer operations that are
   exactly vload_half and vstore_half_rte (IEEE binary16, round to nearest even) but,
   unlike PoCL's library calls, vectorise with the work-item loop (measured 7x faster). */
typedef ushort store_t;

inline __attribute__((always_inline)) float half_bits_to_float(const uint h)
{
    const uint sign = (h & 0x8000u) << 16;
    const uint exponent = (h >> 10) & 0x1fu;
    const uint mantissa = h & 0x3ffu;
    const uint normal = ((h & 0x7fffu) << 13) + ((127u - 15u) << 23);
    const uint infnan = 0x7f800000u | (mantissa << 13);
    /* subnormal halves: mantissa * 2^-24, exact in float */
    const uint subnormal = as_uint((float)mantissa * 0x1.0p-24f);
    const uint magnitude = exponent == 0 ? subnormal : exponent == 31 ? infnan : normal;
    return as_float(sign | magnitude);
}

inline __attribute__((always_inline)) ushort float_to_half_bits(const float value)
{
    /* F. Giesen's float_to_half_fast3_rtne, branch-free: round to nearest even. */
    uint f = as_uint(value);
    const uint sign = f & 0x80000000u;
    f ^= sign;
    const uint overflow = f > 0x7f800000u ? 0x7e00u : 0x7c00u;        /* NaN : Inf */
    const float magic = as_float(((127u - 15u) + (23u - 10u) + 1u) << 23);
    const uint small = as_uint(as_float(f) + magic) - as_uint(magic);  /* subnormal, zero */
    const uint odd = (f >> 13) & 1u;
    const uint normal = (f + ((uint)(15 - 127) << 23) + 0xfffu + odd) >> 13;
    const uint magnitude = f >= 0x47800000u ? overflow : f < 0x38800000u ? small : normal;
    return (ushort)(magnitude | (sign >> 16));
}

#define LOAD(p, i) half_bits_to_float((p)[i])
#define STORE(p, i, v) ((p)[i] = float_to_half_bits(v))
#else
typedef real store_t;
#define LOAD(p, i) ((p)[i])
#define STORE(p, i, v) ((p)[i] = (v))
#endif

/* One statement per channel. */
#if CHANNELS == 1
#define FOR_CH(X, ...) X(0, __VA_ARGS__)
#elif CHANNELS == 3
#define FOR_CH(X, ...) X(0, __VA_ARGS__) X(1, __VA_ARGS__) X(2, __VA_ARGS__)
#else
#error "CHANNELS must be 1 or 3"
#endif

/* The neighbourhood K, from the host's list macro NEIGHBOURHOOD(FIRST, NEXT) (config
   .neighbour_list): FIRST(dz, dy, dx) for the first offset of config.offsets, then
   NEXT(dz, dy, dx) for each other in their order (DESIGN.md's, lexicographic in numpy
   axis order), so the sum rounds as the reference's s = t_0; s = s + t_k. */
#ifndef NEIGHBOURHOOD
#error "the host passes the kernel's offsets as NEIGHBOURHOOD(FIRST, NEXT)"
#endif
#define NEIGHBOUR_SUM NEIGHBOURHOOD(FIRST, NEXT)

/* Padded index of the neighbour c + o. */
#ifdef BOUNDARY_CLAMP
/* c + d clamped into the grid, times the axis' stride: precomputed for |d| <= 1, so a
   kernel of the faces, edges and corners compiles to what it always did; a kernel
   reaching further (and a HALO to hold it) clamps its far offsets here. */
#define CLAMP_AXIS(d, c, n, stride, minus, zero, plus) ((d) == 0 ? (zero) : (d) == -1 ? (minus) : (d) == 1 ? (plus) \
    : (clamp((c) + (d), 0, (n) - 1) + HALO) * (stride))
#define NB_INDEX(dz, dy, dx) (CLAMP_AXIS(dz, z, nz, SZ, zm, zc, zp) + CLAMP_AXIS(dy, y, ny, SY, ym, yc, yp) \
    + CLAMP_AXIS(dx, x, nx, 1, xm, xc, xp))
#else
#define NB_INDEX(dz, dy, dx) (ip + (dz) * SZ + (dy) * SY + (dx))
#endif

/* L(c + o) in channel ch, the boundary value outside the grid. */
#ifdef BOUNDARY_SKY
#define INSIDE_AXIS(d, c, n) ((d) == 0 ? 1 : (d) == -1 ? (c) > 0 : (d) == 1 ? (c) < (n) - 1 \
    : ((c) + (d) >= 0 && (c) + (d) < (n)))
#define INSIDE(dz, dy, dx) (INSIDE_AXIS(dz, z, nz) && INSIDE_AXIS(dy, y, ny) && INSIDE_AXIS(dx, x, nx))
#define NB_VALUE(ch, dz, dy, dx) \
    (INSIDE(dz, dy, dx) ? (real)LOAD(src##ch, NB_INDEX(dz, dy, dx)) : sky##ch)
#else
#define NB_VALUE(ch, dz, dy, dx) ((real)LOAD(src##ch, NB_INDEX(dz, dy, dx)))
#endif

/* a_o(c): the product over the axes o moves along, in increasing axis order. */
#ifdef AXIS
#if DIMS == 3
#define AXIS_FACTOR(dz, dy, dx) \
    ((dz) ? ((dy) ? ((dx) ? a012 : a01) : ((dx) ? a02 : a0)) : ((dy) ? ((dx) ? a12 : a1) : a2))
#else
#define AXIS_FACTOR(dz, dy, dx) ((dy) ? ((dx) ? a01 : a0) : a1)
#endif
#define TERM(ch, dz, dy, dx) (AXIS_FACTOR(dz, dy, dx) * NB_VALUE(ch, dz, dy, dx))
#else
#define TERM(ch, dz, dy, dx) NB_VALUE(ch, dz, dy, dx)
#endif

#define FIRST_CH(ch, dz, dy, dx) real s##ch = TERM(ch, dz, dy, dx);
#define NEXT_CH(ch, dz, dy, dx) s##ch = s##ch + TERM(ch, dz, dy, dx);
#define FIRST(dz, dy, dx) FOR_CH(FIRST_CH, dz, dy, dx)
#define NEXT(dz, dy, dx) FOR_CH(NEXT_CH, dz, dy, dx)

#ifdef CENTRE_WEIGHT
#define GATHER(ch, _) const real g##ch = s##ch * wn + (real)LOAD(src##ch, ip) * wc;
#else
#define GATHER(ch, _) const real g##ch = s##ch * wn;
#endif
#define WRITE(ch, _) STORE(dst##ch, ip, emit ? t * g##ch + e##ch : t * g##ch);
#define PLANES(ch, _) global const store_t* restrict src##ch = src + (size_t)(ch) * P; \
                      global store_t* restrict dst##ch = dst + (size_t)(ch) * P;

#define RULE_ARGS global const store_t* restrict src, global store_t* restrict dst, \
    global const real* restrict transmittance, global const real* restrict axis, \
    const int nx, const int ny, const int nz, const real wn, const real wc, \
    const real sky0, const real sky1, const real sky2

/* DESIGN.md's rule at cell (x, y, z) (z = 0 in 2D), written to dst; with emit, E = (e0,
   e1, e2) is added after T * G (a compile-time constant after inlining). */
/* always_inline: past PoCL's inlining threshold (k26) a call in the work-item loop
   stops the loop vectoriser (measured 5x slower). */
inline __attribute__((always_inline)) void flow_cell(RULE_ARGS, const int x, const int y, const int z,
                      const bool emit, const real e0, const real e1, const real e2)
{
    const int SY = PADDED_SY(nx);
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
#if DIMS == 3
    const int SZ = PADDED_SZ(nx, ny);
    const int j = (z * ny + y) * nx + x;
    const int N = nx * ny * nz;
#else
    const int SZ = 0;
    const int j = y * nx + x;
    const int N = nx * ny;
#endif
#ifdef BOUNDARY_CLAMP
    const int xm = max(x - 1, 0) + HALO, xc = x + HALO, xp = min(x + 1, nx - 1) + HALO;
    const int ym = (max(y - 1, 0) + HALO) * SY, yc = (y + HALO) * SY, yp = (min(y + 1, ny - 1) + HALO) * SY;
#if DIMS == 3
    const int zm = (max(z - 1, 0) + HALO) * SZ, zc = (z + HALO) * SZ, zp = (min(z + 1, nz - 1) + HALO) * SZ;
#else
    const int zm = 0, zc = 0, zp = 0;
#endif
#endif
#ifdef AXIS
    const real a0 = axis[j];
    const real a1 = axis[N + j];
    const real a01 = a0 * a1;
#if DIMS == 3
    const real a2 = axis[2 * N + j];
    const real a02 = a0 * a2;
    const real a12 = a1 * a2;
    const real a012 = a01 * a2;
#endif
#endif
    FOR_CH(PLANES, _)
    NEIGHBOUR_SUM
    FOR_CH(GATHER, _)
    const real t = transmittance[j];
    FOR_CH(WRITE, _)
}

/* One iteration over the whole grid: global size (nx, ny[, nz]). */
kernel void flow(RULE_ARGS, global const real* restrict emission)
{
    const int x = get_global_id(0);
    const int y = get_global_id(1);
#if DIMS == 3
    const int z = get_global_id(2);
    const int j = (z * ny + y) * nx + x;
    const int N = nx * ny * nz;
#else
    const int z = 0;
    const int j = y * nx + x;
    const int N = nx * ny;
#endif
#ifdef DENSE_EMISSION
    const real e0 = emission[j];
#if CHANNELS == 3
    const real e1 = emission[N + j], e2 = emission[2 * N + j];
#else
    const real e1 = 0, e2 = 0;
#endif
    flow_cell(src, dst, transmittance, axis, nx, ny, nz, wn, wc, sky0, sky1, sky2, x, y, z, true, e0, e1, e2);
#else
    flow_cell(src, dst, transmittance, axis, nx, ny, nz, wn, wc, sky0, sky1, sky2, x, y, z, false, 0, 0, 0);
#endif
}

#ifndef STORAGE_HALF
/* Sparse emitters, after flow on the same queue, at the flat unpadded cells cells[k] with
   colours[k * CHANNELS + ch]. With float or double storage, flow stored T * G rounded
   once, so adding E there rounds exactly as the dense rule's T * G + E: */
kernel void emit_add(global store_t* restrict dst, global const int* restrict cells,
                     global const real* restrict colours, const int nx, const int ny,
                     const int nz, const int count)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    const int cell = cells[k];
    const int x = cell % nx;
#if DIMS == 3
    const int y = (cell / nx) % ny;
    const int z = cell / (nx * ny);
#else
    const int y = cell / nx;
    const int z = 0;
#endif
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
    for (int ch = 0; ch < CHANNELS; ++ch)
        STORE(dst, (size_t)ch * P + ip, (real)LOAD(dst, (size_t)ch * P + ip) + colours[k * CHANNELS + ch]);
}

#else

/* ... but half storage has rounded T * G already, so there emit recomputes each listed
   cell with its E added, for the single rounding of T * G + E. */
kernel void emit(RULE_ARGS, global const int* restrict cells, global const real* restrict colours,
                 const int count)
{
    const int k = get_global_id(0);
    if (k >= count)
        return;
    const int cell = cells[k];
    const int x = cell % nx;
#if DIMS == 3
    const int y = (cell / nx) % ny;
    const int z = cell / (nx * ny);
#else
    const int y = cell / nx;
    const int z = 0;
#endif
    const real e0 = colours[k * CHANNELS];
#if CHANNELS == 3
    const real e1 = colours[k * CHANNELS + 1], e2 = colours[k * CHANNELS + 2];
#else
    const real e1 = 0, e2 = 0;
#endif
    flow_cell(src, dst, transmittance, axis, nx, ny, nz, wn, wc, sky0, sky1, sky2, x, y, z, true, e0, e1, e2);
}
#endif
