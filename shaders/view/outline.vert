// The view's wall outlines: the walls' crease edges as lines, (x, y, z) in cell units,
// drawn a little nearer the camera than the walls they lie on (no fighting with them).
in vec3 in_position;
uniform mat4 u_view_projection;

void main() {
    gl_Position = u_view_projection * vec4(in_position, 1.0);
    gl_Position.z -= 2e-4 * gl_Position.w;
}
