// The classroom paint demo's display, vertex stage: the canvas rectangle (the viewport)
// covered by a triangle strip from gl_VertexID, no buffers needed.
out vec2 uv;
void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    uv = vec2(corner.x, 1.0 - corner.y);  // row 0 of the grid at the top
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
