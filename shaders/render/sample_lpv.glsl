// Sampling the lpv model's coefficients (DESIGN.md "Light propagation volumes"), the
// GLSL twin of flowlight.light.lpv_sampling.lpv_shading(..., float32). Include it after
// defining DIMS (2 or 3) and CHANNELS (1 or 3).
//
// One RGBA32F texture per colour channel, laid out as render/sample_volume.glsl's volume
// (the plain atlas in 3D): texel = (v0, vx, vy, vz) of that channel (2D: vz unused).
// The interpolation is sample_volume.glsl's, on all four coefficients at once; the
// shading is what a white Lambertian surface sends back, E(n) / pi (2D: E(n) / 2):
// r0 v0 - r1 (v . n), with along = (vx nx + vy ny) + vz nz, each operation `precise`.
#include "render/sample_volume.glsl"

uniform sampler2D u_lpv_red;     // channel 0 (the only one with CHANNELS 1)
#if CHANNELS == 3
uniform sampler2D u_lpv_green;
uniform sampler2D u_lpv_blue;
#endif
uniform float u_lpv_r0;          // the shading weights, rounded once on the host
uniform float u_lpv_r1;

vec4 lpv_cell(sampler2D s, int x, int y, int z) {
#if DIMS == 3
    ivec2 texel = ivec2((z % u_columns) * u_grid.x + x, (z / u_columns) * u_grid.y + y);
#else
    ivec2 texel = ivec2(x, y);
#endif
    return texelFetch(s, texel, 0);
}

vec4 lpv_blend(vec4 a, vec4 b, float f) {
    precise vec4 r = a * (1.0 - f) + b * f;
    return r;
}

vec4 lpv_bilinear(sampler2D s, int x0, int x1, float fx, int y0, int y1, float fy, int z) {
    vec4 a = lpv_blend(lpv_cell(s, x0, y0, z), lpv_cell(s, x1, y0, z), fx);
    vec4 b = lpv_blend(lpv_cell(s, x0, y1, z), lpv_cell(s, x1, y1, z), fx);
    return lpv_blend(a, b, fy);
}

// The coefficients of one channel at p, interpolated as sample_volume interpolates light.
vec4 lpv_sample(sampler2D s, VOLUME_POS p) {
    int x0, x1, y0, y1;
    float fx, fy;
    volume_axis(p.x, u_grid.x, x0, x1, fx);
    volume_axis(p.y, u_grid.y, y0, y1, fy);
#if DIMS == 3
    int z0, z1;
    float fz;
    volume_axis(p.z, u_grid.z, z0, z1, fz);
    return lpv_blend(lpv_bilinear(s, x0, x1, fx, y0, y1, fy, z0), lpv_bilinear(s, x0, x1, fx, y0, y1, fy, z1), fz);
#else
    return lpv_bilinear(s, x0, x1, fx, y0, y1, fy, 0);
#endif
}

float lpv_shade(vec4 v, VOLUME_POS n) {
#if DIMS == 3
    precise float along = (v.y * n.x + v.z * n.y) + v.w * n.z;
#else
    precise float along = v.y * n.x + v.z * n.y;
#endif
    precise float r = u_lpv_r0 * v.x - u_lpv_r1 * along;
    return r;
}

// The shading of every channel at p for the unit normal n (grey: the one channel thrice).
vec3 lpv_shading(VOLUME_POS p, VOLUME_POS n) {
#if CHANNELS == 3
    return vec3(lpv_shade(lpv_sample(u_lpv_red, p), n), lpv_shade(lpv_sample(u_lpv_green, p), n), lpv_shade(lpv_sample(u_lpv_blue, p), n));
#else
    return vec3(lpv_shade(lpv_sample(u_lpv_red, p), n));
#endif
}
