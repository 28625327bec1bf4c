/* flowlight: the lpv's geometry volume built on the device from the device's T (DESIGN.md
   "Occlusion, the geometry volume" steps 1 to 3; the host's flowlight.model.geometry),
   when the resident frame's objects have been written into T. Three passes, each in the
   rule's order, every sum, difference and product rounded once (FP_CONTRACT OFF), so the
   bits are the host builder's given the same T:

     face_differences   Delta_k = T(c) - T(c - e_k) on every face of numpy axis k, 0 on
                        the grid's border planes;        global size (nx+1, ny+1[, nz+1])
     geometry_volume    at corner q, per numpy axis k over its N = 2^(DIMS-1) faces of
                        axis k (the face plane q_k, cells q_j - 1 and q_j along each other
                        axis j, lexicographic, the first varying slowest; a face outside
                        the grid is 0): s_k and a_k the sums of Delta and |Delta|, left to
                        right; then G0 = g0 * (a_0 + a_1 [+ a_2]), G_k = g1 * s_k;
                                                         global size as above
     face_transmission  per cell c and face offset o (the order of K), the face of c
                        towards s = c + o, crossed along -o (sign SG along numpy axis k):
                        over its N corners (lexicographic) b0 and bk the sums of G0 and
                        G_k, left to right; B = (b0 + SG * bk) * (1 / N),
                        Phi = 1 - min(max(B, 0), 1);    global size (nx, ny[, nz])

   Layouts, x varying fastest: T planar unpadded (the frame's); Delta one buffer, numpy
   axis 0's faces first, each block the grid with one more plane along its axis and one
   zero face more each side along the others (BLOCK_ below); G
   (DIMS + 1) planes of the corner lattice (nx+1)(ny+1)[(nz+1)], by world axis as the
   coefficients (G0, Gx, Gy[, Gz]) (numpy axis k is plane 1 + DIMS-1-k); Phi 2 DIMS
   planes of the grid, plane o, as kernels/lpv.cl reads it. Float32, the resident
   frame's precision. Defines: DIMS. */

#pragma OPENCL FP_CONTRACT OFF

typedef float real;

/* The work-item's cell or corner (x, y, z), z = 0 in 2D. */
#if DIMS == 3
#define WORK_ITEM const int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2)
#else
#define WORK_ITEM const int x = get_global_id(0), y = get_global_id(1), z = 0
#endif

/* Index of (x, y, z) in a block of shape (sx, sy[, sz]), x fastest (z ignored in 2D). */
#if DIMS == 3
#define AT(x, y, z, sx, sy) (((z) * (sy) + (y)) * (sx) + (x))
#else
#define AT(x, y, z, sx, sy) ((y) * (sx) + (x))
#endif

/* The Delta blocks, numpy axis 0's first (3D numpy axes (z, y, x), 2D (y, x)), each
   padded by one zero face on each side of its other axes, so that a corner reads its
   faces with no test of the grid's border: block W (world axis) has n_W + 1 face planes
   along W and n + 2 along the others; face (plane p along W, cells c along the others)
   sits at p along W and c + 1 along the others. The host zero-fills the buffer once;
   face_differences writes only the grid's faces. */
#if DIMS == 3
#define AND_Z(cond) && (cond)
#define BLOCK_Z 0
#define BLOCK_Y ((nz + 1) * (ny + 2) * (nx + 2))
#define BLOCK_X (BLOCK_Y + (nz + 2) * (ny + 1) * (nx + 2))
#else
#define AND_Z(cond)
#define BLOCK_Y 0
#define BLOCK_X ((ny + 1) * (nx + 2))
#endif
/* face at padded coordinates (the plane along its own axis, cell + 1 along the others) */
#define PAD_X(x, y, z) delta[BLOCK_X + AT(x, y, z, nx + 1, ny + 2)]
#define PAD_Y(x, y, z) delta[BLOCK_Y + AT(x, y, z, nx + 2, ny + 1)]
#define PAD_Z(x, y, z) delta[BLOCK_Z + AT(x, y, z, nx + 2, ny + 2)]
#if DIMS == 3
#define ZP(z) ((z) + 1)
#else
#define ZP(z) (z)
#endif

