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
   axis 0's faces first, each block the grid with one more plane along its axis; G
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

/* The Delta blocks: numpy axis 0 first. In 3D numpy axes (z, y, x); in 2D (y, x). Face
   (x, y, z) of the block of world axis W sits at plane W's coordinate, between the cells
   there and one lower along W. */
#if DIMS == 3
#define AND_Z(cond) && (cond)
#define BLOCK_Z 0
#define BLOCK_Y ((nz + 1) * ny * nx)
#define BLOCK_X (BLOCK_Y + nz * (ny + 1) * nx)
#else
#define AND_Z(cond)
#define BLOCK_Y 0
#define BLOCK_X ((ny + 1) * nx)
#endif
#define FACE_X(x, y, z) delta[BLOCK_X + AT(x, y, z, nx + 1, ny)]
#define FACE_Y(x, y, z) delta[BLOCK_Y + AT(x, y, z, nx, ny + 1)]
#define FACE_Z(x, y, z) delta[BLOCK_Z + AT(x, y, z, nx, ny)]

kernel void face_differences(global const real* restrict transmittance, global real* restrict delta,
                             const int nx, const int ny, const int nz)
{
    WORK_ITEM;
    /* the faces of world axis x at plane x exist for cells y < ny (and z < nz), and so on */
    if (y < ny AND_Z(z < nz))
        FACE_X(x, y, z) = (x > 0 && x < nx) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x - 1, y, z, nx, ny)] : (real)0;
    if (x < nx AND_Z(z < nz))
        FACE_Y(x, y, z) = (y > 0 && y < ny) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x, y - 1, z, nx, ny)] : (real)0;
#if DIMS == 3
    if (x < nx && y < ny)
        FACE_Z(x, y, z) = (z > 0 && z < nz) ? transmittance[AT(x, y, z, nx, ny)] - transmittance[AT(x, y, z - 1, nx, ny)] : (real)0;
#endif
}

/* A face of the block (0 where its cell coordinates leave the grid: the corner's faces
   beyond the border) */
#define FX(x, y, z) (((y) >= 0 && (y) < ny AND_Z((z) >= 0 && (z) < nz)) ? FACE_X(x, y, z) : (real)0)
#define FY(x, y, z) (((x) >= 0 && (x) < nx AND_Z((z) >= 0 && (z) < nz)) ? FACE_Y(x, y, z) : (real)0)
#define FZ(x, y, z) (((x) >= 0 && (x) < nx && (y) >= 0 && (y) < ny) ? FACE_Z(x, y, z) : (real)0)

/* s and a over the faces f0.. of one axis, left to right */
#if DIMS == 3
#define SUMS(s, a, q0, q1, q2, q3) \
    const real s = ((q0 + q1) + q2) + q3; \
    const real a = ((fabs(q0) + fabs(q1)) + fabs(q2)) + fabs(q3);
#else
#define SUMS(s, a, q0, q1) \
    const real s = q0 + q1; \
    const real a = fabs(q0) + fabs(q1);
#endif

kernel void geometry_volume(global const real* restrict delta, global real* restrict volume,
                            const int nx, const int ny, const int nz, const real g0, const real g1)
{
    WORK_ITEM;
#if DIMS == 3
    const int NC = (nx + 1) * (ny + 1) * (nz + 1);
    /* numpy axis 0 (z): the other axes (y, x), lexicographic */
    const real z0 = FZ(x - 1, y - 1, z), z1 = FZ(x, y - 1, z), z2 = FZ(x - 1, y, z), z3 = FZ(x, y, z);
    /* numpy axis 1 (y): the other axes (z, x) */
    const real y0 = FY(x - 1, y, z - 1), y1 = FY(x, y, z - 1), y2 = FY(x - 1, y, z), y3 = FY(x, y, z);
    /* numpy axis 2 (x): the other axes (z, y) */
    const real x0 = FX(x, y - 1, z - 1), x1 = FX(x, y, z - 1), x2 = FX(x, y - 1, z), x3 = FX(x, y, z);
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
    const real y0 = FY(x - 1, y, z), y1 = FY(x, y, z);
    const real x0 = FX(x, y - 1, z), x1 = FX(x, y, z);
    SUMS(sy, ay, y0, y1)
    SUMS(sx, ax, x0, x1)
    const int q = AT(x, y, z, nx + 1, ny + 1);
    volume[q] = g0 * (ay + ax);
    volume[NC + q] = g1 * sx;
    volume[2 * NC + q] = g1 * sy;
#endif
}

