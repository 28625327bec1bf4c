// flowlight: a point's emission, added to the target by blending (ONE, ONE):
// dst = dst + E, one float32 addition rounded once, as L' = T * G + E.
#include "flow/common.glsl"
flat in vec4 colour;
out vec4 result;

void main() {
    result = colour;
}
