// flowlight: the lpv's injection of one frame on the device (DESIGN.md "Injection", "The
// lit frame"; the host's flowlight.light.lpv_frame, kernels/lpv_frame.cl on OpenCL), after
// the flow's frame passes for the scene without its albedo (flow/frame_objects.frag, and
// flow/frame_emission.frag with the scratchpad's points: E = E_scene + scratchpad, no
// bounce) have drawn T and that E on the flow's layout. One fragment a cell of the lpv's
// plain atlas (LPV_COLS tile columns, no gutters):
//
//   per channel, over the exposed faces in slot order (numpy axis order, side -1, +1;
//   the face of the solid cell s = c - side e_k, normal side e_k into c):
//       b   = albedo(s) * r(face)       (r by the exact traversal, flow/frame.glsl)
//             [+ albedo(s) * Y0 * max(0, c00 u0 - side * c0a u_a), FURTHER;
//              u = V(c) at the frame's start, a the face's world axis]
//       E   = E + b,  D_k = D_k + side * b
//   J0 = K0 * E, J[1 + a] = K1 * D_k (a = DIMS - 1 - k): result_ch, one RGBA per channel;
//   (T, E) into result_CHANNELS: the transmittance the lpv iteration reads (.x) and the
//   frame's emission for reads.
//
// The flow's defines (from the flow's GL backend that draws the frame, its layout) and
// LPV_COLS, ALBEDO, FURTHER. Everything float32; products and sums `precise`.
#include "flow/frame.glsl"

FIELD_SAMPLERS(emission)
#ifdef ALBEDO
FIELD_SAMPLERS(albedo)
#endif
#ifdef FURTHER
uniform sampler2D coefficients_0;
#if CHANNELS == 3
uniform sampler2D coefficients_1;
uniform sampler2D coefficients_2;
#endif
#endif
uniform float K0;
uniform float K1;
uniform float Y0;
uniform float c00;
uniform float c0a;

#if PHASES == 2 && CHANNELS == 3
layout(location = 2) out vec4 result_2;
layout(location = 3) out vec4 result_3;
#endif

ivec2 lpv_texel(ivec3 c) { return ivec2((c.z % LPV_COLS) * GRID.x + c.x, (c.z / LPV_COLS) * GRID.y + c.y); }

#ifdef FURTHER
vec4 coefficients_at(int ch, ivec3 c) {
#if CHANNELS == 3
    if (ch == 1) return texelFetch(coefficients_1, lpv_texel(c), 0);
    if (ch == 2) return texelFetch(coefficients_2, lpv_texel(c), 0);
#endif
    return texelFetch(coefficients_0, lpv_texel(c), 0);
}
#endif

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec3 c = ivec3(texel.x % GRID.x, texel.y % GRID.y, (texel.y / GRID.y) * LPV_COLS + texel.x / GRID.x);
    vec4 j[3] = vec4[3](vec4(0.0), vec4(0.0), vec4(0.0));
    vec4 et = vec4(0.0);
    if (is_cell(c)) {
        float t = FETCH_CELL(transmittance, c).r;
        vec4 e = FETCH_CELL(emission, c);
        vec3 d[3] = vec3[3](vec3(0.0), vec3(0.0), vec3(0.0));  // per channel, D by numpy axis
#ifdef ALBEDO
        // the exposed faces first, then one loop traces them: the traversal compiled
        // once (flow/frame_emission.frag: one copy per face made llvmpipe's shader slow)
        int slots[2 * DIMS];
        int nfaces = 0;
        if (t > 0.0) {
            for (int slot = 0; slot < 2 * DIMS; ++slot) {
                ivec3 n = ivec3(0);
                n[(DIMS - 1) - slot / 2] = (slot & 1) == 1 ? 1 : -1;
                if (is_cell(c - n) && FETCH_CELL(transmittance, c - n).r == 0.0) {
                    slots[nfaces] = slot;
                    nfaces += 1;
                }
            }
        }
        for (int i = 0; i < nfaces; ++i) {
            int slot = slots[i];
            int k = slot / 2;
            int side = (slot & 1) == 1 ? 1 : -1;
            ivec3 n = ivec3(0);
            n[(DIMS - 1) - k] = side;
            ivec3 s = c - n;
            vec4 a = FETCH_CELL(albedo, s);
            vec3 r = face_light(s, vec3(n), flat_of(s));
            for (int ch = 0; ch < CHANNELS; ++ch) {
                precise float b = a[ch] * r[ch];
#ifdef FURTHER
                vec4 u = coefficients_at(ch, c);
                precise float lobe = c00 * u.x - (float(side) * c0a) * u[DIMS - k];
                precise float fb = a[ch] * (Y0 * max(0.0, lobe));
                b = b + fb;
#endif
                precise float bounced = e[ch] + b;
                e[ch] = bounced;
                precise float along = d[ch][k] + float(side) * b;
                d[ch][k] = along;
            }
        }
#endif
        for (int ch = 0; ch < CHANNELS; ++ch) {
            precise float j0 = K0 * e[ch];
            j[ch].x = j0;
            for (int k = 0; k < DIMS; ++k) {
                precise float jk = K1 * d[ch][k];
                j[ch][DIMS - k] = jk;
            }
        }
        et = vec4(t, e.r, e.g, e.b);
    }
#if CHANNELS == 1
    result_0 = j[0];
    result_1 = et;
#else
    result_0 = j[0];
    result_1 = j[1];
    result_2 = j[2];
    result_3 = et;
#endif
}