/* G0 and G_W (plane W) at corner (x, y, z) */
#define G(W, x, y, z) volume[(W) * NC + AT(x, y, z, nx + 1, ny + 1)]
/* Phi of one face from its corners' sums: B = (b0 + SG * bk) * (1 / N) */
#define PHI(b0, bk, SG) ((real)1 - fmin(fmax(((b0) + ((SG) > 0 ? (bk) : -(bk))) * INV_N, (real)0), (real)1))

kernel void face_transmission(global const real* restrict volume, global real* restrict phi,
                              const int nx, const int ny, const int nz)
{
    WORK_ITEM;
#if DIMS == 3
    const int NC = (nx + 1) * (ny + 1) * (nz + 1);
    const int N = nx * ny * nz;
    const real INV_N = (real)0.25;
    /* a face of numpy axis 0 (z) at plane PZ: corners over (y, x) lexicographic */
#define FACE_Z_PHI(PZ, SG) PHI(((G(0, x, y, PZ) + G(0, x + 1, y, PZ)) + G(0, x, y + 1, PZ)) + G(0, x + 1, y + 1, PZ), \
                               ((G(3, x, y, PZ) + G(3, x + 1, y, PZ)) + G(3, x, y + 1, PZ)) + G(3, x + 1, y + 1, PZ), SG)
    /* numpy axis 1 (y) at plane PY: corners over (z, x) */
#define FACE_Y_PHI(PY, SG) PHI(((G(0, x, PY, z) + G(0, x + 1, PY, z)) + G(0, x, PY, z + 1)) + G(0, x + 1, PY, z + 1), \
                               ((G(2, x, PY, z) + G(2, x + 1, PY, z)) + G(2, x, PY, z + 1)) + G(2, x + 1, PY, z + 1), SG)
    /* numpy axis 2 (x) at plane PX: corners over (z, y) */
#define FACE_X_PHI(PX, SG) PHI(((G(0, PX, y, z) + G(0, PX, y + 1, z)) + G(0, PX, y, z + 1)) + G(0, PX, y + 1, z + 1), \
                               ((G(1, PX, y, z) + G(1, PX, y + 1, z)) + G(1, PX, y, z + 1)) + G(1, PX, y + 1, z + 1), SG)
    const int j = AT(x, y, z, nx, ny);
    /* K = (-1,0,0) (0,-1,0) (0,0,-1) (0,0,1) (0,1,0) (1,0,0): the source below along an
       axis sends +1 (the face plane c's own), above sends -1 (plane c + 1) */
    phi[j] = FACE_Z_PHI(z, 1);
    phi[N + j] = FACE_Y_PHI(y, 1);
    phi[2 * N + j] = FACE_X_PHI(x, 1);
    phi[3 * N + j] = FACE_X_PHI(x + 1, -1);
    phi[4 * N + j] = FACE_Y_PHI(y + 1, -1);
    phi[5 * N + j] = FACE_Z_PHI(z + 1, -1);
#else
    const int NC = (nx + 1) * (ny + 1);
    const int N = nx * ny;
    const real INV_N = (real)0.5;
#define FACE_Y_PHI(PY, SG) PHI(G(0, x, PY, z) + G(0, x + 1, PY, z), G(2, x, PY, z) + G(2, x + 1, PY, z), SG)
#define FACE_X_PHI(PX, SG) PHI(G(0, PX, y, z) + G(0, PX, y + 1, z), G(1, PX, y, z) + G(1, PX, y + 1, z), SG)
    const int j = AT(x, y, z, nx, ny);
    /* K = (-1,0) (0,-1) (0,1) (1,0) */
    phi[j] = FACE_Y_PHI(y, 1);
    phi[N + j] = FACE_X_PHI(x, 1);
    phi[2 * N + j] = FACE_X_PHI(x + 1, -1);
    phi[3 * N + j] = FACE_Y_PHI(y + 1, -1);
#endif
}