kernel void face_differences(global const real* restrict transmittance, global real* restrict delta,
                             const int nx, const int ny, const int nz)
{
    WORK_ITEM;
    /* the faces of world axis x at plane x exist for cells y < ny (and z < nz), and so on */
    if (y < ny AND_Z(z < nz))
        PAD_X(x, y + 1, ZP(z)) = (x > 0 && x < nx) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x - 1, y, z, nx, ny)] : (real)0;
    if (x < nx AND_Z(z < nz))
        PAD_Y(x + 1, y, ZP(z)) = (y > 0 && y < ny) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x, y - 1, z, nx, ny)] : (real)0;
#if DIMS == 3
    if (x < nx && y < ny)
        PAD_Z(x + 1, y + 1, z) = (z > 0 && z < nz) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x, y, z - 1, nx, ny)] : (real)0;
#endif
}

/* |q| as its bits with the sign cleared: fabs exactly, which PoCL does not vectorise */
#define ABS(q) as_float(as_uint(q) & 0x7fffffffu)
/* s and a over the faces q0.. of one axis, left to right */
#if DIMS == 3
#define SUMS(s, a, q0, q1, q2, q3) \
    const real s = ((q0 + q1) + q2) + q3; \
    const real a = ((ABS(q0) + ABS(q1)) + ABS(q2)) + ABS(q3);
#else
#define SUMS(s, a, q0, q1) \
    const real s = q0 + q1; \
    const real a = ABS(q0) + ABS(q1);
#endif

kernel void geometry_volume(global const real* restrict delta, global real* restrict volume,
                            const int nx, const int ny, const int nz, const real g0, const real g1)
{
    WORK_ITEM;
    /* corner q's faces of each axis: cells q_j - 1 and q_j along the others, which sit
       at q_j and q_j + 1 in the padded blocks */
#if DIMS == 3
    const int NC = (nx + 1) * (ny + 1) * (nz + 1);
    /* numpy axis 0 (z): the other axes (y, x), lexicographic */
    const real z0 = PAD_Z(x, y, z), z1 = PAD_Z(x + 1, y, z), z2 = PAD_Z(x, y + 1, z), z3 = PAD_Z(x + 1, y + 1, z);
    /* numpy axis 1 (y): the other axes (z, x) */
    const real y0 = PAD_Y(x, y, z), y1 = PAD_Y(x + 1, y, z), y2 = PAD_Y(x, y, z + 1), y3 = PAD_Y(x + 1, y, z + 1);
    /* numpy axis 2 (x): the other axes (z, y) */
    const real x0 = PAD_X(x, y, z), x1 = PAD_X(x, y + 1, z), x2 = PAD_X(x, y, z + 1), x3 = PAD_X(x, y + 1, z + 1);
    SUMS(sz, az, z0, z1, z2, z3)
    SUMS(sy, ay, y0, y1, y2, y3)
    SUMS(sx, ax, x0, x1, x2, x3)
    const int q = AT(x, y, z, nx + 1, ny + 1);
    volume[q] = g0 * ((az + ay) + ax);
    volume[NC + q] = g1 * sx;
    volume[2 * NC + q] = g1 * sy;
    volume[3 * NC + q] = g1 * sz;
#else
    const int NC = (nx + 1) * (ny + 1);
    /* numpy axis 0 (y): the other axis x; numpy axis 1 (x): the other axis y */
    const real y0 = PAD_Y(x, y, z), y1 = PAD_Y(x + 1, y, z);
    const real x0 = PAD_X(x, y, z), x1 = PAD_X(x, y + 1, z);
    SUMS(sy, ay, y0, y1)
    SUMS(sx, ax, x0, x1)
    const int q = AT(x, y, z, nx + 1, ny + 1);
    volume[q] = g0 * (ay + ax);
    volume[NC + q] = g1 * sx;
    volume[2 * NC + q] = g1 * sy;
#endif
}

/* Phi of one face from its corners' sums: B = (b0 + SG * bk) * (1 / N) */
/* min(max(b, 0), 1) as selects: PoCL does not vectorise fmin and fmax (measured at 64^3:
   the pass 12 ms with them, 1 ms with these); the same value for every finite b */
