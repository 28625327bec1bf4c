/* flowlight: one iteration of DESIGN.md's light propagation volumes, V -> V'.

   Per cell c and channel, over the face offsets o in the order of K (the source
   s = c + o sends light along e = -o, world axis a, sign sg):
       p0  = c00 * u0 + (sg * c0a) * u_a
       p_a = (sg * ca0) * u0 + caa * u_a
       p_t = ctt * u_t                      (the other axes)
       p   = A(c, k) * p                    (with AXIS)
       S   = p, then S = S + p
       V'  = T * S + J
   Each operation rounds once (FP_CONTRACT OFF); sg * c is exact.

   Written on scalars, the face terms and the channels unrolled by macros (FACE,
   CHANNEL): a loop over the channels or private coefficient arrays kept PoCL from
   vectorising the work-item loop (measured on a loaded 2-core machine: 20 to 70 times
   slower, the same bits).

     DIMS            2 or 3;  CHANNELS  1 or 3
     BOUNDARY_CLAMP  neighbour coordinates clamped to the grid; otherwise the padded
                     buffers' halo (HALO cells) holds the boundary value (dark: 0; sky:
                     K0 * sky in coefficient 0)
     AXIS            axis transmittance, one plane per numpy axis
     USE_DOUBLE      compute and store in double
     GEOMETRY        occlusion="geometry" (DESIGN.md "Occlusion, the geometry volume"):
                     before the weights, per face offset o, u = j + Phi_o(c) * (u - j)
                     coefficient by coefficient, j = J(s) (0 outside the grid), Phi planar
                     unpadded, plane o (the order of K); without it Phi is never read

   Layout: coefficients planar, plane (ch * (DIMS + 1) + i) of the padded grid
   (padded.h: (nz+2H, ny+2H, nx+2H), interior at +H, H = HALO); transmittance, axis, injection J
   and Phi planar and unpadded (J: plane ch * (DIMS + 1) + i; Phi: plane o). */

#pragma OPENCL FP_CONTRACT OFF

#include "padded.h"

#ifdef USE_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif

#define M (DIMS + 1)

#define PICK(d, minus, zero, plus) ((d) < 0 ? (minus) : (d) > 0 ? (plus) : (zero))
#ifdef BOUNDARY_CLAMP
#define NB_INDEX(dz, dy, dx) (PICK(dz, zm, zc, zp) + PICK(dy, ym, yc, yp) + PICK(dx, xm, xc, xp))
#else
#define NB_INDEX(dz, dy, dx) (ip + (dz) * SZ + (dy) * SY + (dx))
#endif

/* One face offset's contribution, written out per coefficient on scalars (no private
   arrays, no loops over coefficients: PoCL's work-item loop then vectorises the kernel
   as it does the flow's). A is the coefficient index of the axis the offset moves along
   (a literal, so the choice of each coefficient's rule folds at compile time), SG its
   sign, AF the axis factor (unused without AXIS), FIRST whether S starts here. */
#define TERM(t, A, SG, u0, ua, ut) ((t) == (A) ? ((SG) * ca0) * (u0) + caa * (ua) : ctt * (ut))
#ifdef AXIS
#define FACTOR(AF, p) ((AF) * (p))
#else
#define FACTOR(AF, p) (p)
#endif
#define ACC(FIRST, S, p) S = (FIRST) ? (p) : S + (p)
#ifdef GEOMETRY
/* The light that has travelled, V(s) - J(s), passes Phi: u = j + F * (u - j), j = J(s)
   read at JOFF (unpadded) from the cell's, 0 where IN (s in the grid) is false. A
   conditional load: an unconditional one from the cell's own index and a select
   measured twice as slow on PoCL (64^3, 10 to 14 ms an iteration against 4 to 6). */
#define SEEN(IN, JOFF, F, I, u) { \
        const real j_ = (IN) ? inj[(I) * N + (JOFF)] : (real)0; \
        u = j_ + (F) * (u - j_); \
    }
#else
#define SEEN(IN, JOFF, F, I, u)
#endif
#if DIMS == 3
#define FACE(NB, A, SG, AF, FIRST, IN, JOFF, F) do { \
        const int nb_ = (NB); \
        real u0_ = s[nb_], u1_ = s[P + nb_], u2_ = s[2 * P + nb_], u3_ = s[3 * P + nb_]; \
        SEEN(IN, JOFF, F, 0, u0_) SEEN(IN, JOFF, F, 1, u1_) SEEN(IN, JOFF, F, 2, u2_) SEEN(IN, JOFF, F, 3, u3_) \
        const real ua_ = (A) == 1 ? u1_ : (A) == 2 ? u2_ : u3_; \
        const real q0_ = FACTOR(AF, c00 * u0_ + ((SG) * c0a) * ua_); \
        const real q1_ = FACTOR(AF, TERM(1, A, SG, u0_, ua_, u1_)); \
        const real q2_ = FACTOR(AF, TERM(2, A, SG, u0_, ua_, u2_)); \
        const real q3_ = FACTOR(AF, TERM(3, A, SG, u0_, ua_, u3_)); \
        ACC(FIRST, S0, q0_); ACC(FIRST, S1, q1_); ACC(FIRST, S2, q2_); ACC(FIRST, S3, q3_); \
    } while (0)
