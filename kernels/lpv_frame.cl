/* flowlight: the lpv's injection of one frame on the device (DESIGN.md "Injection", "The
   lit frame"; the host's flowlight.light.lpv_frame), after the flow's frame kernels
   (kernels/frame.cl) have written, for the frame's lights and objects, the transmittance
   T, the isotropic emission E (E_scene + the bounce albedo * r of every exposed face +
   the scratchpad) and each open cell's faces' received light r (RECORD_FACES: plane
   (slot * CHANNELS + ch), slot in numpy axis order, side -1 then +1, the face of the
   solid cell s = c - side e_k, its normal side e_k into c).

     inject     per cell and channel, over the exposed faces in slot order:
                    b = albedo(s) * r           [+ albedo(s) * Y0 * max(0, c00 u0 - n_a c0a u_a)
                                                 with FURTHER, u = V(c) at the frame's start,
                                                 a the face's world axis, n_a its sign; that
                                                 part also added to E, which is written back]
                    D_k = D_k + side * b        (numpy axis k of the face's normal)
                J0 = K0 * E,  J[1 + a] = K1 * D_k (world axis a = DIMS - 1 - k), each a
                product rounded once, as flowlight.model.lpv.injection rounds it
   Everything is float32 (the host's D is summed in float64: the tests' tolerance of
   the direct light covers it). Layouts: planar and unpadded (plane * N + j) except the
   coefficients V (padded planar, padded.h); D planes ch * DIMS + k (numpy axis k),
   J planes ch * (DIMS + 1) + i. Defines: DIMS, CHANNELS, HALO, ALBEDO, FURTHER. */

#pragma OPENCL FP_CONTRACT OFF

#include "padded.h"

#define M (DIMS + 1)

/* Written on scalars, the faces and channels unrolled by macros (FACE, CHANNEL), as
   kernels/lpv.cl is: private arrays and loops over them kept PoCL from vectorising. */
#if CHANNELS == 1
#define FOR_CH(X) X(0)
#else
#define FOR_CH(X) X(0) X(1) X(2)
#endif

#ifdef FURTHER
/* the lpv's further bounce of the face: what V(c) carries into the wall, albedo included */
#define FURTHER_TERM(CH, A, SIDE) { \
        const float fb_ = a_ * (Y0 * fmax(0.0f, c00 * u0_ - ((float)(SIDE) * c0a) * coefficients[((CH) * M + (A)) * P + ip])); \
        b_ = b_ + fb_; \
        e_ = e_ + fb_; \
    }
#define START_U0(CH) const float u0_ = coefficients[((CH) * M) * P + ip];
#define STORE_E(CH) emission[(CH) * N + j] = e_;
#else
#define FURTHER_TERM(CH, A, SIDE)
#define START_U0(CH)
#define STORE_E(CH)
#endif

/* face SLOT of channel CH: the solid cell j - SIDE * STRIDE (INSIDE: it is in the grid),
   A the coefficient of its normal's world axis, D the sum it adds to */
#define FACE(CH, SLOT, A, SIDE, INSIDE, STRIDE, D) \
    if ((INSIDE) && transmittance[j - (SIDE) * (STRIDE)] == 0.0f) { \
        const float a_ = albedo[(CH) * N + j - (SIDE) * (STRIDE)]; \
        float b_ = a_ * faces[((SLOT) * CHANNELS + (CH)) * N + j]; \
        FURTHER_TERM(CH, A, SIDE) \
        D = D + (float)(SIDE) * b_; \
    }

#if DIMS == 3
#define FACES(CH) \
    FACE(CH, 0, 3, -1, z + 1 < nz, SZ, dz_) FACE(CH, 1, 3, 1, z >= 1, SZ, dz_) \
    FACE(CH, 2, 2, -1, y + 1 < ny, nx, dy_) FACE(CH, 3, 2, 1, y >= 1, nx, dy_) \
    FACE(CH, 4, 1, -1, x + 1 < nx, 1, dx_) FACE(CH, 5, 1, 1, x >= 1, 1, dx_)
#define STORE_D(CH) \
    directional[((CH) * DIMS) * N + j] = dz_; directional[((CH) * DIMS + 1) * N + j] = dy_; \
    directional[((CH) * DIMS + 2) * N + j] = dx_; \
    injection[((CH) * M + 3) * N + j] = K1 * dz_; injection[((CH) * M + 2) * N + j] = K1 * dy_; \
    injection[((CH) * M + 1) * N + j] = K1 * dx_;
#else
#define FACES(CH) \
    FACE(CH, 0, 2, -1, y + 1 < ny, nx, dy_) FACE(CH, 1, 2, 1, y >= 1, nx, dy_) \
    FACE(CH, 2, 1, -1, x + 1 < nx, 1, dx_) FACE(CH, 3, 1, 1, x >= 1, 1, dx_)
#define STORE_D(CH) \
    directional[((CH) * DIMS) * N + j] = dy_; directional[((CH) * DIMS + 1) * N + j] = dx_; \
    injection[((CH) * M + 2) * N + j] = K1 * dy_; injection[((CH) * M + 1) * N + j] = K1 * dx_;
#endif

#ifdef ALBEDO
#define LIT_FACES(CH) if (open) { START_U0(CH) FACES(CH) }
#else
#define LIT_FACES(CH)
#endif

#define CHANNEL(CH) { \
        float e_ = emission[(CH) * N + j]; \
        float dz_ = 0.0f, dy_ = 0.0f, dx_ = 0.0f; \
        LIT_FACES(CH) \
        STORE_E(CH) \
        injection[((CH) * M) * N + j] = K0 * e_; \
        STORE_D(CH) \
    }

kernel void inject(global const float* restrict transmittance, global float* restrict emission,
                   global const float* restrict faces, global const float* restrict albedo,
                   global const float* restrict coefficients, global float* restrict directional,
                   global float* restrict injection, const int nx, const int ny, const int nz,
                   const float K0, const float K1, const float Y0, const float c00, const float c0a)
{
    const int x = get_global_id(0);
    const int y = get_global_id(1);
#if DIMS == 3
    const int z = get_global_id(2);
#else
    const int z = 0;
#endif
    const int N = nx * ny * nz;
    const int SZ = nx * ny;
    const int j = (z * ny + y) * nx + x;
    const bool open = transmittance[j] > 0.0f;
#ifdef FURTHER
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
#endif
    FOR_CH(CHANNEL)
}
