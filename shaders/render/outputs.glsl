// The renderer's four colour attachments, written by every fragment shader:
// 0 the display colour (tone mapped), 1 the linear HDR colour (for EXR),
// 2 the surface point (x, y, z) and the object id + 1 (0: nothing drawn),
// 3 the normal used and gl_PrimitiveID, so tests can redo each pixel on the host.
// With OUTPUTS 1 (a window's picture: one attachment) only the display colour is
// written, and nothing is computed for the other three (gl_PrimitiveID costs llvmpipe
// a pass over every primitive); the display colour is computed the same either way.
#ifndef OUTPUTS
#define OUTPUTS 4
#endif

layout(location = 0) out vec4 out_display;
#if OUTPUTS == 4
layout(location = 1) out vec4 out_linear;
layout(location = 2) out vec4 out_position;
layout(location = 3) out vec4 out_normal;

uniform float u_object_id;
#endif

void write_outputs(vec3 linear, vec3 display, vec3 position, vec3 normal) {
    out_display = vec4(display, 1.0);
#if OUTPUTS == 4
    out_linear = vec4(linear, 1.0);
    out_position = vec4(position, u_object_id + 1.0);
    out_normal = vec4(normal, float(gl_PrimitiveID));
#endif
}
