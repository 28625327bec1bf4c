// Sampling the volume (DESIGN.md "Sampling the volume"), the GLSL twin of
// flowlight/sampling.py. Include it after defining DIMS (2 or 3).
//
// The volume is one RGBA32F texture: in 2D the field itself (texel (x, y) = V[y, x]);
// in 3D the sliced atlas without gutters, slice z at tile column z % u_columns and tile
// row z / u_columns (texel row = numpy atlas row). Cells are read exactly with
// texelFetch, so the interpolation and the clamp at the edges are written out here
// (texelFetch ignores filtering and wrap modes). rgb is the light; a is a wall mask the
// 2D view uses (1: a solid cell without emission).
//
// Positions are (x, y[, z]) in cell units; cell centres at integer + 0.5.
//
// The blends and the normal rule are `precise`: each operation rounds once, in the order
// written, with no fused multiply-add and no rewriting of a (1 - f) + b f into a lerp
// (Mesa does both otherwise). flowlight.light.sampling.sample(..., dtype=float32) does
// the same float32 operations in the same order, so the host's fixed-function vertex
// colours and this code agree bit for bit (tests/test_render.py).

#if DIMS == 3
#define VOLUME_POS vec3
#else
#define VOLUME_POS vec2
#endif

uniform sampler2D u_volume;
uniform ivec3 u_grid;    // (nx, ny, nz); nz = 1 in 2D
uniform int u_columns;   // atlas tile columns (3D)

vec4 volume_cell(int x, int y, int z) {
#if DIMS == 3
    ivec2 texel = ivec2((z % u_columns) * u_grid.x + x, (z / u_columns) * u_grid.y + y);
#else
    ivec2 texel = ivec2(x, y);
#endif
    return texelFetch(u_volume, texel, 0);
}

// One axis: the lower and upper centre indices around p and the weight of the upper,
// clamped to the outermost centres like sampling.interpolate (lo <= n - 2, so f reaches 1
// at the last centre; a one-cell axis gives lo = hi = 0, f = 0).
void volume_axis(float p, int n, out int lo, out int hi, out float f) {
    float u = clamp(p - 0.5, 0.0, float(n - 1));
    lo = min(int(floor(u)), max(n - 2, 0));
    hi = min(lo + 1, n - 1);
    f = u - float(lo);
}

// The weights as flowlight.light.sampling forms them, (1 - f) and f: exact at f = 0 and at
// f = 1 (the last centre), which mix's a + f (b - a) is not.
vec3 volume_blend(vec3 a, vec3 b, float f) {
    precise vec3 r = a * (1.0 - f) + b * f;
    return r;
}

vec3 volume_bilinear(int x0, int x1, float fx, int y0, int y1, float fy, int z) {
    vec3 a = volume_blend(volume_cell(x0, y0, z).rgb, volume_cell(x1, y0, z).rgb, fx);
    vec3 b = volume_blend(volume_cell(x0, y1, z).rgb, volume_cell(x1, y1, z).rgb, fx);
    return volume_blend(a, b, fy);
}

// Bilinear (2D) or trilinear (3D) light at p: in 3D two bilinear fetches in the
// neighbouring slices and a blend.
vec3 sample_volume(VOLUME_POS p) {
    int x0, x1, y0, y1;
    float fx, fy;
    volume_axis(p.x, u_grid.x, x0, x1, fx);
    volume_axis(p.y, u_grid.y, y0, y1, fy);
#if DIMS == 3
    int z0, z1;
    float fz;
    volume_axis(p.z, u_grid.z, z0, z1, fz);
    return volume_blend(volume_bilinear(x0, x1, fx, y0, y1, fy, z0), volume_bilinear(x0, x1, fx, y0, y1, fy, z1), fz);
#else
    return volume_bilinear(x0, x1, fx, y0, y1, fy, 0);
#endif
}

// The normal rule (the talk's gradient): Ss + F * (Sn - Ss), Sn one cell along n.
vec3 sample_normal_rule(VOLUME_POS p, VOLUME_POS n, float fudge) {
    vec3 ss = sample_volume(p);
    vec3 sn = sample_volume(p + n);
    precise vec3 r = ss + fudge * (sn - ss);
    return r;
}
