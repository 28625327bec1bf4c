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
    const int j = (z * ny + y) * nx + x;
    const int c[3] = {z, y, x};      /* numpy axis order (3D); 2D uses the last two */
    const int n[3] = {nz, ny, nx};
    const int stride[3] = {nx * ny, nx, 1};
    const int first = 3 - DIMS;      /* numpy axis 0's index in c, n, stride */
#ifdef ALBEDO
    const bool open = transmittance[j] > 0.0f;
#endif
#ifdef FURTHER
    const int P = PADDED_PLANE(nx, ny, nz);
    const int ip = PADDED_INDEX(x, y, z, nx, ny);
#endif
    for (int ch = 0; ch < CHANNELS; ++ch) {
        float e = emission[ch * N + j];
        float d[3] = {0.0f, 0.0f, 0.0f};
#ifdef ALBEDO
        for (int slot = 0; slot < 2 * DIMS && open; ++slot) {
            const int k = slot / 2;
            const int side = (slot & 1) ? 1 : -1;
            const int q = c[first + k] - side;   /* the solid cell's coordinate along k */
            if (q < 0 || q >= n[first + k])
                continue;
            const int js = j - side * stride[first + k];
            if (transmittance[js] != 0.0f)
                continue;
            const float a = albedo[ch * N + js];
            float b = a * faces[(slot * CHANNELS + ch) * N + j];
#ifdef FURTHER
            {
                const float u0 = coefficients[(ch * M) * P + ip];
                const float ua = coefficients[(ch * M + DIMS - k) * P + ip];
                const float fb = a * (Y0 * fmax(0.0f, c00 * u0 - ((float)side * c0a) * ua));
                b = b + fb;
                e = e + fb;
            }
#endif
            d[k] = d[k] + (float)side * b;
        }
#endif
#ifdef FURTHER
        emission[ch * N + j] = e;
#endif
        injection[(ch * M) * N + j] = K0 * e;
        for (int k = 0; k < DIMS; ++k) {
            directional[(ch * DIMS + k) * N + j] = d[k];
            injection[(ch * M + DIMS - k) * N + j] = K1 * d[k];
        }
    }
}
