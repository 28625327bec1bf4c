// Evaluate the volume sampler at points (captured by transform feedback), to check the
// GLSL against flowlight.sampling. fudge 0 gives the plain interpolation Ss.
#include "render/sample_volume.glsl"

in VOLUME_POS in_point;
in VOLUME_POS in_normal;
uniform float u_fudge;
out vec3 out_value;

void main() {
    out_value = sample_normal_rule(in_point, in_normal, u_fudge);
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}
