// Fixed-function mode, static geometry: the colour of each vertex was sampled on the
// host (the normal rule, times albedo, plus emission); the hardware only interpolates
// it across the triangle (Gouraud).
in vec3 in_position;
in vec3 in_normal;
in vec3 in_colour;
uniform mat4 u_view_projection;

out vec3 v_colour;
out vec3 v_position;
out vec3 v_normal;

void main() {
    v_colour = in_colour;
    v_position = in_position;
    v_normal = in_normal;
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
