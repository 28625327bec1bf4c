// The two tone curves of flowlight.io.tone (the Python copy; tests/test_tone.py holds the
// two within float32 rounding), of the exposed light x = L * 2^exposure:
//   TONE_LINEAR: sRGB(1 - exp(-x)) per channel;
//   TONE_LOG:    d = min(1, log2(1 + m * 2^S / 4) / S) for the largest channel m, over
//                a range of S = `stops` stops, every channel scaled with it (x * d / m):
//                white at x = 4, each stop below 1/S of the display, black S stops down.
#define TONE_LINEAR 0
#define TONE_LOG 1
const float TONE_WHITE = 4.0;

vec3 srgb_encode(vec3 linear) {
    vec3 x = clamp(linear, 0.0, 1.0);
    return mix(1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, 12.92 * x, lessThanEqual(x, vec3(0.0031308)));
}

vec3 tone_curve(vec3 x, int tone, float stops) {
    if (tone == TONE_LOG) {
        float m = max(x.r, max(x.g, x.b));
        if (!(m > 0.0)) return vec3(0.0);
        float d = min(1.0, log2(1.0 + m * (exp2(stops) / TONE_WHITE)) / stops);
        return clamp(x * (d / m), 0.0, 1.0);
    }
    return srgb_encode(1.0 - exp(-x));
}
