// Per-pixel mode, vertex stage: pass the surface point and normal on; the lighting is
// done per fragment.
in vec3 in_position;
in vec3 in_normal;
in vec3 in_albedo;
in vec3 in_emission;
uniform mat4 u_view_projection;

out vec3 v_position;
out vec3 v_normal;
flat out vec3 v_albedo;
flat out vec3 v_emission;

void main() {
    v_position = in_position;
    v_normal = in_normal;
    v_albedo = in_albedo;
    v_emission = in_emission;
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