#define CLAMP01(b) ((b) > (real)1 ? (real)1 : (b) > (real)0 ? (b) : (real)0)
#define PHI(b0, bk, SG) ((real)1 - CLAMP01(((b0) + ((SG) > 0 ? (bk) : -(bk))) * INV_N))
/* component W of the cell's corner (x + DX, y + DY[, z + DZ]), loaded once: gW_DZ DY DX */
#define LOAD(W, DZ, DY, DX) const real g##W##_##DZ##DY##DX = volume[(W) * NC + q + (DZ) * SZ + (DY) * SY + (DX)];
#define LOAD_CORNERS(W) LOAD(W, 0, 0, 0) LOAD(W, 0, 0, 1) LOAD(W, 0, 1, 0) LOAD(W, 0, 1, 1) \
                        LOAD(W, 1, 0, 0) LOAD(W, 1, 0, 1) LOAD(W, 1, 1, 0) LOAD(W, 1, 1, 1)
#define LOAD_CORNERS_2D(W) LOAD(W, 0, 0, 0) LOAD(W, 0, 0, 1) LOAD(W, 0, 1, 0) LOAD(W, 0, 1, 1)

kernel void face_transmission(global const real* restrict volume, global real* restrict phi,
                              const int nx, const int ny, const int nz)
{
    WORK_ITEM;
    const int SY = nx + 1;
    const int q = AT(x, y, z, nx + 1, ny + 1);
    const int j = AT(x, y, z, nx, ny);
#if DIMS == 3
    const int SZ = (nx + 1) * (ny + 1);
    const int NC = SZ * (nz + 1);
    const int N = nx * ny * nz;
    const real INV_N = (real)0.25;
    LOAD_CORNERS(0) LOAD_CORNERS(1) LOAD_CORNERS(2) LOAD_CORNERS(3)
    /* a face's corners, lexicographic over the other axes: numpy axis 0 (z) at plane
       DZ over (y, x); axis 1 (y) at DY over (z, x); axis 2 (x) at DX over (z, y) */
#define SUM_Z(W, DZ) ((g##W##_##DZ##00 + g##W##_##DZ##01) + g##W##_##DZ##10) + g##W##_##DZ##11
#define SUM_Y(W, DY) ((g##W##_0##DY##0 + g##W##_0##DY##1) + g##W##_1##DY##0) + g##W##_1##DY##1
#define SUM_X(W, DX) ((g##W##_00##DX + g##W##_01##DX) + g##W##_10##DX) + g##W##_11##DX
    /* K = (-1,0,0) (0,-1,0) (0,0,-1) (0,0,1) (0,1,0) (1,0,0): the source below along an
       axis sends +1 (the face plane c's own), above sends -1 (plane c + 1) */
    phi[j] = PHI(SUM_Z(0, 0), SUM_Z(3, 0), 1);
    phi[N + j] = PHI(SUM_Y(0, 0), SUM_Y(2, 0), 1);
    phi[2 * N + j] = PHI(SUM_X(0, 0), SUM_X(1, 0), 1);
    phi[3 * N + j] = PHI(SUM_X(0, 1), SUM_X(1, 1), -1);
    phi[4 * N + j] = PHI(SUM_Y(0, 1), SUM_Y(2, 1), -1);
    phi[5 * N + j] = PHI(SUM_Z(0, 1), SUM_Z(3, 1), -1);
#else
    const int SZ = 0;
    const int NC = (nx + 1) * (ny + 1);
    const int N = nx * ny;
    const real INV_N = (real)0.5;
    LOAD_CORNERS_2D(0) LOAD_CORNERS_2D(1) LOAD_CORNERS_2D(2)
    /* numpy axis 0 (y) at plane DY over x; axis 1 (x) at DX over y */
#define SUM_Y(W, DY) g##W##_0##DY##0 + g##W##_0##DY##1
#define SUM_X(W, DX) g##W##_00##DX + g##W##_01##DX
    /* K = (-1,0) (0,-1) (0,1) (1,0) */
    phi[j] = PHI(SUM_Y(0, 0), SUM_Y(2, 0), 1);
    phi[N + j] = PHI(SUM_X(0, 0), SUM_X(1, 0), 1);
    phi[2 * N + j] = PHI(SUM_X(0, 1), SUM_X(1, 1), -1);
    phi[3 * N + j] = PHI(SUM_Y(0, 1), SUM_Y(2, 1), -1);
#endif
}
