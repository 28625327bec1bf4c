// flowlight: where a cell lives on the light texture.
//
// Included first by every stage of the flow (flow/*.vert, flow/*.frag); flowlight.backends.gl
// defines:
//   DIMS              2 or 3
//   TILE_W, NY, NZ    a slice's width in texels, its height, the slice count (1 in 2D)
//   COLS              tile columns of the atlas (1 in 2D)
//   TILE_PAD          unused texel columns that make a tile's width a multiple of PHASES
//   PHASES            2 or 4: texels a fragment computes (texture per column phase)
//   PACKED            four cells along x share one RGBA texel (lane = x % 4)
//   LAST_LANE         with PACKED: the lane of the last cell of a row, (nx - 1) % 4
//   CHANNELS          1 or 3 (3 rides in RGBA, alpha unused)
//   BOUNDARY_DARK, BOUNDARY_CLAMP or BOUNDARY_SKY
//
// Cells are addressed as ivec3(x, y, z), x in texels (so in groups of four when
// PACKED), z = 0 in 2D. DESIGN.md's sliced atlas with a one-texel gutter: each slice
// is a tile of (TILE_W + 2 + TILE_PAD) x (NY + 2) texels, the cells inside a frame of gutter
// texels, and a 3D volume has a gutter tile before slice 0 and after slice NZ - 1.
// Tile t = z + 1 sits at tile column t % COLS, tile row t / COLS. The gutters are
// what a cell next to the boundary reads: every pass redraws them with 0 (dark) or,
// across y and z, the nearest edge cell (clamp); flow/iterate.frag has the details.
//
// PHASES texels per fragment: every field lies on PHASES textures, _k holding the
// texel columns x with x % PHASES == k (texel x at column x / PHASES of texture
// x % PHASES), and a fragment computes texels (PHASES * i + k, y), k = 0 .. PHASES - 1,
// into PHASES render targets. Tile widths are multiples of PHASES, so a fragment's
// texels never straddle two tiles and a texel's phase is known where the shader is
// compiled.

#ifdef PACKED
#define LIGHT vec4      // four cells' light (one channel)
#define SCALAR vec4     // four cells' transmittance or axis factor
#elif CHANNELS == 1
#define LIGHT float
#define SCALAR float
#else
#define LIGHT vec4      // r, g, b and an unused alpha
#define SCALAR float
#endif

const ivec3 GRID = ivec3(TILE_W, NY, NZ);
const int TILE_WG = TILE_W + 2 + TILE_PAD;  // a tile's size with its gutter (width: PHASES * n)
const int TILE_HG = NY + 2;

// Integer division of a texel coordinate (>= 0, < 2^14) by a constant, in float:
// (n + 0.5) / d lies at least 0.5 / d from an integer and float32 is off by less
// than n * 2^-23 / d, so the truncation is exact; llvmpipe's vector integer
// division is much slower.
#define DIVIDE(n, d) int((float(n) + 0.5) * (1.0 / float(d)))

#if DIMS == 3
// the texel of cell (0, 0) of slice z (z = -1 and NZ: the gutter tiles)
ivec2 tile_origin(int z) {
    int t = z + 1;
    int row = DIVIDE(t, COLS);
    return ivec2((t - row * COLS) * TILE_WG + 1, row * TILE_HG + 1);
}
ivec2 texel_of(ivec3 cell) { return tile_origin(cell.z) + cell.xy; }
ivec3 cell_of(ivec2 texel) {
    int col = DIVIDE(texel.x, TILE_WG);
    int row = DIVIDE(texel.y, TILE_HG);
    return ivec3(texel.x - col * TILE_WG - 1, texel.y - row * TILE_HG - 1, row * COLS + col - 1);
}
#else
ivec2 texel_of(ivec3 cell) { return cell.xy + 1; }
ivec3 cell_of(ivec2 texel) { return ivec3(texel - 1, 0); }
#endif
