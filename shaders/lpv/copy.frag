// flowlight: the lpv's coefficients set to its injection J on the device, texel for texel
// (the accumulated frame's start under the geometry volume: V = J, DESIGN.md "The
// accumulated frame" step 3). CHANNELS 1 or 3: one RGBA texture a channel.

uniform sampler2D source_0;
#if CHANNELS == 3
uniform sampler2D source_1;
uniform sampler2D source_2;
#endif

layout(location = 0) out vec4 result_0;
#if CHANNELS == 3
layout(location = 1) out vec4 result_1;
layout(location = 2) out vec4 result_2;
#endif

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    result_0 = texelFetch(source_0, texel, 0);
#if CHANNELS == 3
    result_1 = texelFetch(source_1, texel, 0);
    result_2 = texelFetch(source_2, texel, 0);
#endif
}
