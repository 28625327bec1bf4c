// The documented tone map (flowlight.io.images.tone_map): x = L * 2^exposure,
// d = 1 - exp(-x), then the sRGB transfer function. Quantised to 8 bits on the host.
uniform float u_exposure;

vec3 srgb_encode(vec3 linear) {
    vec3 x = clamp(linear, 0.0, 1.0);
    return mix(1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, 12.92 * x, lessThanEqual(x, vec3(0.0031308)));
}

vec3 tone_map(vec3 light) {
    vec3 x = light * exp2(u_exposure);
    return srgb_encode(1.0 - exp(-x));
}
