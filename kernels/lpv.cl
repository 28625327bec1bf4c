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

     DIMS            2 or 3;  CHANNELS  1 or 3
     BOUNDARY_CLAMP  neighbour coordinates clamped to the grid; otherwise the padded
                     buffers' one-cell halo holds the boundary value (dark: 0; sky:
                     K0 * sky in coefficient 0)
     AXIS            axis transmittance, one plane per numpy axis
     USE_DOUBLE      compute and store in double

   Layout: coefficients planar, plane (ch * (DIMS + 1) + i) of the padded grid
   (nz+2, ny+2, nx+2), interior at +1; transmittance, axis and injection J planar and
   unpadded (J: plane ch * (DIMS + 1) + i). */

#pragma OPENCL FP_CONTRACT OFF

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

/* One face offset's contribution: coefficient index a of the axis it moves along, its
   sign sg, the axis factor af (1 and unused without AXIS). */
inline __attribute__((always_inline)) void face_term(real S[M], global const real* restrict s,
    const int P, const int nb, const int a, const real sg, const real af, const bool first,
    const real c00, const real c0a, const real ca0, const real caa, const real ctt)
{
    const real u0 = s[nb];
    const real ua = s[a * P + nb];
    real p[M];
    p[0] = c00 * u0 + (sg * c0a) * ua;
    for (int t = 1; t < M; ++t)
        p[t] = t == a ? (sg * ca0) * u0 + caa * ua : ctt * s[t * P + nb];
#ifdef AXIS
    for (int t = 0; t < M; ++t)
        p[t] = af * p[t];
#endif
    for (int t = 0; t < M; ++t)
        S[t] = first ? p[t] : S[t] + p[t];
}

/* One iteration over the whole grid: global size (nx, ny[, nz]). */
kernel void lpv(global const real* restrict src, global real* restrict dst,
                global const real* restrict transmittance, global const real* restrict axis,
                global const real* restrict injection, const int nx, const int ny, const int nz,
                const real c00, const real c0a, const real ca0, const real caa, const real ctt)
{
    const int x = get_global_id(0);
    const int y = get_global_id(1);
    const int SY = nx + 2;
#if DIMS == 3
    const int z = get_global_id(2);
    const int SZ = SY * (ny + 2);
    const int P = SZ * (nz + 2);
    const int ip = (z + 1) * SZ + (y + 1) * SY + (x + 1);
    const int j = (z * ny + y) * nx + x;
    const int N = nx * ny * nz;
#else
    const int z = 0;
    const int SZ = 0;
    const int P = SY * (ny + 2);
    const int ip = (y + 1) * SY + (x + 1);
    const int j = y * nx + x;
    const int N = nx * ny;
#endif
#ifdef BOUNDARY_CLAMP
    const int xm = max(x - 1, 0) + 1, xc = x + 1, xp = min(x + 1, nx - 1) + 1;
    const int ym = (max(y - 1, 0) + 1) * SY, yc = (y + 1) * SY, yp = (min(y + 1, ny - 1) + 1) * SY;
#if DIMS == 3
    const int zm = (max(z - 1, 0) + 1) * SZ, zc = (z + 1) * SZ, zp = (min(z + 1, nz - 1) + 1) * SZ;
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
    for (int ch = 0; ch < CHANNELS; ++ch) {
        global const real* restrict s = src + (size_t)(ch * M) * P;
        real S[M];
#if DIMS == 3
        /* K = (-1,0,0) (0,-1,0) (0,0,-1) (0,0,1) (0,1,0) (1,0,0); numpy axes z, y, x are
           coefficients 3, 2, 1 */
        face_term(S, s, P, NB_INDEX(-1, 0, 0), 3, (real)1, a0, true, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, -1, 0), 2, (real)1, a1, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 0, -1), 1, (real)1, a2, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 0, 1), 1, (real)-1, a2, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 1, 0), 2, (real)-1, a1, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(1, 0, 0), 3, (real)-1, a0, false, c00, c0a, ca0, caa, ctt);
#else
        /* K = (-1,0) (0,-1) (0,1) (1,0); numpy axes y, x are coefficients 2, 1 */
        face_term(S, s, P, NB_INDEX(0, -1, 0), 2, (real)1, a0, true, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 0, -1), 1, (real)1, a1, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 0, 1), 1, (real)-1, a1, false, c00, c0a, ca0, caa, ctt);
        face_term(S, s, P, NB_INDEX(0, 1, 0), 2, (real)-1, a0, false, c00, c0a, ca0, caa, ctt);
#endif
        for (int i = 0; i < M; ++i)
            dst[(size_t)(ch * M + i) * P + ip] = t * S[i] + injection[(size_t)(ch * M + i) * N + j];
    }
}
