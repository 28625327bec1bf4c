/* flowlight: the padded planar layout of the light, shared by flow.cl, lpv.cl and
   frame.cl (each #includes it; flowlight/backends/opencl/program.py expands it).

   A light plane (one per channel, or per channel and coefficient) is the grid with a
   HALO-cell border on every side (HALO, a #define: the config's halo, the kernel's reach):
   shape (nz + 2 HALO, ny + 2 HALO, nx + 2 HALO), 2D (ny + 2 HALO, nx + 2 HALO), the
   interior at +HALO; x varies fastest. */

#ifndef HALO
#error "the host passes the halo width as HALO (FlowConfig.halo: the kernel's reach)"
#endif

/* Row and slice strides of a padded plane, its size, and the padded index of (x, y, z)
   (z ignored in 2D). */
#define PADDED_SY(nx) ((nx) + 2 * HALO)
#define PADDED_SZ(nx, ny) (PADDED_SY(nx) * ((ny) + 2 * HALO))
#if DIMS == 3
#define PADDED_PLANE(nx, ny, nz) (PADDED_SZ(nx, ny) * ((nz) + 2 * HALO))
#define PADDED_INDEX(x, y, z, nx, ny) \
    (((z) + HALO) * PADDED_SZ(nx, ny) + ((y) + HALO) * PADDED_SY(nx) + ((x) + HALO))
#else
#define PADDED_PLANE(nx, ny, nz) PADDED_SZ(nx, ny)
#define PADDED_INDEX(x, y, z, nx, ny) (((y) + HALO) * PADDED_SY(nx) + ((x) + HALO))
#endif
