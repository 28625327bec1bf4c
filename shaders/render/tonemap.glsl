// The documented tone map (flowlight.io.tone.tone_map): x = L * 2^exposure, then the curve
// u_tone names (render/tone_curve.glsl: 0 the linear sRGB(1 - exp(-x)), which an unset
// uniform gives, as flowlight render draws; 1 the log curve over u_tone_stops stops).
// Quantised to 8 bits on the host.
#include "render/tone_curve.glsl"
uniform float u_exposure;
uniform int u_tone;
uniform float u_tone_stops;

vec3 tone_map(vec3 light) {
    return tone_curve(light * exp2(u_exposure), u_tone, u_tone_stops);
}