#else
#define FACE(NB, A, SG, AF, FIRST, IN, JOFF, F) do { \
        const int nb_ = (NB); \
        real u0_ = s[nb_], u1_ = s[P + nb_], u2_ = s[2 * P + nb_]; \
        SEEN(IN, JOFF, F, 0, u0_) SEEN(IN, JOFF, F, 1, u1_) SEEN(IN, JOFF, F, 2, u2_) \
        const real ua_ = (A) == 1 ? u1_ : u2_; \
        const real q0_ = FACTOR(AF, c00 * u0_ + ((SG) * c0a) * ua_); \
        const real q1_ = FACTOR(AF, TERM(1, A, SG, u0_, ua_, u1_)); \
        const real q2_ = FACTOR(AF, TERM(2, A, SG, u0_, ua_, u2_)); \
        ACC(FIRST, S0, q0_); ACC(FIRST, S1, q1_); ACC(FIRST, S2, q2_); \
    } while (0)
#endif

/* One channel of one cell: the face terms in the order of K, then V' = T * S + J. */
#if DIMS == 3
/* K = (-1,0,0) (0,-1,0) (0,0,-1) (0,0,1) (0,1,0) (1,0,0); numpy axes z, y, x are
   coefficients 3, 2, 1 */
#define CHANNEL(CH) do { \
        global const real* restrict s = src + (size_t)((CH) * M) * P; \
        global real* restrict out = dst + (size_t)((CH) * M) * P + ip; \
        global const real* restrict inj = injection + (size_t)((CH) * M) * N + j; \
        real S0, S1, S2, S3; \
        FACE(NB_INDEX(-1, 0, 0), 3, (real)1, a0, true, z > 0, -nx * ny, f0); \
        FACE(NB_INDEX(0, -1, 0), 2, (real)1, a1, false, y > 0, -nx, f1); \
        FACE(NB_INDEX(0, 0, -1), 1, (real)1, a2, false, x > 0, -1, f2); \
        FACE(NB_INDEX(0, 0, 1), 1, (real)-1, a2, false, x < nx - 1, 1, f3); \
        FACE(NB_INDEX(0, 1, 0), 2, (real)-1, a1, false, y < ny - 1, nx, f4); \
        FACE(NB_INDEX(1, 0, 0), 3, (real)-1, a0, false, z < nz - 1, nx * ny, f5); \
        out[0] = t * S0 + inj[0]; \
        out[P] = t * S1 + inj[N]; \
        out[2 * P] = t * S2 + inj[2 * N]; \
        out[3 * P] = t * S3 + inj[3 * N]; \
    } while (0)
#else
/* K = (-1,0) (0,-1) (0,1) (1,0); numpy axes y, x are coefficients 2, 1 */
#define CHANNEL(CH) do { \
        global const real* restrict s = src + (size_t)((CH) * M) * P; \
        global real* restrict out = dst + (size_t)((CH) * M) * P + ip; \
        global const real* restrict inj = injection + (size_t)((CH) * M) * N + j; \
        real S0, S1, S2; \
        FACE(NB_INDEX(0, -1, 0), 2, (real)1, a0, true, y > 0, -nx, f0); \
        FACE(NB_INDEX(0, 0, -1), 1, (real)1, a1, false, x > 0, -1, f1); \
        FACE(NB_INDEX(0, 0, 1), 1, (real)-1, a1, false, x < nx - 1, 1, f2); \
        FACE(NB_INDEX(0, 1, 0), 2, (real)-1, a0, false, y < ny - 1, nx, f3); \
        out[0] = t * S0 + inj[0]; \
        out[P] = t * S1 + inj[N]; \
        out[2 * P] = t * S2 + inj[2 * N]; \
    } while (0)
#endif

/* One iteration over the whole grid: global size (nx, ny[, nz]). */
kernel void lpv(global const real* restrict src, global real* restrict dst,
                global const real* restrict transmittance, global const real* restrict axis,
                global const real* restrict injection, global const real* restrict phi,
                const int nx, const int ny, const int nz,
                const real c00, const real c0a, const real ca0, const real caa, const real ctt)
{
    const int x = get_global_id(0);
    const int y = get_global_id(1);
    const int SY = PADDED_SY(nx);
#if DIMS == 3
    const int z = get_global_id(2);
    const int SZ = PADDED_SZ(nx, ny);
    const int j = (z * ny + y) * nx + x;
    const int N = nx * ny * nz;
#else
    const int z = 0;
    const int SZ = 0;
    const int j = y * nx + x;
    const int N = nx * ny;
#endif
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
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
    const real a0 = axis[j], a1 = axis[N + j];
#if DIMS == 3
    const real a2 = axis[2 * N + j];
#endif
#else
    const real a0 = 1, a1 = 1, a2 = 1;
#endif
    const real t = transmittance[j];
#ifdef GEOMETRY
    const real f0 = phi[j], f1 = phi[N + j], f2 = phi[2 * N + j], f3 = phi[3 * N + j];
#if DIMS == 3
    const real f4 = phi[4 * N + j], f5 = phi[5 * N + j];
#endif
#endif
    /* the channels written out, not looped: a loop over them keeps PoCL from
       vectorising the work-item loop (measured: 3 channels 20x slower than 1) */
    CHANNEL(0);
#if CHANNELS == 3
    CHANNEL(1);
    CHANNEL(2);
#endif
}

/* The accumulated frame's start on the device (DESIGN.md "The accumulated frame" step 3)
   in the grid's cells of one coefficient buffer, the halo keeping its boundary value:
   dark (load 0; the host writes the dark state instead) or, under GEOMETRY, V = J (load
   1: the injection's first step is free of the geometry volume). Global size
   (nx, ny[, nz]). */
kernel void lpv_start(global real* restrict v, global const real* restrict injection, const int load,
                      const int nx, const int ny, const int nz)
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
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
    for (int plane = 0; plane < CHANNELS * M; ++plane)
        v[plane * P + ip] = load ? injection[plane * N + j] : (real)0;
}
