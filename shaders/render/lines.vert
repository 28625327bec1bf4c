// The 2D view's outlines (walls, objects): points (x, y) in cell units, y down.
in vec2 in_point;
uniform vec2 u_grid_size;
out vec2 v_point;

void main() {
    v_point = in_point;
    gl_Position = vec4(2.0 * in_point.x / u_grid_size.x - 1.0, 1.0 - 2.0 * in_point.y / u_grid_size.y, 0.0, 1.0);
}
