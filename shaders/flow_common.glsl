// flowlight: where a cell lives on the light texture, and the boundary rule.
//
// Prepended to every stage by flowlight/backends/gl.py, which defines:
//   DIMS              2 or 3
//   TILE_W, NY, NZ    a tile's width in texels, its height, the slice count (1 in 2D)
//   COLS              tile columns of the sliced atlas (1 in 2D)
//   PACKED            four cells along x share one RGBA texel (lane = x % 4)
//   LAST_LANE         with PACKED: the lane of the last cell of a row, (nx - 1) % 4
//   CHANNELS          1 or 3 (3 rides in RGBA, alpha unused and kept 0)
//   BOUNDARY_DARK, BOUNDARY_CLAMP or BOUNDARY_SKY
//
// Cells are addressed as ivec3(x, y, z), x in texels (so in groups of four when
// PACKED), z = 0 in 2D. DESIGN.md's atlas: slice z is the tile at column z % COLS,
// row z / COLS, without gutters; the boundary is written out in load() below,
// since texelFetch ignores wrap modes.

#ifdef PACKED
#define LIGHT vec4      // four cells' light (one channel)
#define SCALAR vec4     // four cells' transmittance or axis factor
#elif CHANNELS == 1
#define LIGHT float
#define SCALAR float
#else
#define LIGHT vec4      // r, g, b and an unused 0
#define SCALAR float
#endif

const ivec3 GRID = ivec3(TILE_W, NY, NZ);

#if DIMS == 3
ivec2 tile_origin(int z) { return ivec2((z % COLS) * TILE_W, (z / COLS) * NY); }
ivec2 texel_of(ivec3 cell) { return tile_origin(cell.z) + cell.xy; }
ivec3 cell_of(ivec2 texel) {
    int col = texel.x / TILE_W;
    int row = texel.y / NY;
    return ivec3(texel.x - col * TILE_W, texel.y - row * NY, row * COLS + col);
}
#else
ivec2 texel_of(ivec3 cell) { return cell.xy; }
ivec3 cell_of(ivec2 texel) { return ivec3(texel, 0); }
#endif
